"""One rate schedule (core/schedule.py), shared by Adroc, the video pipeline and the ROS 2 node."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from adroc.core.schedule import SLOT_TOLERANCE_S, RateSchedule

SRC = Path(__file__).resolve().parents[2] / "src" / "adroc"


def test_every_slot_is_t0_plus_k_periods_never_a_sum_of_periods():
    s = RateSchedule(10.0)
    s.anchor(3.0)
    times = [s.advance() for _ in range(1000)]
    assert times == [3.0 + k * 0.1 for k in range(1000)]  # bit for bit


def test_after_a_clock_fault_the_first_slot_is_one_period_after_the_anchor():
    s = RateSchedule(20.0)
    s.anchor(7.0, first_at_t0=False)
    assert s.due_s == 7.0 + 0.05 and not s.reached(7.04) and s.reached(7.05)


def test_a_stamp_just_short_of_a_slot_reaches_it_only_with_the_stamp_tolerance():
    s = RateSchedule(15.0, tolerance_s=SLOT_TOLERANCE_S)
    s.anchor(0.0)
    s.advance()
    slot = s.due_s  # 1/15
    assert s.reached(slot - SLOT_TOLERANCE_S / 2) and not s.reached(slot - 2 * SLOT_TOLERANCE_S)
    exact = RateSchedule(15.0)  # the runner's: due exactly at the slot's time
    exact.anchor(0.0)
    exact.advance()
    assert exact.reached(slot) and not exact.reached(slot - 1e-15)


def test_take_runs_at_most_once_per_sample_and_skips_the_missed_slots():
    s = RateSchedule(10.0, tolerance_s=SLOT_TOLERANCE_S)
    frames = [k / 30.0 for k in range(31)]  # a 30 fps video, one second
    taken = [t for t in frames if s.take(t)]
    assert taken == pytest.approx([k / 10.0 for k in range(11)])  # every third frame
    late = RateSchedule(10.0)
    assert late.take(0.0) and late.take(0.35) and late.k == 4  # slots 0.1-0.3 skipped
    assert not late.take(0.39) and late.take(0.4)


def test_no_module_keeps_a_rate_schedule_of_its_own():
    # The runner, the pipeline and the ROS 2 driver use RateSchedule; none computes
    # ``t0 + k * period`` slots or defines a schedule class itself.
    for rel in ("core/adroc.py", "replay/pipeline.py", "bridges/ros2/driver.py"):
        tree = ast.parse((SRC / rel).read_text(encoding="utf-8"))
        classes = [n.name for n in ast.walk(tree) if isinstance(n, ast.ClassDef)]
        assert not [c for c in classes if "schedule" in c.lower()], rel
        names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
        assert "RateSchedule" in names, rel
        assert "1e-9" not in (SRC / rel).read_text(encoding="utf-8"), rel  # one tolerance
