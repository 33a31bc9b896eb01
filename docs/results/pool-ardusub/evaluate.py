"""Reproduce docs/results/pool-ardusub: the pool with the ArduSub actuation chain beside ideal,
the count of Table II cells inside the paper's Wilson 95 % intervals, and the ablation.

Run from the repository root:  python docs/results/pool-ardusub/evaluate.py [--repeats 2 10]
Each ablation is the loco profile with one element of the chain switched off (written to
OUT/profiles/); no parameter is fitted.
"""

from __future__ import annotations

import argparse
import json
import tomllib
from importlib import resources
from pathlib import Path

from adroc.config import load_preset
from adroc.experiments.experiment import run_experiment
from adroc.experiments.summary import wilson_interval

# Table II of the paper (successes, trials) per cell.
PAPER = {
    ("by_pool", "clear"): (96, 108), ("by_pool", "cloudy"): (36, 54),
    ("by_distance", "3"): (50, 54), ("by_distance", "6"): (45, 54),
    ("by_distance", "9"): (37, 54),
    ("by_angle", "0"): (42, 54), ("by_angle", "45"): (45, 54), ("by_angle", "90"): (45, 54),
}
PAPER_TIME_S = {("by_pool", "clear"): 25, ("by_pool", "cloudy"): 28, ("by_distance", "3"): 21,
                ("by_distance", "6"): 28, ("by_distance", "9"): 29, ("by_angle", "0"): 22,
                ("by_angle", "45"): 24, ("by_angle", "90"): 33}
ABLATIONS = {
    "no deadband": {"esc_deadband_us": 0.0},
    "linear curve, symmetric": {"curve_exponent": 1.0, "reverse_curve_exponent": 1.0,
                                "max_reverse_n": 23.14},
    "MANUAL (no yaw-rate loop)": {"mode": "manual"},
    "pilot relays continuously (no 10 Hz link)": {"link_rate_hz": 0.0},
    "latency 0.1 s (sensitivity)": {"latency_s": 0.1},
    "latency 0.3 s (sensitivity)": {"latency_s": 0.3},
    "deadband 40 us (sensitivity)": {"esc_deadband_us": 40.0},
    "curve exponents 1.0 (sensitivity)": {"curve_exponent": 1.0, "reverse_curve_exponent": 1.0},
    "curve exponents 1.5 (sensitivity)": {"curve_exponent": 1.5, "reverse_curve_exponent": 1.5},
    "square law, exponents 2 (sensitivity; the curve before 2026-12-15)":
        {"curve_exponent": 2.0, "reverse_curve_exponent": 2.0},
    "rate loop gains x2 (sensitivity)": {"rate_yaw_kp": 0.36, "rate_yaw_ki": 0.036,
                                         "rate_yaw_imax": 0.444},
    "back to the heading target when the stick centres (the model before 2026-12-15)":
        {"heading_settle_s": 0.0},
    "that, and ArduCopter's angle P 4.5 with a 30 deg limit (the loop before 2026-12-15)":
        {"heading_settle_s": 0.0, "angle_yaw_p": 4.5, "max_heading_error_deg": 30.0},
}


def cells_inside(summary: dict) -> int:
    """How many of the 8 cells have our success rate inside the paper's Wilson 95 % interval."""
    inside = 0
    for (group, key), (k, n) in PAPER.items():
        lo, hi = wilson_interval(k, n)
        inside += lo <= summary[group][key]["success_rate"] <= hi
    return inside


def profile_with(changes: dict, path: Path) -> str:
    text = (resources.files("adroc.sim") / "profiles" / "vehicles" / "loco.toml").read_text("utf-8")
    data = tomllib.loads(text)
    lines = text.split("\n[actuation]")[0].rstrip("\n").split("\n")
    table = {**data["actuation"], **changes, "model": "ardusub"}
    lines.append("\n[actuation]")
    for key, value in table.items():
        lines.append(f"{key} = {json.dumps(value)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return str(path)


def row(label: str, s: dict) -> str:
    cells = " | ".join(
        f"{100 * s[g][k]['success_rate']:.1f} % / {s[g][k]['mean_time_s']:.0f} s"
        for g, k in PAPER)
    o = s["overall"]
    return (f"| {label} | {cells} | {100 * o['success_rate']:.1f} % / {o['mean_time_s']:.1f} s "
            f"| {cells_inside(s)} of 8 |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=Path("/tmp/pool-ardusub"))
    ap.add_argument("--repeats", type=int, nargs="+", default=[2, 10])
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    config = load_preset("paper")
    head = ("| run | " + " | ".join(f"{k if g != 'by_angle' else k + '°'}"
                                      f"{' m' if g == 'by_distance' else ''}" for g, k in PAPER)
            + " | overall | cells in paper's CI |")
    sep = "|" + "---|" * (len(PAPER) + 3)
    paper = ("| paper | " + " | ".join(f"{100 * k / n:.1f} % / {PAPER_TIME_S[c]} s"
                                       for c, (k, n) in PAPER.items())
             + " | 81.5 % / 26 s | — |")
    out = ["success / mean time per Table II cell; last column: cells whose success rate lies "
           "inside the Wilson 95 % interval of the paper's own counts.", ""]
    for repeats in args.repeats:
        out += [f"### {81 * repeats} trials (--repeats {repeats})", "", head, sep, paper]
        runs = {"ideal": ("loco", "ideal"), "ardusub": ("loco", "ardusub")}
        if repeats == min(args.repeats):
            for label, changes in ABLATIONS.items():
                name = label.split(" (")[0].replace(" ", "_").replace(",", "")
                runs[f"ardusub, {label}"] = (profile_with(
                    changes, args.out / "profiles" / f"{name}.toml"), "ardusub")
        for label, (vehicle, actuation) in runs.items():
            folder = args.out / f"r{repeats}-{label.replace(' ', '_').replace(',', '')}"
            res = run_experiment("pool", config, folder, repeats=repeats, workers=args.workers,
                                 progress=False, figures=False, vehicle=vehicle,
                                 actuation=actuation)
            assert res.summary is not None
            out.append(row(label, res.summary))
        out.append("")
    print("\n".join(out))


if __name__ == "__main__":
    main()
