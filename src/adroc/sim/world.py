"""The closed-loop world: vehicle, diver, camera, water and simulated perception.

:class:`DiverApproachEnv` is a Gymnasium-style environment: ``reset(seed=...)``
and ``step(command)`` advance the physics one fixed step, and the observation
holds the perception frames that arrived in that step (with their capture
timestamps).  :func:`run_adroc` closes the loop with the ADROC core and logs
every tick.  Everything random draws from one ``numpy.random.Generator`` made
from the seed, so one seed gives one byte-identical log.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from adroc.config import AdrocConfig
from adroc.core.adroc import Adroc
from adroc.sim import vehicle_kernel as VK
from adroc.sim import world_kernel as WK
from adroc.sim.actuation import actuated
from adroc.sim.camera import Camera
from adroc.sim.diver import (
    LEFT_SHOULDER,
    RIGHT_SHOULDER,
    Diver,
    DriftParams,
    Hover,
    Posture,
    SwimTo,
    TurnTo,
)
from adroc.sim.diver_motion import DiverArrays
from adroc.sim.log import RunLog, ViewFrame
from adroc.sim.perception import SimPerception
from adroc.sim.scenario import Scenario
from adroc.sim.trial_rule import TrialOutcome, classify_trial
from adroc.sim.vehicle import Vehicle, load_vehicle_profile
from adroc.sim.water import load_water_profile
from adroc.types import DRP, Command, PerceptionFrame, State, Transition

_run_ticks = WK.run_ticks_jit if WK.run_ticks_jit is not None else WK.run_ticks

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
        self.vehicle = Vehicle(self.profile, scenario.physics_dt_s)
        self.diver: Diver | None = None
        self.perception: SimPerception | None = None
        self.rng = np.random.default_rng(0)
        cn, ce, cd = scenario.current_ned_m_s
        self._current = (float(cn), float(ce), float(cd))
        self._fail_at_s: float | None = None
        self._pushed = False
        self._ctl = np.zeros(WK.N_CONTROL)
        self._ctl[WK.C_CURRENT : WK.C_CURRENT + 3] = self._current
        self._ctl[WK.C_DT] = self.vehicle.dt_s
        self._kernel_args: tuple[Any, ...] = ()
        self._kernel: Any = _run_ticks if self.vehicle.jit else WK.run_ticks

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
        self.perception = SimPerception(self.camera, self.water, self.rng)
        self.perception.reset()
        self._fail_at_s = None if s.thruster_failure is None else s.thruster_failure_time_s
        self._pushed = False
        ctl = self._ctl
        ctl[WK.C_MD_MIN], ctl[WK.C_MD_EVERY] = math.inf, 0.0
        ctl[WK.C_FAIL_AT] = math.inf if self._fail_at_s is None else self._fail_at_s
        ctl[WK.C_HALF_WIDTH] = 0.5 * self.diver.shoulder_width_m
        ctl[WK.C_RADIUS] = self.diver.bounding_radius_m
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

    def _run(self, action: Command, until_steps: float, t_stop_s: float, stop_on_frames: bool
             ) -> tuple[float, list[tuple[float, PerceptionFrame]]]:  # fmt: skip
        v, perception = self.vehicle, self.perception
        assert self.diver is not None and perception is not None
        v.set_command(action)
        ctl = self._ctl
        ctl[WK.C_UNTIL], ctl[WK.C_T_STOP] = until_steps, t_stop_s
        ctl[WK.C_STOP_ON_FRAMES] = 1.0 if stop_on_frames else 0.0
        kernel = self._kernel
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
        ctl[WK.C_N_STALLS] = len(perception.stall_schedule)
        ctl[WK.C_DET_COVERED], ctl[WK.C_POSE_COVERED], _ = perception.coverage
        diver_arrays = DiverArrays(diver.kernel_state, diver.legs_array, diver.normals,
                                   diver.kernel_columns)  # fmt: skip
        self._kernel_args = (ctl, self.vehicle.kernel_arrays, diver_arrays,
                             perception.kernel_arrays)  # fmt: skip
        return self._kernel_args

    @property
    def pushed(self) -> bool:
        """Whether the scenario's push has been started in this episode."""
        return self._pushed

    def push(self) -> None:
        """Start the scenario's yaw push now (positive ``push_deg``: to port)."""
        s = self.scenario
        self.vehicle.push_yaw(-math.radians(s.push_deg), s.push_duration_s)
        self._pushed = True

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
        assert self.diver is not None
        kp = self.diver.keypoints_ned()
        mid = 0.5 * (kp[LEFT_SHOULDER] + kp[RIGHT_SHOULDER])
        pos, r = self._camera_pose()
        rel = r.T @ (mid - pos)  # camera frame: x right, z forward
        return float(np.linalg.norm(rel)), math.degrees(math.atan2(rel[0], rel[2]))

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


