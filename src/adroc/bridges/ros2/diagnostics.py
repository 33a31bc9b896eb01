"""What ``/diagnostics`` reports: watchdog, perception and core, as plain data.

Each status is ``(level, name, message, values)`` with the levels of
diagnostic_msgs/DiagnosticStatus (0 OK, 1 WARN, 2 ERROR).  Rates are in the
images' time (runs per second of stamps), as the pipeline schedules them.
"""

from __future__ import annotations

from adroc.bridges.ros2.driver import CoreDriver, Mode
from adroc.bridges.ros2.worker import PerceptionWorker

OK, WARN, ERROR = 0, 1, 2

Status = tuple[int, str, str, dict[str, str]]


def _rate(runs: int, first: float | None, last: float | None) -> str:
    if first is None or last is None or last <= first:
        return "-"
    return f"{runs / (last - first):.2f}"


def _counts(counts: dict[str, int]) -> str:
    """Counts by reason as one value: ``"a: 1, b: 2"`` (sorted), or ``"none"``."""
    return ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())) or "none"


def diagnostic_statuses(driver: CoreDriver, worker: PerceptionWorker, now_s: float
                        ) -> list[Status]:
    """The three statuses at node time ``now_s``."""
    with driver.lock:
        mode = driver.mode(now_s)
        last_image = driver.last_image_s
        adroc = driver.adroc
        drp = adroc.last_drp
        rejections = dict(adroc.estimator.rejections.counts)
        clock_rejections = adroc.clock_rejections
        trips = driver.watchdog_trips
        jumps = driver.time_jumps
        thruster_fault = adroc.thruster_fault
        fault_events = adroc.thruster_fault_events
        recede_limited = adroc.controller.recede_limited
        filter_rejections = dict(adroc.drp_filter.rejections.counts)
    age = "-" if last_image is None else f"{now_s - last_image:.3f}"
    watchdog_values = {"frame_age_s": age, "timeout_s": f"{driver.watchdog_timeout_s:g}",
                       "trips": str(trips)}
    if mode == Mode.STALE:
        watchdog: Status = (ERROR, "adroc: watchdog",
                            f"no image for over {driver.watchdog_timeout_s:g} s: commanding zero",
                            watchdog_values)
    elif mode == Mode.IDLE:
        watchdog = (OK, "adroc: watchdog", "idle: commanding zero", watchdog_values)
    else:
        watchdog = (OK, "adroc: watchdog", "images arriving", watchdog_values)
    s = worker.stats
    errors = sum(s.errors.values())
    perception_values = {
        "frames_in": str(s.frames_in), "frames_done": str(s.frames_done),
        "frames_dropped": str(s.frames_dropped), "detector_runs": str(s.detector_runs),
        "pose_runs": str(s.pose_runs),
        "detector_rate_hz": _rate(s.detector_runs, s.first_stamp_s, s.last_stamp_s),
        "pose_rate_hz": _rate(s.pose_runs, s.first_stamp_s, s.last_stamp_s),
        "errors": _counts(s.errors),
    }
    level = WARN if s.frames_dropped or errors else OK
    message = f"{s.frames_dropped} dropped, {errors} failed" if level else "ok"
    perception: Status = (level, "adroc: perception", message, perception_values)
    drp_age = "-" if drp is None else f"{now_s - drp.timestamp_s:.3f}"
    core_values = {
        "state": mode, "drp_age_s": drp_age,
        "rejections": _counts(rejections),
        "clock_rejections": str(clock_rejections), "watchdog_trips": str(trips),
        "stamp_jumps": str(jumps),
        "thruster_fault": thruster_fault or "none",
        "thruster_fault_events": "; ".join(f"{t:.3f} s {what}" for t, what in fault_events)
        or "none",
        "recede_limited": str(recede_limited),
        "filter_rejections": _counts(filter_rejections),
    }
    runaway = filter_rejections.get("pd_not_positive", 0)
    core_level = WARN if clock_rejections or jumps or runaway else OK
    message = f"state {mode}"
    if runaway:
        message += f"; the DRP filter's PD ran past every distance (pd_not_positive: {runaway})"
    if thruster_fault is not None:  # the approach is a zig-zag on the other rear thruster
        core_level = ERROR
        message += f"; {thruster_fault} rear thruster taken as failed (controller.degraded)"
    core: Status = (core_level, "adroc: core", message, core_values)
    return [watchdog, perception, core]
