from __future__ import annotations

import dataclasses
import inspect
import math
import pickle

import pytest

from adroc.types import (
    DRP,
    BoundingBox,
    Command,
    DRPSource,
    Keypoint,
    PerceptionFrame,
    RejectionCounter,
    Shoulders,
    State,
    Transition,
)

VALUE_TYPES = [BoundingBox, Keypoint, Shoulders, PerceptionFrame, DRP, Command, Transition]


@pytest.mark.parametrize("cls", VALUE_TYPES)
def test_the_quick_constructor_keeps_the_dataclass_signature_and_defaults(cls):
    params = list(inspect.signature(cls).parameters.values())
    fields = dataclasses.fields(cls)
    assert [p.name for p in params] == [f.name for f in fields]
    for p, f in zip(params, fields, strict=True):
        want = inspect.Parameter.empty if f.default is dataclasses.MISSING else f.default
        assert p.default == want


def _examples():
    kp = Keypoint(1.0, 2.0, 0.9)
    box = BoundingBox(1.0, 2.0, 30.0, 40.0, 0.8)
    return [
        box, kp, Shoulders(kp, Keypoint(5.0, 2.0)), PerceptionFrame(0.5, 640, 480, (box,)),
        DRP(1.0, 0.9, 320.0, 240.0, 1.0, DRPSource.BOTH, DRPSource.POSE, 640, 480),
        Command(0.1, -0.2, 0.3), Transition(1.0, State.INIT, State.SEARCH, "no diver"),
    ]


@pytest.mark.parametrize("value", _examples(), ids=lambda v: type(v).__name__)
def test_value_objects_stay_frozen_comparable_hashable_and_picklable(value):
    name = dataclasses.fields(value)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(value, name, 0)
    copy = dataclasses.replace(value)
    assert copy == value and hash(copy) == hash(value) and copy is not value
    assert pickle.loads(pickle.dumps(value)) == value
    assert repr(value).startswith(type(value).__name__ + "(")


def test_keywords_and_defaults_work_as_before():
    box = BoundingBox(x_min=1.0, y_min=2.0, x_max=3.0, y_max=4.0, confidence=0.5, track_id=7)
    assert box.label == "diver" and box.track_id == 7
    assert PerceptionFrame(0.0, 640, 480).boxes is None
    with pytest.raises(TypeError):
        BoundingBox(1.0, 2.0, 3.0)  # type: ignore[call-arg]


def test_a_command_is_still_sanitised_on_construction():
    c = Command(2.0, math.nan, -math.inf)
    assert (c.surge, c.yaw, c.pitch) == (1.0, 0.0, 0.0)
    assert Command(pitch=-3.0).pitch == -1.0


def test_a_rejection_counter_reports_its_counts_sorted_by_reason_as_a_copy():
    counter = RejectionCounter()
    for reason in ("b", "a", "b"):
        counter.add(reason)
    report = counter.by_reason()
    assert list(report.items()) == [("a", 1), ("b", 2)]
    report["a"] = 9
    assert counter.counts["a"] == 1 and counter.total == 3
