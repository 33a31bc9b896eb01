"""boxes_from_rows with precomputed allowed classes gives what the per-frame mask gave."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from adroc.perception.yolo import Transform, allowed_class_ids, boxes_from_rows, nms
from adroc.types import BoundingBox

NAMES = ("diver", "fish", "scuba_diver", "diver")
IDENTITY = Transform(1.0, 1.0, 0.0, 0.0)


def _masked_reference(cxcywh, class_scores, transform, w, h, names, *, class_filter,
                      confidence_threshold, iou_threshold, max_detections):
    """The previous implementation: a full-size masked copy of the scores per frame."""
    if cxcywh.shape[0] == 0 or class_scores.shape[1] == 0:
        return ()
    allowed = np.array([class_filter in n for n in names], dtype=bool)
    masked = np.where(allowed[None, :], class_scores, -np.inf)
    cls = np.argmax(masked, axis=1)
    score = masked[np.arange(cls.size), cls]
    ok = np.isfinite(score) & (score >= confidence_threshold) & np.isfinite(cxcywh).all(axis=1)
    if not ok.any():
        return ()
    c, s, cls = cxcywh[ok].astype(np.float64), score[ok], cls[ok]
    x0, y0 = transform.to_image(c[:, 0] - c[:, 2] / 2, c[:, 1] - c[:, 3] / 2)
    x1, y1 = transform.to_image(c[:, 0] + c[:, 2] / 2, c[:, 1] + c[:, 3] / 2)
    xyxy = np.stack([np.clip(x0, 0, w), np.clip(y0, 0, h), np.clip(x1, 0, w),
                     np.clip(y1, 0, h)], axis=1)
    valid = (xyxy[:, 2] > xyxy[:, 0]) & (xyxy[:, 3] > xyxy[:, 1])
    xyxy, s, cls = xyxy[valid], s[valid], cls[valid]
    offset = cls[:, None].astype(np.float64) * (4.0 * max(w, h) + 1)
    keep = nms((xyxy + offset).astype(np.float32), s.astype(np.float32), iou_threshold)
    return tuple(
        BoundingBox(float(xyxy[i, 0]), float(xyxy[i, 1]), float(xyxy[i, 2]), float(xyxy[i, 3]),
                    float(min(1.0, max(0.0, s[i]))), names[int(cls[i])])
        for i in keep[:max_detections]
    )


# Few distinct score values, so ties between classes are common; NaN and -inf too.
score = st.sampled_from([0.0, 0.2, 0.5, 0.5, 0.9, 0.9, 1.0, np.nan, -np.inf])
coord = st.one_of(st.sampled_from([0.0, 10.0, 50.0, 90.0, np.nan]), st.floats(-20, 120))


@settings(max_examples=400, deadline=None)
@given(
    st.integers(0, 8).flatmap(lambda n: st.tuples(
        st.lists(st.lists(coord, min_size=4, max_size=4), min_size=n, max_size=n),
        st.lists(st.lists(score, min_size=4, max_size=4), min_size=n, max_size=n))),
    st.sampled_from(["", "diver", "fish", "shark", "scuba"]),
    st.sampled_from([0.0, 0.5, 0.95]),
    st.sampled_from([np.float32, np.float64]),
)
def test_results_equal_the_masked_reference(rows, class_filter, threshold, dtype):
    boxes, scores = rows
    cxcywh = np.array(boxes, dtype=np.float32).reshape(-1, 4)
    class_scores = np.array(scores, dtype=dtype).reshape(-1, 4)
    kwargs = dict(class_filter=class_filter, confidence_threshold=threshold,
                  iou_threshold=0.45, max_detections=5)
    expected = _masked_reference(cxcywh, class_scores, IDENTITY, 100, 80, NAMES, **kwargs)
    assert boxes_from_rows(cxcywh, class_scores, IDENTITY, 100, 80, NAMES, **kwargs) == expected
    ids = allowed_class_ids(NAMES, class_filter)
    assert boxes_from_rows(cxcywh, class_scores, IDENTITY, 100, 80, NAMES, class_ids=ids,
                           **kwargs) == expected


def test_allowed_class_ids_ascend_and_the_first_of_tied_allowed_classes_wins():
    assert allowed_class_ids(NAMES, "diver").tolist() == [0, 2, 3]
    assert allowed_class_ids(NAMES, "").tolist() == [0, 1, 2, 3]
    assert allowed_class_ids(NAMES, "shark").tolist() == []
    cxcywh = np.array([[50.0, 40.0, 20.0, 20.0]], np.float32)
    tied = np.array([[0.1, 0.9, 0.8, 0.8]], np.float32)  # fish best; then scuba_diver = diver
    kwargs = dict(confidence_threshold=0.5, iou_threshold=0.45, max_detections=5)
    (box,) = boxes_from_rows(cxcywh, tied, IDENTITY, 100, 80, NAMES, class_filter="diver",
                             **kwargs)
    assert (box.label, box.confidence) == ("scuba_diver", np.float32(0.8))
    (box,) = boxes_from_rows(cxcywh, tied, IDENTITY, 100, 80, NAMES, class_filter="", **kwargs)
    assert box.label == "fish"
