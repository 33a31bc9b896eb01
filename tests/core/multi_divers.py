"""Constructed scenes of several divers for the tracking tests: boxes and shoulders over time.

A :class:`Walker` is one diver whose box centre moves at a constant velocity; :func:`scene`
turns a few of them into perception frames (detector at 15 Hz, pose at 10 Hz, as in the
paper), with corner noise, detector dropouts and the occlusions a test asks for.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from adroc.types import BoundingBox, Keypoint, PerceptionFrame, Shoulders

W, H = 640, 480


@dataclass(frozen=True)
class Walker:
    """One diver: box centre x0 + vx t, y0; box width, height [px]; detector confidence."""

    x0: float
    vx: float
    y0: float
    width: float
    height: float
    confidence: float = 0.8
    start_s: float = 0.0
    stop_s: float = float("inf")

    def centre(self, t: float) -> tuple[float, float]:
        return self.x0 + self.vx * t, self.y0

    def visible(self, t: float) -> bool:
        return self.start_s <= t < self.stop_s

    def box(self, t: float, rng: np.random.Generator, noise_px: float) -> BoundingBox:
        cx, cy = self.centre(t)
        n = rng.normal(0.0, noise_px, 4)
        return BoundingBox(cx - self.width / 2 + n[0], cy - self.height / 2 + n[1],
                           cx + self.width / 2 + n[2], cy + self.height / 2 + n[3],
                           self.confidence)

    def shoulders(self, t: float, rng: np.random.Generator, noise_px: float) -> Shoulders:
        cx, cy = self.centre(t)
        half, y = 0.35 * self.width, cy - 0.3 * self.height
        n = rng.normal(0.0, noise_px, 4)
        return Shoulders(Keypoint(cx - half + n[0], y + n[1], 0.9),
                         Keypoint(cx + half + n[2], y + n[3], 0.9))


Hidden = Callable[[int, float], bool]
"""(walker index, t) -> whether that diver is hidden (occluded) at t."""


def never(_: int, __: float) -> bool:
    return False


def scene(
    walkers: list[Walker],
    duration_s: float,
    *,
    seed: int = 1,
    noise_px: float = 2.0,
    dropout: float = 0.1,
    hidden: Hidden = never,
    extra_boxes: Callable[[float, np.random.Generator], list[BoundingBox]] | None = None,
) -> list[tuple[PerceptionFrame, list[int]]]:
    """Frames in time order, each with the walker index of each box or pair it holds (-1: none)."""
    rng = np.random.default_rng(seed)
    events = [(k / 15.0, "det") for k in range(int(duration_s * 15) + 1)]
    events += [(k / 10.0 + 0.01, "pose") for k in range(int(duration_s * 10) + 1)]
    frames: list[tuple[PerceptionFrame, list[int]]] = []
    for t, kind in sorted(events):
        seen = [i for i, wk in enumerate(walkers) if wk.visible(t) and not hidden(i, t)]
        seen = [i for i in seen if rng.random() >= dropout]
        if kind == "det":
            boxes = [walkers[i].box(t, rng, noise_px) for i in seen]
            owners = list(seen)
            if extra_boxes is not None:
                fps = extra_boxes(t, rng)
                boxes += fps
                owners += [-1] * len(fps)
            frames.append((PerceptionFrame(t, W, H, tuple(boxes), None), owners))
        else:
            poses = tuple(walkers[i].shoulders(t, rng, noise_px) for i in seen)
            frames.append((PerceptionFrame(t, W, H, None, poses), seen))
    return frames


def crossing(first: str = "near") -> list[Walker]:
    """Two divers crossing at t = 2 s: the near one (larger box) passes in front of the far one.

    ``first`` says which of the two comes into view first (0.3 s before the other), or
    ``"both"``: both at once.
    """
    near = Walker(100.0, 110.0, 250.0, 80.0, 160.0, 0.8)
    far = Walker(540.0, -110.0, 230.0, 50.0, 100.0, 0.9)
    later = 0.3
    if first == "both":
        pass
    elif first == "near":
        far = Walker(far.x0, far.vx, far.y0, far.width, far.height, far.confidence, later)
    else:
        near = Walker(near.x0, near.vx, near.y0, near.width, near.height, near.confidence, later)
    return [near, far]


def far_hidden_behind_near(walkers: list[Walker]) -> Hidden:
    """The far diver (index 1) is hidden while its centre is within 40 px of the near one's."""

    def hidden(i: int, t: float) -> bool:
        if i != 1:
            return False
        return abs(walkers[0].centre(t)[0] - walkers[1].centre(t)[0]) < 40.0

    return hidden
