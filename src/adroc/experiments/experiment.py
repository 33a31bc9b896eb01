"""Run a named experiment end to end and write its outputs.

``pool``: the paper's 162-trial protocol (§V-B) → trials.csv, summary.json,
table.md, success.png, times.png, timeline_success.png, timeline_failure.png.
``limits``: the §V-D limitation experiments → the same files for each part.
``moving``, ``faults``: the pool protocol once per part (:mod:`adroc.experiments.variants`)
→ trials.csv, summary.json, table.md, success_by_part.png, times.png.
The experiments are named in :mod:`adroc.experiments.registry`.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from adroc._paths import prepare_out_dir
from adroc._validate import check_int_in_range
from adroc.config import AdrocConfig, config_to_dict
from adroc.errors import ConfigError
from adroc.experiments.manifest import fingerprint, write_atomic
from adroc.experiments.protocol import TrialSpec
from adroc.experiments.registry import ExperimentEntry, get_experiment
from adroc.experiments.rules import DEFAULT_TOLERANCE_M, MAX_SEARCH_ENTRIES
from adroc.experiments.runner import run_trials
from adroc.experiments.summary import (
    aggregate,
    group,
    rounded_for_json,
    summarize,
    table_markdown,
)
from adroc.experiments.trials import (
    NUMERIC_COLUMNS,
    TIME_LIMIT_S,
    TRIAL_COLUMNS,
    ScenarioChanges,
    run_trial,
    scenario_for,
)
from adroc.experiments.variants import scenario_changes, write_derived_profiles
from adroc.sim.kernels import prepare_kernels
from adroc.sim.perception.profile import load_perception_profile
from adroc.sim.profile_files import is_path
from adroc.sim.vehicle.profile import load_vehicle_profile
from adroc.sim.water import load_water_profile

LIMITS_PAPER = {
    "scuba": "no reduction in accuracy compared to non-scuba trials",
    "scuba_baseline": "(the same diver and conditions without scuba gear)",
    "push": "no significant reduction in accuracy; the robot reacquired its path",
    "long_range": "generally still functions to 15 m; yaw overshoot on SEARCH→APPROACH",
}


@dataclass(frozen=True)
class ExperimentOutcome:
    """Where the outputs went and how long it took."""

    out_dir: Path
    rows: list[dict[str, str]]
    summary: dict[str, Any] | None
    wall_s: float

    @property
    def complete(self) -> bool:
        """Whether every trial is recorded (the outputs are written only then)."""
        return self.summary is not None


def run_experiment(
    name: str,
    config: AdrocConfig,
    out_dir: Path,
    *,
    seed: int = 0,
    workers: int | None = None,
    repeats: int = 2,
    scheduler: str | None = None,
    progress: bool = True,
    figures: bool = True,
    vehicle: str = "loco",
    specs: Sequence[TrialSpec] | None = None,
    actuation: str | None = None,
) -> ExperimentOutcome:
    """Run (or resume) experiment ``name`` into ``out_dir`` and write its outputs."""
    entry = get_experiment(name)
    if entry.protocol is None:
        raise ConfigError(f"experiment {name!r} is made of other runs; use its own runner "
                          "(adroc experiment ablation)")
    check_run_arguments(seed=seed, repeats=repeats, workers=workers)
    protocol = list(specs) if specs is not None else entry.protocol(repeats)
    manifest = run_manifest(name, config, protocol, seed=seed, repeats=repeats, vehicle=vehicle)
    if actuation is not None:  # only when asked, so earlier runs still resume
        manifest["actuation"] = actuation
    changes = _part_changes(entry, protocol, out_dir, manifest)
    start = time.perf_counter()
    # Compile once, here, announced and with its own progress bar, before the workers start
    # (they inherit the machine code): the trial bar that follows then times trials only.
    prepare_kernels(progress=progress)
    fn = partial(run_trial, config=config, vehicle=vehicle, actuation=actuation, changes=changes)
    rows = run_trials(
        protocol, fn, out_dir, columns=TRIAL_COLUMNS, experiment_seed=seed, manifest=manifest,
        workers=workers, scheduler=scheduler, progress=progress,
        numeric_columns=NUMERIC_COLUMNS,
    )
    wall = time.perf_counter() - start
    summary = None
    if len(rows) == len(protocol):
        summary = _write_outputs(entry, config, out_dir, rows, protocol, seed, figures, vehicle,
                                 actuation)
        summary["wall_s"] = wall
        _write_json(out_dir / "summary.json", summary)
    return ExperimentOutcome(out_dir, rows, summary, wall)


def _part_changes(entry: ExperimentEntry, protocol: Sequence[TrialSpec], out_dir: Path,
                  manifest: dict[str, Any]) -> ScenarioChanges | None:
    """The parts' scenario changes (writing their derived profiles); recorded in ``manifest``."""
    if not entry.parts:
        return None
    manifest["parts"] = {p.name: p.record() for p in entry.parts}
    prepare_out_dir(out_dir, "output folder")
    pools = sorted({s.pool for s in protocol})
    return scenario_changes(entry.parts, write_derived_profiles(entry.parts, pools, out_dir))


