"""ADROC behind a lock, as a node drives it: start, stop, reset, frames in, ticks out.

The node's two threads meet here: the perception worker hands in frames, the
control timer (on the node's clock) asks for the commands due.  The core may
run a tick at time ``t`` only once every frame stamped up to ``t`` has been
observed, so it is advanced to ``min(now, newest frame stamp)``: then the
commands are the ones ``adroc video --replay`` gives on the same frames,
however late the perception thread is.  The command of each controller tick
(``t0 + k / controller.rate_hz``, the core's own schedule) is returned once,
for publishing.  Pure Python: no rclpy.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass

from adroc.config import AdrocConfig
from adroc.core.adroc import Adroc
from adroc.core.schedule import RateSchedule
from adroc.types import DRP, Command, PerceptionFrame, State


@dataclass(frozen=True, slots=True)
class Tick:
    """One controller tick: its time [s] and the command after it."""

    time_s: float
    command: Command


MAX_FORWARD_JUMP_S = 3600.0
"""A frame stamped this much after the newest one starts a fresh core: the stamps' clock jumped
(a camera re-synced its time), and running every tick of the gap would stall the node."""


class Mode:
    """What ``~/state`` says besides the core's own states."""

    IDLE = "IDLE"
    """Not started (or stopped): commanding zero."""
    STALE = "STALE"
    """Started, but no image for longer than the watchdog timeout: commanding zero."""


class CoreDriver:
    """The core, its run state (idle/running) and its control-tick schedule.

    Parameters
    ----------
    config
        The configuration the core is built from (replaced by :meth:`set_config`).
    watchdog_timeout_s
        No frame accepted by the core for longer than this (on the node's clock) makes
        the node STALE.
    core_factory
        Builds each new core (a recording one with ``--record``).
    """

    def __init__(self, config: AdrocConfig, watchdog_timeout_s: float,
                 core_factory: Callable[[AdrocConfig], Adroc] = Adroc) -> None:
        self.lock = threading.RLock()
        self._factory = core_factory
        self.config = config
        self.watchdog_timeout_s = watchdog_timeout_s
        self._pending: AdrocConfig | None = None
        self.running = False
        self.adroc = core_factory(config)
        self._ticks = RateSchedule(config.controller.rate_hz)
        """The core's controller slots (anchored at the run's first frame, as the core's)."""
        self._newest_s = -math.inf
        self._last_image_s: float | None = None
        self.watchdog_trips = 0
        self.time_jumps = 0
        """Fresh cores started because the images' stamps jumped (see MAX_FORWARD_JUMP_S)."""
        self._stale = False
        self.core_runs = 0

    # -- run state ------------------------------------------------------------------------
    def _new_core(self) -> None:
        if self._pending is not None:
            self.config, self._pending = self._pending, None
        self.adroc = self._factory(self.config)
        self._ticks = RateSchedule(self.config.controller.rate_hz)
        self._newest_s = -math.inf
        self.core_runs += 1

    def start(self, now_s: float) -> tuple[bool, str]:
        """Begin a run from INIT (the paper's "approach diver" goal)."""
        with self.lock:
            if self.running:
                return False, f"already running (state {self.adroc.state.value})"
            self._new_core()
            self.running = True
            self._last_image_s = now_s
            self._stale = False
            return True, "started: state INIT"

    def stop(self) -> tuple[bool, str]:
        """End the run (the goal's cancel): the node commands zero until started again."""
        with self.lock:
            if not self.running:
                return False, "not running"
            self.running = False
            return True, f"stopped in state {self.adroc.state.value}"

    def reset(self, now_s: float) -> tuple[bool, str]:
        """A fresh core (INIT), keeping the run state; applies a pending configuration."""
        with self.lock:
            self._new_core()
            self._last_image_s = now_s
            self._stale = False
            return True, "reset: state INIT" + ("" if self.running else " (idle)")

    def set_config(self, config: AdrocConfig) -> str:
        """Use ``config``: at once while idle, from the next start or reset while running."""
        with self.lock:
            if self.running:
                self._pending = config
                return "applies at the next ~/reset or ~/start"
            self.config, self._pending = config, None
            self.adroc = self._factory(config)
            self._ticks, self._newest_s = RateSchedule(config.controller.rate_hz), -math.inf
            return "applied"

    # -- input ----------------------------------------------------------------------------
    def observe(self, frame: PerceptionFrame, arrived_s: float) -> bool:
        """Hand a perception frame to the core while running (False if not taken).

        A frame the core accepts feeds the watchdog with ``arrived_s``, the node's time
        when its image arrived: so an image that never makes it through perception, or
        that the core refuses (a stamp going backwards, say), counts as no image.
        """
        with self.lock:
            if not self.running:
                return False
            t, newest = frame.timestamp_s, self._newest_s
            if newest != -math.inf and (t - newest > MAX_FORWARD_JUMP_S
                                        or newest - t > self.watchdog_timeout_s):
                # The stamps' clock jumped (forward by hours, or back beyond jitter, as when a
                # camera restarts): the old core's time means nothing now.
                self.time_jumps += 1
                self._new_core()
            ok = self.adroc.observe(frame)
            if ok:
                self._last_image_s = arrived_s
                if self._ticks.t0_s is None:
                    self._ticks.anchor(frame.timestamp_s)  # the core's slots start there too
                self._newest_s = max(self._newest_s, frame.timestamp_s)
            return ok

    # -- output ---------------------------------------------------------------------------
    def is_stale(self, now_s: float) -> bool:
        """Running, and no image for longer than the watchdog timeout at node time ``now_s``."""
        with self.lock:
            last = self._last_image_s
            stale = self.running and last is not None and now_s - last > self.watchdog_timeout_s
            if stale and not self._stale:
                self.watchdog_trips += 1
            self._stale = stale
            return stale

    def advance(self, now_s: float) -> list[Tick]:
        """Run the core to ``min(now_s, newest frame)``; the controller ticks that ran."""
        with self.lock:
            if not self.running:
                return []
            horizon = min(now_s, self._newest_s)
            t0 = self._ticks.t0_s
            if t0 is None or horizon < t0:
                return []
            adroc = self.adroc
            ticks: list[Tick] = []
            while self._ticks.reached(horizon):  # the core's own schedule type and slots
                tick_s = self._ticks.advance()
                ticks.append(Tick(tick_s, adroc.step(tick_s)))
            adroc.step(horizon)
            return ticks

    def mode(self, now_s: float) -> str:
        """IDLE, STALE, or the core's state."""
        with self.lock:
            if not self.running:
                return Mode.IDLE
            if self.is_stale(now_s):
                return Mode.STALE
            return self.adroc.state.value

    @property
    def newest_frame_s(self) -> float:
        """Stamp of the newest frame the core has observed in this run (-inf before one) [s]."""
        return self._newest_s

    @property
    def last_image_s(self) -> float | None:
        """Node time the core last accepted a frame (or of the start, before one came) [s]."""
        return self._last_image_s

    @property
    def state(self) -> State:
        """The core's state."""
        return self.adroc.state

    @property
    def last_drp(self) -> DRP | None:
        """The core's newest DRP."""
        return self.adroc.last_drp
