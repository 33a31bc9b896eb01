"""The perception pipeline on a thread of its own, fed by the image callback.

The executor thread only converts a message and queues it; this thread runs
:class:`~adroc.replay.pipeline.Pipeline` (detector and pose at their
configured rates, in the time of the images' stamps) and hands each result
on.  A slow detector therefore never blocks the node's timers or services.
When the queue is full the oldest image is dropped and counted.
"""

from __future__ import annotations

import collections
import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from adroc.perception.base import Image
from adroc.replay.pipeline import FrameResult, Pipeline


@dataclass(slots=True)
class WorkerStats:
    """Counters for ``/diagnostics``."""

    frames_in: int = 0
    frames_done: int = 0
    frames_dropped: int = 0
    detector_runs: int = 0
    pose_runs: int = 0
    first_stamp_s: float | None = None
    last_stamp_s: float | None = None
    errors: dict[str, int] = field(default_factory=dict)


ResultHandler = Callable[[float, Image, FrameResult, float], None]
"""``(stamp_s, image, result, arrived_s)``: ``arrived_s`` is what :meth:`PerceptionWorker.submit`
was told (the node's time when the image arrived)."""


class PerceptionWorker:
    """A daemon thread that runs the pipeline on queued ``(stamp, image)`` pairs in order.

    Parameters
    ----------
    make_pipeline
        Builds a fresh pipeline (its rate slots restart at the next image).
    on_result
        Called on this thread with ``(stamp_s, image, result, arrived_s)`` after each image.
    queue_size
        Images waiting at most; more drop the oldest.
    """

    def __init__(self, make_pipeline: Callable[[], Pipeline], on_result: ResultHandler,
                 queue_size: int) -> None:
        self._make = make_pipeline
        self._on_result = on_result
        self._queue: collections.deque[tuple[float, Image, float]] = collections.deque()
        self._size = max(1, queue_size)
        self._cv = threading.Condition()
        self._closing = False
        self._renew = False
        self._busy = False
        self.pipeline = make_pipeline()
        self.stats = WorkerStats()
        self._thread = threading.Thread(target=self._run, name="adroc-perception", daemon=True)
        self._thread.start()

    def submit(self, stamp_s: float, image: Image, arrived_s: float = math.nan) -> None:
        """Queue an image (dropping the oldest waiting one if the queue is full)."""
        with self._cv:
            self.stats.frames_in += 1
            if len(self._queue) >= self._size:
                self._queue.popleft()
                self.stats.frames_dropped += 1
            self._queue.append((stamp_s, image, arrived_s))
            self._cv.notify()

    def renew(self) -> None:
        """Use a fresh pipeline from the next image on (on start and reset)."""
        with self._cv:
            self._renew = True

    def idle(self) -> bool:
        """Nothing queued and nothing in progress."""
        with self._cv:
            return not self._queue and not self._busy

    def count_error(self, reason: str) -> None:
        """Count an image that could not be converted."""
        with self._cv:
            self.stats.errors[reason] = self.stats.errors.get(reason, 0) + 1

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._queue and not self._closing:
                    self._cv.wait()
                if self._closing:
                    return
                stamp_s, image, arrived_s = self._queue.popleft()
                self._busy = True
                if self._renew:
                    self.pipeline.close()
                    self.pipeline = self._make()
                    self._renew = False
                pipeline = self.pipeline
            result: FrameResult | None = None
            try:
                result = pipeline.process(stamp_s, image)
                self._on_result(stamp_s, image, result, arrived_s)
            except Exception as exc:  # a failing backend must not end the node's perception
                self.count_error(f"{type(exc).__name__}: {exc}"[:120])
            with self._cv:
                self._busy = False
                s = self.stats
                s.frames_done += 1
                if result is not None:
                    s.detector_runs += int(result.boxes is not None)
                    s.pose_runs += int(result.shoulders is not None)
                s.first_stamp_s = stamp_s if s.first_stamp_s is None else s.first_stamp_s
                s.last_stamp_s = stamp_s

    def close(self) -> None:
        """Stop the thread (the image being processed is finished first)."""
        with self._cv:
            self._closing = True
            self._cv.notify_all()
        self._thread.join(timeout=10.0)
        self.pipeline.close()
