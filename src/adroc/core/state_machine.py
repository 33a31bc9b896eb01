"""The ADROC state machine: INIT, SEARCH, APPROACH, CONCLUDE (paper §III-B).

Transitions (checked at every :meth:`StateMachine.tick`):

* INIT → APPROACH when a diver is visible, else INIT → SEARCH;
* SEARCH → APPROACH when a diver becomes visible;
* APPROACH → SEARCH when the diver is no longer visible;
* APPROACH → CONCLUDE when the DRP is stable at the ideal position;
* CONCLUDE is terminal and commands zero.

"Visible" means a DRP younger than ``visible_timeout_s``.  Every transition is
recorded with its time and reason, and SEARCH entries after the first
APPROACH are counted (the paper's trial rule fails a trial at the third).
"""

from __future__ import annotations

from adroc.config import StateMachineConfig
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
        self.config = config
        self.search = make_search_behaviour(config.search)
        self.stability = make_stability_policy(config.stability)
        self.state = State.INIT
        self.transitions: list[Transition] = []
        self.search_entries_after_approach = 0
        self._approached = False
        self._last_drp: DRP | None = None
        self._state_since_s = 0.0

    def observe(self, drp: DRP) -> None:
        """Record a new DRP (kept for visibility; judged for stability in APPROACH)."""
        self._last_drp = drp
        if self.state is State.APPROACH or not self.config.stability.clear_on_transition:
            self.stability.add(drp)

    def visible(self, t: float) -> bool:
        """Whether a diver is visible at ``t``: a DRP younger than the visibility timeout."""
        d = self._last_drp
        return d is not None and 0.0 <= t - d.timestamp_s <= self.config.visible_timeout_s

    def _go(self, t: float, to: State, reason: str) -> None:
        self.transitions.append(Transition(t, self.state, to, reason))
        if to is State.SEARCH and self._approached:
            self.search_entries_after_approach += 1
        if to is State.APPROACH:
            self._approached = True
        if self.config.stability.clear_on_transition:
            self.stability.clear()
        self.state = to
        self._state_since_s = t

    def tick(self, t: float) -> State:
        """Evaluate the transition conditions at time ``t`` [s]; return the state."""
        s = self.state
        if s is State.CONCLUDE:
            return s
        seen = self.visible(t)
        if s is State.INIT:
            if seen:
                self._go(t, State.APPROACH, "diver visible at start")
            else:
                self._go(t, State.SEARCH, "no diver visible at start")
        elif s is State.SEARCH:
            if seen:
                self._go(t, State.APPROACH, "diver found")
        elif s is State.APPROACH:
            if not seen:
                self._go(t, State.SEARCH, "diver lost")
            elif self.stability.is_stable(t):
                self._go(t, State.CONCLUDE, "stable at the ideal position")
        return self.state

    def search_command(self, t: float) -> Command:
        """The search behaviour's command at ``t`` (zero outside SEARCH)."""
        if self.state is not State.SEARCH:
            return Command.zero()
        return self.search.command(t - self._state_since_s)

    @property
    def state_since_s(self) -> float:
        """When the current state was entered [s]."""
        return self._state_since_s
