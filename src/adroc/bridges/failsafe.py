"""The link's failsafes: what to send on each tick, decided from the ages of its inputs.

Pure and clock-free (every time is an argument), so each rule is tested on
constructed times.  Each failsafe is counted once per episode (when it
starts) and logged on the ``adroc.mavlink`` logger:

* ``link_lost``: the vehicle's heartbeat is older than ``heartbeat_timeout_s``:
  neutral, "link lost", until a heartbeat returns (``link_restored``);
* ``stall``: ADROC's loop has been silent for ``stall_timeout_s``: send nothing,
  so that ArduSub's own pilot-input failsafe engages;
* before ADROC's first command: neutral (not a failsafe; ADROC is starting);
* ``stale_command``: ADROC's newest command is older than ``command_timeout_s``: neutral;
* ``stale_perception``: no perception frame for ``perception_timeout_s``: neutral;
* ``exit``: neutral sent before exiting (signal, exception, end of input).
"""

from __future__ import annotations

import enum
import logging
import math
from collections import Counter
from dataclasses import dataclass

from adroc.config.vehicle_link import VehicleLinkConfig

log = logging.getLogger("adroc.mavlink")

FAILSAFES = ("link_lost", "link_restored", "stall", "stale_command", "stale_perception", "exit")


class Action(enum.Enum):
    """What the link sends on one tick."""

    COMMAND = "command"
    """ADROC's command."""
    NEUTRAL = "neutral"
    """Neutral pilot input."""
    SILENT = "silent"
    """Nothing: the autopilot's pilot-input timeout takes over."""


@dataclass(frozen=True, slots=True)
class Inputs:
    """The times [s] (link clock) the decision depends on; ``-inf`` when never seen."""

    now_s: float
    heartbeat_at_s: float
    """Newest vehicle heartbeat."""
    loop_alive_at_s: float
    """When ADROC's loop last reported (with or without a new command)."""
    command_at_s: float
    """When ADROC last produced a command."""
    perception_at_s: float
    """Newest perception frame's time."""


class Supervisor:
    """Applies the failsafes in order: link lost, stall, stale command, stale perception."""

    def __init__(self, config: VehicleLinkConfig) -> None:
        self.config = config
        self.counts: Counter[str] = Counter({name: 0 for name in FAILSAFES})
        self._active: set[str] = set()
        self._link_up = False

    def _episode(self, name: str, active: bool, message: str) -> bool:
        if active and name not in self._active:
            self._active.add(name)
            self.counts[name] += 1
            log.warning(message)
        elif not active:
            self._active.discard(name)
        return active

    @property
    def link_up(self) -> bool:
        """False while the vehicle's heartbeat is lost."""
        return self._link_up

    def decide(self, x: Inputs) -> Action:
        """The action for this tick, counting and logging any failsafe that starts."""
        c = self.config
        up = x.now_s - x.heartbeat_at_s <= c.heartbeat_timeout_s
        if up and not self._link_up and self.counts["link_lost"]:
            self.counts["link_restored"] += 1
            log.warning("link restored: vehicle heartbeat back, resuming commands")
        self._link_up = up
        lost = self._episode(
            "link_lost", not up,
            f"link lost: no vehicle heartbeat for more than {c.heartbeat_timeout_s:g} s; "
            "sending neutral",
        )
        stalled = self._episode(
            "stall", not lost and x.now_s - x.loop_alive_at_s > c.stall_timeout_s,
            f"stall: ADROC's loop silent for more than {c.stall_timeout_s:g} s; "
            "streaming stopped (the autopilot's pilot-input failsafe takes over)",
        )
        if lost:
            return Action.NEUTRAL
        if stalled:
            return Action.SILENT
        if x.command_at_s == -math.inf:
            return Action.NEUTRAL  # ADROC has not started yet
        stale_cmd = self._episode(
            "stale_command", x.now_s - x.command_at_s > c.command_timeout_s,
            f"stale command: none for more than {c.command_timeout_s:g} s; sending neutral",
        )
        stale_perc = self._episode(
            "stale_perception", not stale_cmd
            and x.now_s - x.perception_at_s > c.perception_timeout_s,
            f"stale perception: no frame for more than {c.perception_timeout_s:g} s; "
            "sending neutral",
        )
        return Action.NEUTRAL if stale_cmd or stale_perc else Action.COMMAND

    def exiting(self, why: str) -> None:
        """Count and log the neutral sent before exiting."""
        self.counts["exit"] += 1
        log.warning("exit (%s): sending neutral", why)