MAX_SEED = 2**63 - 1
MAX_REPEATS = 1000
"""Most trials per condition (the paper ran 2; the x10 runs in docs/results ran 20)."""
MAX_WORKERS = 1024


def check_run_arguments(*, seed: int, repeats: int, workers: int | None) -> None:
    """Refuse arguments no run can use, before anything is written."""
    for label, value, low, high in (("--seed", seed, 0, MAX_SEED),
                                    ("--repeats", repeats, 1, MAX_REPEATS),
                                    ("--workers", workers, 1, MAX_WORKERS)):
        if value is None and label == "--workers":
            continue
        check_int_in_range(value, label, low, high)


def run_manifest(name: str, config: AdrocConfig, protocol: Sequence[TrialSpec], *, seed: int,
                 repeats: int, vehicle: str) -> dict[str, Any]:
    """What the run's results depend on (``run.json``); loading the profiles also checks them.

    The vehicle, water and perception profiles are loaded here, so a bad ``--vehicle`` or
    pool is refused before the output folder is touched.
    """
    load_vehicle_profile(vehicle)
    paths = [vehicle] if is_path(vehicle) else []
    for pool in sorted({s.pool for s in protocol}):
        water = load_water_profile(pool)
        load_perception_profile(water.perception)
        paths += [p for p in (pool, water.perception) if is_path(p)]
    seeds = hashlib.sha256("".join(f"{s.key}={s.seed(seed)}\n" for s in protocol).encode())
    return {
        "experiment": name,
        "seed": seed,
        "repeats": repeats,
        "vehicle": vehicle,
        "trials": len(protocol),
        "trial_seeds_sha256": seeds.hexdigest(),
        "config": config_to_dict(config),
        "time_limit_s": TIME_LIMIT_S,
        "tolerance_m": DEFAULT_TOLERANCE_M,
        "max_search_entries": MAX_SEARCH_ENTRIES,
        **fingerprint(paths),
    }


def _write_json(path: Path, data: Any) -> None:
    text = json.dumps(rounded_for_json(data), indent=2, sort_keys=False, default=float)
    write_atomic(path, text + "\n")


def _seeds_text(seed: int, rows: Sequence[dict[str, str]]) -> str:
    return f"experiment seed {seed}; per-trial seeds in trials.csv ({len(rows)} trials)"


def _write_outputs(entry: ExperimentEntry, config: AdrocConfig, out_dir: Path,
                   rows: list[dict[str, str]], protocol: Sequence[TrialSpec], seed: int,
                   figures: bool, vehicle: str, actuation: str | None = None
                   ) -> dict[str, Any]:
    name = entry.name
    meta: dict[str, Any] = {"experiment": name, "preset": config.name, "seed": seed,
                            "vehicle": vehicle, "tolerance_m": DEFAULT_TOLERANCE_M,
                            "time_limit_s": TIME_LIMIT_S}
    if actuation is not None:
        meta["actuation"] = actuation
    if entry.report == "pool":
        summary = {"meta": meta, **summarize(rows)}
        title = f"Pool experiment (simulated, preset '{config.name}') beside the paper's Table II"
        (out_dir / "table.md").write_text(
            table_markdown(summary, title=title, seeds=_seeds_text(seed, rows)), encoding="utf-8"
        )
    elif entry.report == "limits":
        parts = {}
        for part in sorted({r["experiment"] for r in rows}):
            sub = [r for r in rows if r["experiment"] == part]
            parts[part] = {**summarize(sub), "paper": LIMITS_PAPER.get(part, "")}
        summary = {"meta": meta, "overall": aggregate(rows), "parts": parts}
        (out_dir / "table.md").write_text(_limits_table(summary, seed, rows), encoding="utf-8")
    else:
        from adroc.experiments.variants_report import parts_summary, parts_table

        summary = {"meta": meta, "overall": aggregate(rows),
                   "parts": parts_summary(rows, entry.parts)}
        (out_dir / "table.md").write_text(
            parts_table(summary, title=_parts_title(entry, config, vehicle),
                        seeds=_seeds_text(seed, rows)), encoding="utf-8")
    if figures:
        _write_figures(entry, config, out_dir, rows, protocol, summary, vehicle, actuation)
    return summary


def _parts_title(entry: ExperimentEntry, config: AdrocConfig, vehicle: str) -> str:
    return (f"{entry.name.capitalize()} experiment (simulated, preset '{config.name}', "
            f"vehicle '{vehicle}'): the pool protocol once per part")


