"""``adroc experiment``: the paper's protocols in simulation (issue: pool reproduction)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, get_args

from adroc._cli_help import DefaultsHelpFormatter
from adroc._cliargs import int_in_range, out_path
from adroc.config import DEFAULT_PRESET
from adroc.errors import InputError
from adroc.experiments.protocol import POOL_REPEATS
from adroc.sim.scenario import Scenario
from adroc.sim.vehicle.actuation import ActuationModel


def register(sub: Any) -> None:
    """Add the ``experiment`` parser."""
    from adroc.experiments.registry import EXPERIMENTS

    p: argparse.ArgumentParser = sub.add_parser(
        "experiment",
        help="run the paper's pool protocol (162 trials), its limitation experiments, or ours",
        description=(
            "Run a protocol of simulated trials in parallel, resumably: re-running with the "
            "same arguments skips finished trials. Writes trials.csv, summary.json, table.md "
            "and figures to --out. Distances are in metres; a trial's 'distance' columns are the "
            "true camera-to-shoulders distance (see the README, \"Distance\")."
        ),
        formatter_class=DefaultsHelpFormatter,
    )
    p.add_argument("name", choices=list(EXPERIMENTS), help="which experiment: " + "; ".join(
        f"{e.name}: {e.help}" for e in EXPERIMENTS.values()))
    p.add_argument("--preset", default=DEFAULT_PRESET,
                   help="ADROC preset (paper, released-code, adroc-plus, ...)")
    p.add_argument("--config", type=Path, default=None, help="ADROC configuration file")
    p.add_argument("--out", type=out_path, required=True, help="output folder")
    p.add_argument("--seed", type=int_in_range(0, 2**63 - 1), default=0,
                   help="experiment seed (default 0)")
    p.add_argument("--workers", type=int_in_range(1, 1024), default=None,
                   help="worker processes (default: cores)")
    p.add_argument("--repeats", type=int_in_range(1, 1000), default=POOL_REPEATS,
                   help="trials per condition (paper: 2)")
    p.add_argument("--vehicle", default=Scenario().vehicle,
                   help="vehicle profile (loco, bluerov2, path)")
    p.add_argument("--actuation", choices=get_args(ActuationModel), default=None,
                   help="command to thrust: the linear map, or ArduSub's chain "
                   "(default: the profile's actuation.model, ideal)")
    p.add_argument("--scheduler", default=None,
                   help="dask.distributed scheduler address (needs adroc[dask])")
    p.add_argument("--additions", type=Path, default=None,
                   help="ablation only: a TOML [additions] table of name = [keys] (default: "
                   "one addition per section in which the configuration differs from paper)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _rate_line(o: dict[str, Any]) -> str:
    lo, hi = o["ci95"]
    t = o["mean_time_s"]
    return (f"{o['successes']}/{o['n']} successes = {100 * o['success_rate']:.1f} % "
            f"(95 % CI {100 * lo:.1f}-{100 * hi:.1f} %), mean time "
            + ("-" if t is None else f"{t:.1f} s"))


def run(args: argparse.Namespace) -> int:
    """Run the experiment and print where its outputs are."""
    from adroc.config import resolve_config
    from adroc.experiments.experiment import run_experiment

    config = resolve_config(args.preset, args.config)
    if args.additions is not None and args.name != "ablation":
        raise InputError("--additions is for the ablation experiment only")
    if args.name == "ablation":
        return _run_ablation(args, config)
    if args.name == "multi-diver":
        return _run_multi_diver(args, config)
    outcome = run_experiment(
        args.name, config, args.out, seed=args.seed, workers=args.workers,
        repeats=args.repeats, scheduler=args.scheduler, progress=not args.quiet,
        figures=not args.no_figures, vehicle=args.vehicle, actuation=args.actuation,
    )
    if outcome.summary is None:
        print(f"incomplete: {len(outcome.rows)} trials recorded in {args.out}", file=sys.stderr)
        return 1
    s = outcome.summary
    if args.name == "pool":
        print(f"{args.name}: {_rate_line(s['overall'])}, wall {outcome.wall_s:.1f} s")
        print("failures: " + json.dumps(s["failures"]))
    else:  # unrelated parts: one line each, no pooled rate
        print(f"{args.name}: {s['overall']['n']} trials in {len(s['parts'])} parts, "
              f"wall {outcome.wall_s:.1f} s")
        for part, p in s["parts"].items():
            print(f"  {part}: {_rate_line(p['overall'])}")
    print(f"outputs in {args.out}: trials.csv summary.json table.md"
          + ("" if args.no_figures else " *.png"))
    return 0


def _run_ablation(args: argparse.Namespace, config: Any) -> int:
    from adroc.experiments.ablation import run_ablation

    outcome = run_ablation(
        config, args.out, additions=args.additions, seed=args.seed, repeats=args.repeats,
        workers=args.workers, scheduler=args.scheduler, progress=not args.quiet,
        figures=not args.no_figures, vehicle=args.vehicle, actuation=args.actuation,
    )
    if outcome.summary is None:
        print(f"incomplete: a run in {args.out}/runs is unfinished; re-run to resume",
              file=sys.stderr)
        return 1
    for name, r in outcome.summary["runs"].items():
        v = r.get("vs_full")
        effect = "" if v is None else (f", effect {100 * v['difference']:+.1f} pp "
                                       f"(McNemar p = {v['mcnemar_p']:.3g})")
        print(f"  {name}: {r['successes']}/{r['n']} = {100 * r['success_rate']:.1f} %{effect}")
    print(f"ablation: wall {outcome.wall_s:.1f} s; outputs in {args.out}: table.md "
          "summary.json runs/" + ("" if args.no_figures else " ablation.png"))
    return 0


def _run_multi_diver(args: argparse.Namespace, config: Any) -> int:
    from adroc.experiments.multi_diver_report import run_multi_diver

    outcome = run_multi_diver(
        config, args.out, seed=args.seed, repeats=args.repeats, workers=args.workers,
        scheduler=args.scheduler, progress=not args.quiet, figures=not args.no_figures,
        vehicle=args.vehicle, actuation=args.actuation,
    )
    if outcome.summary is None:
        print(f"incomplete: {len(outcome.rows)} trials recorded in {args.out}", file=sys.stderr)
        return 1
    o = outcome.summary["overall"]
    rt = o["right_target_mean"]
    print(f"multi-diver: {_rate_line(o)}, right target "
          + ("-" if rt is None else f"{100 * rt:.1f} %")
          + f", switches {o['switches']}, closest approach {o['min_distance_any_m']:.2f} m, "
          f"wall {outcome.wall_s:.1f} s")
    print("failures: " + json.dumps(o["failures"]))
    print(f"outputs in {args.out}: trials.csv summary.json table.md"
          + ("" if args.no_figures else " multi_diver.png"))
    return 0
