"""Run ``adroc experiment multi-diver`` and write its trials, summary, table and figure.

The trials are :mod:`adroc.experiments.multi_diver`'s; they run (and resume) through
:func:`adroc.experiments.runner.run_trials` as the pool protocol's do.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Sequence
from functools import partial
from pathlib import Path
from typing import Any

from adroc.config import AdrocConfig, config_to_dict
from adroc.experiments.experiment import ExperimentOutcome, check_run_arguments
from adroc.experiments.manifest import fingerprint, write_atomic
from adroc.experiments.multi_diver import (
    LAYOUTS,
    NUMERIC_COLUMNS,
    TRIAL_COLUMNS,
    MultiDiverSpec,
    multi_diver_protocol,
    run_multi_diver_trial,
)
from adroc.experiments.rules import DEFAULT_TOLERANCE_M
from adroc.experiments.runner import run_trials
from adroc.experiments.summary import rounded_for_json, wilson_interval
from adroc.experiments.trials import AFTER_CONCLUDE_S
from adroc.sim.kernels import prepare_kernels
from adroc.sim.trial_rule import TIME_LIMIT_S
from adroc.sim.vehicle.profile import load_vehicle_profile

SAFETY_DISTANCE_M = 0.5
"""Issue 15's closest-approach target: no trial closer than this to any diver [m]."""
FAILURES = ("wrong_target", "search", "early_conclusion", "no_conclusion",
            "conclusion_too_close")


def run_multi_diver(
    config: AdrocConfig, out_dir: Path, *, seed: int = 0, repeats: int = 2,
    workers: int | None = None, scheduler: str | None = None, progress: bool = True,
    figures: bool = True, vehicle: str = "loco", actuation: str | None = None,
    specs: Sequence[MultiDiverSpec] | None = None,
) -> ExperimentOutcome:
    """Run (or resume) the multi-diver experiment into ``out_dir`` and write its outputs."""
    check_run_arguments(seed=seed, repeats=repeats, workers=workers)
    load_vehicle_profile(vehicle)
    protocol = list(specs) if specs is not None else multi_diver_protocol(repeats)
    seeds = hashlib.sha256("".join(f"{s.key}={s.seed(seed)}\n" for s in protocol).encode())
    manifest: dict[str, Any] = {
        "experiment": "multi-diver", "seed": seed, "repeats": repeats, "vehicle": vehicle,
        "trials": len(protocol), "trial_seeds_sha256": seeds.hexdigest(),
        "config": config_to_dict(config), "time_limit_s": TIME_LIMIT_S,
        "tolerance_m": DEFAULT_TOLERANCE_M, **fingerprint([]),
    }
    if actuation is not None:
        manifest["actuation"] = actuation
    start = time.perf_counter()
    prepare_kernels(progress=progress)
    fn = partial(run_multi_diver_trial, config=config, vehicle=vehicle, actuation=actuation)
    rows = run_trials(
        protocol, fn, out_dir, columns=TRIAL_COLUMNS, experiment_seed=seed,  # type: ignore[arg-type]
        manifest=manifest, workers=workers, scheduler=scheduler, progress=progress,
        numeric_columns=NUMERIC_COLUMNS,
    )
    wall = time.perf_counter() - start
    summary = None
    if len(rows) == len(protocol):
        summary = summarize_multi(rows)
        summary["meta"] = {"experiment": "multi-diver", "preset": config.name, "seed": seed,
                           "policy": config.targeting.policy, "vehicle": vehicle,
                           "max_people": _max_people(rows)}
        summary["wall_s"] = wall
        text = json.dumps(rounded_for_json(summary), indent=2, default=float)
        write_atomic(out_dir / "summary.json", text + "\n")
        write_atomic(out_dir / "table.md", table_markdown(summary))
        if figures:
            multi_diver_figure(summary, out_dir / "multi_diver.png")
    return ExperimentOutcome(out_dir, rows, summary, wall)


def _max_people(rows: Sequence[dict[str, str]]) -> int:
    from adroc.sim.perception.profile import load_perception_profile
    from adroc.sim.water import load_water_profile

    pools = sorted({r["pool"] for r in rows})
    return max(load_perception_profile(load_water_profile(p).perception).pose.max_people
               for p in pools)


