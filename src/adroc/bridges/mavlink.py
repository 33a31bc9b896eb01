"""Fly an ArduSub vehicle with ADROC over MAVLink.

Two loops share one :class:`Board`:

* the **link loop** (:meth:`LinkRunner.run`, the main thread, so signals reach
  it) owns the connection: it reads the vehicle's messages, sends the ground
  station heartbeat at 1 Hz and, at ``vehicle_link.rate_hz``, the pilot input
  the :class:`~adroc.bridges.failsafe.Supervisor` allows;
* the **ADROC loop** (a worker thread) runs a :class:`Producer`: perception
  frames into the core and its command out, with the times the supervisor
  judges staleness by.

Before the link loop exits, for whatever reason (SIGINT, SIGTERM, an
exception in either loop, the end of the input, CONCLUDE), it sends neutral,
disarms if it armed, and closes the connection.
"""

from __future__ import annotations

import logging
import math
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from types import FrameType
from typing import Any, Protocol

from adroc.bridges.failsafe import Action, Inputs, Supervisor
from adroc.bridges.mavlink_link import MavlinkLink, VehicleStatus
from adroc.bridges.pilot import (
    NEUTRAL,
    PilotAxes,
    channel_map,
    manual_control,
    pilot_axes,
    rc_override,
)
from adroc.config import AdrocConfig
from adroc.errors import AdrocError
from adroc.types import Command, State

log = logging.getLogger("adroc.mavlink")
HEARTBEAT_PERIOD_S = 1.0
EXIT_NEUTRAL_REPEATS = 3
"""Neutral is sent this many times before exiting (UDP may lose one)."""


class ScaledClock:
    """Monotonic time since creation, times ``speed`` [s]; sleeps are scaled to match.

    ``speed`` 1 is real time; a simulated vehicle run N times faster is talked
    to with ``speed`` N, so every rate and timeout holds in its time.
    """

    def __init__(self, speed: float = 1.0) -> None:
        if not speed > 0 or not math.isfinite(speed):
            raise AdrocError(f"speed must be a positive number, got {speed!r}")
        self.speed = float(speed)
        self._start = time.monotonic()

    def __call__(self) -> float:
        """The time now [s]."""
        return (time.monotonic() - self._start) * self.speed

    def sleep(self, seconds: float) -> None:
        """Sleep ``seconds`` of this clock."""
        if seconds > 0:
            time.sleep(seconds / self.speed)


@dataclass(frozen=True, slots=True)
class Produced:
    """One result of the ADROC loop."""

    command: Command | None
    """ADROC's command, or None if the core was not stepped this time."""
    perception_at_s: float | None
    """Time of the newest perception frame handed in, None if none arrived."""
    state: State | None = None
    finished: bool = False
    """The input has ended (video over, or CONCLUDE): stop after this."""


class Producer(Protocol):
    """The ADROC side: perception into the core, the command out (run in the worker thread)."""

    period_s: float
    """How often :meth:`produce` is called [link-clock s]."""

    def produce(self, now_s: float, vehicle: VehicleStatus) -> Produced:
        """Advance to ``now_s`` with the vehicle's latest report; may block (reading a camera)."""
        ...

    def summary(self) -> dict[str, Any]:
        """What to report at the end."""
        ...


@dataclass(slots=True)
class Board:
    """What the two loops share, behind one lock."""

    lock: threading.Lock = field(default_factory=threading.Lock)
    command: Command = field(default_factory=Command.zero)
    command_at_s: float = -math.inf
    perception_at_s: float = -math.inf
    loop_alive_at_s: float = -math.inf
    state: State | None = None
    finished: bool = False
    error: BaseException | None = None
    vehicle: VehicleStatus = field(default_factory=VehicleStatus)


