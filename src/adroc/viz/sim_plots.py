"""Figures of a simulated run (matplotlib).

A Fig. 4-style timeline, a top-down trajectory, and an animation of the camera
view with the paper's DRP visualisation.

What the figures read is written as two small Protocols, :class:`RunLogLike` and
:class:`ViewFrameLike`, not as ``adroc.sim.log``'s classes.  The reason is the
house's rule, not an import cycle: ``viz`` sits beside ``sim``, below the rooms
that use both (``experiments``, ``replay``, ``commands``), and may import only
``core`` and the base (tests/test_architecture.py).  Importing the simulator
would make drawing a figure load the simulator's numba kernels.  The Protocols
name the few members drawn; ``tests/sim/test_world.py`` draws real
``adroc.sim.log`` runs through them, and mypy checks that those classes fit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from adroc.errors import DependencyNotInstalled
from adroc.viz.overlay import drp_radius_px, ideal_circle


class RunLogLike(Protocol):
    """A run log: named numeric and text columns (``adroc.sim.log.RunLog`` is one)."""

    def column(self, name: str) -> NDArray[np.float64]:
        """A numeric column."""
        ...

    def text_column(self, name: str) -> list[str]:
        """A text column."""
        ...


class ViewFrameLike(Protocol):
    """One camera-view instant (``adroc.sim.log.ViewFrame`` is one)."""

    time_s: float
    keypoints_uv: NDArray[np.float64]
    box: tuple[float, float, float, float] | None
    shoulders: tuple[float, float, float, float] | None
    drp: tuple[float, float, float] | None
    state: str
    command: tuple[float, float, float]

STATE_COLOURS = {
    "INIT": "#dddddd",
    "SEARCH": "#f4c7a1",
    "APPROACH": "#bcd8ee",
    "CONCLUDE": "#b9e3b0",
}


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend, or DependencyNotInstalled naming the extra."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - matplotlib is in the sim extra
        raise DependencyNotInstalled("matplotlib", "sim") from exc
    return plt


DPI = 150
"""Resolution of every saved figure [dots per inch]."""


def _state_spans(t: np.ndarray, states: Sequence[str]) -> list[tuple[str, float, float]]:
    """(state, start, end) of each stretch of one state in the log."""
    spans: list[tuple[str, float, float]] = []
    start = 0
    for i in range(1, len(states) + 1):
        if i == len(states) or states[i] != states[start]:
            end_t = float(t[i]) if i < len(states) else float(t[-1])
            spans.append((states[start], float(t[start]), end_t))
            start = i
    return spans


def _draw_states(axes: Sequence[Any], spans: list[tuple[str, float, float]]) -> str | None:
    """State bands on every axis; the final state, if it lasts no time, as a labelled line.

    A run stops in the tick it enters CONCLUDE (or its third SEARCH after an APPROACH), so
    that state has no band: a vertical line marks it instead.  Returns that state, if any.
    """
    final = spans[-1] if spans else None
    instant = final is not None and final[2] - final[1] <= 0.0 and len(spans) > 1
    for ax in axes:
        for state, t0, t1 in spans:
            if t1 > t0:
                ax.axvspan(t0, t1, color=STATE_COLOURS.get(state, "#eeeeee"), alpha=0.6, lw=0)
        if instant and final is not None:
            ax.axvline(final[1], color=_EDGE.get(final[0], "k"), lw=2.0)
    if instant and final is not None:
        axes[0].annotate(f"{final[0]} at {final[1]:.1f} s", (final[1], 1.0),
                         xycoords=("data", "axes fraction"), xytext=(-4, -12),
                         textcoords="offset points", ha="right", fontsize=8,
                         color=_EDGE.get(final[0], "k"))
        return final[0]
    return None


_EDGE = {"CONCLUDE": "#2e7d32", "SEARCH": "#d9822b", "APPROACH": "#1f77b4", "INIT": "#777777"}


def timeline_figure(
    log: RunLogLike, path: Path, *, width_px: int, height_px: int, title: str = "",
    ideal_distance_m: float | None = None, tolerance_m: float = 0.5,
) -> dict[str, Any]:
    """True distance, PD error and target-point errors over time with the states (Fig. 4).

    The top panel is the true camera-to-shoulders distance with the ideal distance and the
    ±``tolerance_m`` success band (when ``ideal_distance_m`` is given).  Returns what was
    drawn: the state spans, the states in the legend, the final instant state, the band.
    """
    plt = pyplot()
    t = log.column("time_s")
    pd = log.column("drp_pseudo_distance")
    tx, ty = log.column("drp_target_x"), log.column("drp_target_y")
    states = log.text_column("state")
    src = log.text_column("drp_pd_source")
    width, height = float(width_px), float(height_px)
    fig, axes = plt.subplots(4, 1, figsize=(10.3, 8.2), sharex=True,
                             gridspec_kw={"height_ratios": [1.3, 1, 1, 1]})
    spans = _state_spans(t, states)
    final = _draw_states(axes, spans)
    ax_d = axes[0]
    ax_d.plot(t, log.column("distance_m"), "-", color="black", lw=1.2, label="true distance")
    band = None
    if ideal_distance_m is not None:
        band = [ideal_distance_m - tolerance_m, ideal_distance_m + tolerance_m]
        ax_d.axhspan(band[0], band[1], color="#2e7d32", alpha=0.18, lw=0,
                     label=f"success band: ideal ± {tolerance_m:g} m")
        ax_d.axhline(ideal_distance_m, color="#2e7d32", lw=1, ls="--",
                     label=f"ideal distance {ideal_distance_m:.2f} m")
    ax_d.set_ylabel("camera to shoulders [m]")
    ax_d.set_ylim(bottom=0)
    pose = np.array([s == "pose" for s in src])
    box = np.array([s == "box" for s in src])
    axes[1].plot(t[pose], 1 - pd[pose], ".", ms=2.5, color="tab:blue", label="from the pose")
    axes[1].plot(t[box], 1 - pd[box], ".", ms=2.5, color="tab:red", label="from the box")
    axes[1].set_ylabel("1 − PD\n(0: ideal; > 0: far)")
    axes[2].plot(t, (tx - width / 2) / width, ".", ms=2.5, color="tab:purple")
    axes[2].set_ylabel("yaw error\n[image widths]")
    axes[3].plot(t, (ty - height / 2) / height, ".", ms=2.5, color="tab:green")
    axes[3].set_ylabel("pitch error\n[image heights]")
    axes[3].set_xlabel("time since ADROC started [s]")
    for ax in axes[1:]:
        ax.axhline(0.0, color="k", lw=0.6)
    for ax in axes[:2]:
        ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=7, frameon=False)
    shown = [s for s, t0, t1 in spans if t1 > t0]
    legend_states = [s for s in STATE_COLOURS if s in shown]
    handles = [plt.Rectangle((0, 0), 1, 1, color=STATE_COLOURS[s], alpha=0.6)
               for s in legend_states]
    fig.legend(handles, legend_states, loc="upper center", ncol=4, fontsize=8, frameon=False,
               bbox_to_anchor=(0.45, 0.955), title="state", title_fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return {"spans": spans, "legend_states": legend_states, "final_instant_state": final,
            "band_m": band, "distance_trace": True, "title": title}


def trajectory_figure(
    log: RunLogLike, path: Path, *, ideal_distance_m: float, title: str = ""
) -> dict[str, Any]:
    """Top-down view (east right, north up): vehicle path and heading, diver and ideal ring.

    The first switch to APPROACH and the end state are marked.  Returns the markers drawn.
    """
    plt = pyplot()
    x, y, yaw = log.column("x_m"), log.column("y_m"), log.column("yaw_rad")
    dx, dy = log.column("diver_x_m"), log.column("diver_y_m")
    dpsi = log.column("diver_heading_rad")
    states = log.text_column("state")
    fig, ax = plt.subplots(figsize=(6.4, 6.4))
    ax.plot(y, x, "-", color="tab:blue", lw=1.2, label="vehicle path")
    step = max(1, len(x) // 25)
    ax.quiver(y[::step], x[::step], np.sin(yaw[::step]), np.cos(yaw[::step]), color="tab:blue",
              scale=25, width=0.004, alpha=0.7, label="vehicle heading")
    ax.plot(dy, dx, "-", color="tab:orange", lw=1.0, label="diver path")
    marks: dict[str, Any] = {}
    if len(dx):
        ax.quiver([dy[-1]], [dx[-1]], [math.sin(dpsi[-1])], [math.cos(dpsi[-1])],
                  color="tab:orange", scale=12, width=0.008, label="diver facing")
        ring = plt.Circle((dy[-1], dx[-1]), ideal_distance_m, fill=False, ls="--", color="grey",
                          label=f"ideal distance {ideal_distance_m:.2f} m")
        ax.add_patch(ring)
        ax.plot([y[0]], [x[0]], "o", color="tab:blue", ms=6, label="start")
        switch = next((i for i, s in enumerate(states) if s == "APPROACH"), None)
        if switch is not None and switch > 0 and states[0] != "APPROACH":
            ax.plot([y[switch]], [x[switch]], "^", color="#d9822b", ms=9,
                    label="SEARCH → APPROACH")
            marks["approach_at_s"] = float(log.column("time_s")[switch])
        ax.plot([y[-1]], [x[-1]], "s", color="tab:blue", ms=6, label=f"end ({states[-1]})")
        marks["end_state"] = states[-1]
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    marks["legend"] = [t.get_text() for t in ax.get_legend().get_texts()]
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return marks


SKELETON = (
    ("head", "neck"), ("neck", "left_shoulder"), ("neck", "right_shoulder"),
    ("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
    ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"),
    ("left_shoulder", "left_hip"), ("right_shoulder", "right_hip"), ("left_hip", "right_hip"),
    ("left_hip", "left_knee"), ("left_knee", "left_ankle"),
    ("right_hip", "right_knee"), ("right_knee", "right_ankle"),
)


GIF_LEGEND = (
    ("#e8e8e8", "-", "diver, true pose now"),
    ("yellow", "-", "detector box (delivered)"),
    ("magenta", "o", "shoulders (delivered)"),
    ("lime", "-", "DRP: target point, radius ~ PD"),
    ("white", ":", "where the DRP circle should end"),
)
"""Colour key of the camera-view animation (drawn in every frame)."""
LATENCY_NOTE = ("box and shoulders are the latest frames delivered, 75 / 110 ms after capture"
                " (more in a spike),\ndrawn over the true pose now; the box is the silhouette, "
                "arms and fins included")


def camera_animation(
    frames: Sequence[ViewFrameLike],
    path: Path,
    *,
    width_px: int,
    height_px: int,
    keypoint_names: Sequence[str],
    fps: float = 10.0,
) -> dict[str, Any]:
    """An animated GIF of the camera view: diver skeleton, box, shoulders, DRP circle, state.

    Drawn at the camera's resolution, with a colour key and a note on latency in every
    frame.  Returns the key, the note, the frame count and the size in pixels.
    """
    plt = pyplot()
    from PIL import Image  # Pillow: a dependency of matplotlib

    index = {n: i for i, n in enumerate(keypoint_names)}
    bones = [(index[a], index[b]) for a, b in SKELETON if a in index and b in index]
    dpi = 100
    fig, ax = plt.subplots(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
    fig.subplots_adjust(0, 0, 1, 1)
    ax.set_xlim(0, width_px)
    ax.set_ylim(height_px, 0)
    ax.set_axis_off()
    ax.imshow(_static_layer(plt, width_px, height_px, dpi), extent=(0, width_px, height_px, 0),
              interpolation="nearest", zorder=0)
    # Only what changes is drawn per frame; the static layer (key, note) is drawn once.
    bone_lines = [ax.plot([], [], "-", color="#e8e8e8", lw=2)[0] for _ in bones]
    box = plt.Rectangle((0, 0), 0, 0, fill=False, color="yellow", visible=False)
    ax.add_patch(box)
    (shoulders,) = ax.plot([], [], "o", color="magenta", ms=6)
    drp_circle = plt.Circle((0, 0), 1.0, fill=False, color="lime", lw=2, visible=False)
    ax.add_patch(drp_circle)
    (drp_point,) = ax.plot([], [], "+", color="lime", ms=10)
    clock = ax.text(8, 22, "", color="white", fontsize=12)
    command = ax.text(8, height_px - 12, "", color="white", fontsize=10)
    images = []
    for f in frames:
        uv = f.keypoints_uv
        for line, (a, b) in zip(bone_lines, bones, strict=True):
            line.set_data(uv[[a, b], 0], uv[[a, b], 1])
        box.set_visible(f.box is not None)
        if f.box is not None:
            x0, y0, x1, y1 = f.box
            box.set_bounds(x0, y0, x1 - x0, y1 - y0)
        sh = f.shoulders
        shoulders.set_data(([], []) if sh is None else (sh[0::2], sh[1::2]))
        drp_circle.set_visible(f.drp is not None)
        if f.drp is not None:
            tx, ty, pd = f.drp
            drp_circle.set_center((tx, ty))
            drp_circle.set_radius(drp_radius_px(pd, width_px))
        drp_point.set_data(([], []) if f.drp is None else ([f.drp[0]], [f.drp[1]]))
        s, yv, p = f.command
        clock.set_text(f"t = {f.time_s:5.1f} s  {f.state}")
        command.set_text(f"surge {s:+.2f}  yaw {yv:+.2f}  pitch {p:+.2f}")
        fig.canvas.draw()
        images.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()))
    plt.close(fig)
    if images:
        images[0].save(str(path), save_all=True, append_images=images[1:], loop=0,
                       duration=round(1000 / fps))
    return {"legend": [label for _, _, label in GIF_LEGEND], "latency_note": LATENCY_NOTE,
            "frames": len(frames), "size_px": [width_px, height_px], "fps": round(fps)}


def _static_layer(plt: Any, width_px: int, height_px: int, dpi: int) -> NDArray[np.uint8]:
    """The animation's unchanging layer as an image: water, ideal circle, colour key, note."""
    fig, ax = plt.subplots(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
    fig.subplots_adjust(0, 0, 1, 1)
    ax.set_xlim(0, width_px)
    ax.set_ylim(height_px, 0)
    ax.set_facecolor("#0b3d5c")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)
    ideal = ideal_circle(width_px, height_px)
    ax.add_patch(plt.Circle((ideal.x_px, ideal.y_px), ideal.radius_px, fill=False, ls=":",
                            color="white", alpha=0.6))
    ax.text(8, height_px - 34, LATENCY_NOTE, color="#cfd8dc", fontsize=6.5, va="bottom")
    key = [plt.Line2D([], [], color=c, ls=ls if ls != "o" else "", marker="o" if ls == "o" else "",
                      label=label) for c, ls, label in GIF_LEGEND]
    ax.legend(handles=key, loc="upper right", fontsize=7, framealpha=0.35, facecolor="#0b3d5c",
              labelcolor="white", edgecolor="none")
    fig.canvas.draw()
    layer = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return layer
