"""Aggregates, Wilson intervals and the paper's Table II beside ours."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from adroc.experiments.rules import DEFAULT_TOLERANCE_M, FAILURE_TYPES
from adroc.experiments.trials import AFTER_CONCLUDE_S

# Table II of the paper (success rate, mean time in s), §V-C.
PAPER_TABLE: dict[str, dict[str, tuple[float, float]]] = {
    "by_pool": {"clear": (0.889, 25.0), "cloudy": (0.667, 28.0)},
    "by_distance": {"3": (0.926, 21.0), "6": (0.833, 28.0), "9": (0.685, 29.0)},
    "by_angle": {"0": (0.778, 22.0), "45": (0.833, 24.0), "90": (0.833, 33.0)},
    "overall": {"all": (0.815, 26.0)},
}
PAPER_FAILURES = {"search": 12, "early_conclusion": 11, "no_conclusion": 7}
CLOSE_PASS_M = 0.5
"""A trial whose vehicle came within this of the diver's shoulders counts as a close pass [m]."""


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval for a binomial proportion (95 % by default)."""
    if n <= 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # At p = 1 (or 0) the bound is exactly 1 (or 0); rounding made it 1 - 1e-16, which put
    # the rate outside its own interval (and a negative error bar in the figures).
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return (lo, hi)


JSON_DIGITS = 4
"""Significant digits of the floats in summary.json (n = 162 resolves a rate to 0.006)."""


def rounded_for_json(value: Any, digits: int = JSON_DIGITS) -> Any:
    """``value`` with every float rounded to ``digits`` significant digits.

    0.8999999999999999 becomes 0.9; dicts, lists and tuples are copied (tuples
    as lists, as JSON has them), other values kept.
    """
    if isinstance(value, float):
        return float(f"{value:.{digits}g}") if math.isfinite(value) else value
    if isinstance(value, dict):
        return {k: rounded_for_json(v, digits) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [rounded_for_json(v, digits) for v in value]
    return value


def _truthy(v: Any) -> bool:
    return str(v).strip().lower() in ("1", "true", "yes")


def _num(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _mean(values: Iterable[float]) -> float | None:
    vals = [v for v in values if math.isfinite(v)]
    return sum(vals) / len(vals) if vals else None


def aggregate(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """n, success rate, Wilson 95 % interval, mean time and mean time/bound of ``rows``."""
    n = len(rows)
    k = sum(_truthy(r["success"]) for r in rows)
    lo, hi = wilson_interval(k, n)
    return {
        "n": n,
        "successes": k,
        "success_rate": k / n if n else None,
        "ci95": [lo, hi],
        "mean_time_s": _mean(_num(r["time_s"]) for r in rows),
        "mean_time_success_s": _mean(_num(r["time_s"]) for r in rows if _truthy(r["success"])),
        "mean_time_ratio_to_bound": _mean(_num(r["time_ratio_to_bound"]) for r in rows),
        **_dynamic_ratio(rows),
        "closest_approach_m": min(
            (_num(r["min_distance_m"]) for r in rows if "min_distance_m" in r), default=None
        ),
        "trials_closer_than_0_5_m": sum(_num(r.get("min_distance_m")) < CLOSE_PASS_M
                                        for r in rows),
        **_after_conclude(rows),
        **_thruster_faults(rows),
    }


def _thruster_faults(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Trials in which the core took a rear thruster as failed (``controller.degraded``)."""
    if not rows or "thruster_fault_at_s" not in rows[0]:
        return {}
    return {"trials_thruster_fault_taken": sum(str(r["thruster_fault_at_s"]) != ""
                                               for r in rows)}


