"""``adroc experiment ablation``: each addition of a configuration switched off in turn.

An *addition* is a group of configuration keys in which the configuration
differs from the ``paper`` preset: by default one group per section (the dotted
path of the table that holds the keys: ``drp``, ``controller.surge``,
``state_machine.stability``, ...), or the groups of an ``--additions`` TOML file::

    [additions]
    filter = ["drp.filter"]                      # a section: every key under it
    surge_profile = ["controller.surge_profile", "controller.speed_cap"]

Runs, each the pool protocol with the same seed (so the same trials, paired):
the full configuration; the configuration with each addition reverted to
``paper``'s values; ``paper``.  Each is a complete ``pool`` run in its own
folder (``runs/<name>``) with its own manifest, so resuming never mixes runs;
the ablation's own ``run.json`` records the groups.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from adroc._paths import prepare_out_dir
from adroc.config import AdrocConfig, config_from_dict, config_to_dict, load_preset
from adroc.config.files import read_table
from adroc.errors import ConfigError
from adroc.experiments.manifest import check_run_manifest, write_atomic
from adroc.experiments.paired import paired_comparison
from adroc.experiments.protocol import TrialSpec
from adroc.experiments.summary import rounded_for_json, wilson_interval

IGNORED_SECTIONS = ("name", "description", "perception", "vehicle_link")
"""Top-level keys the simulated pool never reads (labels, real perception, the MAVLink link)."""
REFERENCE = "paper"


def _leaves(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in data.items():
        path = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, Mapping) and v:
            out.update(_leaves(v, path))
        else:
            out[path] = v
    return out


def _differing(config: AdrocConfig, reference: AdrocConfig) -> dict[str, Any]:
    """Leaf keys (dotted) whose value differs from the reference's, sections ignored."""
    a, b = _leaves(config_to_dict(config)), _leaves(config_to_dict(reference))
    return {k: a[k] for k in sorted(a) if k.split(".")[0] not in IGNORED_SECTIONS
            and a[k] != b.get(k)}


def additions_by_section(config: AdrocConfig, reference: AdrocConfig) -> dict[str, list[str]]:
    """The differing keys grouped by the section (dotted parent path) that holds them."""
    groups: dict[str, list[str]] = {}
    for key in _differing(config, reference):
        groups.setdefault(key.rpartition(".")[0] or key, []).append(key)
    return groups


def additions_from_file(path: Path, config: AdrocConfig, reference: AdrocConfig
                        ) -> dict[str, list[str]]:
    """The groups of an ``[additions]`` table: name -> keys or sections, expanded to leaf keys."""
    data = read_table(path, what="additions file")
    table = data.get("additions")
    if not isinstance(table, Mapping) or not table or set(data) != {"additions"}:
        raise ConfigError(f"{path}: needs one [additions] table of name = [keys], got keys "
                          f"{sorted(data)}")
    leaves = _leaves(config_to_dict(config))
    differing = _differing(config, reference)
    groups: dict[str, list[str]] = {}
    for name, keys in table.items():
        if not isinstance(keys, list) or not keys or not all(isinstance(k, str) for k in keys):
            raise ConfigError(f"{path}: additions.{name} must be a list of dotted keys, got "
                              f"{keys!r}")
        expanded = []
        for key in keys:
            under = [k for k in leaves if k == key or k.startswith(key + ".")]
            if not under:
                raise ConfigError(f"{path}: additions.{name}: {key!r} is not a configuration "
                                  "key or section")
            expanded += [k for k in under if k in differing and k not in expanded]
        if not expanded:
            raise ConfigError(f"{path}: additions.{name}: the configuration equals "
                              f"{REFERENCE!r} in {keys}, so there is nothing to switch off")
        groups[str(name)] = expanded
    return groups


def revert(config: AdrocConfig, reference: AdrocConfig, keys: Sequence[str]) -> AdrocConfig:
    """``config`` with ``keys`` (dotted leaves) set to the reference's values."""
    data = config_to_dict(config)
    ref = _leaves(config_to_dict(reference))
    for key in keys:
        *parents, leaf = key.split(".")
        node = data
        for p in parents:
            node = node[p]
        node[leaf] = ref[key]
    data["name"] = f"{config.name} without {', '.join(keys)}"[:200]
    return config_from_dict(data)


@dataclass(frozen=True)
class AblationOutcome:
    """Where the outputs went, the summary (None if a run is unfinished) and the wall time."""

    out_dir: Path
    summary: dict[str, Any] | None
    wall_s: float


