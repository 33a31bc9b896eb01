"""The report of an experiment made of parts: a summary, a table and a figure by part."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from adroc.experiments.rules import FAILURE_TYPES
from adroc.experiments.summary import CLOSE_PASS_M, summarize
from adroc.experiments.trials import AFTER_CONCLUDE_S
from adroc.experiments.variants import Part


def parts_summary(rows: Sequence[dict[str, str]], parts: Sequence[Part]) -> dict[str, Any]:
    """Per part, in the parts' order: the pool summary of its trials and its description."""
    out: dict[str, Any] = {}
    for part in parts:
        sub = [r for r in rows if r["experiment"] == part.name]
        if sub:
            out[part.name] = {**summarize(sub), "description": part.description}
    return out


def _ci(agg: dict[str, Any]) -> str:
    lo, hi = agg["ci95"]
    return f"{100 * agg['success_rate']:.1f} % ({100 * lo:.0f}–{100 * hi:.0f} %)"


def parts_table(summary: dict[str, Any], *, title: str, seeds: str) -> str:
    """Success (Wilson 95 %), mean time and failures by part; then by part and distance."""
    lines = [f"# {title}", "", f"Seeds: {seeds}. Wilson 95 % intervals.", "",
             "| part | what changes | success (95 % CI) | n | mean time | closest approach "
             f"| with the {AFTER_CONCLUDE_S:g} s after CONCLUDE (trials < {CLOSE_PASS_M} m) "
             "| thruster taken as failed (trials) |",
             "|---|---|---|---|---|---|---|---|"]
    for name, s in summary["parts"].items():
        o = s["overall"]
        t, close = o["mean_time_s"], o["closest_approach_m"]
        after = o.get("closest_approach_after_conclude_m")
        lines.append(f"| {name} | {s['description']} | {_ci(o)} | {o['n']} | "
                     f"{'—' if t is None else f'{t:.0f} s'} | "
                     f"{'—' if close is None else f'{close:.2f} m'} | "
                     + ("—" if after is None else
                        f"{after:.2f} m ({o['trials_closer_than_0_5_m_after_conclude']})")
                     + f" | {o.get('trials_thruster_fault_taken', '—')} |")
    lines += ["", "| part | " + " | ".join(f.replace("_", " ") for f in FAILURE_TYPES) + " |",
              "|---|" + "---|" * len(FAILURE_TYPES)]
    for name, s in summary["parts"].items():
        lines.append(f"| {name} | " + " | ".join(str(s["failures"][f]) for f in FAILURE_TYPES)
                     + " |")
    distances = sorted({d for s in summary["parts"].values() for d in s["by_distance"]},
                       key=float)
    lines += ["", "| part | " + " | ".join(f"{d} m" for d in distances) + " |",
              "|---|" + "---|" * len(distances)]
    for name, s in summary["parts"].items():
        cells = [_ci(s["by_distance"][d]) if d in s["by_distance"] else "—" for d in distances]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def parts_figure(summary: dict[str, Any], path: Path, *, title: str) -> dict[str, Any]:
    """Success rate by part with Wilson 95 % intervals; returns the bars drawn."""
    from adroc.viz.sim_plots import DPI, pyplot

    plt = pyplot()
    names = list(summary["parts"])
    bars = []
    for name in names:
        o = summary["parts"][name]["overall"]
        lo, hi = o["ci95"]
        bars.append({"part": name, "rate": o["success_rate"], "ci95": [lo, hi], "n": o["n"]})
    fig, ax = plt.subplots(figsize=(max(6.0, 1.2 * len(names) + 2.0), 4.2))
    xs = range(len(bars))
    rates = [b["rate"] for b in bars]
    err = [[b["rate"] - b["ci95"][0] for b in bars], [b["ci95"][1] - b["rate"] for b in bars]]
    ax.bar(xs, rates, 0.6, color="tab:blue", yerr=err, capsize=4)
    for x, b in zip(xs, bars, strict=True):
        ax.text(x, 0.02, f"{100 * b['rate']:.0f} %", ha="center", color="white", fontsize=9)
    ax.set_xticks(list(xs), [f"{b['part'].replace('_', ' ')}\nn = {b['n']}" for b in bars])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (Wilson 95 % interval)")
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return {"bars": bars}