def _write_figures(entry: ExperimentEntry, config: AdrocConfig, out_dir: Path,
                   rows: list[dict[str, str]], protocol: Sequence[TrialSpec],
                   summary: dict[str, Any], vehicle: str, actuation: str | None
                   ) -> None:
    from adroc.experiments.figures import success_figure, time_figure

    name = entry.name
    if entry.report == "pool":
        success_figure(summary, out_dir / "success.png",
                       label=f"simulation, preset '{config.name}'")
    if entry.report == "parts":
        from adroc.experiments.variants_report import parts_figure

        parts_figure(summary, out_dir / "success_by_part.png",
                     title=f"{name.capitalize()} experiment, preset '{config.name}', "
                     f"vehicle '{vehicle}'")
    what = {"pool": "Pool experiment", "limits": "Limitation experiments (§V-D)"}.get(
        entry.report, f"{name.capitalize()} experiment")
    time_figure(rows, out_dir / "times.png",
                title=f"{what}, simulated, preset '{config.name}': trial times")
    if entry.report != "parts":
        _example_timelines(config, out_dir, rows, protocol, vehicle, actuation)


def _limits_table(summary: dict[str, Any], seed: int, rows: Sequence[dict[str, str]]) -> str:
    lines = [
        "# Limitation experiments (simulated) beside the paper's §V-D",
        "",
        f"Seeds: {_seeds_text(seed, rows)}. Wilson 95 % intervals.",
        "",
        "| part | condition | success (95 % CI) | n | mean time | paper says |",
        "|---|---|---|---|---|---|",
    ]
    for part, s in summary["parts"].items():
        if part == "push":
            push_rows = [r for r in rows if r["experiment"] == "push"]
            groups = group(push_rows, lambda r: f"{float(r['push_deg']):g}°")
        else:
            groups = s["by_distance"]
        for cond, agg in [("all", s["overall"]), *sorted(groups.items())]:
            lo, hi = agg["ci95"]
            label = cond if cond == "all" or part == "push" else f"{cond} m"
            t = agg["mean_time_s"]
            lines.append(
                f"| {part} | {label} | {100 * agg['success_rate']:.1f} % "
                f"({100 * lo:.0f}–{100 * hi:.0f} %) | {agg['n']} | "
                f"{'—' if t is None else f'{t:.0f} s'} | {s['paper'] if cond == 'all' else ''} |"
            )
    lines += ["", "| part | search | early conclusion | no conclusion | too close |",
              "|---|---|---|---|---|"]
    for part, s in summary["parts"].items():
        f = s["failures"]
        lines.append(f"| {part} | {f['search']} | {f['early_conclusion']} | "
                     f"{f['no_conclusion']} | {f['conclusion_too_close']} |")
    return "\n".join(lines) + "\n"


def _example_timelines(config: AdrocConfig, out_dir: Path, rows: Sequence[dict[str, str]],
                       protocol: Sequence[TrialSpec], vehicle: str,
                       actuation: str | None = None) -> None:
    """Re-run one success and one failure with logging and draw their timelines."""
    from adroc.sim.closed_loop import run_adroc
    from adroc.viz.sim_plots import timeline_figure

    by_key = {s.key: s for s in protocol}
    # Prefer the paper's Fig. 4 cases: a 9 m, 90° success and a 9 m, 0° failure.
    picks = {
        "success": _pick(rows, success=True, distance=9.0, angle=90.0),
        "failure": _pick(rows, success=False, distance=9.0, angle=0.0),
    }
    for label, row in picks.items():
        if row is None:
            continue
        spec = by_key[row["key"]]
        result = run_adroc(scenario_for(spec, vehicle, actuation), config, seed=int(row["seed"]),
                           log=True)
        assert result.log is not None
        width, height = result.image_size_px
        timeline_figure(result.log, out_dir / f"timeline_{label}.png", width_px=width,
                        height_px=height, title=_timeline_title(spec, row),
                        ideal_distance_m=result.ideal_distance_m)


def _timeline_title(spec: TrialSpec, row: dict[str, str]) -> str:
    """What the trial was and how it ended, once: the part, the setting, the verdict."""
    part = "" if spec.experiment == "pool" else f"{spec.experiment} part, "
    setting = (f"{part}diver {spec.diver_id} ({100 * spec.shoulder_width_m:.1f} cm), "
               f"{spec.pool} pool, {spec.distance_m:g} m start, {spec.angle_deg:g}°"
               + (f", push {spec.push_deg:g}°" if spec.push_deg else ""))
    ideal = float(row["ideal_distance_m"])
    if row["failure"] == "search":
        verdict = "failure: third SEARCH after the first APPROACH"
    elif row["distance_at_conclude_m"]:
        d = float(row["distance_at_conclude_m"])
        verdict = (f"{'success' if row['success'] == '1' else 'failure: ' + row['failure']}, "
                   f"CONCLUDE at {d:.2f} m (ideal {ideal:.2f} m)")
    else:
        verdict = f"failure: {row['failure']}"
    return f"{setting}: {verdict}"


def _pick(rows: Sequence[dict[str, str]], *, success: bool, distance: float, angle: float
          ) -> dict[str, str] | None:
    want = [r for r in rows if bool(int(r["success"])) == success]
    exact = [r for r in want if float(r["distance_m"]) == distance
             and float(r["angle_deg"]) == angle]
    pool = exact or want
    return pool[0] if pool else None
