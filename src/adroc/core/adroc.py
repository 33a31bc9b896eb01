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
from adroc.core.drp import DRPEstimator, as_time
from adroc.core.filters import DRPFilter, PassThrough
from adroc.core.pilot import PilotRelay
from adroc.core.state_machine import StateMachine
from adroc.core.targeting import TargetChange
from adroc.types import DRP, Command, PerceptionFrame, RejectionCounter, State


class Adroc:
    """The ADROC algorithm as one deterministic object.

    Parameters
    ----------
    config
        The whole configuration tree.
    drp_filter
        Optional filter between the raw DRP and the controller/state machine.
    """

    def __init__(self, config: AdrocConfig, drp_filter: DRPFilter | None = None) -> None:
        self.config = config
        watchdog = config.watchdog
        self._max_jump_s = watchdog.max_clock_jump_s
        self._perception_timeout_s = watchdog.perception_timeout_s
        self._max_lead_s = watchdog.max_frame_lead_s
        self.estimator = DRPEstimator(config.drp, watchdog.max_pending_frames, config.targeting)
        self.state_machine = StateMachine(config.state_machine)
        self.controller = ApproachController(config.controller)
        self.drp_filter: DRPFilter = drp_filter if drp_filter is not None else PassThrough()
        self._cap = config.controller.speed_cap
        periods = [
            1.0 / config.drp.rate_hz,
            1.0 / config.state_machine.rate_hz,
            1.0 / config.controller.rate_hz,
        ]
        self.pilot: PilotRelay | None = None
        """The relay of ``pilot.mode = "relay"`` (a fourth schedule), else None."""
        if config.pilot.mode == "relay":
            self.pilot = PilotRelay()
            periods.append(1.0 / config.pilot.rate_hz)
        self._periods = tuple(periods)
        self._t0: float | None = None
        self._k = [0] * len(periods)
        self._due = [math.inf] * len(periods)
        self._next_due = -math.inf
        self._now = -math.inf
        self.last_drp: DRP | None = None
        self._command = Command.zero()
        self.faults = RejectionCounter()
        """Clock faults and rejected times by reason, and entries into stale perception."""
        self._perception_stale = True  # until the first frame

    @property
    def state(self) -> State:
        """The state machine's current state."""
        return self.state_machine.state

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
            arrival = self._now if self._t0 is not None else None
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
    def target_id(self) -> int | None:
        """The target's track id (None without a tracker or without a target)."""
        targeting = self.estimator.targeting
        return None if targeting is None else targeting.target_id

    def request_target(self, track_id: int) -> bool:
        """Approach the confirmed track ``track_id`` from now on (logged as ``"requested"``).

        False, and nothing changes, without a tracker or without such a track.
        """
        t = self._now if self._t0 is not None else self.estimator.newest_frame_s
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
        if self._t0 is None:
            return -math.inf
        due = self._due
        if self.pilot is not None:
            return min(due[1], due[2], due[3])
        return due[1] if due[1] < due[2] else due[2]

    def drp_ticks_before(self, t: float) -> list[float]:
        """Due times [s] of the DRP ticks not yet run that come strictly before ``t``.

        A caller that batches its input can use them to step to each of these
        ticks with the frames that had arrived by then (empty before the first step).
        Kept for the simulator's batched closed loop (:func:`adroc.sim.closed_loop.run_adroc`);
        nothing else needs it.
        """
        if self._t0 is None:
            return []
        out: list[float] = []
        k, due, t0, period = self._k[0], self._due[0], self._t0, self._periods[0]
        while due < t:
            out.append(due)
            k += 1
            due = t0 + k * period
        return out

    def step(self, t: float) -> Command:
        """Run every component tick due up to time ``t`` [s]; return the command.

        A time that is not a finite number within ±1e10 s, or earlier than the previous
        step by up to ``watchdog.max_clock_jump_s``, is rejected, counted in
        :attr:`faults` and answered with a zero command.  A jump further than that,
        either way, is a clock fault (see the module docstring).
        """
        now = as_time(t)
        if now is None:
            self.faults.add("time_invalid")
            return Command.zero()
        if self._t0 is None:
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
        due, k, periods = self._due, self._k, self._periods
        t0 = self._t0 if self._t0 is not None else now  # always set by now (anchored above)
        relay = self.pilot is not None
        while True:
            # Lowest time first; at equal times DRP, state machine, controller, pilot.
            i = 0
            if due[1] < due[i]:
                i = 1
            if due[2] < due[i]:
                i = 2
            if relay and due[3] < due[i]:
                i = 3
            tick_t = due[i]
            if tick_t > now:
                break
            k[i] += 1
            due[i] = t0 + k[i] * periods[i]
            if i == 0:
                self._drp_tick(tick_t)
            elif i == 1:
                self._state_tick(tick_t)
            elif i == 2:
                self._control_tick(tick_t)
            else:
                self._pilot_tick()
        self._next_due = min(due)
        return self._command

    def _anchor(self, t0: float, *, first_ticks_at_t0: bool) -> None:
        """Start every schedule afresh from ``t0``: ticks at ``t0 + k / rate``.

        The first ticks are at ``t0`` itself, or one period later after a clock fault.
        """
        self._t0 = t0
        self._now = t0
        k0 = 0 if first_ticks_at_t0 else 1
        self._k = [k0] * len(self._periods)
        self._due = [t0 + k0 * period for period in self._periods]
        self._next_due = min(self._due)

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
        raw = self.estimator.estimate(t)
        if raw is None:
            return
        drp = self.drp_filter.update(raw)
        self.last_drp = drp
        self.state_machine.observe(drp)

    def _state_tick(self, t: float) -> None:
        sm = self.state_machine
        before = sm.state
        state = sm.tick(t)
        if state is not before:
            self.controller.enable(state is State.APPROACH)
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
        elif state is State.APPROACH:
            command = self.controller.command  # each axis already within the speed cap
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
            (state is State.APPROACH and from_controller)
            or (state is State.SEARCH and not from_controller and command != Command.zero())
        ):
            # What the released nodes published: the controller on each of its ticks while
            # active, the search on its turning ticks; nothing otherwise.
            self.pilot.publish(command)