@dataclass(slots=True)
class SimResult:
    """The outcome of one closed-loop run."""

    scenario: Scenario
    seed: int | None
    transitions: list[Transition]
    end_time_s: float
    end_reason: str
    """'concluded', 'search_limit' or 'time_limit'."""
    final_state: State
    final_distance_m: float
    distance_at_conclude_m: float | None
    ideal_distance_m: float
    search_entries: int
    image_size_px: tuple[int, int]
    """The camera's (width, height) [px], for drawing the log."""
    min_distance_m: float
    """Closest camera-to-diver distance during the run (checked at 10 Hz) [m]."""
    log: RunLog | None
    rejections: dict[str, int]
    """Perception inputs the DRP estimator refused, by reason (see the README's "Outputs")."""
    start_distance_m: float = math.nan
    """True camera-to-shoulders distance at the start [m].

    The scenario's ``distance_m`` separates the vehicle's and the diver's centres; the
    camera sits ahead of the vehicle's centre (LoCO: 0.29 m), so this is up to that much
    shorter, depending on the start angle."""

    @property
    def outcome(self) -> TrialOutcome:
        """The run judged by the trial rule, as the experiments judge their trials.

        Success, failure class, time and SEARCH entries, by
        :func:`adroc.sim.trial_rule.classify_trial` with its default tolerance.
        """
        return classify_trial(self.transitions, end_time_s=self.end_time_s,
                              distance_at_conclude_m=self.distance_at_conclude_m,
                              ideal_distance_m=self.ideal_distance_m)  # fmt: skip

    @property
    def success(self) -> bool:
        """Whether the run succeeded by the trial rule.

        CONCLUDE within 0.5 m of the ideal distance, before the third SEARCH
        after the first APPROACH; ``end_reason == 'concluded'`` alone is not success.
        """
        return self.outcome.success

    @property
    def failure(self) -> str | None:
        """The failure class by the trial rule, or None on success.

        One of ``search``, ``early_conclusion``, ``no_conclusion``, ``conclusion_too_close``.
        """
        return self.outcome.failure


RunResult = SimResult
"""The result of :func:`run_adroc` (another name for :class:`SimResult`)."""


def run_adroc(
    scenario: Scenario,
    config: AdrocConfig,
    *,
    seed: int | None = None,
    log: bool = True,
    view_every_s: float | None = None,
    camera: Camera | None = None,
    core: Adroc | None = None,
) -> SimResult:
    """Run ADROC in the simulated world until CONCLUDE, the search limit or the time limit.

    Parameters
    ----------
    scenario
        The trial's setting.
    config
        The ADROC configuration.
    seed
        Seed of the run's random generator.
    log
        Record every physics tick (:data:`adroc.sim.log.LOG_COLUMNS`).
    view_every_s
        Also record the camera view this often (for the animation); None: never.
    camera
        The camera (default: 80° HFOV, 640×480).
    core
        The ADROC core to run, built from ``config`` (default: a new
        :class:`~adroc.core.adroc.Adroc`); e.g. one that records its calls.
    """
    env = DiverApproachEnv(scenario, camera=camera, truth_in_info=log)
    chain = actuated(env.vehicle, scenario.actuation)
    adroc = core if core is not None else Adroc(config)
    sm = adroc.state_machine
    obs, _ = env.reset(seed=seed)
    start_distance_m = env.truth()[0]  # the diver was evaluated at t = 0 by reset: no draw
    # Frames with their arrival times (what drp.age_from = "arrival" ages them from).
    t = obs.time_s
    frames = [(t, f) for f in obs.frames]
    while t < scenario.warmup_s - 1e-9:  # perception up before ADROC starts
        for arrival_s, f in frames:
            adroc.observe(f, arrival_s)
        t, arrived = env.advance(Command.zero())
        frames = [(t, f) for f in arrived]
    t_start = t
    next_view = t_start
    rl = RunLog() if log else None
    approach_t: float | None = None
    conclude_distance: float | None = None
    reason = "time_limit"
    last_box: tuple[float, ...] = (math.nan,) * 5
    last_sh: tuple[float, ...] = (math.nan,) * 4
    prev_drp: DRP | None = None
    cmd = Command.zero()
    env.track_closest_approach(every_steps=5)  # 10 Hz
    t_end = env.end_time_s
    push_deg, push_delay_s = scenario.push_deg, scenario.push_delay_s
    max_searches = scenario.max_search_entries
    while True:
        box_cells: tuple[float, ...] = (math.nan,) * 5
        sh_cells: tuple[float, ...] = (math.nan,) * 4
        if frames:
            for arrival_s, f in frames:
                adroc.observe(f, arrival_s)
                if rl is None:
                    continue
                if f.boxes:
                    b = max(f.boxes, key=lambda bb: bb.confidence)
                    box_cells = (b.x_min, b.y_min, b.x_max, b.y_max, b.confidence)
                    last_box = box_cells
                elif f.boxes is not None:
                    last_box = (math.nan,) * 5
                if f.shoulders:
                    p = f.shoulders[0]
                    sh_cells = (p.left.x_px, p.left.y_px, p.right.x_px, p.right.y_px)
                    last_sh = sh_cells
                elif f.shoulders is not None:
                    last_sh = (math.nan,) * 4
            cmd = adroc.step(t)
        elif t >= adroc.next_tick_s:
            cmd = adroc.step(t)
        state = sm.state
        if state is State.APPROACH and approach_t is None:
            approach_t = t
        if push_deg and approach_t is not None and not env.pushed and (
            t >= approach_t + push_delay_s
        ):
            env.push()
        if rl is not None:
            info = env.info()
            new_drp = adroc.last_drp if adroc.last_drp is not prev_drp else None
            prev_drp = adroc.last_drp
            _log_tick(rl, env, t - t_start, info, box_cells, sh_cells, new_drp, adroc, cmd)
            if view_every_s is not None and t + 1e-9 >= next_view:
                rl.view.append(_view_frame(env, t, t_start, last_box, last_sh, adroc, cmd))
                next_view += view_every_s
        if state is State.CONCLUDE:
            conclude_distance = env.truth()[0]
            reason = "concluded"
            break
        if max_searches is not None and sm.search_entries_after_approach > max_searches:
            reason = "search_limit"
            break
        if chain is not None:  # the ArduSub chain: step by step (the slower path)
            chain.apply(cmd, t)
            t, arrived = env.advance(Command.zero())
            frames = [(t, f) for f in arrived]
        elif rl is not None:
            t, arrived = env.advance(cmd)
            frames = [(t, f) for f in arrived]
        else:
            # The command cannot change before ADROC's next state-machine or controller
            # tick, so run the world to it in one call.  The frames that arrived on the
            # way are handed in (in arrival order) as the step-by-step loop would have:
            # those that had arrived by each DRP tick on the way, then that tick.
            t_stop = min(adroc.next_command_tick_s, t_end)
            if push_deg and approach_t is not None and not env.pushed:
                t_stop = min(t_stop, approach_t + push_delay_s)
            t, timed = env.run_until(cmd, t_stop)
            i = 0
            for tick_s in adroc.drp_ticks_before(t_stop):
                t_tick = env.step_time_s(tick_s)
                while i < len(timed) and timed[i][0] <= t_tick:
                    adroc.observe(timed[i][1], timed[i][0])
                    i += 1
                cmd = adroc.step(t_tick)
            frames = timed[i:]
        if t >= t_end:
            break
    assert env.diver is not None
    return SimResult(
        scenario=scenario,
        seed=seed,
        transitions=[Transition(tr.time_s - t_start, tr.from_state, tr.to_state, tr.reason)
                     for tr in sm.transitions],
        end_time_s=t - t_start,
        end_reason=reason,
        final_state=sm.state,
        final_distance_m=env.truth()[0],
        distance_at_conclude_m=conclude_distance,
        ideal_distance_m=ideal_distance_m(env.camera, scenario.shoulder_width_m,
                                          config.drp.pose_target_ratio),
        search_entries=sm.search_entries_after_approach,
        image_size_px=(env.camera.width_px, env.camera.height_px),
        min_distance_m=min(env.closest_approach_m, env.distance_m()),
        log=rl,
        rejections=dict(adroc.estimator.rejections.counts),
        start_distance_m=start_distance_m,
    )


