"""Simulated perception of several divers: projection, occlusion, the others' outputs, ownership.

The one-diver model (:mod:`adroc.sim.perception.model`, compiled) keeps seeing the target
diver exactly as it does alone, false positives included.  With other divers in the scene
(:class:`adroc.sim.crowd_env.CrowdEnv`) each captured image also gets:

* every diver projected (:func:`project`): the true box (the extent of its silhouette in
  the image, clipped to it), its shoulders and its depth;
* occlusion (:func:`visible_part`): the divers sorted by depth, a nearer diver's true box
  hides what lies behind it; a box keeps its visible part (the extent of what is left) and
  is dropped when less than :data:`MIN_VISIBLE_FRACTION` of it is left; a shoulder pair
  is dropped when either shoulder is hidden;
* the other divers' detections and shoulders (:func:`draw_box`, :func:`draw_pair`), by the
  profile's own figures (probability = ``max_probability x quality`` of the visible
  size and the contrast at the diver's range, corner / joint noise, confidence), each
  diver from its own random stream, a fixed count of numbers per image;
* the pose estimator's ``pose.max_people`` most prominent pairs (the widest shoulders
  first): 1 as a single-person network (BlazePose) reports one person, more as a
  multi-person one (docs/sources.md#multi-diver-simulator).

Each delivered box and pair is recorded with its owner (the diver's index, 0 = the target,
-1 = a false positive) in an :class:`OwnerBook`, for scoring; the frames the core sees
carry no such thing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from adroc.sim.camera import Camera
from adroc.sim.diver.body import LEFT_SHOULDER, RIGHT_SHOULDER
from adroc.sim.diver.model import Diver
from adroc.sim.perception import state as S
from adroc.sim.perception.profile import PerceptionProfile
from adroc.sim.water import WaterProfile
from adroc.types import BoundingBox, Keypoint, Shoulders

FloatArray = NDArray[np.float64]
Box = tuple[float, float, float, float]

MIN_VISIBLE_FRACTION = 0.3
"""A box less visible than this is not reported (assumption; pedestrian benchmarks call
35-80 % occluded "heavy occlusion", where detectors' miss rates rise steeply:
docs/sources.md#multi-diver-simulator)."""
_GRID = 24
"""Samples per side of a box when its visible part is measured."""
FALSE_POSITIVE = -1
"""The owner of a false-positive box."""


@dataclass(frozen=True, slots=True)
class SeenDiver:
    """One diver in one image: noise-free box, shoulders and depth (camera frame)."""

    index: int
    depth_m: float
    """Depth of the shoulder midpoint [m] (sorts the divers near to far)."""
    range_m: float
    box: Box | None
    """Extent of the silhouette's points in front of the camera, clipped to the image [px]."""
    shoulders: Box | None
    """(left u, left v, right u, right v) [px] when both are in front and in the image."""


def project(camera: Camera, diver: Diver, index: int, pos: FloatArray, r: FloatArray
            ) -> SeenDiver:
    """Where ``diver`` (already updated to the image's time) appears from this camera pose."""
    sil = diver.silhouette_ned()
    uv, depth = camera.project(sil, pos, r)
    front = np.asarray(depth) >= camera.near_m
    w, h = camera.width_px, camera.height_px
    mid = 0.5 * (sil[LEFT_SHOULDER] + sil[RIGHT_SHOULDER])
    rel = r.T @ (mid - pos)
    box: Box | None = None
    if front.any():
        pts = np.asarray(uv)[front]
        x0, y0 = max(0.0, float(pts[:, 0].min())), max(0.0, float(pts[:, 1].min()))
        x1, y1 = min(float(w), float(pts[:, 0].max())), min(float(h), float(pts[:, 1].max()))
        if x1 > x0 and y1 > y0:
            box = (x0, y0, x1, y1)
    shoulders: Box | None = None
    if front[LEFT_SHOULDER] and front[RIGHT_SHOULDER]:
        (ul, vl), (ur, vr) = np.asarray(uv)[[LEFT_SHOULDER, RIGHT_SHOULDER]].tolist()
        if 0.0 <= ul <= w and 0.0 <= ur <= w and 0.0 <= vl <= h and 0.0 <= vr <= h:
            shoulders = (ul, vl, ur, vr)
    return SeenDiver(index, float(rel[2]), float(np.linalg.norm(rel)), box, shoulders)


def _nearer(scene: list[SeenDiver], who: SeenDiver) -> list[Box]:
    return [o.box for o in scene if o.index != who.index and o.box is not None
            and o.depth_m < who.depth_m]


def _inside(u: float, v: float, boxes: list[Box]) -> bool:
    return any(b[0] <= u <= b[2] and b[1] <= v <= b[3] for b in boxes)


def visible_part(box: Box, occluders: list[Box]) -> tuple[float, Box | None]:
    """(visible fraction, extent of the visible part) of ``box`` behind ``occluders``.

    Measured on a :data:`_GRID` x :data:`_GRID` grid of cell centres; the extent is that
    of the visible cells (None when nothing is visible).
    """
    hits = [o for o in occluders if o[0] < box[2] and o[2] > box[0] and o[1] < box[3]
            and o[3] > box[1]]
    if not hits:
        return 1.0, box
    x0, y0, x1, y1 = box
    du, dv = (x1 - x0) / _GRID, (y1 - y0) / _GRID
    us = x0 + du * (np.arange(_GRID) + 0.5)
    vs = y0 + dv * (np.arange(_GRID) + 0.5)
    uu, vv = np.meshgrid(us, vs)
    hidden = np.zeros(uu.shape, dtype=bool)
    for a, b, c, d in hits:
        hidden |= (uu >= a) & (uu <= c) & (vv >= b) & (vv <= d)
    seen = ~hidden
    fraction = float(seen.mean())
    if not seen.any():
        return 0.0, None
    cols, rows = np.flatnonzero(seen.any(axis=0)), np.flatnonzero(seen.any(axis=1))
    return fraction, (
        max(x0, float(us[cols[0]]) - 0.5 * du), max(y0, float(vs[rows[0]]) - 0.5 * dv),
        min(x1, float(us[cols[-1]]) + 0.5 * du), min(y1, float(vs[rows[-1]]) + 0.5 * dv),
    )


def pair_hidden(pair: Box, occluders: list[Box]) -> bool:
    """Whether either shoulder of ``pair`` lies inside a nearer diver's box."""
    return _inside(pair[0], pair[1], occluders) or _inside(pair[2], pair[3], occluders)


def _contrast(water: WaterProfile, range_m: float) -> float:
    return water.inherent_contrast * math.exp(-water.beam_attenuation_per_m * range_m)


def draw_box(box: Box, range_m: float, u: float, z: FloatArray, profile: PerceptionProfile,
             water: WaterProfile, scale: float, w: float, h: float
             ) -> BoundingBox | None:
    """An other diver's detection of its visible ``box``, from one uniform and 5 normals.

    The model of :mod:`adroc.sim.perception.detector_kernel`: found with probability
    ``max_probability x quality(sqrt(w h), contrast)``, corners off by
    ``floor + fraction x side`` sigma, confidence rising with the quality.
    """
    d = profile.detector
    x0, y0, x1, y1 = box
    bw, bh = x1 - x0, y1 - y0
    quality = d.quality(math.sqrt(bw * bh) / scale, _contrast(water, range_m))
    if not u < d.max_probability * quality:
        return None
    sx, sy = d.corner_sigma_px * scale + d.corner_sigma_fraction * bw, (
        d.corner_sigma_px * scale + d.corner_sigma_fraction * bh)
    zz = [float(v) for v in z[:5]]
    a, b = sorted((x0 + sx * zz[0], x1 + sx * zz[1]))
    c, e = sorted((y0 + sy * zz[2], y1 + sy * zz[3]))
    conf = d.confidence_low + (d.confidence_high - d.confidence_low) * quality
    conf += d.confidence_sigma * zz[4]
    return BoundingBox(max(0.0, a), max(0.0, c), min(w, b), min(h, e), min(max(conf, 0.0), 1.0))


def draw_pair(pair: Box, range_m: float, u: float, z: FloatArray, profile: PerceptionProfile,
              water: WaterProfile, scale: float, w: float, h: float
              ) -> Shoulders | None:
    """An other diver's shoulders from one uniform and 6 normals.

    The pose kernel's model, without its outliers and swaps.
    """
    p = profile.pose
    ul, vl, ur, vr = pair
    width_px = math.hypot(ur - ul, vr - vl)
    quality = p.quality(width_px / scale, _contrast(water, range_m))
    if not u < p.max_probability * quality:
        return None
    sigma = p.joint_sigma_px * scale + p.joint_sigma_fraction * width_px
    zz = [float(v) for v in z[:6]]
    base = p.confidence_low + (p.confidence_high - p.confidence_low) * quality
    cl = min(max(base + p.confidence_sigma * zz[4], 0.0), 1.0)
    cr = min(max(base + p.confidence_sigma * zz[5], 0.0), 1.0)
    return Shoulders(
        Keypoint(min(max(ul + sigma * zz[0], 0.0), w), min(max(vl + sigma * zz[1], 0.0), h), cl),
        Keypoint(min(max(ur + sigma * zz[2], 0.0), w), min(max(vr + sigma * zz[3], 0.0), h), cr),
    )


def target_box(ps: FloatArray, det_u: FloatArray, det_n: FloatArray, w: float, h: float
               ) -> tuple[float, float, float, float] | None:
    """The target's noisy box in the detector's latest record, or None if it was not found.

    Recomputed from the record's noise-free box and the random numbers the detector kernel
    read (its stream pointers still point at them), so it matches one delivered box exactly
    and the false positives can be told from it.  Call right after the capture.
    """
    rec = ps[S.DET_REC : S.DET_REC + S.DET_RECORD]
    if not rec[S.R_HAS_TRUE]:
        return None
    iu, i_n = int(ps[S.DET_U + S.STREAM_LEFT]), int(ps[S.DET_N + S.STREAM_LEFT])
    u, z = det_u[int(ps[S.DET_U])], det_n[int(ps[S.DET_N])]
    if not u[iu + 3] < rec[S.R_DET_P]:
        return None
    x0, y0, x1, y1 = rec[S.R_TRUE : S.R_TRUE + 4].tolist()
    floor, frac = ps[S.DET_K + 5], ps[S.DET_K + 6]
    sx, sy = floor + frac * (x1 - x0), floor + frac * (y1 - y0)
    a, b = x0 + sx * z[i_n], x1 + sx * z[i_n + 1]
    c, d = y0 + sy * z[i_n + 2], y1 + sy * z[i_n + 3]
    a, b = (a, b) if a < b else (b, a)
    c, d = (c, d) if c < d else (d, c)
    return (0.0 if a < 0.0 else a, 0.0 if c < 0.0 else c, w if b > w else b, h if d > h else d)


def box_key(b: BoundingBox) -> Box:
    """What identifies a delivered box in an :class:`OwnerBook`."""
    return (b.x_min, b.y_min, b.x_max, b.y_max)


def pair_key(s: Shoulders) -> Box:
    """What identifies a delivered shoulder pair in an :class:`OwnerBook`."""
    return (s.left.x_px, s.left.y_px, s.right.x_px, s.right.y_px)


class OwnerBook:
    """Who each delivered box and shoulder pair belongs to (diver index, -1: false positive)."""

    def __init__(self) -> None:
        self._boxes: dict[tuple[float, Box], int] = {}
        self._pairs: dict[tuple[float, Box], int] = {}
        self._by_corners: dict[Box, int] = {}

    def add_box(self, capture_s: float, box: BoundingBox, owner: int) -> None:
        """Record that ``box``, delivered in the frame captured at ``capture_s``, is ``owner``'s."""
        self._boxes[(capture_s, box_key(box))] = owner
        self._by_corners[box_key(box)] = owner

    def add_pair(self, capture_s: float, pair: Shoulders, owner: int) -> None:
        """Record that ``pair``, in the frame captured at ``capture_s``, is ``owner``'s."""
        self._pairs[(capture_s, pair_key(pair))] = owner

    def box_owner(self, capture_s: float, box: BoundingBox) -> int | None:
        """The owner of a box delivered in the frame captured at ``capture_s`` (None: unknown)."""
        return self._boxes.get((capture_s, box_key(box)))

    def owner_of(self, box: BoundingBox) -> int | None:
        """The owner of a delivered box, by its corners alone (None: not delivered)."""
        return self._by_corners.get(box_key(box))

    def pair_owner(self, capture_s: float, pair: Shoulders) -> int | None:
        """The owner of a pair delivered in the frame captured at ``capture_s`` (None: unknown)."""
        return self._pairs.get((capture_s, pair_key(pair)))

    @property
    def boxes(self) -> dict[tuple[float, Box], int]:
        """Every delivered box: (capture time, corners) -> owner."""
        return dict(self._boxes)

    @property
    def pairs(self) -> dict[tuple[float, Box], int]:
        """Every delivered pair: (capture time, (left u, v, right u, v)) -> owner."""
        return dict(self._pairs)


__all__ = [
    "FALSE_POSITIVE", "MIN_VISIBLE_FRACTION", "OwnerBook", "SeenDiver", "draw_box", "draw_pair",
    "pair_hidden", "project", "target_box", "visible_part",
]
