"""The ADROC state machine: INIT, SEARCH, APPROACH, CONCLUDE (paper §III-B).

Transitions (checked at every :meth:`StateMachine.tick`):

* INIT → APPROACH when a diver is visible, else INIT → SEARCH;
* SEARCH → APPROACH when a diver becomes visible;
* APPROACH → SEARCH when the diver is no longer visible;
* APPROACH → CONCLUDE when the DRP is stable at the ideal position;
* CONCLUDE is terminal and commands zero, or, with ``conclude_behaviour = "hold"``,
  keeps the approach controller regulating the DRP to the target (station keeping).

On entry to SEARCH the search behaviour is handed the last DRP the machine holds (the
filtered one when a filter is configured), so it can turn towards the diver.

"Visible" means a DRP whose newest perception input is younger than
``visible_timeout_s``: the age is the observation's, not the estimate's, so a DRP
re-estimated from an old frame does not keep the diver visible.  Every transition is
recorded with its time and reason, and SEARCH entries after the first
APPROACH are counted (the paper's trial rule fails a trial at the third).
"""

from __future__ import annotations

from adroc.config import StateMachineConfig
from adroc.core.drp import is_fresh
from adroc.core.search import make_search_behaviour
from adroc.core.stability import make_stability_policy
from adroc.types import DRP, Command, State, Transition


class StateMachine:
    """The four-state ADROC machine, driven by :meth:`observe` and :meth:`tick`.

    Parameters
    ----------
    config
        The ``state_machine`` section of the configuration.
    """

    def __init__(self, config: StateMachineConfig) -> None:
        self._config = config
        self._visible_timeout_s = config.visible_timeout_s
        self._visible_inclusive = config.visible_timeout_inclusive
        self._age_from_estimate = config.drp_age_from == "estimate"
        self._stable_first = config.approach_checks == "stable_first"
        self._clear_on_transition = config.stability.clear_on_transition
        self._distinct = config.stability.distinct_observations
        self.search = make_search_behaviour(config.search)
        self.stability = make_stability_policy(config.stability)
        self.state = State.INIT
        self.transitions: list[Transition] = []
        self.search_entries_after_approach = 0
        self._approached = False
        self._last_drp: DRP | None = None
        self._last_judged_s: float | None = None
        self._hold_at_conclude = config.conclude_behaviour == "hold"
        self._handover_min = config.search.handover_min_observations
        self._surge_while_turning = config.search.surge_while_turning
        self._approach_observations = 0
        self._last_observed_s: float | None = None

    @property
    def controller_active(self) -> bool:
        """Whether the approach controller drives the vehicle in the current state.

        In APPROACH, and at CONCLUDE with ``conclude_behaviour = "hold"``.
        """
        s = self.state
        return s is State.APPROACH or (s is State.CONCLUDE and self._hold_at_conclude)

    @property
    def last_drp(self) -> DRP | None:
        """The last DRP observed."""
        return self._last_drp

    def handover_drp(self) -> DRP | None:
        """What SEARCH is handed on entry: the last DRP, or None.

        None unless the APPROACH before saw at least ``search.handover_min_observations``
        distinct observations.
        """
        if self._approach_observations < self._handover_min:
            return None
        return self._last_drp

    @property
    def config(self) -> StateMachineConfig:
        """The ``state_machine`` section of the configuration (fixed at construction)."""
        return self._config

    def observe(self, drp: DRP) -> None:
        """Record a new DRP (kept for visibility; judged for stability in APPROACH).

        With ``stability.distinct_observations`` a DRP made from the same perception
        input as the last one judged is not judged again.
        """
        self._last_drp = drp
        approach = self.state is State.APPROACH
        if approach and drp.observed_at_s != self._last_observed_s:
            self._approach_observations += 1
        self._last_observed_s = drp.observed_at_s
        if approach or not self._clear_on_transition:
            if self._distinct and drp.observed_at_s == self._last_judged_s:
                return
            self._last_judged_s = drp.observed_at_s
            self.stability.add(drp)

    def visible(self, t: float) -> bool:
        """Whether a diver is visible at ``t``: a DRP observed within the visibility timeout.

        With ``drp_age_from = "estimate"`` the age is counted from when the DRP was
        made instead (the released code).
        """
        d = self._last_drp
        if d is None:
            return False
        stamp = d.timestamp_s if self._age_from_estimate else d.observed_at_s
        return is_fresh(stamp, t, self._visible_timeout_s, self._visible_inclusive)

    def rebase_clock(self, t: float) -> None:
        """After a clock fault: forget the DRPs seen so far and restart the state's timer at ``t``.

        The state is kept; a diver who was visible is judged afresh on new DRPs.
        """
        self._last_drp = None
        self._last_judged_s = None
        self.stability.clear()
        if self.state is State.SEARCH:
            self.search.enter(t)

    def _go(self, t: float, to: State, reason: str) -> None:
        self.transitions.append(Transition(t, self.state, to, reason))
        if to is State.SEARCH and self._approached:
            self.search_entries_after_approach += 1
        if to is State.APPROACH:
            self._approached = True
            # The DRP that made the diver visible is the approach's first observation.
            self._approach_observations = 0 if self._last_drp is None else 1
        if self._clear_on_transition:
            self.stability.clear()
            self._last_judged_s = None
        self.state = to
        if to is State.SEARCH:
            self.search.enter(t, self.handover_drp())
            self._approach_observations = 0

    def tick(self, t: float) -> State:
        """Evaluate the transition conditions at time ``t`` [s]; return the state."""
        s = self.state
        # APPROACH, where the machine spends its ticks, is tested first (each State.X is a
        # lookup through the enum's metaclass on Python 3.11)
        approach = s is State.APPROACH
        if not approach and s is State.CONCLUDE:
            return s
        seen = self.visible(t)
        if approach:
            if self._stable_first and self.stability.is_stable(t):
                self._go(t, State.CONCLUDE, "stable at the ideal position")
            elif not seen:
                self._go(t, State.SEARCH, "diver lost")
            elif not self._stable_first and self.stability.is_stable(t):
                self._go(t, State.CONCLUDE, "stable at the ideal position")
        elif s is State.INIT:
            if seen:
                self._go(t, State.APPROACH, "diver visible at start")
            else:
                self._go(t, State.SEARCH, "no diver visible at start")
        elif s is State.SEARCH:
            if seen:
                self._go(t, State.APPROACH, "diver found")
            else:
                self.search.tick(t)
        return self.state

    def search_command(self, t: float) -> Command:
        """The search behaviour's command at ``t`` (zero outside SEARCH).

        With ``search.surge_while_turning`` set, that surge goes with every command that
        turns (against a vehicle's forward creep as it yaws in place).
        """
        if self.state is not State.SEARCH:
            return Command.zero()
        command = self.search.command(t)
        if self._surge_while_turning != 0.0 and command.yaw != 0.0:
            return Command(self._surge_while_turning, command.yaw, command.pitch)
        return command