def aggregate_multi(rows: Sequence[dict[str, str]]) -> dict[str, Any]:
    """Success (Wilson 95 %), right target, switches, failures, closest approaches."""
    n = len(rows)
    k = sum(int(r["success"]) for r in rows)
    shares = [float(r["right_target"]) for r in rows if r["right_target"] != ""]
    concluded = [r for r in rows if r["conclude_owner"] != ""]
    any_min = [float(r["min_distance_any_m"]) for r in rows]
    with_after = [min(float(r["min_distance_any_m"]),
                      float(r.get("min_distance_any_after_conclude_m") or "inf")) for r in rows]
    times = [float(r["time_s"]) for r in rows if int(r["success"])]
    return {
        "n": n, "successes": k, "success_rate": k / n if n else 0.0,
        "ci95": list(wilson_interval(k, n)),
        "right_target_mean": sum(shares) / len(shares) if shares else None,
        "right_target_all_ticks": sum(1 for s in shares if s == 1.0),
        "concluded_on_target": sum(1 for r in concluded if r["conclude_owner"] == "0"),
        "concluded": len(concluded),
        "switches": sum(int(r["target_switches"]) for r in rows),
        "trials_with_switch": sum(1 for r in rows if int(r["target_switches"]) > 0),
        "failures": {f: sum(1 for r in rows if r["failure"] == f) for f in FAILURES},
        "min_distance_any_m": min(any_min) if any_min else None,
        "closer_than_safety": sum(1 for d in any_min if d < SAFETY_DISTANCE_M),
        "min_distance_any_after_conclude_m": min(with_after) if with_after else None,
        "closer_than_safety_after_conclude": sum(1 for d in with_after
                                                 if d < SAFETY_DISTANCE_M),
        "mean_time_s": sum(times) / len(times) if times else None,
    }


def summarize_multi(rows: Sequence[dict[str, str]]) -> dict[str, Any]:
    """Overall, by layout, by distance and by pool."""
    def by(col: str, keys: Sequence[str]) -> dict[str, Any]:
        return {k: aggregate_multi([r for r in rows if r[col] == k]) for k in keys}

    distances = sorted({r["distance_m"] for r in rows}, key=float)
    return {"overall": aggregate_multi(rows), "by_layout": by("layout", LAYOUTS),
            "by_distance": by("distance_m", distances),
            "by_pool": by("pool", sorted({r["pool"] for r in rows}))}


def _after(a: dict[str, Any]) -> str:
    d = a.get("min_distance_any_after_conclude_m")
    return "—" if d is None else f"{d:.2f} m ({a['closer_than_safety_after_conclude']})"


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.1f} %"


def table_markdown(summary: dict[str, Any]) -> str:
    """The table: success, right target, switches, failures, closest approach, by layout."""
    m = summary.get("meta", {})
    lines = [
        "# Several divers (simulated): success against the target diver",
        "",
        f"Preset '{m.get('preset')}', targeting policy '{m.get('policy')}', pose "
        f"max_people = {m.get('max_people')}, experiment seed {m.get('seed')}. Right target: "
        "the mean share of APPROACH DRP ticks whose box in use is the target's. Closest "
        f"approach: to any diver, true camera-to-shoulders distance; safety target "
        f"{SAFETY_DISTANCE_M} m; 'with after': counting the {AFTER_CONCLUDE_S:g} s after "
        "CONCLUDE as well.",
        "",
        "| part | success (95 % CI) | n | right target | concluded on target | switches "
        "(trials) | wrong target | search | early | no concl. | closest approach | "
        f"< {SAFETY_DISTANCE_M} m | with after (< {SAFETY_DISTANCE_M} m) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    parts = [("all", summary["overall"])]
    parts += [(k, v) for k, v in summary["by_layout"].items() if v["n"]]
    parts += [(f"{float(k):g} m", v) for k, v in summary["by_distance"].items()]
    parts += list(summary["by_pool"].items())
    for name, a in parts:
        lo, hi = a["ci95"]
        f = a["failures"]
        dmin = a["min_distance_any_m"]
        lines.append(
            f"| {name} | {_pct(a['success_rate'])} ({100 * lo:.0f}–{100 * hi:.0f} %) | "
            f"{a['n']} | {_pct(a['right_target_mean'])} | {a['concluded_on_target']}/"
            f"{a['concluded']} | {a['switches']} ({a['trials_with_switch']}) | "
            f"{f['wrong_target']} | {f['search']} | {f['early_conclusion']} | "
            f"{f['no_conclusion']} | {'—' if dmin is None else f'{dmin:.2f} m'} | "
            f"{a['closer_than_safety']} | {_after(a)} |"
        )
    return "\n".join(lines) + "\n"


def multi_diver_figure(summary: dict[str, Any], path: Path) -> None:
    """Success and right target by layout, with the success intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    layouts = [k for k, v in summary["by_layout"].items() if v["n"]]
    aggs = [summary["by_layout"][k] for k in layouts]
    x = list(range(len(layouts)))
    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    rates = [100 * a["success_rate"] for a in aggs]
    err = [[r - 100 * a["ci95"][0] for r, a in zip(rates, aggs, strict=True)],
           [100 * a["ci95"][1] - r for r, a in zip(rates, aggs, strict=True)]]
    ax.bar([i - 0.2 for i in x], rates, 0.4, yerr=err, capsize=3, label="success")
    right = [100 * (a["right_target_mean"] or 0.0) for a in aggs]
    ax.bar([i + 0.2 for i in x], right, 0.4, label="right target (APPROACH ticks)")
    ax.set_xticks(x, [k.replace("_", " ") for k in layouts])
    ax.set_ylim(0, 105)
    ax.set_ylabel("%")
    m = summary.get("meta", {})
    ax.set_title(f"Several divers, preset '{m.get('preset')}', policy '{m.get('policy')}'")
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


__all__ = ["aggregate_multi", "multi_diver_figure", "run_multi_diver", "summarize_multi",
           "table_markdown"]