class _Stop(Exception):
    """A signal asked the link loop to stop."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextmanager
def _signals_stop(stopping: threading.Event) -> Iterator[None]:
    """Turn SIGINT and SIGTERM into :class:`_Stop` in the main thread while inside.

    Once ``stopping`` is set (the shutdown has begun) further signals are
    ignored, so a second Ctrl-C cannot cut the neutral and the disarm short.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: FrameType | None) -> None:
        if not stopping.is_set():
            raise _Stop(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


class LinkRunner:
    """Connect, set the mode, arm if asked, and stream ADROC's commands with failsafes.

    Parameters
    ----------
    config
        The configuration tree (``vehicle_link`` and the speed cap).
    producer
        The ADROC loop's work.
    arm
        Arm at start (and disarm before exiting).
    clock
        The link clock (default real time).
    duration_s
        Stop after this long (None: run until the input ends or CONCLUDE).
    """

    def __init__(self, config: AdrocConfig, producer: Producer, *, arm: bool = False,
                 clock: ScaledClock | None = None, duration_s: float | None = None) -> None:
        self.config = config
        self.link_config = config.vehicle_link
        self.producer = producer
        self.arm = arm
        self.clock = clock or ScaledClock()
        self.duration_s = duration_s
        self.link = MavlinkLink(self.link_config.connection, clock=self.clock,
                                sleep=self.clock.sleep)
        self.supervisor = Supervisor(self.link_config)
        self.board = Board()
        self.ticks = {a.value: 0 for a in Action}
        self.exit_reason = ""
        self._armed_here = False
        self._stop = threading.Event()
        self._cap = config.controller.speed_cap
        self._map = channel_map(self.link_config.channel_map)

    # -- the ADROC loop ------------------------------------------------------------------
    def _adroc_loop(self) -> None:
        board, clock, period = self.board, self.clock, self.producer.period_s
        next_t = clock()
        try:
            while not self._stop.is_set():
                with board.lock:
                    vehicle = VehicleStatus(**{k: getattr(board.vehicle, k)
                                               for k in VehicleStatus.__slots__})
                out = self.producer.produce(clock(), vehicle)
                now = clock()
                with board.lock:
                    board.loop_alive_at_s = now
                    if out.command is not None:
                        board.command, board.command_at_s = out.command, now
                    if out.perception_at_s is not None:
                        board.perception_at_s = now
                    board.state = out.state if out.state is not None else board.state
                    board.finished = out.finished
                if out.finished:
                    return
                next_t += period
                clock.sleep(next_t - clock())
                if clock() - next_t > period:
                    next_t = clock()  # fell behind: do not try to catch up
        except BaseException as exc:  # reported by the link loop, which sends neutral
            with board.lock:
                board.error = exc

    # -- the link loop -------------------------------------------------------------------
    def _send(self, axes: PilotAxes) -> None:
        c = self.link_config
        if c.output == "manual-control":
            self.link.send_manual_control(manual_control(axes))
        else:
            self.link.send_rc_override(rc_override(axes, self._map, c.pwm_per_unit_us))

    def _tick(self, now: float) -> bool:
        """One link tick; False when the run is over."""
        board = self.board
        with board.lock:
            self.link.poll()
            board.vehicle = self.link.vehicle
            if board.error is not None:
                raise board.error
            inputs = Inputs(now, self.link.vehicle.heartbeat_at_s, board.loop_alive_at_s,
                            board.command_at_s, board.perception_at_s)
            command, finished, state = board.command, board.finished, board.state
        action = self.supervisor.decide(inputs)
        self.ticks[action.value] += 1
        if action is Action.COMMAND:
            self._send(pilot_axes(command, self.link_config.pitch_axis, self._cap))
        elif action is Action.NEUTRAL:
            self._send(NEUTRAL)
        if finished:
            self.exit_reason = "concluded" if state is State.CONCLUDE else "input ended"
            return False
        if self.duration_s is not None and now >= self.duration_s:
            self.exit_reason = "duration"
            return False
        return True

    def run(self) -> int:
        """Run until the input ends, CONCLUDE, the duration, a signal or an error; exit code."""
        link, clock, c = self.link, self.clock, self.link_config
        code = 0
        worker: threading.Thread | None = None
        with _signals_stop(self._stop):
            try:
                link.open()
                link.wait_vehicle(c.connect_timeout_s)
                link.set_mode(c.mode)
                if self.arm:
                    link.arm(True)
                    self._armed_here = True
                self.board.loop_alive_at_s = clock()  # the stall rule counts from here
                worker = threading.Thread(target=self._adroc_loop, name="adroc-loop", daemon=True)
                worker.start()
                period = 1.0 / c.rate_hz
                next_tick = next_beat = clock()
                while True:
                    now = clock()
                    if now >= next_beat:
                        link.send_heartbeat()
                        next_beat += HEARTBEAT_PERIOD_S
                    if now >= next_tick:
                        if not self._tick(now):
                            break
                        next_tick += period
                        if clock() - next_tick > period:
                            next_tick = clock()
                    clock.sleep(min(next_tick, next_beat) - clock())
            except _Stop as stop:
                self.exit_reason = stop.args[0]
                code = 128 + stop.signum
            except BaseException as exc:
                self.exit_reason = f"error: {exc}"
                raise
            finally:
                self._stop.set()
                self._shutdown()
                if worker is not None:
                    worker.join(timeout=2.0)
        return code

    def _shutdown(self) -> None:
        """Neutral, disarm if armed here, close: whatever happened before."""
        link = self.link
        try:
            if link.is_open and link.vehicle.system_id:
                self.supervisor.exiting(self.exit_reason or "exit")
                for _ in range(EXIT_NEUTRAL_REPEATS):
                    self._send(NEUTRAL)
                if self._armed_here:
                    try:
                        link.arm(False)
                    except AdrocError as exc:
                        log.error("could not disarm: %s", exc)
        finally:
            link.close()

    def summary(self) -> dict[str, Any]:
        """Counts of everything that happened, for the command's printout."""
        return {
            "exit_reason": self.exit_reason,
            "final_state": self.board.state.value if self.board.state else None,
            "ticks": dict(self.ticks),
            "failsafes": dict(self.supervisor.counts),
            "messages_sent": dict(self.link.sent),
            "armed_here": self._armed_here,
            **self.producer.summary(),
        }


def run_link(config: AdrocConfig, producer: Producer, **kwargs: Any) -> tuple[int, dict[str, Any]]:
    """Build a :class:`LinkRunner`, run it; (exit code, summary)."""
    runner = LinkRunner(config, producer, **kwargs)
    code = runner.run()
    return code, runner.summary()

