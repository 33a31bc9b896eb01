"""A planar model plant for controller tests: a LoCO-like vehicle and a pinhole camera.

Surge has quadratic drag (``m u' = T u_cmd - X |u| u``: LoCO's mass, two T100s and its
surge drag, so a full command gives 1.5 m/s); yaw is a first-order lag towards the
quadratic-drag turn rate ``0.771 sqrt(|cmd|)`` rad/s (LoCO's, docs/sources.md#plus-control).
The diver stands at the origin; the camera sees their shoulders (pose) and a box 1.5
times as wide, and its frames arrive ``latency_s`` after capture.  Nothing here is
fitted to the simulator: it is a plant simple enough to reason about.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from adroc.types import BoundingBox, Command, Keypoint, PerceptionFrame, Shoulders

W, H = 640, 480
HFOV_DEG = 64.0
FOCAL_PX = (W / 2) / math.tan(math.radians(HFOV_DEG) / 2)
MASS_KG, THRUST_N, DRAG_X = 13.2, 2 * 23.15, 20.6
YAW_RATE_FULL_RAD_S, YAW_TAU_S = 0.771, 0.25


@dataclass
class Plant:
    """Vehicle at (x, y) [m] heading ``psi_rad``; the diver at the origin."""

    x_m: float
    y_m: float = 0.0
    psi_rad: float = 0.0
    u_m_s: float = 0.0
    r_rad_s: float = 0.0
    shoulder_m: float = 0.40
    t_s: float = 0.0
    diver_speed_m_s: float = 0.0
    diver_x_m: float = 0.0
    push_rad_s: float = 0.0
    """An external turn rate added to the vehicle's own (a push, + to starboard)."""
    log: list[tuple[float, float, float]] = field(default_factory=list)

    @classmethod
    def facing_diver(cls, distance_m: float, bearing_deg: float = 0.0) -> Plant:
        """``distance_m`` from the diver, who is ``bearing_deg`` to starboard of the bow."""
        psi = math.pi - math.radians(bearing_deg)  # the diver is at the origin, we are on +x
        return cls(x_m=distance_m, psi_rad=psi)

    @property
    def ideal_distance_m(self) -> float:
        """Where the pose PD is 1 with the paper's ratio 0.2."""
        return FOCAL_PX * self.shoulder_m / (0.2 * W)

    def distance_m(self) -> float:
        return math.hypot(self.x_m - self.diver_x_m, self.y_m)

    def bearing_rad(self) -> float:
        """The diver's bearing from the bow [rad], + to starboard."""
        to_diver = math.atan2(-self.y_m, self.diver_x_m - self.x_m)
        return (to_diver - self.psi_rad + math.pi) % (2 * math.pi) - math.pi

    def step(self, cmd: Command, dt: float = 0.02) -> None:
        """Advance by ``dt`` [s] under ``cmd``."""
        u_dot = (THRUST_N * cmd.surge - DRAG_X * abs(self.u_m_s) * self.u_m_s) / MASS_KG
        rate = math.copysign(YAW_RATE_FULL_RAD_S * math.sqrt(abs(cmd.yaw)), cmd.yaw)
        self.r_rad_s += (rate - self.r_rad_s) * dt / YAW_TAU_S
        self.u_m_s += u_dot * dt
        self.psi_rad += (self.r_rad_s + self.push_rad_s) * dt
        self.x_m += self.u_m_s * math.cos(self.psi_rad) * dt
        self.y_m += self.u_m_s * math.sin(self.psi_rad) * dt
        self.diver_x_m += self.diver_speed_m_s * dt
        self.t_s += dt
        self.log.append((self.t_s, self.distance_m(), self.bearing_rad()))

    def frame(self) -> PerceptionFrame:
        """What the camera sees now: shoulders and a box, or nothing outside the view."""
        b = self.bearing_rad()
        d = self.distance_m()
        if abs(b) >= math.radians(HFOV_DEG / 2):
            return PerceptionFrame(self.t_s, W, H, boxes=(), shoulders=())
        cx = W / 2 + FOCAL_PX * math.tan(b)
        half_px = 0.5 * FOCAL_PX * self.shoulder_m / (d * math.cos(b))
        cy = H / 2
        box = BoundingBox(cx - 1.5 * half_px, cy - 3 * half_px, cx + 1.5 * half_px,
                          cy + 3 * half_px, 0.9, "diver")
        sh = Shoulders(Keypoint(cx - half_px, cy, 0.9), Keypoint(cx + half_px, cy, 0.9))
        return PerceptionFrame(self.t_s, W, H, boxes=(box,), shoulders=(sh,))


def run_closed_loop(adroc, plant: Plant, seconds: float, latency_s: float = 0.1,
                    frame_rate_hz: float = 10.0, perception_until_s: float = math.inf):
    """Drive ``plant`` with ``adroc`` for ``seconds``; frames arrive ``latency_s`` late.

    Returns the commands and states per 0.02 s step.
    """
    pending: list[tuple[float, PerceptionFrame]] = []
    next_frame_s = 0.0
    out = []
    steps = round(seconds / 0.02)
    for _ in range(steps):
        t = plant.t_s
        if t + 1e-9 >= next_frame_s:
            next_frame_s += 1.0 / frame_rate_hz
            if t < perception_until_s:
                pending.append((t + latency_s, plant.frame()))
        while pending and pending[0][0] <= t + 1e-9:
            arrival, f = pending.pop(0)
            adroc.observe(f, arrival)
        cmd = adroc.step(t)
        out.append((t, cmd, adroc.state))
        plant.step(cmd)
    return out
