"""The ADROC runner: DRP estimator, state machine and controller at their own rates.

Driven entirely by an injected clock: :meth:`Adroc.observe` takes perception
frames with their timestamps, :meth:`Adroc.step` advances to a time and returns
the command to send.  Each component runs on its own fixed schedule
(``t0 + k / rate``), so the result depends only on the inputs and the times,
never on how often ``step`` is called.  No threads, no wall clock.

The runner is its own watchdog (the ``watchdog`` section of the configuration):

* a step further than ``max_clock_jump_s`` from the previous one, either way, is a
  clock fault: counted in :attr:`Adroc.faults`, answered with a zero command, the
  observations forgotten and the schedules re-anchored at the new time, so a step
  costs at most ``max_clock_jump_s`` worth of ticks however far the clock jumped;
* a time that is not a finite number within ±1e10 s, or a small step backwards,
  is rejected, counted and answered with zero;
* when no perception frame (diver or not) is stamped within
  ``perception_timeout_s`` of the current time, every command is zero (so also
  before the first frame, and after a clock fault until a frame arrives);
* frames stamped more than ``max_frame_lead_s`` after their arrival time are
  rejected, and a frame from the future can never blind the estimator: frames wait
  for their time in timestamp order.
"""

from __future__ import annotations

import math

from adroc.config import AdrocConfig
from adroc.core.controller import ApproachController
from adroc.core.degraded import SIDE_NAMES
from adroc.core.drp import MAX_ABS_TIME_S, DRPEstimator, as_time
from adroc.core.filters import DRPFilter, make_drp_filter
from adroc.core.pilot import PilotRelay
from adroc.core.schedule import RateSchedule
from adroc.core.state_machine import StateMachine
from adroc.core.targeting import TargetChange
from adroc.types import DRP, Command, DRPUncertainty, PerceptionFrame, RejectionCounter, State


