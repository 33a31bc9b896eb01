"""The simulated world: vehicle, diver, camera, water and simulated perception, as an env.

:class:`DiverApproachEnv` is a Gymnasium-style environment: ``reset(seed=...)``
and ``step(command)`` advance the physics one fixed step, and the observation
holds the perception frames that arrived in that step (with their capture
timestamps).  :mod:`adroc.sim.closed_loop` closes the loop with the ADROC core.
Everything random draws from one ``numpy.random.Generator`` made from the seed,
so one seed gives one byte-identical run.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from adroc.sim import env_kernel as WK
from adroc.sim.camera import Camera
from adroc.sim.diver.body import LEFT_SHOULDER, RIGHT_SHOULDER
from adroc.sim.diver.model import Diver, DriftParams, Hover, Posture, SwimTo, TurnTo
from adroc.sim.diver.motion import D_POS, D_PSI, N_DIVER_STATE, DiverArrays, wrap_angle
from adroc.sim.perception.model import SimPerception
from adroc.sim.perception.profile import load_perception_profile
from adroc.sim.scenario import Scenario
from adroc.sim.vehicle import kernel as VK
from adroc.sim.vehicle.model import Vehicle
from adroc.sim.vehicle.profile import load_vehicle_profile
from adroc.sim.water import load_water_profile
from adroc.types import Command, PerceptionFrame

TURN_RAD = math.radians(60.0)
"""How far the 'turn' diver turns from facing the vehicle (assumption: a diver looking about)."""
POSTURE_HOLD_S = (6.0, 14.0)
"""While hovering, the diver holds "arms at the sides" for a uniform 6-14 s ... (assumption)"""
POSTURE_OTHER_S = (1.5, 4.0)
"""... then opens the arms or fins for 1.5-4 s (assumption: divers gesture and scull to
hold station; the paper names open arms as the reason box PD is unreliable, §IV-B)."""


@dataclass(slots=True)
class Observation:
    """What the robot gets in one step: the time and the perception frames that arrived."""

    time_s: float
    frames: list[PerceptionFrame] = field(default_factory=list)


def _posture_changes(s: Scenario, rng: np.random.Generator) -> Iterator[Hover]:
    """The hovering diver's postures up to 10 s past the time limit, then arms at the sides."""
    t = 0.0
    while t < s.time_limit_s + 10.0:
        hold = float(rng.uniform(*POSTURE_HOLD_S))
        other = float(rng.uniform(*POSTURE_OTHER_S))
        posture: Posture = "arms_open" if rng.random() < 0.5 else "finning"
        yield Hover(hold, "arms_side")
        yield Hover(other, posture)
        t += hold + other
    yield Hover(posture="arms_side")


