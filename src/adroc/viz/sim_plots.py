"""Figures of a simulated run (matplotlib).

A Fig. 4-style timeline, a top-down trajectory, and an animation of the camera
view with the paper's DRP visualisation.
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


def _state_bands(ax: Any, t: np.ndarray, states: Sequence[str]) -> None:
    if not len(t):
        return
    start = 0
    for i in range(1, len(states) + 1):
        if i == len(states) or states[i] != states[start]:
            end_t = t[i] if i < len(states) else t[-1]
            ax.axvspan(t[start], end_t, color=STATE_COLOURS.get(states[start], "#eeeeee"),
                       alpha=0.6, lw=0)
            start = i


def timeline_figure(
    log: RunLogLike, path: Path, *, width_px: int, height_px: int, title: str = ""
) -> None:
    """PD error, target-point errors and state bands over time, as in the paper's Fig. 4."""
    plt = pyplot()
    t = log.column("time_s")
    pd = log.column("drp_pseudo_distance")
    tx, ty = log.column("drp_target_x"), log.column("drp_target_y")
    states = log.text_column("state")
    src = log.text_column("drp_pd_source")
    width, height = float(width_px), float(height_px)
    fig, axes = plt.subplots(3, 1, figsize=(9, 6.5), sharex=True)
    for ax in axes:
        _state_bands(ax, t, states)
        ax.axhline(0.0, color="k", lw=0.6)
    pose = np.array([s == "pose" for s in src])
    box = np.array([s == "box" for s in src])
    axes[0].plot(t[pose], 1 - pd[pose], ".", ms=2.5, color="tab:blue", label="pose PD")
    axes[0].plot(t[box], 1 - pd[box], ".", ms=2.5, color="tab:red", label="box PD")
    axes[0].set_ylabel("PD error (1 − PD)")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].plot(t, (tx - width / 2) / width, ".", ms=2.5, color="tab:purple")
    axes[1].set_ylabel("yaw error")
    axes[2].plot(t, (ty - height / 2) / height, ".", ms=2.5, color="tab:green")
    axes[2].set_ylabel("pitch error")
    axes[2].set_xlabel("time [s]")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, alpha=0.6) for c in STATE_COLOURS.values()]
    fig.legend(handles, list(STATE_COLOURS), loc="upper center", ncol=4, fontsize=8,
               frameon=False, bbox_to_anchor=(0.5, 0.995))
    if title:
        axes[0].set_title(title, fontsize=9, pad=18)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def trajectory_figure(
    log: RunLogLike, path: Path, *, ideal_distance_m: float, title: str = ""
) -> None:
    """Top-down view (east right, north up): vehicle path and heading, diver and ideal ring."""
    plt = pyplot()
    x, y, yaw = log.column("x_m"), log.column("y_m"), log.column("yaw_rad")
    dx, dy = log.column("diver_x_m"), log.column("diver_y_m")
    dpsi = log.column("diver_heading_rad")
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(y, x, "-", color="tab:blue", lw=1.2, label="vehicle")
    step = max(1, len(x) // 25)
    ax.quiver(y[::step], x[::step], np.sin(yaw[::step]), np.cos(yaw[::step]), color="tab:blue",
              scale=25, width=0.004, alpha=0.7)
    ax.plot(dy, dx, "-", color="tab:orange", lw=1.0, label="diver")
    if len(dx):
        ax.quiver([dy[-1]], [dx[-1]], [math.sin(dpsi[-1])], [math.cos(dpsi[-1])],
                  color="tab:orange", scale=12, width=0.008)
        ring = plt.Circle((dy[-1], dx[-1]), ideal_distance_m, fill=False, ls="--", color="grey",
                          label=f"ideal distance {ideal_distance_m:.2f} m")
        ax.add_patch(ring)
        ax.plot([y[0]], [x[0]], "o", color="tab:blue", ms=6, label="start")
        ax.plot([y[-1]], [x[-1]], "s", color="tab:blue", ms=6, label="end")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


SKELETON = (
    ("head", "neck"), ("neck", "left_shoulder"), ("neck", "right_shoulder"),
    ("left_shoulder", "left_elbow"), ("left_elbow", "left_wrist"),
    ("right_shoulder", "right_elbow"), ("right_elbow", "right_wrist"),
    ("left_shoulder", "left_hip"), ("right_shoulder", "right_hip"), ("left_hip", "right_hip"),
    ("left_hip", "left_knee"), ("left_knee", "left_ankle"),
    ("right_hip", "right_knee"), ("right_knee", "right_ankle"),
)


def camera_animation(
    frames: Sequence[ViewFrameLike],
    path: Path,
    *,
    width_px: int,
    height_px: int,
    keypoint_names: Sequence[str],
    fps: float = 10.0,
) -> None:
    """An animated GIF of the camera view: diver skeleton, box, shoulders, DRP circle, state."""
    plt = pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter

    index = {n: i for i, n in enumerate(keypoint_names)}
    bones = [(index[a], index[b]) for a, b in SKELETON if a in index and b in index]
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=60)
    fig.subplots_adjust(0, 0, 1, 1)

    def draw(k: int) -> list[Any]:
        ax.clear()
        ax.set_xlim(0, width_px)
        ax.set_ylim(height_px, 0)
        ax.set_facecolor("#0b3d5c")
        ax.set_xticks([])
        ax.set_yticks([])
        f = frames[k]
        uv = f.keypoints_uv
        for a, b in bones:
            ax.plot(uv[[a, b], 0], uv[[a, b], 1], "-", color="#e8e8e8", lw=2)
        if f.box is not None:
            x0, y0, x1, y1 = f.box
            ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, color="yellow"))
        if f.shoulders is not None:
            ax.plot(f.shoulders[0::2], f.shoulders[1::2], "o", color="magenta", ms=6)
        ideal = ideal_circle(width_px, height_px)
        ax.add_patch(plt.Circle((ideal.x_px, ideal.y_px), ideal.radius_px, fill=False, ls=":",
                                color="white", alpha=0.6))  # fmt: skip
        if f.drp is not None:
            tx, ty, pd = f.drp
            r = drp_radius_px(pd, width_px)
            ax.add_patch(plt.Circle((tx, ty), r, fill=False, color="lime", lw=2))
            ax.plot([tx], [ty], "+", color="lime", ms=10)
        s, yv, p = f.command
        ax.text(8, 20, f"t={f.time_s:5.1f}s  {f.state}", color="white", fontsize=12)
        ax.text(8, height_px - 12, f"surge {s:+.2f}  yaw {yv:+.2f}  pitch {p:+.2f}",
                color="white", fontsize=11)
        return []

    anim = FuncAnimation(fig, draw, frames=len(frames), blit=False)
    anim.save(str(path), writer=PillowWriter(fps=round(fps)))
    plt.close(fig)
