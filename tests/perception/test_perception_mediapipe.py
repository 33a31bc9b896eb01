"""BlazePose (MediaPipe) on real photographs that ship inside packages.

The shoulder joint centres were marked by hand by looking at the images
(grids drawn on 2x-4x crops): the shoulder's outer corner was located on the
outline, then the joint centre placed about half an upper arm's width inside
and below it.  Under a spacesuit or a jacket the joint cannot be seen, so the
marks themselves are uncertain by roughly 5 % of the shoulder span; the
tolerance is set to that: 20 px (astronaut span ~220 px, Grace Hopper ~380 px).
"""

from __future__ import annotations

import numpy as np
import pytest
from perception_helpers import astronaut, grace_hopper

pytest.importorskip("mediapipe")
pytest.importorskip("cv2")

from adroc.perception.config import PoseConfig  # noqa: E402
from adroc.perception.mediapipe_pose import MediaPipePose  # noqa: E402

TOLERANCE_PX = 20.0
# (person's left shoulder, person's right shoulder) in image pixels, marked by hand.
ASTRONAUT = ((318.0, 268.0), (100.0, 248.0))
GRACE_HOPPER = ((457.0, 420.0), (80.0, 415.0))


@pytest.fixture
def still_pose():
    pose = MediaPipePose(PoseConfig(tracking=False))
    pose.setup()
    yield pose
    pose.shutdown()


@pytest.mark.parametrize(("load", "marked"), [(astronaut, ASTRONAUT), (grace_hopper, GRACE_HOPPER)],
                         ids=["astronaut", "grace_hopper"])
def test_blazepose_finds_both_shoulders_near_the_hand_marked_joints(still_pose, load, marked):
    image = load()
    (sh,) = still_pose.estimate(image)
    for joint, (x, y) in ((sh.left, marked[0]), (sh.right, marked[1])):
        assert np.hypot(joint.x_px - x, joint.y_px - y) < TOLERANCE_PX, (joint, (x, y))
        assert joint.confidence > 0.9
    marked_span = np.hypot(marked[0][0] - marked[1][0], marked[0][1] - marked[1][1])
    span = np.hypot(sh.left.x_px - sh.right.x_px, sh.left.y_px - sh.right.y_px)
    assert span == pytest.approx(marked_span, rel=0.15)


@pytest.mark.parametrize(("kind", "tolerance_px"), [("rgba", 1.0), ("gray", 25.0),
                                                ("odd_size", 12.0)])
def test_grayscale_rgba_and_odd_sized_frames_still_give_shoulders(still_pose, kind, tolerance_px):
    """Format handling, not accuracy: compared with the model's own answer on the colour photo.

    RGBA only adds alpha, so the answer is the same.  A grayscale image is a different
    input to the network; on the astronaut its joints move by ~16 px (Grace Hopper in
    gray is not found at all, which is the model's limit, not a format error).  An
    odd-sized resize of Grace Hopper (333x391) gives the same joints scaled, within
    ~7 px.  (BlazePose's answer moves by tens of pixels with the framing, e.g. when
    the astronaut is padded into a larger frame, so finer checks would test the model.)
    """
    import cv2

    from adroc.perception.images import to_rgb

    image = grace_hopper() if kind == "odd_size" else astronaut()
    (ref,) = still_pose.estimate(image)
    h, w = image.shape[:2]
    sx = sy = 1.0
    if kind == "gray":
        raw = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    elif kind == "rgba":
        raw = np.dstack([image, np.full(image.shape[:2], 255, np.uint8)])
    else:
        raw = cv2.resize(image, (333, 391), interpolation=cv2.INTER_AREA)
        sx, sy = 333 / w, 391 / h
    (sh,) = still_pose.estimate(to_rgb(raw, order="rgb"))
    for got, want in ((sh.left, ref.left), (sh.right, ref.right)):
        assert np.hypot(got.x_px - want.x_px * sx, got.y_px - want.y_px * sy) < tolerance_px


def test_an_empty_scene_gives_no_shoulders(still_pose):
    assert still_pose.estimate(np.full((240, 320, 3), (20, 70, 90), np.uint8)) == ()
