"""How a thruster fault the core takes (controller.degraded) reaches an operator: the ROS 2
core status turns ERROR naming the thruster and when; the MAVLink run's summary lists it."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("cv2")

import ros2_helpers  # noqa: E402, F401  (puts tests/perception on the path)
from perception_helpers import letterbox_by_hand, tiny_darknet  # noqa: E402

from adroc.bridges.ros2.diagnostics import ERROR, OK, diagnostic_statuses  # noqa: E402
from adroc.bridges.ros2.driver import CoreDriver  # noqa: E402
from adroc.bridges.ros2.worker import PerceptionWorker  # noqa: E402
from adroc.config import load_preset  # noqa: E402
from adroc.config.perception import DetectorConfig  # noqa: E402
from adroc.perception.registry import make_detector  # noqa: E402
from adroc.replay.pipeline import Pipeline  # noqa: E402
from adroc.types import Command  # noqa: E402


@pytest.fixture
def worker(tmp_path: Path):
    """A real perception worker (a tiny generated detector), idle: nothing is submitted."""
    cfg, weights, _ = tiny_darknet(tmp_path, letterbox_by_hand((100, 40, 220, 200), 320, 240))
    detector = make_detector(DetectorConfig(cfg_path=str(cfg), weights_path=str(weights),
                                            class_filter=""))
    detector.setup()
    w = PerceptionWorker(lambda: Pipeline(load_preset("paper"), detector, None),
                         lambda *args: None, queue_size=1)
    yield w
    w.close()


def _core_status(driver: CoreDriver, worker: PerceptionWorker) -> tuple[int, str, dict[str, str]]:
    statuses = {name: (level, message, values)
                for level, name, message, values in diagnostic_statuses(driver, worker, 5.0)}
    return statuses["adroc: core"]


def _latch_port_failure(driver: CoreDriver) -> None:
    """The core's own detector, fed what a port-failed vehicle shows: surge 0.5, yaw +0.1
    (healthy: the diver moves left) and the diver moving right at 0.2 image widths/s."""
    detector = driver.adroc.controller.fault_detector
    assert detector is not None
    for k in range(31):
        t = 0.1 * k
        detector.update(0.2 * t, t, Command(0.5, 0.1, 0.0), t)


def test_a_healthy_core_reports_ok_and_no_fault(worker):
    level, message, values = _core_status(CoreDriver(load_preset("adroc-plus"), 0.5), worker)
    assert level == OK and "thruster" not in message
    assert values["thruster_fault"] == "none" and values["thruster_fault_events"] == "none"


def test_a_latched_thruster_fault_is_an_error_naming_the_thruster_and_when(worker):
    driver = CoreDriver(load_preset("adroc-plus"), 0.5)
    _latch_port_failure(driver)
    assert driver.adroc.thruster_fault == "port"
    (t, what), = driver.adroc.thruster_fault_events
    assert what == "port failed" and 1.0 < t < 3.0
    level, message, values = _core_status(driver, worker)
    assert level == ERROR
    assert "port rear thruster taken as failed" in message
    assert values["thruster_fault"] == "port"
    assert values["thruster_fault_events"] == f"{t:.3f} s port failed"


def test_without_the_degraded_mode_there_is_no_fault_to_report(worker):
    driver = CoreDriver(load_preset("paper"), 0.5)
    assert driver.adroc.controller.fault_detector is None
    assert driver.adroc.thruster_fault is None and driver.adroc.thruster_fault_events == ()
    assert _core_status(driver, worker)[0] == OK


def test_the_mavlink_runs_summary_lists_the_fault_events():
    pytest.importorskip("pymavlink")
    from adroc.bridges.mavlink_inputs import core_summary
    from adroc.core.adroc import Adroc

    healthy = core_summary(Adroc(load_preset("adroc-plus")))
    assert healthy["thruster_fault_events"] == [] and healthy["transitions"] == []
    driver = CoreDriver(load_preset("adroc-plus"), 0.5)
    _latch_port_failure(driver)
    events = core_summary(driver.adroc)["thruster_fault_events"]
    assert [e["event"] for e in events] == ["port failed"]
    assert events[0]["time_s"] == round(driver.adroc.thruster_fault_events[0][0], 3)


def test_a_simulated_run_records_when_the_core_took_the_thruster_as_failed():
    from adroc.sim.closed_loop import run_adroc
    from adroc.sim.scenario import Scenario

    config = load_preset("adroc-plus")
    failed = run_adroc(Scenario(distance_m=6.0, thruster_failure=0, thruster_failure_time_s=3.0),
                       config, seed=2, log=False)
    (t, what), = failed.thruster_fault_events  # thruster 0 is LoCO's rear port one
    assert what == "port failed" and t > 2.0  # it fails 2 s after ADROC starts
    healthy = run_adroc(Scenario(distance_m=6.0), config, seed=2, log=False)
    assert healthy.thruster_fault_events == ()
    # the experiments' column and its count
    from adroc.experiments.summary import aggregate
    from adroc.experiments.trials import thruster_fault_at_s

    assert thruster_fault_at_s(failed) == t and thruster_fault_at_s(healthy) == ""
    rows = [{"success": "1", "time_s": "9", "time_ratio_to_bound": "1.5", "min_distance_m": "1",
             "thruster_fault_at_s": str(cell)}
            for cell in (thruster_fault_at_s(failed), thruster_fault_at_s(healthy), "")]
    assert aggregate(rows)["trials_thruster_fault_taken"] == 1


def test_flying_the_degraded_mode_through_ardusub_is_warned_about():
    from adroc.commands.mavlink import DEGRADED_THROUGH_ARDUSUB, link_warnings

    assert link_warnings(load_preset("adroc-plus")) == [DEGRADED_THROUGH_ARDUSUB]
    assert link_warnings(load_preset("paper")) == []
    off = load_preset("adroc-plus").replace(**{"controller.degraded.enabled": False})
    assert link_warnings(off) == []


def _hold_five_pds(adroc) -> None:
    """Near (PD 1.5) for 0.5 s, then suddenly far (0.4): the recede limit holds the last five."""
    from adroc.types import DRP, DRPSource

    adroc.controller.enable(True)
    for k, pd in enumerate([1.5] * 5 + [0.4] * 5):
        t = 0.1 * k
        adroc.controller.update(DRP(t, t, 320.0, 240.0, pd, DRPSource.POSE, DRPSource.POSE,
                                    640, 480), t)


def test_the_summary_and_the_core_status_count_the_pds_the_recede_limit_held(worker):
    pytest.importorskip("pymavlink")
    from adroc.bridges.mavlink_inputs import core_summary
    from adroc.core.adroc import Adroc

    assert core_summary(Adroc(load_preset("adroc-plus")))["recede_limited"] == 0
    limited = load_preset("adroc-plus").replace(**{"controller.max_recede_per_s": 0.5})
    adroc = Adroc(limited)
    _hold_five_pds(adroc)
    assert core_summary(adroc)["recede_limited"] == 5
    driver = CoreDriver(limited, 0.5)
    assert _core_status(driver, worker)[2]["recede_limited"] == "0"
    _hold_five_pds(driver.adroc)
    assert _core_status(driver, worker)[2]["recede_limited"] == "5"


def _run_the_filter_past_zero(adroc) -> None:
    """Fast-falling PDs teach the filter a rate of about -1.6 PD/s; a silent second then
    carries its prediction past PD = 0 (tests/core/test_filters.py has the mechanism)."""
    from adroc.types import DRP, DRPSource

    f = adroc.drp_filter
    for t, pd in [(0.0, 1.6), (0.08, 1.45), (0.16, 1.3), (0.24, 1.15), (0.32, 1.0), (0.40, 0.85)]:
        f.update(DRP(t, t, 320.0, 240.0, pd, DRPSource.POSE, DRPSource.POSE, 640, 480), t,
                 Command(0.0, 0.0, 0.0))
    for k in range(1, 21):
        f.update(None, 0.40 + 0.05 * k, Command(0.0, 0.0, 0.0))


def test_the_summary_and_the_core_status_report_a_filter_that_ran_past_every_distance(worker):
    pytest.importorskip("pymavlink")
    from adroc.bridges.mavlink_inputs import core_summary
    from adroc.core.adroc import Adroc

    config = load_preset("adroc-plus").replace(**{"filter.max_predict_s": 2.0})
    assert core_summary(Adroc(config))["filter_rejections"] == {}
    assert core_summary(Adroc(load_preset("paper")))["filter_rejections"] == {}  # PassThrough
    adroc = Adroc(config)
    _run_the_filter_past_zero(adroc)
    assert core_summary(adroc)["filter_rejections"]["pd_not_positive"] == 1
    driver = CoreDriver(config, 0.5)
    level, message, values = _core_status(driver, worker)
    assert values["filter_rejections"] == "none" and "ran past" not in message
    _run_the_filter_past_zero(driver.adroc)
    level, message, values = _core_status(driver, worker)
    assert "pd_not_positive: 1" in values["filter_rejections"]
    assert level != OK and "ran past every distance (pd_not_positive: 1)" in message
