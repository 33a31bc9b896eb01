"""Real perception: image -> PerceptionFrame, each backend behind one small protocol.

Backends (chosen by name, see :mod:`adroc.perception.registry`): detectors
'darknet' (the paper's YOLOv4-tiny format, through OpenCV DNN) and 'onnx'
(YOLOv5/v8/11 exports, through ONNX Runtime); pose estimators 'mediapipe'
(BlazePose, weights inside the pinned wheel) and 'onnx' (YOLO-pose exports).
Heavy libraries are imported only inside the backend that needs them.
"""

from adroc.perception.base import Detector as Detector
from adroc.perception.base import PoseEstimator as PoseEstimator
from adroc.perception.config import DetectorConfig as DetectorConfig
from adroc.perception.config import PerceptionConfig as PerceptionConfig
from adroc.perception.config import PoseConfig as PoseConfig
from adroc.perception.registry import make_detector as make_detector
from adroc.perception.registry import make_pose_estimator as make_pose_estimator
