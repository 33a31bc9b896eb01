"""COCO-17 keypoint models exported to ONNX (YOLOv8/YOLO11-pose), run by ONNX Runtime.

Output layout ``[1, 56, N]``: per candidate cx, cy, w, h (network pixels), the
person score, then 17 keypoints as (x, y, confidence).  In COCO order the
shoulders are keypoints 5 (left) and 6 (right).  Ultralytics' export already
applies the sigmoid to keypoint confidences; values are clipped to [0, 1].

Other keypoint layouts: the paper's trt_pose model uses 18 keypoints (COCO's 17
plus a neck), with left/right shoulder at indices 5 and 6 as well; export such
a model with this ``[1, 5 + 3K, N]`` layout, or wrap it in a backend of your own
(see :mod:`adroc.perception.registry`) that returns :class:`~adroc.types.Shoulders`.
"""

from __future__ import annotations

import numpy as np

from adroc.errors import InputError
from adroc.perception._onnx import OnnxModel, load_onnx
from adroc.perception.base import Image
from adroc.perception.config import PoseConfig
from adroc.perception.images import pose_input
from adroc.perception.yolo import nms
from adroc.types import BoundingBox, Keypoint, Shoulders

COCO_KEYPOINTS = 17
LEFT_SHOULDER = 5
RIGHT_SHOULDER = 6
POSE_CHANNELS = 5 + 3 * COCO_KEYPOINTS  # 56


class OnnxPose:
    """A YOLO-pose model: people boxes with 17 COCO keypoints; shoulders are 5 and 6."""

    name = "onnx"

    def __init__(self, config: PoseConfig) -> None:
        self.config = config
        self.model: OnnxModel | None = None

    def setup(self) -> None:
        """Load the model and check that its output is ``[1, 56, N]``."""
        cfg = self.config
        model = load_onnx(cfg.model_path, "ONNX pose model", "--pose-model (or --model)",
                          cfg.input_size_px, cfg.threads)
        channels = model.output_shape[1]
        if channels is not None and channels != POSE_CHANNELS:
            raise InputError(
                f"ONNX pose model {model.path!r}: output shape {list(model.output_shape)} is not "
                f"the COCO-17 pose layout [1, {POSE_CHANNELS}, N]"
            )
        self.model = model

    def estimate(self, image: Image, box: BoundingBox | None = None) -> tuple[Shoulders, ...]:
        """Shoulders of every person found, most confident first."""
        if self.model is None:
            raise RuntimeError("OnnxPose.setup() has not been called")
        image, x_off, y_off = pose_input(image, box, self.config)
        out, transform = self.model.run(image)
        if out.ndim != 3 or out.shape[1] != POSE_CHANNELS:
            raise InputError(
                f"ONNX pose model {self.model.path!r} returned shape {list(out.shape)}; "
                f"expected [1, {POSE_CHANNELS}, N]"
            )
        rows = out[0].T
        score = rows[:, 4]
        ok = np.isfinite(rows).all(axis=1) & (score >= self.config.confidence_threshold)
        rows, score = rows[ok], score[ok]
        if rows.shape[0] == 0:
            return ()
        c = rows[:, :4]
        xyxy = np.stack([c[:, 0] - c[:, 2] / 2, c[:, 1] - c[:, 3] / 2,
                         c[:, 0] + c[:, 2] / 2, c[:, 1] + c[:, 3] / 2], axis=1)
        keep = nms(xyxy.astype(np.float32), score.astype(np.float32),
                   self.config.nms_iou_threshold)
        result = []
        for i in keep:
            kps = rows[i, 5:].reshape(COCO_KEYPOINTS, 3)
            joints = []
            for k in (LEFT_SHOULDER, RIGHT_SHOULDER):
                x, y = transform.to_image(kps[k : k + 1, 0], kps[k : k + 1, 1])
                conf = float(np.clip(kps[k, 2], 0.0, 1.0))
                joints.append(Keypoint(float(x[0]) + x_off, float(y[0]) + y_off, conf))
            result.append(Shoulders(joints[0], joints[1]))
        return tuple(result)

    def shutdown(self) -> None:
        """Drop the session."""
        self.model = None
