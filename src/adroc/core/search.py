"""SEARCH behaviours, chosen by name (paper §III-B: "a simple slow yaw motion").

A behaviour is told when SEARCH is entered (with the last DRP the state machine
holds: the filtered one when a filter is configured) and at every state-machine tick
in SEARCH, and gives the command at any time.  New behaviours register themselves in
:data:`SEARCH_BEHAVIOURS` by name.

The paper's pulsed yaw, the released code's tick-counted pulses and a constant turn
reproduce the published behaviour; the ADROC+ strategies (issue 15) are in
:mod:`adroc.core.search_plus`: a continuous sweep at a rate chosen from the field of
view and the detector's rate, a turn towards the last-seen bearing, and sweeps of
growing amplitude about it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from adroc.config import SearchConfig
from adroc.core.search_plus import ContinuousSweep, ExpandingSweep, LastSeenTurn
from adroc.errors import ConfigError
from adroc.types import DRP, Command


class SearchBehaviour(Protocol):
    """What SEARCH does: told when SEARCH is entered and at each state-machine tick in it."""

    def enter(self, t: float, last_drp: DRP | None = None) -> None:
        """SEARCH was entered at ``t`` [s]; ``last_drp`` is the last DRP seen (if any)."""
        ...

    def tick(self, t: float) -> None:
        """One state-machine tick at ``t`` [s] while staying in SEARCH."""
        ...

    def command(self, t: float) -> Command:
        """The command at ``t`` [s] (any time at or after the last entry)."""
        ...


class PulsedYaw:
    """Yaw at ``yaw`` for ``on_s``, then hold for ``off_s``, repeated, timed from each entry."""

    def __init__(self, config: SearchConfig) -> None:
        self.on_s = config.on_s
        self.period_s = config.on_s + config.off_s
        self._yaw = config.yaw
        self._turn = Command(yaw=config.yaw)
        self._entered_s = 0.0

    @property
    def yaw(self) -> float:
        """Yaw command while turning (fixed at construction)."""
        return self._yaw

    def enter(self, t: float, last_drp: DRP | None = None) -> None:
        """Restart the pattern at ``t`` (the last DRP is not used)."""
        self._entered_s = t

    def tick(self, t: float) -> None:
        """Nothing to do: the pattern is a function of time."""

    def command(self, t: float) -> Command:
        """Turning during the first ``on_s`` of every period, still for the rest."""
        time_in_search_s = t - self._entered_s
        phase = time_in_search_s % self.period_s if time_in_search_s >= 0 else 0.0
        return self._turn if phase < self.on_s else Command.zero()


class PulsedYawTicks:
    """Yaw for ``on_ticks`` state-machine ticks, then hold for ``off_ticks``, repeated.

    The released code's pattern: the first turn comes on the tick after SEARCH is
    entered, and unless ``restart_on_entry`` the tick counter runs on across SEARCH
    entries, so a later SEARCH may begin in its still phase.
    """

    def __init__(self, config: SearchConfig) -> None:
        self.on_ticks = config.on_ticks
        self.period_ticks = config.on_ticks + config.off_ticks
        self.restart_on_entry = config.restart_on_entry
        self._turn = Command(yaw=config.yaw)
        self._count = 0
        self._command = Command.zero()

    def enter(self, t: float, last_drp: DRP | None = None) -> None:
        """Still on the entry tick; the counter restarts only with ``restart_on_entry``."""
        if self.restart_on_entry:
            self._count = 0
        self._command = Command.zero()

    def tick(self, t: float) -> None:
        """Advance the pattern by one tick."""
        turning = self._count % self.period_ticks < self.on_ticks
        self._command = self._turn if turning else Command.zero()
        self._count += 1

    def command(self, t: float) -> Command:
        """The command of the last tick (held between ticks)."""
        return self._command


class ConstantYaw:
    """Turn in place at a constant ``yaw`` command."""

    def __init__(self, config: SearchConfig) -> None:
        self._yaw = config.yaw
        self._turn = Command(yaw=config.yaw)

    @property
    def yaw(self) -> float:
        """Yaw command (fixed at construction)."""
        return self._yaw

    def enter(self, t: float, last_drp: DRP | None = None) -> None:
        """Nothing to restart."""

    def tick(self, t: float) -> None:
        """Nothing to advance."""

    def command(self, t: float) -> Command:
        """Always the same slow turn."""
        return self._turn


SEARCH_BEHAVIOURS: dict[str, Callable[[SearchConfig], SearchBehaviour]] = {
    "pulsed_yaw": PulsedYaw,
    "pulsed_yaw_ticks": PulsedYawTicks,
    "constant_yaw": ConstantYaw,
    "sweep": ContinuousSweep,
    "last_seen": LastSeenTurn,
    "expanding": ExpandingSweep,
}


def make_search_behaviour(config: SearchConfig) -> SearchBehaviour:
    """Build the behaviour ``config.behaviour`` names."""
    try:
        factory = SEARCH_BEHAVIOURS[config.behaviour]
    except KeyError:
        raise ConfigError(
            f"state_machine.search.behaviour must be one of {sorted(SEARCH_BEHAVIOURS)}, "
            f"got {config.behaviour!r}"
        ) from None
    return factory(config)
