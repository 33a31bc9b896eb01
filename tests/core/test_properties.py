"""Arbitrary perception input never raises and always gives safe commands."""

from __future__ import annotations

import math

from conftest import PLUS_CONTROL
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adroc.config import load_preset
from adroc.core.adroc import Adroc
from adroc.types import BoundingBox, Keypoint, PerceptionFrame, Shoulders

wild = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-2000, max_value=2000),
    st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324]),
)
conf = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(0, 1))
label = st.sampled_from(["diver", "scuba_diver", "fish", "", "DIVER"])
boxes = st.builds(BoundingBox, wild, wild, wild, wild, conf, label)
keypoints = st.builds(Keypoint, wild, wild, conf)
poses = st.builds(Shoulders, keypoints, keypoints)
size = st.one_of(st.integers(-5, 5000), st.sampled_from([0, 1, 640, 10**9]))
timestamps = st.one_of(st.floats(-10, 100), st.floats(allow_nan=True, allow_infinity=True))
frames = st.builds(
    PerceptionFrame,
    timestamps,
    size,
    size,
    st.one_of(st.none(), st.lists(boxes, max_size=4).map(tuple)),
    st.one_of(st.none(), st.lists(poses, max_size=3).map(tuple)),
)
PRESETS = {name: load_preset(name) for name in ("paper", "released-code", "adroc-plus")}
PRESETS["plus-control"] = PLUS_CONTROL  # every ADROC+ controller and search behaviour


def _safe(cmd, cap):
    return all(math.isfinite(v) and -cap <= v <= cap for v in (cmd.surge, cmd.yaw, cmd.pitch))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.tuples(frames, st.floats(-1, 0.5)), max_size=40),
    st.sampled_from(sorted(PRESETS)),
    st.booleans(),
)
def test_arbitrary_perception_input_never_raises_and_commands_stay_within_the_cap(
    events, preset, duplicate
):
    cfg = PRESETS[preset]
    cap = cfg.controller.speed_cap
    adroc = Adroc(cfg)
    t = 0.0
    for f, dt in events:
        adroc.observe(f)
        if duplicate:
            adroc.observe(f)
        t += dt  # sometimes backwards: rejected and counted
        assert _safe(adroc.step(t), cap)
    assert _safe(adroc.step(t + 5.0), cap)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(0.01, 0.99), st.floats(0.01, 0.99), st.floats(0.001, 0.9),
                          st.floats(0.0, 0.2)), min_size=1, max_size=60),
       st.sampled_from(["paper", "plus-control"]))
def test_plausible_approach_sequences_keep_every_axis_within_the_cap_in_both_directions(
    seq, preset
):
    cfg = PRESETS[preset]
    adroc = Adroc(cfg)
    t = 0.0
    for fx, fy, fw, dt in seq:
        w = fw * 640
        f = PerceptionFrame(t, 640, 480, (BoundingBox(fx * 640 - w, fy * 480 - 50,
                                                      fx * 640 + w, fy * 480 + 50, 0.9),), None)
        adroc.observe(f)
        assert _safe(adroc.step(t), cfg.controller.speed_cap)
        t += dt
