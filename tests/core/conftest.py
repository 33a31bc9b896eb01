from __future__ import annotations

import pytest

from adroc.config import AdrocConfig, load_preset
from adroc.types import DRP, BoundingBox, DRPSource, Keypoint, PerceptionFrame, Shoulders

W, H = 640, 480

PLUS_CONTROL = load_preset("paper").replace(**{
    "controller.schedule.enabled": True, "controller.schedule.yaw_at_low": 0.5,
    "controller.surge_profile.enabled": True, "controller.surge_profile.speed_gain": 1.0,
    "controller.surge_profile.lead_s": 0.2, "controller.yaw_first.enabled": True,
    "controller.yaw.ki": 0.2, "controller.yaw.integral_zone": 0.1,
    "controller.yaw.conditional_integration": True,
    "state_machine.conclude_behaviour": "hold", "state_machine.search.behaviour": "expanding",
})
"""Every ADROC+ controller and search behaviour on at once (issue 15), for the adversarial
tests: the same promises must hold."""


@pytest.fixture
def paper() -> AdrocConfig:
    return load_preset("paper")


def box(x0: float, y0: float, x1: float, y1: float, conf: float = 0.9, label: str = "diver"):
    return BoundingBox(x0, y0, x1, y1, conf, label)


def shoulders(lx: float, ly: float, rx: float, ry: float, conf: float = 0.9) -> Shoulders:
    return Shoulders(Keypoint(lx, ly, conf), Keypoint(rx, ry, conf))


def frame(t: float, boxes=None, poses=None, w: int = W, h: int = H) -> PerceptionFrame:
    return PerceptionFrame(t, w, h, None if boxes is None else tuple(boxes),
                           None if poses is None else tuple(poses))


def drp_at(t: float, ex: float = 0.0, ey: float = 0.0, pd: float = 1.0) -> DRP:
    """A DRP with the given errors (eqs. 2-4) in a 640x480 image."""
    return DRP(t, t, W / 2 + ex * W, H / 2 + ey * H, pd, DRPSource.POSE, DRPSource.POSE, W, H)