class Adroc:
    """The ADROC algorithm as one deterministic object.

    Parameters
    ----------
    config
        The whole configuration tree.
    drp_filter
        Optional filter between the raw DRP and the controller/state machine (default:
        the one ``config.filter`` names; ``kind = "none"`` passes the raw DRP through).
    """

    def __init__(self, config: AdrocConfig, drp_filter: DRPFilter | None = None) -> None:
        self.config = config
        watchdog = config.watchdog
        self._max_jump_s = watchdog.max_clock_jump_s
        self._perception_timeout_s = watchdog.perception_timeout_s
        self._max_lead_s = watchdog.max_frame_lead_s
        self.estimator = DRPEstimator(
            config.drp, watchdog.max_pending_frames, config.targeting, config.calibration
        )
        self._reset_calibration_on_lost = (
            config.calibration.online and config.calibration.reset_on_lost
        )
        self.state_machine = StateMachine(config.state_machine)
        self.controller = ApproachController(config.controller)
        self.drp_filter: DRPFilter = (
            drp_filter if drp_filter is not None else make_drp_filter(config.filter)
        )
        # Both PDs ride on each DRP only for a consumer that reads them.
        self.estimator.with_components = (
            drp_filter is not None
            or config.filter.kind != "none"
            or config.calibration.online
            or config.state_machine.stability.require_calibrated_box
        )
        self._cap = config.controller.speed_cap
        self._hold_max_surge = config.state_machine.hold_max_surge
        rates = [config.drp.rate_hz, config.state_machine.rate_hz, config.controller.rate_hz]
        self.pilot: PilotRelay | None = None
        """The relay of ``pilot.mode = "relay"`` (a fourth schedule), else None."""
        if config.pilot.mode == "relay":
            self.pilot = PilotRelay()
            rates.append(config.pilot.rate_hz)
        # DRP, state machine, controller[, pilot]: at equal times they run in this order.
        # Exact slots (tolerance 0): callers step to slot times made by the same formula.
        self._schedules = tuple(RateSchedule(rate) for rate in rates)
        self._started = False
        self._next_due = -math.inf
        self._now = -math.inf
        self.last_drp: DRP | None = None
        self._command = Command.zero()
        self._switches_seen = 0
        self.faults = RejectionCounter()
        """Clock faults and rejected times by reason, and entries into stale perception."""
        self._perception_stale = True  # until the first frame

    @property
    def state(self) -> State:
        """The state machine's current state."""
        return self.state_machine.state

    @property
    def drp_uncertainty(self) -> DRPUncertainty | None:
        """The filter's standard deviations on the last DRP (None without a filter)."""
        d = self.last_drp
        return None if d is None else d.uncertainty

    @property
    def command(self) -> Command:
        """The command as of the last step."""
        return self._command

    def observe(self, frame: PerceptionFrame, received_s: float | None = None) -> bool:
        """Take a perception frame; False if it was rejected (see ``estimator.rejections``).

        ``received_s`` [s] is when the frame arrived, on the clock ``step`` is driven
        by.  When it is given, a frame stamped more than ``watchdog.max_frame_lead_s``
        after it is rejected (``frame_from_future``); with ``drp.age_from =
        "arrival"`` the frame is aged from it (default: the time of the last step).
        Without it, a frame from the future is still harmless: it waits for its time.
        """
        if received_s is None:
            arrival = self._now if self._started else None
            return self.estimator.observe(frame, math.inf, arrival)
        received = as_time(received_s)
        if received is None:  # NaN, 10**400, not a number: as untrusted as the frame
            self.estimator.rejections.add("frame_arrival_time_invalid")
            return False
        return self.estimator.observe(frame, received + self._max_lead_s, received)

    @property
    def target_changes(self) -> tuple[TargetChange, ...]:
        """Every change of target (time, from id, to id, reason); empty without a tracker.

        The target changes only for a logged reason (see :mod:`adroc.core.targeting`).
        """
        targeting = self.estimator.targeting
        return () if targeting is None else tuple(targeting.changes)

    @property
    def target_switches(self) -> int:
        """Times the target became a diver other than the one last targeted (0 untracked)."""
        targeting = self.estimator.targeting
        return 0 if targeting is None else targeting.switches

    @property
    def thruster_fault(self) -> str | None:
        """The rear thruster taken as failed, ``"port"`` or ``"starboard"``; None if none.

        Always None unless ``controller.degraded`` is on (:mod:`adroc.core.degraded`):
        then the approach is a zig-zag on the other thruster, which a log should say.
        """
        detector = self.controller.fault_detector
        return None if detector is None else SIDE_NAMES.get(detector.failed_side)

    @property
    def thruster_fault_events(self) -> tuple[tuple[float, str], ...]:
        """Every thruster-fault decision, in order: (time [s], what).

        What is ``"port failed"``, ``"starboard failed"`` or ``"withdrawn"``; empty unless
        ``controller.degraded`` is on.
        """
        detector = self.controller.fault_detector
        return () if detector is None else tuple(detector.events)

    @property
    def target_id(self) -> int | None:
        """The target's track id (None without a tracker or without a target)."""
        targeting = self.estimator.targeting
        return None if targeting is None else targeting.target_id

    def request_target(self, track_id: int) -> bool:
        """Approach the confirmed track ``track_id`` from now on (logged as ``"requested"``).

        False, and nothing changes, without a tracker or without such a track.
        """
        t = self._now if self._started else self.estimator.newest_frame_s
        return self.estimator.request_target(track_id, t)

    @property
    def clock_rejections(self) -> int:
        """Steps whose time was rejected or was a clock fault."""
        return self.faults.total - self.faults.counts.get("perception_stale", 0)

    @property
    def perception_stale(self) -> bool:
        """Whether perception was stale at the last command tick (the command is then zero)."""
        return self._perception_stale

    @property
    def next_tick_s(self) -> float:
        """When the next component tick is due [s] (``-inf`` before the first step).

        Between ticks the command cannot change, so a caller may skip ``step``
        until this time unless it has new frames to hand in.
        """
        return self._next_due

    @property
    def next_command_tick_s(self) -> float:
        """When the command can next change: the next state-machine or controller tick [s].

        ``-inf`` before the first step.  Before it only DRP ticks run (see
        :meth:`drp_ticks_before`); they update the DRP and the state machine's
        view of it, but not the command.  Kept for the simulator's batched closed
        loop (:func:`adroc.sim.closed_loop.run_adroc`), which runs the world to this
        time in one compiled call; nothing else needs it.
        """
        if not self._started:
            return -math.inf
        return min(s.due_s for s in self._schedules[1:])

    def drp_ticks_before(self, t: float) -> list[float]:
        """Due times [s] of the DRP ticks not yet run that come strictly before ``t``.

        A caller that batches its input can use them to step to each of these
        ticks with the frames that had arrived by then (empty before the first step).
        Kept for the simulator's batched closed loop (:func:`adroc.sim.closed_loop.run_adroc`);
        nothing else needs it.
        """
        if not self._started:
            return []
        out: list[float] = []
        drp = self._schedules[0]
        k, due = drp.k, drp.due_s
        while due < t:
            out.append(due)
            k += 1
            due = drp.slot_s(k)
        return out

    def step(self, t: float) -> Command:
        """Run every component tick due up to time ``t`` [s]; return the command.

        A time that is not a finite number within ±1e10 s, or earlier than the previous
        step by up to ``watchdog.max_clock_jump_s``, is rejected, counted in
        :attr:`faults` and answered with a zero command.  A jump further than that,
        either way, is a clock fault (see the module docstring).
        """
        # as_time(t) for a float, written out (two calls a step): itself if within range
        now = t if type(t) is float and -MAX_ABS_TIME_S <= t <= MAX_ABS_TIME_S else as_time(t)
        if now is None:
            self.faults.add("time_invalid")
            return Command.zero()
        if not self._started:
            self._anchor(now, first_ticks_at_t0=True)
        elif now < self._now:
            if self._now - now <= self._max_jump_s:
                self.faults.add("time_backwards")
                return Command.zero()
            return self._clock_fault(now, "clock_jump_backwards")
        elif now - self._now > self._max_jump_s:
            return self._clock_fault(now, "clock_jump_forwards")
        self._now = now
        if now < self._next_due:
            return self._command
        schedules = self._schedules
        drp, sm, ctl = schedules[0], schedules[1], schedules[2]
        pilot = schedules[3] if self.pilot is not None else None
        while True:
            # Lowest time first; at equal times DRP, state machine, controller, pilot.
            s = drp
            if sm.due_s < s.due_s:
                s = sm
            if ctl.due_s < s.due_s:
                s = ctl
            if pilot is not None and pilot.due_s < s.due_s:
                s = pilot
            if not now >= s.due_s - s.tolerance_s:  # s.reached(now), written out (a call a pass)
                break
            tick_t = s.advance()
            if s is drp:
                self._drp_tick(tick_t)
            elif s is sm:
                self._state_tick(tick_t)
            elif s is ctl:
                self._control_tick(tick_t)
            else:
                self._pilot_tick()
        next_due = drp.due_s  # min(s.due_s for s in schedules), without a generator
        for s in schedules:
            if s.due_s < next_due:
                next_due = s.due_s
        self._next_due = next_due
        return self._command

    def _anchor(self, t0: float, *, first_ticks_at_t0: bool) -> None:
        """Start every schedule afresh from ``t0``: ticks at ``t0 + k / rate``.

        The first ticks are at ``t0`` itself, or one period later after a clock fault.
        """
        self._started = True
        self._now = t0
        for schedule in self._schedules:
            schedule.anchor(t0, first_at_t0=first_ticks_at_t0)
        self._next_due = min(s.due_s for s in self._schedules)

    def _clock_fault(self, t: float, reason: str) -> Command:
        """The clock jumped: count it, forget what was seen, re-anchor, command zero."""
        self.faults.add(reason)
        self.estimator.reset(t)
        self.drp_filter.reset()
        self.controller.reset()
        self.state_machine.rebase_clock(t)
        self.last_drp = None
        if self.pilot is not None:
            self.pilot.reset()
        self._anchor(t, first_ticks_at_t0=False)
        self._command = Command.zero()
        return self._command

    def _drp_tick(self, t: float) -> None:
        if self._reset_calibration_on_lost and self.state_machine.state is State.SEARCH:
            self.estimator.reset_calibration()  # the next diver found may be another one
        raw = self.estimator.estimate(t)
        targeting = self.estimator.targeting
        if targeting is not None and targeting.switches != self._switches_seen:
            # Another diver: what the filter and the controller learnt was about the last one.
            self._switches_seen = targeting.switches
            self.drp_filter.reset()
            self.controller.reset()
        drp = self.drp_filter.update(raw, t, self._command,
                                     self.state_machine.state is State.CONCLUDE)
        if drp is None:
            return
        self.last_drp = drp
        self.state_machine.observe(drp)

    def _state_tick(self, t: float) -> None:
        sm = self.state_machine
        before = sm.state
        state = sm.tick(t)
        if state is not before:
            self.controller.enable(sm.controller_active)
        self._emit(t, from_controller=False)

    def _control_tick(self, t: float) -> None:
        self.controller.update(self.last_drp, t)
        self._emit(t, from_controller=True)

    def _pilot_tick(self) -> None:
        assert self.pilot is not None
        self._command = self.pilot.tick()

    def _emit(self, t: float, from_controller: bool) -> None:
        # Perception is alive while a frame (diver or not) is stamped within the timeout.
        stale = t - self.estimator.newest_frame_s > self._perception_timeout_s
        if stale and not self._perception_stale:  # count each loss, not each tick
            self.faults.add("perception_stale")
        self._perception_stale = stale
        state = self.state_machine.state
        if stale:
            command = Command.zero()
        elif self.state_machine.controller_active:  # APPROACH, or CONCLUDE with "hold"
            command = self.controller.command  # each axis already within the speed cap
            hold_max = self._hold_max_surge
            # the state tested last: each State.X is a lookup through the enum's metaclass
            if hold_max is not None and command.surge > hold_max and state is State.CONCLUDE:
                command = Command(hold_max, command.yaw, command.pitch)
        elif state is State.SEARCH:
            command = self.state_machine.search_command(t).capped(self._cap)
        else:
            command = Command.zero()
        if self.pilot is None:
            self._command = command
        elif stale:  # the watchdog does not wait for the relay's next tick
            self.pilot.reset()
            self._command = command
        elif (
            (self.state_machine.controller_active and from_controller)
            or (state is State.SEARCH and not from_controller and command != Command.zero())
        ):
            # What the released nodes published: the controller on each of its ticks while
            # active, the search on its turning ticks; nothing otherwise.
            self.pilot.publish(command)