def _dynamic_ratio(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Mean time over the dynamic bound (:mod:`adroc.experiments.bounds`), if recorded.

    Over all trials and over the successes, and the successes' total time over their
    total dynamic bound.
    """
    if not rows or "time_ratio_to_dynamic_bound" not in rows[0]:
        return {}
    won = [r for r in rows if _truthy(r["success"])]
    bound = sum(_num(r["time_dynamic_bound_s"]) for r in won)
    return {
        "mean_time_ratio_to_dynamic_bound": _mean(_num(r["time_ratio_to_dynamic_bound"])
                                                  for r in rows),
        "mean_time_ratio_to_dynamic_bound_success": _mean(
            _num(r["time_ratio_to_dynamic_bound"]) for r in won),
        "mean_time_ratio_to_bound_success": _mean(_num(r["time_ratio_to_bound"]) for r in won),
        "total_time_over_dynamic_bound_success": (
            sum(_num(r["time_s"]) for r in won) / bound if bound > 0 else None),
    }


def _after_conclude(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Closest approach and rest position counting the run after CONCLUDE (if recorded).

    ``closest_approach_after_conclude_m``: the closest approach of every trial up to the
    end of its run after CONCLUDE (trials without a CONCLUDE: up to their end);
    ``rest_within_tolerance``: concluded trials whose distance at the end of that run is
    within the trial rule's tolerance of the ideal distance.
    """
    if not rows or "min_distance_after_conclude_m" not in rows[0]:
        return {}
    closest = [min(_num(r["min_distance_m"]), _num(r["min_distance_after_conclude_m"]))
               if r["min_distance_after_conclude_m"] != "" else _num(r["min_distance_m"])
               for r in rows]
    rest = [abs(_num(r["distance_after_conclude_m"]) - _num(r["ideal_distance_m"]))
            for r in rows if r["distance_after_conclude_m"] != ""]
    return {
        "closest_approach_after_conclude_m": min(closest),
        "trials_closer_than_0_5_m_after_conclude": sum(c < CLOSE_PASS_M for c in closest),
        "concluded": len(rest),
        "rest_within_tolerance": sum(e <= DEFAULT_TOLERANCE_M for e in rest),
        "mean_speed_after_conclude_m_s": _mean(_num(r["speed_after_conclude_m_s"])
                                               for r in rows),
    }


def group(rows: Sequence[dict[str, Any]], key: Callable[[dict[str, Any]], str]
          ) -> dict[str, dict[str, Any]]:
    """Aggregate ``rows`` by ``key(row)``, in order of first appearance."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(key(r), []).append(r)
    return {k: aggregate(v) for k, v in groups.items()}


def _g(v: Any) -> str:
    return f"{_num(v):g}"


def _diver_label(r: dict[str, Any]) -> str:
    return f"{r['diver']} ({_num(r['shoulder_width_m']) * 100:.1f} cm)"


def summarize(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The summary.json structure: overall, by pool, distance, angle, diver; failures."""
    failures = {f: sum(r["failure"] == f for r in rows) for f in FAILURE_TYPES}
    early_widths = [_num(r["shoulder_width_m"]) for r in rows if r["failure"] == "early_conclusion"]
    return {
        "overall": aggregate(rows),
        "by_pool": group(rows, lambda r: str(r["pool"])),
        "by_distance": group(rows, lambda r: _g(r["distance_m"])),
        "by_angle": group(rows, lambda r: _g(r["angle_deg"])),
        "by_diver": group(rows, _diver_label),
        "failures": failures,
        "early_conclusion_shoulder_widths_m": sorted(early_widths),
    }


def after_conclude_sentence(o: dict[str, Any]) -> str:
    """What the runs after CONCLUDE showed, in one sentence (an aggregate's keys)."""
    speed = o["mean_speed_after_conclude_m_s"]
    return (f"Counting the {AFTER_CONCLUDE_S:g} s after CONCLUDE (the rule reads the distance "
            f"at CONCLUDE; the vehicle may still be moving): closest approach "
            f"{o['closest_approach_after_conclude_m']:.2f} m, "
            f"{o['trials_closer_than_0_5_m_after_conclude']} of {o['n']} trials within "
            f"{CLOSE_PASS_M} m of the diver; {o['rest_within_tolerance']} of the "
            f"{o['concluded']} concluded trials end that time within {DEFAULT_TOLERANCE_M} m "
            f"of the ideal distance"
            + ("" if speed is None else f", at {speed:.2f} m/s on average") + ".")


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.1f} %"


