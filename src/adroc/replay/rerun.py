"""Re-run the core on a recorded field log, and say where the run diverges.

The log's ``/adroc/perception`` and ``/adroc/core_step`` messages are the
calls the recorded core got, in order (by sequence number); each
``/adroc/config`` starts a new core.  Replaying them into a fresh
:class:`~adroc.core.adroc.Adroc` (the recorded configuration, or another one)
gives, step for step, the command and state it would have produced.  With the
recorded configuration they are bit-identical (the core is deterministic and
the log holds exact float64 copies); with another one, the first step that
differs is the regression's answer.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from adroc._optional import require
from adroc.config import AdrocConfig, config_from_dict
from adroc.core.adroc import Adroc
from adroc.errors import InputError
from adroc.replay.mcap_log import CONFIG, PERCEPTION, STEP
from adroc.types import BoundingBox, Command, Keypoint, PerceptionFrame, Shoulders


@dataclass(frozen=True, slots=True)
class Step:
    """One ``step`` call: its time [s], the command returned, the state after it."""

    time_s: float
    command: Command
    state: str


@dataclass
class RecordedRun:
    """A log's core calls, in order.

    Each event is ``('config', AdrocConfig)``, ``('frame', PerceptionFrame)`` or
    ``('step', Step)``.
    """

    events: list[tuple[str, Any]] = field(default_factory=list)
    topics: dict[str, int] = field(default_factory=dict)

    @property
    def steps(self) -> list[Step]:
        """The recorded steps."""
        return [e for kind, e in self.events if kind == "step"]

    @property
    def configs(self) -> list[AdrocConfig]:
        """The configuration of each run in the log."""
        return [e for kind, e in self.events if kind == "config"]


def _frame(m: Any) -> PerceptionFrame:
    boxes = tuple(BoundingBox(b.x_min, b.y_min, b.x_max, b.y_max, b.confidence, b.label,
                              b.track_id if b.has_track_id else None)
                  for b in m.boxes) if m.detector_ran else None
    shoulders = tuple(
        Shoulders(Keypoint(s.left.x, s.left.y, s.left.confidence),
                  Keypoint(s.right.x, s.right.y, s.right.confidence),
                  s.track_id if s.has_track_id else None)
        for s in m.shoulders) if m.pose_ran else None
    return PerceptionFrame(m.timestamp_s, m.image_width, m.image_height, boxes, shoulders)


def read_run(path: str | Path) -> RecordedRun:
    """The core calls recorded in the MCAP file ``path``."""
    decoder_mod = require("mcap_ros2.decoder", "replay", "MCAP replay (mcap-ros2-support)")
    from mcap.reader import make_reader
    p = Path(path)
    if not p.is_file():
        raise InputError(f"log {str(p)!r} does not exist or is not a file")
    rows: list[tuple[int, str, Any]] = []
    run = RecordedRun()
    try:
        with p.open("rb") as fh:
            reader = make_reader(fh, decoder_factories=[decoder_mod.DecoderFactory()])
            for _, channel, message, decoded in reader.iter_decoded_messages(
                    log_time_order=False):
                topic = channel.topic
                run.topics[topic] = run.topics.get(topic, 0) + 1
                if topic in (CONFIG, PERCEPTION, STEP):
                    rows.append((message.sequence, topic, decoded))
    except InputError:
        raise
    except Exception as exc:  # mcap raises its own errors on a truncated or foreign file
        raise InputError(f"{str(p)!r} is not a readable MCAP log: {exc}") from exc
    rows.sort(key=lambda r: r[0])
    for _, topic, m in rows:
        if topic == CONFIG:
            run.events.append(("config", config_from_dict(json.loads(m.data))))
        elif topic == PERCEPTION:
            received = m.received_s if getattr(m, "has_received_s", False) else None
            run.events.append(("frame", (_frame(m), received)))
        else:
            run.events.append(("step", Step(m.time_s, Command(m.surge, m.yaw, m.pitch),
                                            m.state)))
    if not run.configs:
        raise InputError(f"{str(p)!r} holds no {CONFIG} message: not an adroc log")
    return run


def rerun(run: RecordedRun, config: AdrocConfig | None = None) -> list[Step]:
    """The steps a fresh core makes on the recorded calls (``config`` replaces each run's)."""
    core: Adroc | None = None
    out: list[Step] = []
    for kind, item in run.events:
        if kind == "config":
            core = Adroc(config if config is not None else item)
        elif core is None:
            raise InputError("the log has core calls before its first configuration")
        elif kind == "frame":
            frame, received_s = item
            core.observe(frame, received_s)
        else:
            command = core.step(item.time_s)
            out.append(Step(item.time_s, command, core.state.value))
    return out


@dataclass(frozen=True)
class Comparison:
    """Recorded against replayed steps."""

    steps: int
    identical: int
    first_divergence: int | None
    """Index of the first step whose command or state differs (None: none does)."""

    def describe(self, recorded: list[Step], replayed: list[Step]) -> dict[str, Any]:
        """A JSON-able summary, with the first divergence spelt out."""
        out: dict[str, Any] = {"steps": self.steps, "identical_steps": self.identical,
                               "bit_identical": self.first_divergence is None}
        i = self.first_divergence
        if i is not None:
            a, b = recorded[i], replayed[i]
            out["first_divergence"] = {
                "step": i, "time_s": a.time_s,
                "recorded": {"state": a.state, "surge": a.command.surge, "yaw": a.command.yaw,
                             "pitch": a.command.pitch},
                "replayed": {"state": b.state, "surge": b.command.surge, "yaw": b.command.yaw,
                             "pitch": b.command.pitch},
            }
        return out


def compare(recorded: list[Step], replayed: list[Step]) -> Comparison:
    """Compare step by step: the same command (bit for bit) and the same state."""
    if len(recorded) != len(replayed):
        raise InputError(f"{len(recorded)} recorded steps but {len(replayed)} replayed")
    first: int | None = None
    identical = 0
    for i, (a, b) in enumerate(zip(recorded, replayed, strict=True)):
        if a == b:
            identical += 1
        elif first is None:
            first = i
    return Comparison(len(recorded), identical, first)


def timeline_figure(recorded: list[Step], replayed: list[Step], first: int | None,
                    path: Path, title: str) -> None:
    """Commands and states of both runs over time, the first divergence marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = [s.time_s for s in recorded]
    fig, axes = plt.subplots(4, 1, figsize=(9, 8), sharex=True)
    for ax, axis in zip(axes[:3], ("surge", "yaw", "pitch"), strict=True):
        ax.plot(t, [getattr(s.command, axis) for s in recorded], label="recorded", lw=1.6)
        ax.plot(t, [getattr(s.command, axis) for s in replayed], label="replayed", lw=1.0,
                ls="--")
        ax.set_ylabel(axis)
    states = sorted({s.state for s in recorded} | {s.state for s in replayed})
    index = {s: i for i, s in enumerate(states)}
    axes[3].step(t, [index[s.state] for s in recorded], where="post", label="recorded")
    axes[3].step(t, [index[s.state] for s in replayed], where="post", ls="--", label="replayed")
    axes[3].set_yticks(range(len(states)), states)
    axes[3].set_xlabel("time [s]")
    if first is not None:
        for ax in axes:
            ax.axvline(t[first], color="red", lw=0.8)
        axes[0].set_title(f"{title}: first divergence at t = {t[first]:.3f} s (step {first})")
    else:
        axes[0].set_title(f"{title}: bit-identical")
    axes[0].legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def replay_log(path: str | Path, out_dir: str | Path, config: AdrocConfig | None = None,
               *, figure: bool = True) -> dict[str, Any]:
    """Replay ``path``; write ``replay.json`` (and ``timeline.png``) in ``out_dir``."""
    run = read_run(path)
    recorded = run.steps
    replayed = rerun(run, config)
    comparison = compare(recorded, replayed)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = comparison.describe(recorded, replayed)
    summary.update({
        "log": str(path), "runs": len(run.configs),
        "frames": sum(1 for kind, _ in run.events if kind == "frame"),
        "recorded_config": run.configs[0].name,
        "replay_config": config.name if config is not None else "as recorded",
        "duration_s": (recorded[-1].time_s - recorded[0].time_s) if recorded else 0.0,
        "topics": dict(sorted(run.topics.items())),
    })
    (out / "replay.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    if figure and recorded:
        timeline_figure(recorded, replayed, comparison.first_divergence, out / "timeline.png",
                        Path(path).name)
        summary["figure"] = str(out / "timeline.png")
    if not math.isfinite(summary["duration_s"]):  # pragma: no cover - times are finite
        summary["duration_s"] = None
    return summary
