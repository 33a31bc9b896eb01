"""``adroc replay``: re-run the core on a recorded MCAP field log and compare.

With the recorded configuration the replayed commands must be bit-identical
to the recorded ones; with ``--preset``/``--config`` the output says where
and how the run diverges (``replay.json``, ``timeline.png``).
"""

from __future__ import annotations

import argparse
import json
from typing import Any


def register(sub: Any) -> None:
    """Add the ``replay`` parser."""
    p: argparse.ArgumentParser = sub.add_parser(
        "replay",
        help="re-run ADROC on a recorded MCAP log (adroc ros2 --record, adroc simulate --mcap)",
        description=(
            "Re-run the core on the perception frames recorded in an MCAP log, with the "
            "recorded configuration (the commands must be bit-identical) or another one "
            "(--preset/--config: the first divergence and a timeline figure).  Writes "
            "DIR/replay.json and DIR/timeline.png.  Needs the replay extra."
        ),
    )
    p.add_argument("log", help="an MCAP file written by adroc ros2 --record or simulate --mcap")
    p.add_argument("--preset", default=None, help="replay with this preset instead")
    p.add_argument("--config", default=None, help="replay with this configuration file instead")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--no-figure", action="store_true", help="skip timeline.png")
    p.add_argument("--check", action="store_true",
                   help="exit 1 unless the replay is bit-identical (a regression gate)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Replay, write the outputs, print the verdict."""
    from adroc.config import load_config, load_preset
    from adroc.errors import ConfigError
    from adroc.replay.rerun import replay_log

    if args.preset and args.config:
        raise ConfigError("give --preset or --config, not both")
    config = (load_config(args.config) if args.config
              else load_preset(args.preset) if args.preset else None)
    summary = replay_log(args.log, args.out, config, figure=not args.no_figure)
    if args.json:
        print(json.dumps(summary))
    elif summary["bit_identical"]:
        print(f"bit-identical: {summary['steps']} steps, {summary['frames']} frames "
              f"({summary['replay_config']})")
    else:
        d = summary["first_divergence"]
        print(f"diverges at step {d['step']} (t = {d['time_s']:.3f} s): recorded "
              f"{d['recorded']}, replayed {d['replayed']}; "
              f"{summary['identical_steps']}/{summary['steps']} steps identical")
    print(f"outputs in {args.out}")
    return 1 if args.check and not summary["bit_identical"] else 0
