"""SEARCH behaviours, chosen by name (paper §III-B: "a simple slow yaw motion").

A behaviour maps the time since SEARCH was entered to a command.  New
behaviours register themselves in :data:`SEARCH_BEHAVIOURS` by name.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from adroc.config import SearchConfig
from adroc.errors import ConfigError
from adroc.types import Command


class SearchBehaviour(Protocol):
    """What SEARCH does: a command as a function of the time in SEARCH."""

    def command(self, time_in_search_s: float) -> Command:
        """The command ``time_in_search_s`` seconds after SEARCH was entered."""
        ...


class PulsedYaw:
    """Yaw at ``yaw`` for ``on_s``, then hold for ``off_s``, repeated (the released code)."""

    def __init__(self, config: SearchConfig) -> None:
        self.on_s = config.on_s
        self.period_s = config.on_s + config.off_s
        self._yaw = config.yaw
        self._turn = Command(yaw=config.yaw)

    @property
    def yaw(self) -> float:
        """Yaw command while turning (fixed at construction)."""
        return self._yaw

    def command(self, time_in_search_s: float) -> Command:
        """Turning during the first ``on_s`` of every period, still for the rest."""
        phase = time_in_search_s % self.period_s if time_in_search_s >= 0 else 0.0
        return self._turn if phase < self.on_s else Command.zero()


class ConstantYaw:
    """Turn in place at a constant ``yaw`` command."""

    def __init__(self, config: SearchConfig) -> None:
        self._yaw = config.yaw
        self._turn = Command(yaw=config.yaw)

    @property
    def yaw(self) -> float:
        """Yaw command (fixed at construction)."""
        return self._yaw

    def command(self, time_in_search_s: float) -> Command:
        """Always the same slow turn."""
        return self._turn


SEARCH_BEHAVIOURS: dict[str, Callable[[SearchConfig], SearchBehaviour]] = {
    "pulsed_yaw": PulsedYaw,
    "constant_yaw": ConstantYaw,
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