def _sec(x: float | None) -> str:
    return "—" if x is None else f"{x:.0f} s"


def table_markdown(summary: dict[str, Any], *, title: str, seeds: str) -> str:
    """The paper's Table II with the paper's figures beside ours."""
    lines = [
        f"# {title}",
        "",
        f"Seeds: {seeds}. Intervals are Wilson 95 % intervals on our success rates.",
        "",
        "| group | paper success | ours success (95 % CI) | n | paper time | ours time "
        "| ours time / lower bound | ours time / dynamic bound |",
        "|---|---|---|---|---|---|---|---|",
    ]
    sections = [
        ("by_pool", [("clear", "Exp. 1 (clear pool)"), ("cloudy", "Exp. 2 (cloudy pool)")]),
        ("by_distance", [("3", "3 m"), ("6", "6 m"), ("9", "9 m")]),
        ("by_angle", [("0", "0°"), ("45", "45°"), ("90", "90°")]),
        ("overall", [("all", "**Overall**")]),
    ]
    for section, items in sections:
        for key, label in items:
            ours = summary["overall"] if section == "overall" else summary[section].get(key)
            paper_sr, paper_t = PAPER_TABLE[section][key]
            if ours is None:
                lines.append(f"| {label} | {_pct(paper_sr)} | — | 0 | {paper_t:.0f} s | — | — "
                             "| — |")
                continue
            lo, hi = ours["ci95"]
            ratios = (ours["mean_time_ratio_to_bound"],
                      ours.get("mean_time_ratio_to_dynamic_bound"))
            lines.append(
                f"| {label} | {_pct(paper_sr)} | {_pct(ours['success_rate'])} "
                f"({100 * lo:.0f}–{100 * hi:.0f} %) | {ours['n']} | {paper_t:.0f} s "
                f"| {_sec(ours['mean_time_s'])} | "
                + " | ".join("—" if r is None else f"{r:.1f}×" for r in ratios) + " |"
            )
    o = summary["overall"]
    if o.get("closest_approach_m") is not None:
        lines += ["", f"Closest approach over all trials: {o['closest_approach_m']:.2f} m; "
                  f"{o['trials_closer_than_0_5_m']} of {o['n']} trials came within "
                  f"{CLOSE_PASS_M} m of the diver (ADROC has no collision avoidance)."]
    if o.get("mean_time_ratio_to_dynamic_bound_success") is not None:
        lines += ["", "Time over the bounds, successes only: "
                  f"{o['mean_time_ratio_to_bound_success']:.2f}× the lower bound and "
                  f"{o['mean_time_ratio_to_dynamic_bound_success']:.2f}× the dynamic bound "
                  "(the same turn-then-travel path flown time-optimally through the vehicle's own "
                  "dynamics, experiments/bounds.py), per trial on average; total time over total "
                  f"dynamic bound {o['total_time_over_dynamic_bound_success']:.2f}×."]
    if o.get("closest_approach_after_conclude_m") is not None:
        lines += ["", after_conclude_sentence(o)]
    lines += ["", "| failure type | paper | ours |", "|---|---|---|"]
    for f in FAILURE_TYPES:
        lines.append(f"| {f} | {PAPER_FAILURES.get(f, '—')} | {summary['failures'][f]} |")
    widths = summary["early_conclusion_shoulder_widths_m"]
    if widths:
        counts: dict[float, int] = {}
        for w in widths:
            counts[w] = counts.get(w, 0) + 1
        lines += ["", "Early conclusions by shoulder width: "
                  + ", ".join(f"{100 * w:.1f} cm × {n}" for w, n in sorted(counts.items())) + "."]
    lines += ["", "| diver | success (95 % CI) | n |", "|---|---|---|"]
    for name, agg in sorted(summary["by_diver"].items()):
        lo, hi = agg["ci95"]
        lines.append(f"| {name} | {_pct(agg['success_rate'])} ({100 * lo:.0f}–{100 * hi:.0f} %) "
                     f"| {agg['n']} |")
    return "\n".join(lines) + "\n"
