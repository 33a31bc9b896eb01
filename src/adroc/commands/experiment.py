"""``adroc experiment``: the paper's protocols in simulation (issue: pool reproduction)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from adroc._cli_help import DefaultsHelpFormatter
from adroc._cliargs import int_in_range, out_path


def register(sub: Any) -> None:
    """Add the ``experiment`` parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "experiment",
        help="run the paper's pool protocol (162 trials) or its limitation experiments",
        description=(
            "Run a protocol of simulated trials in parallel, resumably: re-running with the "
            "same arguments skips finished trials. Writes trials.csv, summary.json, table.md "
            "and figures to --out. Distances are in metres; a trial's 'distance' columns are the "
            "true camera-to-shoulders distance (see the README, \"Distance\")."
        ),
        formatter_class=DefaultsHelpFormatter,
    )
    p.add_argument("name", choices=["pool", "limits", "multi-diver"],  # multi-sim: multi-diver
                   help="which experiment (multi-diver: 2-3 divers, the target approached)")
    p.add_argument("--preset", default="paper", help="ADROC preset (paper, released-code, ...)")
    p.add_argument("--config", type=Path, default=None, help="ADROC configuration file")
    p.add_argument("--out", type=out_path, required=True, help="output folder")
    p.add_argument("--seed", type=int_in_range(0, 2**63 - 1), default=0,
                   help="experiment seed (default 0)")
    p.add_argument("--workers", type=int_in_range(1, 1024), default=None,
                   help="worker processes (default: cores)")
    p.add_argument("--repeats", type=int_in_range(1, 1000), default=2,
                   help="trials per condition (paper: 2)")
    p.add_argument("--vehicle", default="loco", help="vehicle profile (loco, bluerov2, path)")
    p.add_argument("--actuation", choices=["ideal", "ardusub"], default=None,
                   help="command to thrust: the linear map, or ArduSub's chain "
                   "(default: the profile's actuation.model, ideal)")
    p.add_argument("--scheduler", default=None,
                   help="dask.distributed scheduler address (needs adroc[dask])")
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
    if args.name == "multi-diver":  # multi-sim
        return _run_multi_diver(args, config)
    outcome = run_experiment(
        args.name, config, args.out, seed=args.seed, workers=args.workers,
        repeats=args.repeats, scheduler=args.scheduler, progress=not args.quiet,
        figures=not args.no_figures, vehicle=args.vehicle, actuation=args.actuation,
    )  # fmt: skip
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


def _run_multi_diver(args: argparse.Namespace, config: Any) -> int:  # multi-sim
    from adroc.experiments.multi_diver_report import run_multi_diver

    outcome = run_multi_diver(
        config, args.out, seed=args.seed, repeats=args.repeats, workers=args.workers,
        scheduler=args.scheduler, progress=not args.quiet, figures=not args.no_figures,
        vehicle=args.vehicle, actuation=args.actuation,
    )  # fmt: skip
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
