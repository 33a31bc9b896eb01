"""Frame sources: a video file, a folder of images, or a camera index.

Each yields :class:`RawFrame` s in order.  A frame that cannot be decoded is
yielded with ``image=None`` (the pipeline skips and counts it) rather than
ending the stream.  Timestamps are the video's own time: ``index / fps`` for
files and folders; for a camera, seconds since the first frame (monotonic clock).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from adroc.errors import InputError
from adroc.perception._deps import import_cv2

IMAGE_SUFFIXES = frozenset({".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".ppm",
                            ".pgm"})
DEFAULT_FPS = 30.0
MAX_FPS = 1000.0
"""A stated frame rate at or above this is not believed; a requested ``fps`` above it is refused."""
MAX_CONSECUTIVE_READ_FAILURES = 30
"""A video that fails this many reads in a row before its stated frame count has ended."""


@dataclass(frozen=True, slots=True)
class RawFrame:
    """One frame as the source gave it (BGR, gray or BGRA), or None if it could not be decoded."""

    index: int
    timestamp_s: float
    image: np.ndarray | None


class FrameSource:
    """Iterable of :class:`RawFrame`; use :func:`open_source`."""

    def __init__(self, description: str, fps: float, frames: Iterator[RawFrame],
                 closer: Any = None) -> None:
        self.description = description
        self.fps = fps
        self._frames = frames
        self._closer = closer

    def __iter__(self) -> Iterator[RawFrame]:
        return self._frames

    def close(self) -> None:
        """Release the capture device or file."""
        if self._closer is not None:
            self._closer()
            self._closer = None


def open_source(spec: str, *, fps: float | None = None, max_frames: int | None = None
                ) -> FrameSource:
    """Open ``spec``: a camera index ('0'), a directory of images, or a video file."""
    if fps is not None and not (math.isfinite(fps) and 0.0 < fps <= MAX_FPS):
        raise InputError(f"--fps must be a finite number in (0, {MAX_FPS:g}], got {fps!r}")
    if max_frames is not None and max_frames < 1:
        raise InputError(f"--max-frames must be >= 1, got {max_frames!r}")
    if spec.isdigit() and not Path(spec).exists():
        return _camera(int(spec), max_frames)
    path = Path(spec)
    if not path.exists():
        raise InputError(f"input {spec!r} does not exist (expected a video, a folder or a camera "
                         "index)")
    if path.is_dir():
        return _folder(path, fps or DEFAULT_FPS, max_frames)
    if not path.is_file():  # a FIFO, socket or device: opening it could block for ever
        raise InputError(f"input {spec!r} is not a regular file, a folder or a camera index "
                         "(for a camera, give its index, e.g. 0)")
    return _video(path, fps, max_frames)


def _folder(path: Path, fps: float, max_frames: int | None) -> FrameSource:
    # Regular files only: a folder named x.png is not a frame, and a FIFO would block.
    files = sorted(p for p in path.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES
                   and p.is_file())
    if not files:
        kinds = ", ".join(sorted(IMAGE_SUFFIXES))
        raise InputError(f"folder {str(path)!r} holds no images ({kinds})")
    cv2 = import_cv2()
    files = files[:max_frames] if max_frames is not None else files

    def frames() -> Iterator[RawFrame]:
        for i, f in enumerate(files):
            data = np.fromfile(f, dtype=np.uint8)
            image = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
            yield RawFrame(i, i / fps, image)

    return FrameSource(f"folder {path} ({len(files)} images at {fps:g} fps)", fps, frames())


def _video(path: Path, fps: float | None, max_frames: int | None) -> FrameSource:
    cv2 = import_cv2()
    try:
        with path.open("rb") as fh:
            fh.read(1)
    except OSError as exc:
        raise InputError(f"video {str(path)!r} cannot be read: {exc.strerror or exc}") from exc
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        cap.release()
        raise InputError(f"{str(path)!r} is not a video OpenCV can decode (nor a folder)")
    stated = cap.get(cv2.CAP_PROP_FPS)
    rate = fps or (stated if stated and 0 < stated < MAX_FPS else DEFAULT_FPS)
    count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)

    def frames() -> Iterator[RawFrame]:
        i = failures = 0
        while max_frames is None or i < max_frames:
            ok, image = cap.read()
            if not ok:
                failures += 1
                # End of stream, unless the container says more frames follow.
                if i >= count - 1 or failures >= MAX_CONSECUTIVE_READ_FAILURES:
                    return
                yield RawFrame(i, i / rate, None)
                i += 1
                continue
            failures = 0
            yield RawFrame(i, i / rate, image)
            i += 1

    return FrameSource(f"video {path} ({count} frames at {rate:g} fps)", rate, frames(),
                       cap.release)


def _camera(index: int, max_frames: int | None) -> FrameSource:
    cv2 = import_cv2()
    cap = cv2.VideoCapture(index)
    if not cap.isOpened():
        cap.release()
        raise InputError(f"camera {index} cannot be opened")
    stated = cap.get(cv2.CAP_PROP_FPS)
    rate = stated if stated and 0 < stated < MAX_FPS else DEFAULT_FPS

    def frames() -> Iterator[RawFrame]:
        t0 = time.monotonic()
        i = 0
        while max_frames is None or i < max_frames:
            ok, image = cap.read()
            if not ok:
                return
            yield RawFrame(i, time.monotonic() - t0, image)
            i += 1

    return FrameSource(f"camera {index}", rate, frames(), cap.release)
