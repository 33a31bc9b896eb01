"""``adroc ros2 --record``: the node's core, recorded as an MCAP field log.

Every core the node builds (at start-up, ``~/start``, ``~/reset`` and a
parameter change while idle) is a :class:`~adroc.replay.mcap_log.RecordingAdroc`,
so the file holds each frame the core observed and each step it made, in
order; camera images are added at a reduced rate if asked for.  All calls
come under the core driver's lock, in the order the core saw them.
"""

from __future__ import annotations

import math
from pathlib import Path

from adroc.bridges.ros2.driver import Tick
from adroc.config import AdrocConfig
from adroc.core.adroc import Adroc
from adroc.errors import ConfigError
from adroc.perception.base import Image
from adroc.replay.mcap_log import CoreRecorder, McapLog
from adroc.replay.pipeline import FrameResult
from adroc.types import PerceptionFrame


class NodeRecorder:
    """Writes the node's run to ``path`` (``images_hz`` > 0 adds JPEG images at that rate)."""

    def __init__(self, path: str | Path, *, images_hz: float = 0.0) -> None:
        if not (math.isfinite(images_hz) and images_hz >= 0):
            raise ConfigError(f"--record-images-hz must be >= 0, got {images_hz!r}")
        self.log = McapLog(path)
        self.recorder = CoreRecorder(self.log)
        self.images_hz = images_hz
        self._next_image_s = -math.inf
        self._last_s = 0.0

    def make_core(self, config: AdrocConfig) -> Adroc:
        """A recording core (the node's ``core_factory``)."""
        return self.recorder.new_core(config, self._last_s)

    def on_frame(self, stamp_s: float, image: Image, result: FrameResult,
                 frame: PerceptionFrame, ticks: list[Tick], state: str) -> None:
        """The node's per-image hook: keep the time, store an image now and then."""
        self._last_s = stamp_s
        if self.images_hz > 0 and stamp_s >= self._next_image_s:
            from adroc.perception.images import rgb_to_bgr

            self.recorder.image(stamp_s, rgb_to_bgr(image))
            self._next_image_s = stamp_s + 1.0 / self.images_hz

    def close(self) -> None:
        """Finish the file."""
        self.log.close()
