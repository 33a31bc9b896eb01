"""``adroc tune``: tune a vehicle's gains and search yaw in simulation (issue 15, optuna)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any, get_args

from adroc._cli_help import DefaultsHelpFormatter
from adroc._cliargs import finite_float, int_in_range
from adroc.config import DEFAULT_PRESET
from adroc.errors import InputError
from adroc.sim.vehicle.actuation import ActuationModel

DEFAULT_TRAIN_SEED = 1


def register(sub: Any) -> None:
    """Add the ``tune`` parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "tune",
        help="tune the controller gains and the search yaw for a vehicle in simulation",
        description=(
            "Search the controller gains (yaw, surge, pitch kp and kd) and the search yaw, and "
            "any keys of --space, with optuna's TPE, maximising the success rate on training "
            "trials of the pool protocol whose per-trial seeds are disjoint from the evaluation "
            "(adroc experiment pool --seed 0; an overlap is refused), ties broken by mean time. "
            "The study lives in --storage and resumes: re-running with the same arguments "
            "continues it up to --trials complete candidates. Writes a preset file "
            "(preset = BASE plus the tuned keys). Needs adroc[tune]."
        ),
        formatter_class=DefaultsHelpFormatter,
    )
    p.add_argument("--vehicle", default="loco", help="vehicle profile (loco, bluerov2, path)")
    p.add_argument("--out", type=Path, required=True, help="preset file to write (.toml)")
    p.add_argument("--preset", default=DEFAULT_PRESET, help="preset to start from")
    p.add_argument("--space", type=Path, default=None,
                   help='TOML of [space."dotted.key"] tables (low, high, log) added to the '
                   "default space")
    p.add_argument("--trials", type=int_in_range(1, 100_000), default=100,
                   help="complete candidates the study should hold")
    p.add_argument("--timeout", type=finite_float(0.0, 1e7, low_open=True), default=None,
                   help="stop starting candidates after this many seconds")
    p.add_argument("--train-seed", type=int_in_range(0, 2**63 - 1), default=DEFAULT_TRAIN_SEED,
                   help="experiment seed of the training trials (never the evaluation's 0)")
    p.add_argument("--repeats", type=int_in_range(1, 1000), default=2,
                   help="training trials per pool condition (2: 162 trials)")
    p.add_argument("--seed", type=int_in_range(0, 2**32 - 1), default=0,
                   help="seed of the TPE sampler")
    p.add_argument("--storage", default=None,
                   help="optuna storage URL (default sqlite:///<out without .toml>.study.db)")
    p.add_argument("--study-name", default=None, help="study name (default: the --out stem)")
    p.add_argument("--actuation", choices=get_args(ActuationModel), default=None,
                   help="command to thrust (default: the profile's)")
    p.add_argument("--workers", type=int_in_range(1, 1024), default=None,
                   help="worker processes (default: cores)")
    p.add_argument("--scheduler", default=None,
                   help="dask.distributed scheduler address for the candidates' trials")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Tune, write the preset, print the best candidate."""
    from adroc.config import load_config, load_preset
    from adroc.experiments import tuning
    from adroc.experiments.experiment import run_manifest
    from adroc.experiments.runner import connect
    from adroc.sim.kernels import prepare_kernels

    out: Path = args.out
    if out.suffix != ".toml":
        raise InputError(f"--out must be a .toml file, got {str(out)!r}")
    if not out.parent.is_dir():
        raise InputError(f"--out {str(out)!r}: folder {str(out.parent)!r} does not exist")
    base = load_preset(args.preset)
    space = tuning.DEFAULT_SPACE if args.space is None else tuning.load_space(args.space, base)
    specs = tuning.training_specs(args.repeats)
    tuning.check_disjoint(specs, args.train_seed)
    run_manifest("tune", base, specs, seed=args.train_seed, repeats=args.repeats,
                 vehicle=args.vehicle)  # checks the vehicle profile before anything is written
    storage = args.storage or f"sqlite:///{out.with_suffix('').resolve()}.study.db"
    study_name = args.study_name or out.stem
    prepare_kernels(progress=not args.quiet)
    client = connect(args.scheduler) if args.scheduler else None
    try:
        objective = tuning.PoolObjective(vehicle=args.vehicle, train_seed=args.train_seed,
                                         repeats=args.repeats, workers=args.workers,
                                         client=client, actuation=args.actuation)
        arguments = {"vehicle": args.vehicle, "train_seed": args.train_seed,
                     "repeats": args.repeats, "actuation": args.actuation,
                     "objective": "pool success rate, tie-broken by mean time"}
        result = tuning.tune(base, space, objective, storage=storage, study_name=study_name,
                             n_trials=args.trials, timeout_s=args.timeout,
                             sampler_seed=args.seed, arguments=arguments,
                             progress=not args.quiet)
    finally:
        if client is not None:
            client.close()
    a = result.attrs
    t = a.get("mean_time_s")
    header = [
        f"Tuned by `adroc tune --vehicle {args.vehicle} --preset {args.preset}` "
        f"(optuna TPE, sampler seed {args.seed}).",
        f"Study {study_name!r} in {storage}: {result.n_complete} complete candidates.",
        f"Best: {a.get('success_rate', math.nan) * 100:.1f} % success on the training trials "
        f"(score {result.value:.5f}), mean time of the successes "
        + ("-" if t is None else f"{t:.1f} s") + ".",
        f"Training: the pool protocol with experiment seed {args.train_seed}, {args.repeats} "
        f"repeats ({len(specs)} trials); per-trial seeds checked disjoint from `adroc "
        "experiment pool --seed 0` (up to 10 repeats).",
    ]
    text = tuning.preset_text(args.preset, result.params, name=out.stem, header=header)
    tuning.write_preset(out, text)
    load_config(out)  # the file loads as a configuration
    print("\n".join(header))
    for key, value in sorted(result.params.items()):
        print(f"  {key} = {value:.4g}")
    print(f"wrote {out}")
    return 0 if result.n_complete else 1
