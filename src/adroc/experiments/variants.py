"""Experiments made of parts that change the pool protocol's setting: moving divers, faults.

Each part is the pool protocol (9 divers x 3 distances x 3 angles x repeats) with
one change to every trial's :class:`~adroc.sim.scenario.Scenario`: the diver's
motion, a perception fault, a thruster failure, a current, a push.  A part is
data (:class:`Part`): the scenario fields it sets and, for a perception fault,
the perception-profile values it overrides.  Those values are written into a
derived profile file in the output folder (``profiles/``) that inherits the
bundled one (``base = "clear"``), named by the hash of its text so that no run
ever overwrites another's; the run manifest records the parts themselves, so a
resume with other fault values is refused.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from adroc.experiments.manifest import write_atomic
from adroc.experiments.protocol import TrialSpec, pool_protocol


@dataclass(frozen=True)
class Part:
    """One part of an experiment: what it changes in each pool-protocol trial."""

    name: str
    description: str
    scenario: Mapping[str, Any] = field(default_factory=dict)
    """Scenario fields set in every trial of the part (e.g. ``diver_motion``)."""
    perception: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    """Perception-profile values overridden, by section (``detector``, ``pose``, ``lag``)."""
    push_deg: float = 0.0
    """A yaw push during APPROACH [deg] (part of the trial's identity, as in ``limits``)."""

    def record(self) -> dict[str, Any]:
        """The part as plain JSON data (tuples as lists), for the run manifest."""
        data = {"description": self.description, "scenario": dict(self.scenario),
                "perception": {k: dict(v) for k, v in self.perception.items()},
                "push_deg": self.push_deg}
        return dict(json.loads(json.dumps(data)))


DRIFT_SPEED_M_S = 0.1
"""A slow sideways drift [m/s] (assumption: a diver letting the water carry them)."""
SWIM_SPEED_M_S = 0.2
"""A slow swim [m/s] (assumption: the low end of :class:`~adroc.sim.diver.SwimTo`'s 0.2-0.5 m/s)."""

MOVING_PARTS: tuple[Part, ...] = (
    Part("hover", "the pool protocol's diver: holds station, drifting slowly (baseline)"),
    Part("turn", "turns in place 60° either way and back, 4 s pauses",
         {"diver_motion": "turn"}),
    Part("drift", f"drifts sideways 4 m across the view at {DRIFT_SPEED_M_S} m/s, facing the robot",
         {"diver_motion": "drift", "diver_speed_m_s": DRIFT_SPEED_M_S}),
    Part("swim", f"turns and swims 4 m across the view at {SWIM_SPEED_M_S} m/s",
         {"diver_motion": "swim", "diver_speed_m_s": SWIM_SPEED_M_S}),
)

THRUSTER_FAILURE_INDEX = 0
"""The thruster that fails: the profile's first (LoCO: rear port; BlueROV2: front right)."""
THRUSTER_FAILURE_TIME_S = 3.0
"""When it fails [s of world time]: 2 s after ADROC starts (the warm-up is 1 s)."""
CURRENT_M_S = 0.2
PUSH_DEG = 40.0

FAULT_PARTS: tuple[Part, ...] = (
    Part("none", "no fault (baseline)"),
    Part("dropout_bursts", "perception stalls 0.5-1.5 s, about one every 10 s",
         perception={"lag": {"stall_rate_per_s": 0.1, "stall_min_s": 0.5, "stall_max_s": 1.5}}),
    Part("lag_spikes", "5 % of frames arrive 0.5 s late",
         perception={"lag": {"spike_probability": 0.05, "spike_min_s": 0.5,
                             "spike_max_s": 0.5}}),
    Part("false_positives", "false-positive storm: on average one spurious box in every frame",
         perception={"detector": {"false_positives_per_frame": 1.0}}),
    Part("thruster_failure", f"thruster {THRUSTER_FAILURE_INDEX} fails 2 s after the start",
         {"thruster_failure": THRUSTER_FAILURE_INDEX,
          "thruster_failure_time_s": THRUSTER_FAILURE_TIME_S}),
    Part("current", f"a {CURRENT_M_S} m/s cross current (to the east)",
         {"current_ned_m_s": (0.0, CURRENT_M_S, 0.0)}),
    Part("push", f"a {PUSH_DEG:g}° yaw push during APPROACH", push_deg=PUSH_DEG),
)
"""Fault values are assumptions sized to be clearly worse than the bundled profiles'
(stalls 0.2-0.6 s every ~30 s; 2 % of frames 0.15-0.4 s late; 0.01 spurious boxes a frame)."""

EXPERIMENT_PARTS: dict[str, tuple[Part, ...]] = {"moving": MOVING_PARTS, "faults": FAULT_PARTS}


def parts_protocol(parts: Sequence[Part], repeats: int = 2) -> list[TrialSpec]:
    """The pool protocol once per part, each trial's ``experiment`` the part's name."""
    specs = []
    for part in parts:
        for s in pool_protocol(repeats):
            specs.append(TrialSpec(part.name, s.diver_id, s.shoulder_width_m, s.pool,
                                   s.distance_m, s.angle_deg, s.repeat,
                                   push_deg=part.push_deg))
    return specs


def derived_profile_text(base: str, overrides: Mapping[str, Mapping[str, float]]) -> str:
    """A perception profile that inherits ``base`` (a bundled name) and overrides some values."""
    lines = [f'preset = "{base}"']
    for section, values in sorted(overrides.items()):
        lines += ["", f"[{section}]"]
        lines += [f"{key} = {float(value)!r}" for key, value in sorted(values.items())]
    return "\n".join(lines) + "\n"


def _write_named(folder: Path, stem: str, text: str) -> Path:
    """Write ``text`` to ``folder/<stem>-<hash of text>.toml`` unless it is there; its path."""
    digest = hashlib.sha256(text.encode()).hexdigest()[:12]
    path = folder / f"{stem}-{digest}.toml"
    if not path.exists():
        write_atomic(path, text)
    return path


def write_derived_profiles(parts: Sequence[Part], pools: Sequence[str], out_dir: Path
                           ) -> dict[str, dict[str, str]]:
    """Write each perception-fault part's profiles; return part -> pool -> water file path.

    For each pool, a perception profile inherits the pool's own (the water profile names
    it) with the part's values laid over it, and a water profile inherits the pool and
    names that perception file. A file is named by its part, its base pool and the hash
    of its text, so a file once written is never changed (another run's values get
    another name).
    """
    from adroc.sim.water import load_water_profile

    folder = out_dir / "profiles"
    paths: dict[str, dict[str, str]] = {}
    for part in parts:
        if not part.perception:
            continue
        folder.mkdir(parents=True, exist_ok=True)
        for pool in pools:
            base = load_water_profile(pool).perception
            perception = _write_named(folder, f"{part.name}-{pool}-perception",
                                      derived_profile_text(base, part.perception))
            water = _write_named(folder, f"{part.name}-{pool}",
                                 f'preset = "{pool}"\nperception = "{perception.name}"\n')
            paths.setdefault(part.name, {})[pool] = str(water.resolve())
    return paths


def scenario_changes(parts: Sequence[Part], profile_paths: Mapping[str, Mapping[str, str]]
                     ) -> dict[str, dict[str, Any]]:
    """Per part, the scenario fields to set (``pool``: a mapping from the trial's pool)."""
    out: dict[str, dict[str, Any]] = {}
    for part in parts:
        changes = dict(part.scenario)
        if part.name in profile_paths:
            changes["pool"] = dict(profile_paths[part.name])
        if changes:
            out[part.name] = changes
    return out

