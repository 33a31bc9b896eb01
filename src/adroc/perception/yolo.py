"""What every YOLO backend shares: letterboxing, NMS and turning rows into boxes.

Pure numpy, except :func:`letterbox`, which resizes with OpenCV when it is
installed (numpy nearest-neighbour otherwise).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from adroc.perception.base import Image
from adroc.types import BoundingBox

FloatArray = NDArray[np.float32]


@dataclass(frozen=True, slots=True)
class Transform:
    """Image -> network input mapping: ``x_net = x_img * scale_x + pad_x`` (same for y)."""

    scale_x: float
    scale_y: float
    pad_x: float
    pad_y: float

    def to_image(self, x_net: NDArray[np.floating], y_net: NDArray[np.floating]
                 ) -> tuple[NDArray[np.floating], NDArray[np.floating]]:
        """Map network-input pixel coordinates back to the original image."""
        return (x_net - self.pad_x) / self.scale_x, (y_net - self.pad_y) / self.scale_y


def _resize(image: Image, width: int, height: int) -> Image:
    try:
        import cv2
    except ImportError:  # pragma: no cover - cv2 is in the perception extra
        ys = (np.arange(height) * image.shape[0] / height).astype(np.intp)
        xs = (np.arange(width) * image.shape[1] / width).astype(np.intp)
        return np.ascontiguousarray(image[ys][:, xs])
    resized = cv2.resize(image, (width, height), interpolation=cv2.INTER_LINEAR)
    out: Image = np.asarray(resized, dtype=np.uint8)
    return out


def letterbox(
    image: Image, width_px: int, height_px: int, *, pad_value: int = 114, keep_aspect: bool = True
) -> tuple[Image, Transform]:
    """Fit ``image`` into ``width_px`` x ``height_px``, centred and padded with ``pad_value``.

    With ``keep_aspect=False`` the image is stretched instead (no padding).
    """
    h, w = image.shape[:2]
    if not keep_aspect:
        return _resize(image, width_px, height_px), Transform(width_px / w, height_px / h, 0, 0)
    scale = min(width_px / w, height_px / h)
    new_w, new_h = max(1, round(w * scale)), max(1, round(h * scale))
    pad_x, pad_y = (width_px - new_w) // 2, (height_px - new_h) // 2
    canvas = np.full((height_px, width_px, 3), pad_value, dtype=np.uint8)
    canvas[pad_y : pad_y + new_h, pad_x : pad_x + new_w] = _resize(image, new_w, new_h)
    return canvas, Transform(new_w / w, new_h / h, float(pad_x), float(pad_y))


def nms(boxes_xyxy: FloatArray, scores: FloatArray, iou_threshold: float) -> list[int]:
    """Greedy non-maximum suppression; indices of the kept boxes, best first."""
    order = np.argsort(-scores, kind="stable")
    x0, y0, x1, y1 = boxes_xyxy.T
    area = np.maximum(0.0, x1 - x0) * np.maximum(0.0, y1 - y0)
    keep: list[int] = []
    while order.size:
        i = int(order[0])
        keep.append(i)
        rest = order[1:]
        iw = np.maximum(0.0, np.minimum(x1[i], x1[rest]) - np.maximum(x0[i], x0[rest]))
        ih = np.maximum(0.0, np.minimum(y1[i], y1[rest]) - np.maximum(y0[i], y0[rest]))
        inter = iw * ih
        iou = inter / np.maximum(area[i] + area[rest] - inter, 1e-12)
        order = rest[iou <= iou_threshold]
    return keep


def class_ids_matching(names: Sequence[str], class_filter: str) -> NDArray[np.bool_]:
    """Mask of classes whose name contains ``class_filter`` ('' matches every class)."""
    return np.array([class_filter in n for n in names], dtype=bool)


def allowed_class_ids(names: Sequence[str], class_filter: str) -> NDArray[np.intp]:
    """Indices, ascending, of the classes whose name contains ``class_filter``.

    Depends only on the names and the filter, so a detector computes it once (at setup)
    and hands it to :func:`boxes_from_rows`.
    """
    return np.flatnonzero(class_ids_matching(names, class_filter))


def class_names(count: int, given: Sequence[str] | None = None) -> tuple[str, ...]:
    """Names for ``count`` classes.

    ``given`` if it has enough names, else 'diver' for a one-class model, else
    'class0', 'class1', ...
    """
    if given is not None and len(given) >= count:
        return tuple(given[:count])
    if count == 1:
        return ("diver",)
    return tuple(f"class{i}" for i in range(count))


def read_names(path: str) -> list[str]:
    """Class names, one per line (Darknet's .names format); blank lines ignored."""
    from pathlib import Path

    from adroc.errors import InputError

    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read class names {path!r}: {exc.strerror or exc}") from exc
    return [line.strip() for line in text.splitlines() if line.strip()]


def boxes_from_rows(
    cxcywh: FloatArray,
    class_scores: FloatArray,
    transform: Transform,
    image_width_px: int,
    image_height_px: int,
    names: Sequence[str],
    *,
    class_filter: str,
    confidence_threshold: float,
    iou_threshold: float,
    max_detections: int,
    class_ids: NDArray[np.intp] | None = None,
) -> tuple[BoundingBox, ...]:
    """Boxes from candidate rows: centre/size in network pixels and per-class scores.

    Keeps the best class of each row if its name matches ``class_filter`` and its
    score reaches ``confidence_threshold``, maps the box back through ``transform``,
    clips it to the image and runs class-aware NMS.  ``class_ids`` is
    ``allowed_class_ids(names, class_filter)`` if the caller has it (computed here if not).
    Of equally scored allowed classes the first wins.
    """
    n_classes = class_scores.shape[1]
    if cxcywh.shape[0] == 0 or n_classes == 0:
        return ()
    ids = allowed_class_ids(names, class_filter) if class_ids is None else class_ids
    rows = np.arange(class_scores.shape[0])
    if ids.size == n_classes:  # every class allowed: nothing to mask
        cls = np.argmax(class_scores, axis=1)
        score = class_scores[rows, cls]
    elif ids.size == 0:
        return ()
    else:  # only the allowed columns; ids ascend, so ties still go to the first class
        allowed_scores = class_scores[:, ids]
        best = np.argmax(allowed_scores, axis=1)
        cls, score = ids[best], allowed_scores[rows, best]
    ok = np.isfinite(score) & (score >= confidence_threshold) & np.isfinite(cxcywh).all(axis=1)
    if not ok.any():
        return ()
    c, s, cls = cxcywh[ok].astype(np.float64), score[ok], cls[ok]
    x0, y0 = transform.to_image(c[:, 0] - c[:, 2] / 2, c[:, 1] - c[:, 3] / 2)
    x1, y1 = transform.to_image(c[:, 0] + c[:, 2] / 2, c[:, 1] + c[:, 3] / 2)
    xyxy = np.stack(
        [np.clip(x0, 0, image_width_px), np.clip(y0, 0, image_height_px),
         np.clip(x1, 0, image_width_px), np.clip(y1, 0, image_height_px)], axis=1,
    )
    valid = (xyxy[:, 2] > xyxy[:, 0]) & (xyxy[:, 3] > xyxy[:, 1])
    xyxy, s, cls = xyxy[valid], s[valid], cls[valid]
    # Class-aware NMS: shift each class into its own region of the plane.
    offset = cls[:, None].astype(np.float64) * (4.0 * max(image_width_px, image_height_px) + 1)
    keep = nms((xyxy + offset).astype(np.float32), s.astype(np.float32), iou_threshold)
    return tuple(
        BoundingBox(
            float(xyxy[i, 0]), float(xyxy[i, 1]), float(xyxy[i, 2]), float(xyxy[i, 3]),
            float(min(1.0, max(0.0, s[i]))), names[int(cls[i])],
        )
        for i in keep[:max_detections]
    )
