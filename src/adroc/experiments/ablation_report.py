"""The ablation's table (markdown) and figure (png)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def ablation_table(summary: dict[str, Any]) -> str:
    """One row per run: success (Wilson 95 %), and against the full run the paired effect."""
    meta = summary.get("meta", {})
    lines = [
        f"# Ablation of preset '{meta.get('preset', '?')}' on the pool protocol (simulated)",
        "",
        f"Every run is the same {next(iter(summary['runs'].values()))['n']} trials (experiment "
        f"seed {meta.get('seed', '?')}, vehicle '{meta.get('vehicle', '?')}'), so the "
        "comparison is paired. Effect = full success rate minus this run's (positive: the "
        "addition helps), with a paired bootstrap 95 % interval; discordant pairs: trials only "
        "the full run won / only this run won; p: McNemar's exact test.",
        "",
        "| run | keys reverted to paper | success (95 % CI) | effect of the addition (95 % CI) "
        "| discordant | McNemar p |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in summary["runs"].items():
        lo, hi = r["ci95"]
        cells = [name, ", ".join(f"`{k}`" for k in r["keys"]) or ("all" if name == "paper"
                                                                  else "—"),
                 f"{100 * r['success_rate']:.1f} % ({100 * lo:.0f}–{100 * hi:.0f} %)"]
        v = r.get("vs_full")
        if v is None:
            cells += ["—", "—", "—"]
        else:
            dlo, dhi = v["ci95"]
            cells += [f"{100 * v['difference']:+.1f} pp ({100 * dlo:+.1f} to {100 * dhi:+.1f})",
                      f"{v['full_only']} / {v['this_only']}", f"{v['mcnemar_p']:.3g}"]
        lines.append("| " + " | ".join(cells) + " |")
    for name, why in summary.get("skipped", {}).items():
        lines += ["", f"Not run: without {name}: the configuration is invalid with only these "
                  f"keys reverted ({why})."]
    return "\n".join(lines) + "\n"


def ablation_figure(summary: dict[str, Any], path: Path) -> dict[str, Any]:
    """Left: success by run; right: each addition's paired effect. Returns what was drawn."""
    from adroc.viz.sim_plots import DPI, pyplot

    plt = pyplot()
    names = list(summary["runs"])
    runs = [summary["runs"][n] for n in names]
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, max(3.0, 0.45 * len(names) + 1.6)))
    ys = list(range(len(names)))[::-1]
    rates = [r["success_rate"] for r in runs]
    err = [[r["success_rate"] - r["ci95"][0] for r in runs],
           [r["ci95"][1] - r["success_rate"] for r in runs]]
    ax0.barh(ys, rates, 0.6, xerr=err, capsize=3, color="tab:blue")
    ax0.set_yticks(ys, names)
    ax0.set_xlim(0, 1.05)
    ax0.set_xlabel("success rate (Wilson 95 %)")
    compared = [(n, r["vs_full"]) for n, r in zip(names, runs, strict=True) if "vs_full" in r]
    yc = list(range(len(compared)))[::-1]
    diffs = [100 * v["difference"] for _, v in compared]
    derr = [[100 * (v["difference"] - v["ci95"][0]) for _, v in compared],
            [100 * (v["ci95"][1] - v["difference"]) for _, v in compared]]
    ax1.errorbar(diffs, yc, xerr=derr, fmt="o", color="black", capsize=3)
    ax1.axvline(0.0, color="grey", lw=0.8, ls=":")
    ax1.set_yticks(yc, [f"{n} (p = {v['mcnemar_p']:.2g})" for n, v in compared])
    ax1.set_xlabel("effect [pp]: full minus this run\n(paired bootstrap 95 %)")
    for ax in (ax0, ax1):
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle(f"Ablation of preset '{summary.get('meta', {}).get('preset', '?')}', "
                 "same pool trials in every run", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return {"runs": names, "rates": rates, "effects_pp": diffs}
