"""Figures of an experiment: success beside the paper's, trial times.

Each function draws its figure and returns the data it drew (a JSON-able
dict), so tests check what a figure shows without comparing pixels.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from adroc.experiments.summary import PAPER_TABLE, wilson_interval
from adroc.viz.sim_plots import DPI, pyplot

GROUPS = (
    ("by_distance", ("3", "6", "9"), "initial distance [m]"),
    ("by_angle", ("0", "45", "90"), "initial angle [deg]"),
    ("by_pool", ("clear", "cloudy"), "pool"),
)
PAPER_N: dict[str, dict[str, int]] = {
    "by_distance": {"3": 54, "6": 54, "9": 54},
    "by_angle": {"0": 54, "45": 54, "90": 54},
    "by_pool": {"clear": 108, "cloudy": 54},
}
"""Trials behind each of the paper's rates (§V-B: 6 clear-pool and 3 cloudy-pool divers,
18 trials each; 54 per distance and per angle; docs/sources.md#paper-trial-counts)."""

SIM_COLOUR, PAPER_COLOUR = "tab:blue", "#8c8c8c"
SUCCESS_MARK, FAILURE_MARK = "tab:blue", "tab:red"


def paper_interval(section: str, key: str) -> tuple[float, float, int]:
    """The Wilson 95 % interval of the paper's rate for one group, and its n."""
    n = PAPER_N[section][key]
    k = round(PAPER_TABLE[section][key][0] * n)
    lo, hi = wilson_interval(k, n)
    return lo, hi, n


def success_figure(summary: dict[str, Any], path: Path, *, label: str = "simulation"
                   ) -> dict[str, Any]:
    """Success rate by distance, angle and pool: ours beside the paper's, both with Wilson 95 %.

    ``label`` names our bars (e.g. ``simulation, preset 'paper'``).  Returns the bars drawn.
    """
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(11, 4.2), sharey=True)
    drawn: dict[str, Any] = {"label": label, "groups": {}}
    for ax, (section, keys, xlabel) in zip(axes, GROUPS, strict=True):
        bars = []
        for x, key in enumerate(keys):
            ours = summary[section].get(key, {})
            rate, (lo, hi), n = ours.get("success_rate") or 0.0, ours.get("ci95", [0, 0]), \
                ours.get("n", 0)
            p_rate = PAPER_TABLE[section][key][0]
            p_lo, p_hi, p_n = paper_interval(section, key)
            ax.bar(x - 0.2, p_rate, 0.4, color=PAPER_COLOUR,
                   yerr=[[p_rate - p_lo], [p_hi - p_rate]], capsize=3)
            ax.bar(x + 0.2, rate, 0.4, color=SIM_COLOUR, yerr=[[rate - lo], [hi - rate]],
                   capsize=3)
            bars.append({"key": key, "paper": [p_rate, p_lo, p_hi, p_n],
                         "ours": [rate, lo, hi, n]})
        drawn["groups"][section] = bars
        ax.set_xticks(range(len(keys)), [f"{k}\nn = {b['paper'][3]} / {b['ours'][3]}"
                                         for k, b in zip(keys, bars, strict=True)])
        ax.set_xlabel(xlabel)
        ax.set_ylim(0, 1.05)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("success rate (Wilson 95 % interval)")
    handles = [plt.Rectangle((0, 0), 1, 1, color=PAPER_COLOUR),
               plt.Rectangle((0, 0), 1, 1, color=SIM_COLOUR)]
    fig.legend(handles, ["paper: real pool trials (Table II)", label], loc="upper center",
               ncol=2, fontsize=9, frameon=False, bbox_to_anchor=(0.5, 0.93))
    fig.suptitle("Success rate by initial distance, angle and pool (n = paper / ours)",
                 fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.88))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return drawn


def _categories(rows: Sequence[dict[str, Any]]) -> list[tuple[str, list[dict[str, Any]]]]:
    """Trial groups for the time figure: by distance, or by part and distance (limits)."""
    parts = sorted({str(r.get("experiment", "pool")) for r in rows})
    out: list[tuple[str, list[dict[str, Any]]]] = []
    for part in parts:
        sub = [r for r in rows if str(r.get("experiment", "pool")) == part]
        for d in sorted({float(r["distance_m"]) for r in sub}):
            name = f"{d:g} m" if len(parts) == 1 else f"{part}\n{d:g} m"
            out.append((name, [r for r in sub if float(r["distance_m"]) == d]))
    return out