def _diver_script(s: Scenario, rng: np.random.Generator) -> tuple[Any, ...] | Iterator[Hover]:
    if s.diver_motion == "swim":
        # Cross the vehicle's line of sight from west to east, 4 m each way.
        return (SwimTo(((0.0, 4.0, s.depth_m),), speed_m_s=max(s.diver_speed_m_s, 0.05)),
                Hover(posture="arms_side"))
    if s.diver_motion == "drift":  # sideways across the view, 4 m, still facing the vehicle
        return (SwimTo(((0.0, 4.0, s.depth_m),), speed_m_s=max(s.diver_speed_m_s, 0.05),
                       face_travel=False, posture=None), Hover())
    if s.diver_motion == "turn":  # 60° either way and back, 4 s pauses, to the time limit
        turn = (Hover(4.0), TurnTo(math.pi + TURN_RAD), Hover(4.0), TurnTo(math.pi), Hover(4.0),
                TurnTo(math.pi - TURN_RAD), Hover(4.0), TurnTo(math.pi))
        return turn * math.ceil((s.time_limit_s + 10.0) / 24.0) + (Hover(),)
    if s.diver_motion == "static" or not s.posture_changes:
        return (Hover(posture="arms_side"),)
    if not isinstance(rng.bit_generator, np.random.PCG64):  # pragma: no cover - not default_rng
        return tuple(_posture_changes(s, rng))
    # Drawn lazily, as the diver gets there (Diver.ensure_legs), from a copy of ``rng``;
    # ``rng`` moves on by the numbers the whole script draws (three per change, one 64-bit
    # step each), so every later draw is the one it would have been.
    lazy = np.random.Generator(np.random.PCG64())
    lazy.bit_generator.state = rng.bit_generator.state
    segments = sum(1 for _ in _posture_changes(s, copy.deepcopy(rng)))  # O(1) memory
    rng.bit_generator.advance(3 * (segments - 1) // 2)
    return _posture_changes(s, lazy)


def default_camera() -> Camera:
    """LoCO's camera in the pool: 80° in air (its authors' simulator), behind a flat port."""
    return Camera.behind_flat_port()


def ideal_distance_m(camera: Camera, shoulder_width_m: float, pose_target_ratio: float) -> float:
    """Distance at which this diver's shoulders give pose PD = 1 with this camera."""
    return camera.focal_length_px * shoulder_width_m / (pose_target_ratio * camera.width_px)


class DiverApproachEnv:
    """A Gymnasium-style environment of one vehicle and one diver.

    The action is a :class:`~adroc.types.Command`; one ``step`` is one physics
    step (``scenario.physics_dt_s``).  ``truncated`` becomes True at the
    scenario's time limit; ``terminated`` is never set by the world (success
    is the algorithm's business and the trial rules').
    """

    def __init__(
        self, scenario: Scenario, *, camera: Camera | None = None, truth_in_info: bool = True
    ) -> None:
        self.scenario = scenario
        self.truth_in_info = truth_in_info
        """Put the true distance and bearing in every step's ``info`` (costs ~15 µs a step)."""
        self.camera = camera if camera is not None else default_camera()
        self.profile = load_vehicle_profile(scenario.vehicle)
        self.water = load_water_profile(scenario.pool)
        self.perception_profile = load_perception_profile(self.water.perception)
        self.vehicle = Vehicle(self.profile, scenario.physics_dt_s)
        self.diver: Diver | None = None
        self.perception: SimPerception | None = None
        self.rng = np.random.default_rng(0)
        cn, ce, cd = scenario.current_ned_m_s
        self._current = (float(cn), float(ce), float(cd))
        self._fail_at_s: float | None = None
        self._push_at_s: float | None = None
        self._ctl = np.zeros(WK.N_CONTROL)
        self._ctl[WK.C_CURRENT : WK.C_CURRENT + 3] = self._current
        self._ctl[WK.C_DT] = self.vehicle.dt_s
        self._kernel_args: tuple[Any, ...] = ()
        self._trajectory = np.zeros((0, WK.N_TRAJECTORY))
        self._trajectory_full: list[np.ndarray] = []

    # -- Gymnasium-style API -------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        """Start a new episode; ``seed`` makes it reproducible."""
        s = self.scenario
        self.rng = np.random.default_rng(seed)
        self.vehicle.reset([-s.distance_m, 0.0, s.depth_m, 0.0, 0.0, s.start_heading_rad])
        self.diver = Diver(
            (0.0, 0.0, s.depth_m),
            math.pi,  # facing south, towards the vehicle's start
            height_m=s.diver_height_m,
            shoulder_width_m=s.shoulder_width_m,
            scuba=s.scuba,
            drift=None if s.diver_motion == "static" else DriftParams(),
            script=_diver_script(s, self.rng),
        )
        self.diver.reset(self.rng)
        self.perception = SimPerception(self.camera, self.water, self.perception_profile,
                                        self.rng)
        self.perception.reset()
        self._fail_at_s = None if s.thruster_failure is None else s.thruster_failure_time_s
        self._push_at_s = None
        ctl = self._ctl
        ctl[WK.C_PUSH_AT] = math.inf
        ctl[WK.C_MD_MIN], ctl[WK.C_MD_EVERY] = math.inf, 0.0
        ctl[WK.C_FAIL_AT] = math.inf if self._fail_at_s is None else self._fail_at_s
        ctl[WK.C_HALF_WIDTH] = 0.5 * self.diver.shoulder_width_m
        ctl[WK.C_RADIUS] = self.diver.bounding_radius_m
        ctl[WK.C_TRAJ_ON], ctl[WK.C_TRAJ_ROWS] = 0.0, 0.0
        self._trajectory, self._trajectory_full = np.zeros((0, WK.N_TRAJECTORY)), []
        self._kernel_args = ()
        self._capture(0.0)
        return Observation(0.0, self._poll(0.0)), self.info()

    def step(self, action: Command) -> tuple[Observation, bool, bool, dict[str, Any]]:
        """Apply ``action`` for one physics step; return (obs, terminated, truncated, info)."""
        t, frames = self.advance(action)
        return Observation(t, frames), False, t >= self.end_time_s, self.info()

    @property
    def end_time_s(self) -> float:
        """When the episode is truncated: the warm-up plus the time limit [s]."""
        s = self.scenario
        return s.warmup_s + s.time_limit_s - 1e-9

    def advance(self, action: Command) -> tuple[float, list[PerceptionFrame]]:
        """:meth:`step` without the observation and info objects: (time, arrived frames)."""
        next_step = self.vehicle.kernel_arrays.aux[VK.A_STEPS] + 1.0
        t, timed = self._run(action, next_step, math.inf, True)
        return t, [frame for _, frame in timed]

    def advance_until(
        self, action: Command, t_stop_s: float, *, stop_on_frames: bool = True
    ) -> tuple[float, list[PerceptionFrame]]:
        """Apply ``action`` for steps until the time reaches ``t_stop_s`` [s], in one compiled loop.

        At least one step is made.  With ``stop_on_frames`` it also stops in the
        step where frames arrive: the same as calling :meth:`advance` until it
        returns frames or a time at or after ``t_stop_s``.  Without, the frames
        that arrived on the way come at the end, in the order they arrived
        (those arriving in one step in capture order), just as the
        :meth:`advance` calls would have returned them one after the other.
        """
        t, timed = self._run(action, math.inf, t_stop_s, stop_on_frames)
        return t, [frame for _, frame in timed]

    def run_until(
        self, action: Command, t_stop_s: float
    ) -> tuple[float, list[tuple[float, PerceptionFrame]]]:
        """``advance_until(action, t_stop_s, stop_on_frames=False)``, with arrival times.

        Each frame comes with the time of the step in which it arrived [s].
        """
        return self._run(action, math.inf, t_stop_s, False)

    def step_time_s(self, t_s: float) -> float:
        """The time of the first physics step at or after ``t_s`` [s] (steps are k * dt)."""
        dt = self.vehicle.dt_s
        k = math.ceil(t_s / dt)  # off by at most one step from rounding: settle it exactly
        if k * dt < t_s:
            k += 1
        elif (k - 1) * dt >= t_s:
            k -= 1
        return k * dt if k > 0 else 0.0

    def track_closest_approach(self, every_steps: int = 5) -> None:
        """From now on, record the camera-to-diver distance every ``every_steps`` steps."""
        ctl = self._ctl
        ctl[WK.C_MD_MIN], ctl[WK.C_MD_EVERY] = self.distance_m(), float(every_steps)
        ctl[WK.C_MD_ORIGIN] = self.vehicle.kernel_arrays.aux[VK.A_STEPS]

    @property
    def closest_approach_m(self) -> float:
        """Smallest distance seen by :meth:`track_closest_approach` (inf before it) [m]."""
        return float(self._ctl[WK.C_MD_MIN])

    def closest_each_m(self) -> tuple[float, ...]:
        """Closest approach to every diver so far, the present included (the target first) [m]."""
        return (min(self.closest_approach_m, self.distance_m()),)

    def _run(self, action: Command, until_steps: float, t_stop_s: float, stop_on_frames: bool
             ) -> tuple[float, list[tuple[float, PerceptionFrame]]]:
        v, perception = self.vehicle, self.perception
        assert self.diver is not None and perception is not None
        v.set_command(action)
        ctl = self._ctl
        ctl[WK.C_UNTIL], ctl[WK.C_T_STOP] = until_steps, t_stop_s
        ctl[WK.C_STOP_ON_FRAMES] = 1.0 if stop_on_frames else 0.0
        kernel = WK.run_ticks_compiled
        # The diver's legs are planned as time goes on: far enough for this call.
        dt = v.dt_s
        horizon = min(until_steps * dt, t_stop_s + dt) + dt
        if self.diver.legs_planned_until_s <= horizon and self.diver.ensure_legs(horizon):
            self._kernel_args = ()
        while True:
            code = kernel(*(self._kernel_args or self._pack_kernel_args()))
            if code < WK.FAILURE_DUE:  # done, frames or time: nothing to supply
                break
            if code == WK.FAILURE_DUE:
                assert self.scenario.thruster_failure is not None
                v.fail_thruster(self.scenario.thruster_failure)
                self._fail_at_s = None
                ctl[WK.C_FAIL_AT] = math.inf
            elif code == WK.PUSH_DUE:
                self._push()
            elif code == WK.TRAJECTORY_FULL:
                self._trajectory_full.append(self._trajectory.copy())
                ctl[WK.C_TRAJ_ROWS] = 0.0
                continue  # the same arrays
            elif code == WK.SHORT_NORMALS:
                self.diver.ensure_normals(v.time_s + v.dt_s)
            else:
                perception.supply(code - WK.SHORT_PERCEPTION, v.time_s + v.dt_s)
            self._kernel_args = ()  # arrays may have been replaced
        t = v.time_s
        return t, perception.poll_timed(t)

    def _pack_kernel_args(self) -> tuple[Any, ...]:
        diver, perception, ctl = self.diver, self.perception, self._ctl
        assert diver is not None and perception is not None
        ctl[WK.C_DET_COVERED], ctl[WK.C_POSE_COVERED], _ = perception.coverage
        diver_arrays = DiverArrays(diver.kernel_state, diver.legs_array, diver.normals,
                                   diver.kernel_columns)
        self._kernel_args = (ctl, self.vehicle.kernel_arrays, diver_arrays,
                             perception.kernel_arrays, self._trajectory)
        return self._kernel_args

    def approach_started(self, t_s: float) -> None:
        """The robot reports its first APPROACH at ``t_s`` [s]: the scenario's push follows.

        The push (``Scenario.push_deg``, if any) is an event of the env, as the
        thruster failure is: it starts ``push_delay_s`` later, at the first step at
        or after that time, and happens once an episode (later reports change nothing).
        """
        s = self.scenario
        if s.push_deg and self._push_at_s is None:
            self._push_at_s = t_s + s.push_delay_s
            self._ctl[WK.C_PUSH_AT] = self._push_at_s

    def _push(self) -> None:
        """Start the scenario's yaw push now (positive ``push_deg``: to port)."""
        s = self.scenario
        self.vehicle.push_yaw(-math.radians(s.push_deg), s.push_duration_s)
        self._ctl[WK.C_PUSH_AT] = math.inf

    # -- internals ----------------------------------------------------------------------
    def _camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Camera position (NED) and camera-to-NED rotation, at the current state."""
        v = self.vehicle
        return np.array(v.camera_position_ned()), v.camera_to_ned()

    def _capture(self, t: float) -> None:
        assert self.diver is not None and self.perception is not None
        self.diver.update(t)  # cheap: the body is evaluated lazily
        if t < self.perception.next_capture_s:
            return  # no module is due: skip the camera pose
        pos, r = self._camera_pose()
        self.perception.capture(t, pos, r, self.diver)

    def _poll(self, t: float) -> list[PerceptionFrame]:
        assert self.perception is not None
        return self.perception.poll(t)

    def truth(self) -> tuple[float, float]:
        """True camera-to-shoulder-midpoint distance [m] and bearing [deg] (+: to starboard)."""
        return self.truth_at(self.snapshot())

    def record_trajectory(self, rows: int = 64) -> None:
        """From the next step on, record every step's vehicle and diver state.

        One row of :data:`adroc.sim.env_kernel.TRAJECTORY` a step, in a buffer of
        ``rows`` rows that is emptied when full; :meth:`take_trajectory` hands them out.
        """
        self._trajectory = np.zeros((max(1, int(rows)), WK.N_TRAJECTORY))
        self._trajectory_full = []
        self._ctl[WK.C_TRAJ_ON], self._ctl[WK.C_TRAJ_ROWS] = 1.0, 0.0
        self._kernel_args = ()

    def take_trajectory(self) -> np.ndarray:
        """The rows recorded since the last call (one per step, in order), then forget them."""
        n = int(self._ctl[WK.C_TRAJ_ROWS])
        rows = np.concatenate([*self._trajectory_full, self._trajectory[:n]])
        self._trajectory_full = []
        self._ctl[WK.C_TRAJ_ROWS] = 0.0
        return rows

    def snapshot(self) -> np.ndarray:
        """The world now, as one row of :data:`adroc.sim.env_kernel.TRAJECTORY`."""
        assert self.diver is not None
        self.diver.state()  # evaluates the diver at its time
        row = np.empty(WK.N_TRAJECTORY)
        row[WK.T_STEP] = self.vehicle.kernel_arrays.aux[VK.A_STEPS]
        row[WK.T_VEHICLE : WK.T_VEHICLE + 12] = self.vehicle.kernel_arrays.state
        row[WK.T_DIVER : WK.T_DIVER + N_DIVER_STATE] = self.diver.kernel_state
        return row

    def row_time_s(self, row: np.ndarray) -> float:
        """The time of a :data:`~adroc.sim.env_kernel.TRAJECTORY` row [s]."""
        return int(row[WK.T_STEP]) * self.vehicle.dt_s

    def truth_at(self, row: np.ndarray) -> tuple[float, float]:
        """:meth:`truth` in the world of a :data:`~adroc.sim.env_kernel.TRAJECTORY` row."""
        assert self.diver is not None
        kp = self.diver.keypoints_at(row[WK.T_DIVER : WK.T_DIVER + N_DIVER_STATE])
        mid = 0.5 * (kp[LEFT_SHOULDER] + kp[RIGHT_SHOULDER])
        state, aux = row[WK.T_VEHICLE : WK.T_VEHICLE + 12], self.vehicle.kernel_arrays.aux
        x, y, z = VK.camera_position_compiled(state, aux)
        pos = np.array((float(x), float(y), float(z)))
        r = np.empty(9)
        VK.camera_rotation_compiled(state, aux, r)
        rel = r.reshape(3, 3).T @ (mid - pos)  # camera frame: x right, z forward
        return float(np.linalg.norm(rel)), math.degrees(math.atan2(rel[0], rel[2]))

    def truth_row(self, row: np.ndarray) -> tuple[float, ...]:
        """The :data:`adroc.sim.log.TRUTH_COLUMNS` of a trajectory row.

        Vehicle pose and velocity, diver pose, true distance and bearing, computed
        by the same code as :meth:`truth` (the row: :data:`adroc.sim.env_kernel.TRAJECTORY`).
        """
        diver = row[WK.T_DIVER : WK.T_DIVER + N_DIVER_STATE]
        n, e, d = float(diver[D_POS]), float(diver[D_POS + 1]), float(diver[D_POS + 2])
        return (*row[WK.T_VEHICLE : WK.T_VEHICLE + 12].tolist(), n, e, d,
                wrap_angle(float(diver[D_PSI])), *self.truth_at(row))

    def distance_m(self) -> float:
        """True camera-to-shoulder-midpoint distance [m] (cheaper than :meth:`truth`)."""
        assert self.diver is not None
        n, e, d, _ = self.diver.state()
        x, y, z = self.vehicle.camera_position_ned()
        return math.sqrt((n - x) ** 2 + (e - y) ** 2 + (d - z) ** 2)

    def info(self) -> dict[str, Any]:
        """Ground truth for logging (distance and bearing only with ``truth_in_info``)."""
        if not self.truth_in_info:
            return {"time_s": self.vehicle.time_s}
        d, b = self.truth()
        return {"distance_m": d, "bearing_deg": b, "time_s": self.vehicle.time_s}

    def view(self) -> np.ndarray:
        """Projected diver keypoints (K, 2) [px], NaN where behind the camera."""
        assert self.diver is not None
        pos, r = self._camera_pose()
        uv, depth = self.camera.project(self.diver.keypoints_ned(), pos, r)
        out = np.array(uv, dtype=float)
        out[self.camera.is_behind(depth)] = np.nan
        return out


__all__ = ["DiverApproachEnv", "Observation", "default_camera", "ideal_distance_m"]
