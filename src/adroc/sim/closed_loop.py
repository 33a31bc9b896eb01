"""The closed loop: ADROC's core driving the simulated world, one trial, with its log.

:func:`run_adroc` runs one :class:`~adroc.sim.scenario.Scenario` with an ADROC
configuration until CONCLUDE, the search limit or the time limit, and returns a
:class:`SimResult` (judged by :mod:`adroc.sim.trial_rule`) with, if asked, the
per-tick log (:mod:`adroc.sim.log`).  One seed gives one byte-identical log.

There is one loop, logged or not: the world runs to ADROC's next command tick in
one compiled call (:func:`adroc.sim.env_kernel.run_ticks`), and ADROC's DRP ticks
on the way are run afterwards with the frames that had arrived by each.  A logged
run has the kernel record every step's vehicle and diver state
(:data:`adroc.sim.env_kernel.TRAJECTORY`) and writes the log from those rows,
replaying the truth in Python with the code of ``DiverApproachEnv.truth``.  Only
the ArduSub actuation chain, itself Python, steps the world one step at a time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from adroc.config import AdrocConfig, DRPConfig
from adroc.core.adroc import Adroc
from adroc.core.drp_input import select_diver_box
from adroc.record import TickRecord
from adroc.sim.camera import Camera
from adroc.sim.crowd_env import make_env
from adroc.sim.env import DiverApproachEnv, ideal_distance_m
from adroc.sim.log import RunLog, ViewFrame
from adroc.sim.scenario import Scenario
from adroc.sim.trial_rule import TrialOutcome, classify_trial, end_of_trial
from adroc.sim.vehicle.actuation import actuated
from adroc.types import DRP, BoundingBox, Command, PerceptionFrame, Shoulders, State, Transition


@dataclass(frozen=True, slots=True)
class AfterConclude:
    """Where the vehicle went in the ``scenario.after_conclude_s`` after CONCLUDE.

    The trial rule reads the distance at the instant of CONCLUDE; a vehicle that
    concludes while still moving coasts on (under zero thrust) or is braked (with
    ``conclude_behaviour = "hold"``).  This is what a diver would see next.  (The simulated
    LoCO has quadratic drag only, so it coasts far: docs/sources.md#time-bounds.)
    """

    duration_s: float
    """How long the run went on after CONCLUDE [s]."""
    min_distance_m: float
    """Closest camera-to-diver distance from the start to the end of that time
    (checked at 10 Hz), so never more than :attr:`SimResult.min_distance_m` [m]."""
    final_distance_m: float
    """Camera-to-diver distance at the end of that time [m]."""
    final_speed_m_s: float
    """The vehicle's horizontal speed over ground at the end of that time [m/s]."""
    min_distance_each_m: tuple[float, ...] = ()
    """As ``min_distance_m``, to every diver (the target first) [m]."""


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
    """Closest camera-to-diver distance up to the end of the trial (CONCLUDE, the search limit
    or the time limit; checked at 10 Hz) [m]."""
    log: RunLog | None
    rejections: dict[str, int]
    """Perception inputs the DRP estimator refused, by reason (see the README's "Outputs")."""
    start_distance_m: float = math.nan
    """True camera-to-shoulders distance at the start [m].

    The scenario's ``distance_m`` separates the vehicle's and the diver's centres; the
    camera sits ahead of the vehicle's centre (LoCO: 0.29 m), so this is up to that much
    shorter, depending on the start angle."""
    after_conclude: AfterConclude | None = None
    """The run after CONCLUDE (``scenario.after_conclude_s`` > 0 and a CONCLUDE), else None."""
    min_distance_each_m: tuple[float, ...] = ()
    """As ``min_distance_m``, to every diver in the scene (the target first) [m]."""
    thruster_fault_events: tuple[tuple[float, str], ...] = ()
    """The core's thruster-fault decisions (``controller.degraded``): (time after ADROC's
    start [s], ``"port failed"`` / ``"starboard failed"`` / ``"withdrawn"``)."""
    filter_rejections: dict[str, int] = field(default_factory=dict)
    """What the DRP filter gated or restarted on, by reason (empty for the paper's
    pass-through; ``pd_not_positive``: its estimate ran past every distance)."""

    @property
    def outcome(self) -> TrialOutcome:
        """The run judged by the trial rule, as the experiments judge their trials.

        Success, failure class, time and SEARCH entries, by
        :func:`adroc.sim.trial_rule.classify_trial` with its default tolerance and the
        scenario's search limit (the one the run stopped by).
        """
        return classify_trial(self.transitions, end_time_s=self.end_time_s,
                              distance_at_conclude_m=self.distance_at_conclude_m,
                              ideal_distance_m=self.ideal_distance_m,
                              max_search_entries=self.scenario.max_search_entries)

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
    env: DiverApproachEnv | None = None,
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
        Record every physics tick (:data:`adroc.sim.log.LOG_COLUMNS`), from the
        trajectory the world kernel records; the run itself is the same.
    view_every_s
        Also record the camera view this often (for the animation); None: never.
    camera
        The camera (default: 80° HFOV, 640×480).
    core
        The ADROC core to run, built from ``config`` (default: a new
        :class:`~adroc.core.adroc.Adroc`); e.g. one that records its calls.
    env
        The world to run in, made for ``scenario`` (default:
        :func:`adroc.sim.crowd_env.make_env`, the one-diver env without other divers).
    """
    if env is None:
        env = make_env(scenario, camera=camera, truth_in_info=False)
    chain = actuated(env.vehicle, scenario.actuation)
    adroc = core if core is not None else Adroc(config)
    sm = adroc.state_machine
    obs, _ = env.reset(seed=seed)
    start_distance_m = env.truth()[0]  # the diver was evaluated at t = 0 by reset: no draw
    t, frames = _warm_up(env, adroc, obs.time_s, [(obs.time_s, f) for f in obs.frames])
    t_start = t
    trace = _Trace(config.drp, t, view_every_s) if log else None
    if trace is not None:
        trace.arrived(frames)
        env.record_trajectory()
    approach_t: float | None = None
    conclude_distance: float | None = None
    reason = "time_limit"
    cmd = Command.zero()
    env.track_closest_approach(every_steps=5)  # 10 Hz
    t_end = env.end_time_s
    after: _After | None = None  # the run after CONCLUDE, if the scenario asks for one
    each_m: tuple[float, ...] = ()  # closest approach to every diver up to the trial's end
    max_searches = scenario.max_search_entries
    rows = env.snapshot()[None, :] if trace is not None else None  # the world at the first tick
    while True:
        if frames:
            for arrival_s, f in frames:
                adroc.observe(f, arrival_s)
            cmd = adroc.step(t)
        elif t >= adroc.next_tick_s:
            cmd = adroc.step(t)
        state = sm.state
        if state is State.APPROACH and approach_t is None:
            approach_t = t
            env.approach_started(t)  # the scenario's push, if any, is the env's event
        if trace is not None:
            trace.answered(t, adroc, cmd)
            trace.log(env, rows, adroc)
        ended = None if after is not None else end_of_trial(
            state, sm.search_entries_after_approach, max_searches)
        if ended is not None:
            reason = ended
            if ended != "concluded":
                break
            conclude_distance = env.truth()[0]
            each_m = env.closest_each_m()
            if scenario.after_conclude_s <= 0.0:
                break
            after = _After(t, t + scenario.after_conclude_s, conclude_distance)
            t_end = after.end_s  # past the time limit if need be: the diver's script is longer
        if chain is not None:  # the ArduSub chain: step by step (the slower path)
            chain.apply(cmd, t)
            t, arrived = env.advance(Command.zero())
            frames = [(t, f) for f in arrived]
            if trace is not None:
                trace.arrived(frames)
        else:
            t_stop = t_end if trace is None else min(t_end, trace.next_view_s - 1e-9)
            t, frames, cmd = _run_to_next_command(env, adroc, cmd, t_stop, trace)
        if trace is not None:
            rows = env.take_trajectory()
        if t >= t_end:
            if trace is not None:  # the steps before the last one (it is not a tick)
                trace.log(env, None if rows is None else rows[:-1], adroc)
            break
    final_each_m = env.closest_each_m()
    if after is None:
        each_m = final_each_m
    rl = None if trace is None else trace.run_log
    assert env.diver is not None
    return SimResult(
        scenario=scenario,
        seed=seed,
        transitions=[Transition(tr.time_s - t_start, tr.from_state, tr.to_state, tr.reason)
                     for tr in sm.transitions],
        end_time_s=(t if after is None else after.start_s) - t_start,
        end_reason=reason,
        final_state=sm.state,
        final_distance_m=env.truth()[0] if after is None else after.distance_m,
        distance_at_conclude_m=conclude_distance,
        ideal_distance_m=ideal_distance_m(env.camera, scenario.shoulder_width_m,
                                          config.drp.pose_target_ratio),
        search_entries=sm.search_entries_after_approach,
        image_size_px=(env.camera.width_px, env.camera.height_px),
        min_distance_m=each_m[0],
        log=rl,
        rejections=dict(adroc.estimator.rejections.counts),
        start_distance_m=start_distance_m,
        after_conclude=None if after is None else after.result(env, t, final_each_m),
        min_distance_each_m=each_m,
        thruster_fault_events=tuple((at_s - t_start, what)
                                    for at_s, what in adroc.thruster_fault_events),
        filter_rejections=adroc.drp_filter.rejections.by_reason(),
    )


@dataclass(frozen=True, slots=True)
class _After:
    """The run after CONCLUDE: when it began and when it ends [s]."""

    start_s: float
    end_s: float
    distance_m: float
    """The true distance at CONCLUDE [m] (the result's final distance)."""

    def result(self, env: DiverApproachEnv, t: float, each_m: tuple[float, ...]
               ) -> AfterConclude:
        """What the run after CONCLUDE came to at ``t``; ``each_m``: the closest approaches."""
        u, v = env.vehicle.nu[:2]
        return AfterConclude(duration_s=t - self.start_s, min_distance_m=each_m[0],
                             final_distance_m=env.truth()[0],
                             final_speed_m_s=math.hypot(float(u), float(v)),
                             min_distance_each_m=each_m)


Timed = list[tuple[float, PerceptionFrame]]
"""Perception frames with their arrival times (what ``drp.age_from = "arrival"`` ages from)."""


def _warm_up(env: DiverApproachEnv, adroc: Adroc, t: float, frames: Timed
             ) -> tuple[float, Timed]:
    """Run the world with the thrusters off until the scenario's warm-up ends.

    The perception is up before ADROC starts: ADROC observes, but is not stepped.
    Returns the time and the frames that arrived in the last step (not yet observed).
    """
    while t < env.scenario.warmup_s - 1e-9:
        for arrival_s, f in frames:
            adroc.observe(f, arrival_s)
        t, arrived = env.advance(Command.zero())
        frames = [(t, f) for f in arrived]
    return t, frames


def _run_to_next_command(env: DiverApproachEnv, adroc: Adroc, cmd: Command, t_end: float,
                         trace: _Trace | None = None) -> tuple[float, Timed, Command]:
    """Run the world to ADROC's next command tick in one call; (time, unobserved frames, cmd).

    The command cannot change before ADROC's next state-machine or controller tick.
    The frames that arrived on the way are handed in (in arrival order) as the
    loop stepping one physics step at a time would: those that had arrived by each
    DRP tick on the way, then that tick.  A ``trace`` is told of every frame and of
    each tick's answer.
    """
    t_stop = min(adroc.next_command_tick_s, t_end)
    t, timed = env.run_until(cmd, t_stop)
    if trace is not None:
        trace.arrived(timed)
    i = 0
    for tick_s in adroc.drp_ticks_before(t_stop):
        t_tick = env.step_time_s(tick_s)
        while i < len(timed) and timed[i][0] <= t_tick:
            adroc.observe(timed[i][1], timed[i][0])
            i += 1
        cmd = adroc.step(t_tick)
        if trace is not None:
            trace.answered(t_tick, adroc, cmd)
    return t, timed[i:], cmd


class _Trace:
    """The log of a run, written from the world's recorded steps.

    The world runs in batches (between ADROC's command ticks); the trace is told
    of every frame that arrived (with its arrival time) and of ADROC's state after
    each of its ticks, and writes one row per recorded step: the truth replayed
    from the step's record (:meth:`DiverApproachEnv.truth_row`), the estimator's
    box and the shoulders of the frames that arrived in the step, the DRP made in
    it, and the state and command after the step's tick.  With ``view_every_s``
    it also keeps a camera view that often; the loop stops the world at those times.
    """

    def __init__(self, config: DRPConfig, t_start: float, view_every_s: float | None) -> None:
        self.run_log = RunLog()
        self._seen = _Seen(config)
        self._t_start = t_start
        self._view_every_s = view_every_s
        self.next_view_s = t_start if view_every_s is not None else math.inf
        """When the next camera view is due [s] (inf: never)."""
        self._arrivals: list[tuple[float, PerceptionFrame]] = []
        self._answers: list[tuple[float, DRP | None, State, Command]] = []
        self._answer: tuple[DRP | None, State, Command] | None = None
        self._prev_drp: DRP | None = None

    def arrived(self, timed: Timed) -> None:
        """Frames that arrived, with their arrival times (in arrival order)."""
        self._arrivals.extend(timed)

    def answered(self, t: float, adroc: Adroc, cmd: Command) -> None:
        """ADROC after its tick at ``t`` [s] gave ``cmd``."""
        self._answers.append((t, adroc.last_drp, adroc.state, cmd))

    def log(self, env: DiverApproachEnv, rows: NDArray[np.float64] | None, adroc: Adroc
            ) -> None:
        """Write one log row for each trajectory row (in time order).

        A camera view comes from the world now: the loop stops the world at each
        view time, so a row at a view time is the last one, the world's present.
        """
        assert rows is not None
        arrivals, answers, seen = self._arrivals, self._answers, self._seen
        i = j = 0
        for row in rows:
            t = env.row_time_s(row)
            seen.new_tick()
            while i < len(arrivals) and arrivals[i][0] <= t:
                seen.add(arrivals[i][1])
                i += 1
            while j < len(answers) and answers[j][0] <= t:
                self._answer = answers[j][1:]
                j += 1
            assert self._answer is not None
            last_drp, state, command = self._answer
            new_drp = last_drp if last_drp is not self._prev_drp else None
            self._prev_drp = last_drp
            cells = TickRecord(t - self._t_start, seen.box, seen.shoulders, new_drp, state,
                               command).cells()
            self.run_log.append((cells[0], *env.truth_row(row), *cells[1:]))
            if t + 1e-9 >= self.next_view_s:
                self.run_log.view.append(_view_frame(env, t, self._t_start, seen, adroc,
                                                     command))
                assert self._view_every_s is not None
                self.next_view_s += self._view_every_s
        del arrivals[:i], answers[:j]


class _Seen:
    """The estimator's box and shoulders in the frames of one tick, and the newest ones.

    The box is the one the DRP estimator uses from a detector output
    (:func:`adroc.core.drp_input.select_diver_box`), the shoulders the pose
    estimator's first pair.
    """

    def __init__(self, config: DRPConfig) -> None:
        self._config = config
        self.box: BoundingBox | None = None
        self.shoulders: Shoulders | None = None
        self.last_box: BoundingBox | None = None
        self.last_shoulders: Shoulders | None = None

    def new_tick(self) -> None:
        self.box = self.shoulders = None

    def add(self, frame: PerceptionFrame) -> None:
        """A frame delivered in this tick (a later one in the same tick wins)."""
        if frame.boxes is not None:
            box = select_diver_box(frame.boxes, self._config, frame.image_width_px,
                                   frame.image_height_px)
            self.last_box = box
            self.box = box if box is not None else self.box
        if frame.shoulders is not None:
            pair = frame.shoulders[0] if frame.shoulders else None
            self.last_shoulders = pair
            self.shoulders = pair if pair is not None else self.shoulders


def _view_frame(env: DiverApproachEnv, t: float, t_start: float, seen: _Seen, adroc: Adroc,
                cmd: Command) -> ViewFrame:
    d = adroc.last_drp
    drp = None
    if d is not None and t - d.timestamp_s <= adroc.config.state_machine.visible_timeout_s:
        drp = (d.target_x_px, d.target_y_px, d.pseudo_distance)
    b, s = seen.last_box, seen.last_shoulders
    return ViewFrame(
        time_s=t - t_start,
        keypoints_uv=env.view(),
        box=None if b is None else (b.x_min, b.y_min, b.x_max, b.y_max),
        shoulders=None if s is None else (s.left.x_px, s.left.y_px, s.right.x_px, s.right.y_px),
        drp=drp,
        state=adroc.state.value,
        command=(cmd.surge, cmd.yaw, cmd.pitch),
    )


__all__ = ["RunResult", "SimResult", "run_adroc"]