def _time_groups(cats: list[tuple[str, list[dict[str, Any]]]]) -> list[dict[str, Any]]:
    """Per group: the times and time ratios of its successes and of its failures."""
    out = []
    for name, group in cats:
        ok = [str(r["success"]) in ("1", "True", "true") for r in group]
        entry: dict[str, Any] = {"name": name.replace("\n", " ")}
        for key, col in (("time_s", "time_s"), ("ratio", "time_ratio_to_bound")):
            entry[key] = {"success": [float(r[col]) for r, s in zip(group, ok, strict=True) if s],
                          "failure": [float(r[col]) for r, s in zip(group, ok, strict=True)
                                      if not s]}
        out.append(entry)
    return out


def _time_panel(ax: Any, groups: list[dict[str, Any]], key: str, labels: list[str]) -> None:
    xs = list(range(1, len(groups) + 1))
    ok = [g[key]["success"] for g in groups]
    ax.boxplot([v if v else [float("nan")] for v in ok], positions=xs, widths=0.5,
               showfliers=False, showmeans=True, medianprops={"color": "black"},
               meanprops={"marker": "D", "markerfacecolor": "white",
                          "markeredgecolor": "black", "markersize": 5})
    for x, g in zip(xs, groups, strict=True):
        ax.scatter([x - 0.05] * len(g[key]["success"]), g[key]["success"], s=7,
                   color=SUCCESS_MARK, alpha=0.5, lw=0)
        ax.scatter([x + 0.38] * len(g[key]["failure"]), g[key]["failure"], s=22, marker="x",
                   color=FAILURE_MARK)
    ax.set_xticks(xs, labels)
    ax.set_xlim(0.4, len(groups) + 0.7)
    ax.grid(axis="y", alpha=0.3)


def time_figure(rows: Sequence[dict[str, Any]], path: Path, *, title: str = "Trial times"
                ) -> dict[str, Any]:
    """Times of the successful trials (boxes), and of the failures beside them (crosses).

    Left: time to CONCLUDE (a failure: to its end) [s]; right: that time over the physical
    lower bound.  With several parts (the limits experiment) each part has its own groups.
    Returns the values drawn per group.
    """
    plt = pyplot()
    cats = _categories(rows)
    groups = _time_groups(cats)
    labels = [c[0].replace("_", " ") for c in cats]
    several_parts = any("\n" in name for name in labels)
    if several_parts:  # many groups: one panel above the other, each the full width
        fig, axes = plt.subplots(2, 1, figsize=(max(10.0, 1.05 * len(cats) + 1.5), 8.4))
    else:
        fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.6))
    _time_panel(axes[0], groups, "time_s", labels)
    _time_panel(axes[1], groups, "ratio", labels)
    axes[0].set_ylabel("time to CONCLUDE (failures: to their end) [s]")
    axes[1].set_ylabel("time / physical lower bound")
    axes[1].axhline(1.0, color="grey", lw=0.8, ls=":")
    for ax in axes:
        ax.set_xlabel("part, initial distance" if several_parts else "initial distance")
    drawn: dict[str, Any] = {"groups": groups}
    paper = [PAPER_TABLE["by_distance"].get(name.replace(" m", "")) for name in labels]
    if not several_parts and all(p is not None for p in paper):
        drawn["paper_mean_s"] = [p[1] for p in paper if p is not None]
        axes[0].plot(range(1, len(labels) + 1), drawn["paper_mean_s"], "s", color=PAPER_COLOUR,
                     ms=7)
    handles = [
        plt.Line2D([], [], color=SUCCESS_MARK, marker="o", lw=0, ms=4, label="successful trial"),
        plt.Line2D([], [], color=FAILURE_MARK, marker="x", lw=0,
                   label="failed trial (not in the box)"),
        plt.Line2D([], [], color="black", lw=1,
                   label="box: median and quartiles of the successes; whiskers: 1.5 IQR"),
        plt.Line2D([], [], color="black", marker="D", markerfacecolor="white", lw=0,
                   label="mean of the successes"),
    ]
    if "paper_mean_s" in drawn:
        handles.append(plt.Line2D([], [], color=PAPER_COLOUR, marker="s", lw=0,
                                  label="paper's mean time (all its trials, §V-C)"))
    fig.legend(handles=handles, loc="upper center", ncol=3, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.935 if several_parts else 0.93))
    fig.suptitle(f"{title}\nlower bound: turn in place at the capped yaw rate, then a straight "
                 "line at the capped top speed", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.875 if several_parts else 0.82))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return drawn