def _log_tick(rl: RunLog, env: DiverApproachEnv, time_s: float, info: dict[str, Any],
              box_cells: tuple[float, ...], sh_cells: tuple[float, ...], d: DRP | None,
              adroc: Adroc, cmd: Command) -> None:
    """One log row; ``d`` is the DRP made in this tick, if any."""
    assert env.diver is not None
    v = env.vehicle
    eta, nu = v.eta, v.nu
    dp = env.diver.position_ned
    if d is not None:
        drp_cells: tuple[float | str, ...] = (d.target_x_px, d.target_y_px, d.pseudo_distance,
                                              d.target_source.value, d.pd_source.value)
    else:
        drp_cells = (math.nan, math.nan, math.nan, "", "")
    rl.append((
        time_s, *eta.tolist(), *nu.tolist(),
        float(dp[0]), float(dp[1]), float(dp[2]), env.diver.heading_rad,
        info["distance_m"], info["bearing_deg"],
        *box_cells, *sh_cells, *drp_cells,
        adroc.state.value, cmd.surge, cmd.yaw, cmd.pitch,
    ))


def _view_frame(env: DiverApproachEnv, t: float, t_start: float, box: tuple[float, ...],
                sh: tuple[float, ...], adroc: Adroc, cmd: Command) -> ViewFrame:
    d = adroc.last_drp
    drp = None
    if d is not None and t - d.timestamp_s <= adroc.config.state_machine.visible_timeout_s:
        drp = (d.target_x_px, d.target_y_px, d.pseudo_distance)
    return ViewFrame(
        time_s=t - t_start,
        keypoints_uv=env.view(),
        box=None if math.isnan(box[0]) else (box[0], box[1], box[2], box[3]),
        shoulders=None if math.isnan(sh[0]) else (sh[0], sh[1], sh[2], sh[3]),
        drp=drp,
        state=adroc.state.value,
        command=(cmd.surge, cmd.yaw, cmd.pitch),
    )


__all__ = ["DiverApproachEnv", "Observation", "RunResult", "SimResult", "run_adroc"]
