"""``adroc ros2 --mavlink URL``: the node's command, as it publishes it, flown on ArduSub.

The node keeps each command it publishes on ``cmd_vel`` (the core's
:class:`~adroc.types.Command`, before the Twist conversion) in its
:class:`CommandFeed`, and counts there the frames its core takes.  The vehicle
link is :class:`~adroc.bridges.mavlink.LinkRunner`, unchanged: the same
connection, mode, arming, :func:`~adroc.bridges.pilot.pilot_axes` mapping and
:class:`~adroc.bridges.failsafe.Supervisor` failsafes as ``adroc mavlink``.
Its ADROC loop runs a :class:`NodeProducer`, which waits for the node's next
publication and hands it on, so, in the link's own (real) time:

* IDLE and STALE publish zero, which maps to neutral;
* no publication for ``vehicle_link.command_timeout_s`` (the node's timers
  stopped, a ``/clock`` that stopped): neutral; for ``stall_timeout_s``: the
  ADROC loop is silent, so streaming stops;
* no frame taken by the core for ``perception_timeout_s``: neutral;
* the vehicle's heartbeat lost for ``heartbeat_timeout_s``: neutral, "link lost";
* SIGINT, SIGTERM, an exception in the link or in the node's executor: neutral
  before exit.

The executor spins on a thread of its own (:class:`Spinner`); the link loop
holds the main thread, so that signals reach it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from adroc.bridges.mavlink import LinkRunner, Produced
from adroc.bridges.mavlink_link import VehicleStatus
from adroc.config import AdrocConfig
from adroc.errors import AdrocError
from adroc.types import Command, State


class CommandFeed:
    """What the node last published on ``cmd_vel``, and how many frames its core took.

    Thread-safe: the executor and the perception thread write, the link's loop waits.
    """

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._command = Command.zero()
        self._commands = 0
        self._frames = 0
        self._closed = False

    def published(self, command: Command) -> None:
        """The node has just published ``command`` on cmd_vel."""
        with self._cond:
            self._command = command
            self._commands += 1
            self._cond.notify_all()

    def frame(self) -> None:
        """The core has just taken a perception frame."""
        with self._cond:
            self._frames += 1

    def close(self) -> None:
        """No more publications: wake every waiter."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    def wait(self, seen: int, timeout_s: float) -> tuple[int, Command, int, bool]:
        """Wait until more than ``seen`` commands were published, the feed closes or the timeout.

        Returns (commands published, the newest command, frames taken, closed).
        """
        with self._cond:
            self._cond.wait_for(lambda: self._commands > seen or self._closed, timeout_s)
            return self._commands, self._command, self._frames, self._closed


class Spinner:
    """Runs ``spin`` (the node's executor) on a thread of its own, keeping its exception."""

    def __init__(self, spin: Callable[[], None]) -> None:
        self._spin = spin
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._run, name="ros2-executor", daemon=True)

    def _run(self) -> None:
        try:
            self._spin()
        except BaseException as exc:  # handed to the link loop, which sends neutral
            self.error = exc

    def start(self) -> None:
        """Start spinning."""
        self.thread.start()

    @property
    def alive(self) -> bool:
        """True while the executor spins."""
        return self.thread.is_alive()

    def check(self) -> None:
        """Raise if the executor ended with an exception."""
        if self.error is not None:
            raise AdrocError(f"the ROS 2 node stopped: {self.error!r}") from self.error


class NodeProducer:
    """The link's ADROC loop fed by the node: each ``cmd_vel`` publication, once.

    :meth:`produce` blocks until the node publishes again (checking every
    ``poll_s`` that the executor still runs), so the link's loop is alive
    exactly while the node publishes.

    Parameters
    ----------
    feed
        The node's :class:`CommandFeed`.
    spinner
        The thread spinning the node.
    state
        The core's state while running, None while idle (for the summary).
    """

    period_s = 0.0
    """Paced by the node's publications, not by a period."""

    def __init__(self, feed: CommandFeed, spinner: Spinner,
                 state: Callable[[], State | None], *, poll_s: float = 0.1) -> None:
        self.feed, self.spinner, self.state, self.poll_s = feed, spinner, state, poll_s
        self._seen = 0
        self._frames = 0
        self.commands = 0
        """Publications handed to the link."""
        self.missed = 0
        """Publications that came faster than the link read them (only the newest is sent)."""

    def produce(self, now_s: float, vehicle: VehicleStatus) -> Produced:
        """The node's next command; perception is fresh if its core took a frame since the last."""
        while True:
            self.spinner.check()
            n, command, frames, closed = self.feed.wait(self._seen, self.poll_s)
            if closed or not self.spinner.alive:
                self.spinner.check()
                return Produced(None, None, self.state(), finished=True)
            if n > self._seen:
                break
        self.missed += n - self._seen - 1
        self.commands += 1
        fresh = frames > self._frames
        self._seen, self._frames = n, frames
        return Produced(command, now_s if fresh else None, self.state())

    def summary(self) -> dict[str, Any]:
        """Counts of what the node handed to the link."""
        return {"node_commands": self.commands, "node_commands_superseded": self.missed,
                "node_frames": self._frames}


def fly(node: Any, spin: Callable[[], None], stop_spin: Callable[[], None],
        changes: dict[str, Any], *, arm: bool) -> tuple[int, dict[str, Any]]:
    """Spin ``node`` and fly its commands over MAVLink until a signal, an error or the node ends.

    ``changes`` (the command line's ``vehicle_link.*`` flags) are laid over the node's own
    configuration (its ``--config``/``--preset`` and parameters).  Returns (the link's exit
    code, its summary); the executor is stopped before returning.
    """
    config: AdrocConfig = node.driver.config
    if changes:
        config = config.replace(**changes)
    driver = node.driver
    spinner = Spinner(spin)
    producer = NodeProducer(node.feed, spinner,
                            lambda: driver.state if driver.running else None)
    runner = LinkRunner(config, producer, arm=arm)
    spinner.start()
    try:
        code = runner.run()
    finally:
        node.feed.close()
        stop_spin()
        spinner.thread.join(timeout=5.0)
    return code, runner.summary()
