"""Figures of an experiment: success beside the paper's, time distributions."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from adroc.experiments.summary import PAPER_TABLE
from adroc.viz.sim_plots import pyplot

GROUPS = (
    ("by_distance", ("3", "6", "9"), "initial distance [m]"),
    ("by_angle", ("0", "45", "90"), "initial angle [deg]"),
    ("by_pool", ("clear", "cloudy"), "pool"),
)


def success_figure(summary: dict[str, Any], path: Path, *, label: str = "simulation") -> None:
    """Success rate by distance, angle and pool: ours (with Wilson 95 % CI) beside the paper's."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6), sharey=True)
    for ax, (section, keys, xlabel) in zip(axes, GROUPS, strict=True):
        xs = range(len(keys))
        paper = [PAPER_TABLE[section][k][0] for k in keys]
        ours = [summary[section].get(k, {}).get("success_rate") or 0.0 for k in keys]
        lo = [summary[section].get(k, {}).get("ci95", [0, 0])[0] for k in keys]
        hi = [summary[section].get(k, {}).get("ci95", [0, 0])[1] for k in keys]
        ax.bar([x - 0.2 for x in xs], paper, 0.4, color="#9e9e9e", label="paper (pool)")
        ax.bar([x + 0.2 for x in xs], ours, 0.4, color="tab:blue", label=label,
               yerr=[[o - a for o, a in zip(ours, lo, strict=True)],
                     [b - o for o, b in zip(ours, hi, strict=True)]], capsize=3)
        ax.set_xticks(list(xs), keys)
        ax.set_xlabel(xlabel)
        ax.set_ylim(0, 1.05)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("success rate")
    axes[0].legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def time_figure(rows: Sequence[dict[str, Any]], path: Path) -> None:
    """Distributions of trial time and of time / physical lower bound, by initial distance."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    dists = sorted({float(r["distance_m"]) for r in rows})
    for ax, col, ylabel in ((axes[0], "time_s", "trial time [s]"),
                            (axes[1], "time_ratio_to_bound", "time / lower bound")):
        data = [[float(r[col]) for r in rows if float(r["distance_m"]) == d] for d in dists]
        ax.boxplot(data, tick_labels=[f"{d:g} m" for d in dists], showmeans=True)
        for i, vals in enumerate(data):
            ok = [float(r["success"]) for r in rows if float(r["distance_m"]) == dists[i]]
            ax.scatter([i + 1 + 0.25] * len(vals), vals, s=6,
                       c=["tab:green" if s else "tab:red" for s in ok], alpha=0.6)
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)
    if dists and all(str(int(d)) in PAPER_TABLE["by_distance"] for d in dists):
        axes[0].plot(range(1, len(dists) + 1),
                     [PAPER_TABLE["by_distance"][str(int(d))][1] for d in dists],
                     "D", color="#555555", label="paper mean")
        axes[0].legend(fontsize=8)
    fig.suptitle("green: success, red: failure", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