def _variants(config: AdrocConfig, reference: AdrocConfig, groups: Mapping[str, list[str]]
              ) -> tuple[list[tuple[str, AdrocConfig]], dict[str, str]]:
    """(run name, configuration) for every run, and why a group's reverted form is skipped."""
    runs = [("full", config)]
    skipped: dict[str, str] = {}
    for name, keys in groups.items():
        try:
            runs.append((f"without {name}", revert(config, reference, keys)))
        except ConfigError as exc:  # the group cannot be switched off alone
            skipped[name] = str(exc)
    runs.append((REFERENCE, reference))
    return runs, skipped


def run_ablation(config: AdrocConfig, out_dir: Path, *, additions: Path | None = None,
                 seed: int = 0, repeats: int = 2, workers: int | None = None,
                 scheduler: str | None = None, progress: bool = True, figures: bool = True,
                 vehicle: str = "loco", actuation: str | None = None,
                 specs: Sequence[TrialSpec] | None = None) -> AblationOutcome:
    """Run (or resume) the ablation of ``config`` against ``paper`` into ``out_dir``.

    ``specs``: run these trials instead of the pool protocol (for tests and smoke runs).
    """
    from adroc.experiments.experiment import check_run_arguments, run_experiment

    check_run_arguments(seed=seed, repeats=repeats, workers=workers)
    reference = load_preset(REFERENCE)
    groups = (additions_from_file(additions, config, reference) if additions is not None
              else additions_by_section(config, reference))
    if not groups:
        raise ConfigError(f"the configuration {config.name!r} equals {REFERENCE!r} in every key "
                          "the simulator reads: there is nothing to ablate")
    runs, skipped = _variants(config, reference, groups)
    prepare_out_dir(out_dir, "output folder")
    manifest = {"experiment": "ablation", "seed": seed, "repeats": repeats, "vehicle": vehicle,
                "actuation": actuation, "additions": groups, "config": config_to_dict(config),
                "trials": None if specs is None else [s.key for s in specs]}
    check_run_manifest(out_dir, json.loads(json.dumps(manifest)),
                       has_trials=(out_dir / "runs").exists())
    start = time.perf_counter()
    results: dict[str, list[dict[str, str]]] = {}
    for name, cfg in runs:
        outcome = run_experiment("pool", cfg, out_dir / "runs" / _folder(name), seed=seed,
                                 workers=workers, repeats=repeats, scheduler=scheduler,
                                 progress=progress, figures=False, vehicle=vehicle,
                                 actuation=actuation, specs=specs)
        if outcome.summary is None:
            return AblationOutcome(out_dir, None, time.perf_counter() - start)
        results[name] = outcome.rows
    summary = ablation_summary(results, groups, skipped, seed=seed)
    summary["meta"] = {"preset": config.name, "seed": seed, "repeats": repeats,
                       "vehicle": vehicle, "actuation": actuation}
    from adroc.experiments.ablation_report import ablation_figure, ablation_table

    (out_dir / "table.md").write_text(ablation_table(summary), encoding="utf-8")
    if figures:
        ablation_figure(summary, out_dir / "ablation.png")
    summary["wall_s"] = time.perf_counter() - start
    write_atomic(out_dir / "summary.json",
                 json.dumps(rounded_for_json(summary), indent=2) + "\n")
    return AblationOutcome(out_dir, summary, summary["wall_s"])


def _folder(name: str) -> str:
    return name.replace(" ", "-").replace("/", "_")


def ablation_summary(results: Mapping[str, Sequence[dict[str, str]]],
                     groups: Mapping[str, list[str]], skipped: Mapping[str, str], *,
                     seed: int) -> dict[str, Any]:
    """Each run's success (Wilson 95 %) and its paired comparison with the full run."""
    full = {r["key"]: r["success"] == "1" for r in results["full"]}
    runs: dict[str, Any] = {}
    for name, rows in results.items():
        ok = {r["key"]: r["success"] == "1" for r in rows}
        if ok.keys() != full.keys():
            raise ValueError(f"run {name!r} has other trials than the full run")
        keys = sorted(full)
        k, n = sum(ok.values()), len(ok)
        entry: dict[str, Any] = {"keys": groups.get(name.removeprefix("without "), []),
                                 "successes": k, "n": n, "success_rate": k / n,
                                 "ci95": list(wilson_interval(k, n))}
        if name != "full":
            c = paired_comparison([full[x] for x in keys], [ok[x] for x in keys], seed=seed)
            entry["vs_full"] = {"difference": c.difference, "ci95": list(c.difference_ci95),
                                "full_only": c.a_only, "this_only": c.b_only,
                                "mcnemar_p": c.p_value}
        runs[name] = entry
    return {"runs": runs, "skipped": dict(skipped)}
