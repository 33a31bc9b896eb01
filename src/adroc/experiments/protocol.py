"""The paper's experimental protocols as lists of trial specifications (§V-B, §V-D).

Pool protocol: 9 divers with shoulder widths spanning 33-48 cm, 6 in the clear
pool and 3 in the cloudy pool; initial distances 3, 6, 9 m; initial angles 0°,
45°, 90°; 2 trials per condition: 162 trials.

Limitation experiments (§V-D): scuba gear (one diver from the main trials),
the adversarial push (start at 0°, yaw pushed 20-40° during APPROACH) and long
range (12 and 15 m).

Every trial has a seed derived from the experiment seed and the trial's
identity alone, so results do not depend on worker count or order.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Diver:
    """A protocol participant."""

    diver_id: str
    shoulder_width_m: float
    pool: str


def pool_divers() -> tuple[Diver, ...]:
    """Nine divers, widths evenly spanning 0.33-0.48 m; every third one in the cloudy pool.

    The paper gives only the range.  Interleaving puts narrow, middle and wide
    divers in both pools, so pool and width are not confounded.
    """
    import numpy as np  # here, not at import: `adroc --help` reads POOL_REPEATS without numpy

    widths = np.linspace(0.33, 0.48, 9)
    return tuple(
        Diver(f"D{i + 1}", round(float(w), 4), "cloudy" if i % 3 == 1 else "clear")
        for i, w in enumerate(widths)
    )


DISTANCES_M = (3.0, 6.0, 9.0)
ANGLES_DEG = (0.0, 45.0, 90.0)


@dataclass(frozen=True, slots=True)
class TrialSpec:
    """One trial: who, where, from where, which repeat, which disturbance."""

    experiment: str
    diver_id: str
    shoulder_width_m: float
    pool: str
    distance_m: float
    angle_deg: float
    repeat: int
    scuba: bool = False
    push_deg: float = 0.0
    """Yaw push during APPROACH [deg]; 0 for none."""

    @property
    def key(self) -> str:
        """A stable identity, used for seeds and for resuming."""
        return (
            f"{self.experiment}/{self.diver_id}/{self.pool}/d{self.distance_m:g}"
            f"/a{self.angle_deg:g}/r{self.repeat}/s{int(self.scuba)}/p{self.push_deg:g}"
        )

    def seed(self, experiment_seed: int) -> int:
        """The trial's seed: from the experiment seed and the trial key only."""
        import numpy as np

        crc = zlib.crc32(self.key.encode())
        ss = np.random.SeedSequence(entropy=experiment_seed, spawn_key=(crc,))
        return int(ss.generate_state(1, dtype=np.uint32)[0])


POOL_REPEATS = 2
"""Trials per condition in the paper's pool protocol (§V-B: two per condition)."""


def pool_protocol(repeats: int = POOL_REPEATS) -> list[TrialSpec]:
    """The 162-trial pool protocol (with ``repeats`` trials per condition, 2 in the paper)."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}")
    return [
        TrialSpec("pool", d.diver_id, d.shoulder_width_m, d.pool, dist, ang, r)
        for d in pool_divers()
        for dist in DISTANCES_M
        for ang in ANGLES_DEG
        for r in range(repeats)
    ]


LIMIT_PUSHES_DEG = (20.0, 30.0, 40.0)
LIMIT_LONG_RANGE_M = (12.0, 15.0)


def limits_protocol(repeats: int = 2) -> list[TrialSpec]:
    """The §V-D limitation experiments.

    * ``scuba``: one middle-width clear-pool diver in scuba gear, every main condition, and
      ``scuba_baseline``: the same diver and conditions without the gear, to compare with;
    * ``push``: every clear-pool diver at 3, 6, 9 m from 0°, pushed 20°, 30° or 40°;
    * ``long_range``: every clear-pool diver at 12 and 15 m, from 0°, 45° and 90°.
    """
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}")
    clear = [d for d in pool_divers() if d.pool == "clear"]
    middle = clear[len(clear) // 2]
    specs: list[TrialSpec] = []
    for dist in DISTANCES_M:
        for ang in ANGLES_DEG:
            for r in range(repeats):
                for gear, part in ((True, "scuba"), (False, "scuba_baseline")):
                    specs.append(TrialSpec(part, middle.diver_id, middle.shoulder_width_m,
                                           "clear", dist, ang, r, scuba=gear))
    for d in clear:
        for dist in DISTANCES_M:
            for push in LIMIT_PUSHES_DEG:
                for r in range(repeats):
                    specs.append(TrialSpec("push", d.diver_id, d.shoulder_width_m, "clear",
                                           dist, 0.0, r, push_deg=push))
        for dist in LIMIT_LONG_RANGE_M:
            for ang in ANGLES_DEG:
                for r in range(repeats):
                    specs.append(TrialSpec("long_range", d.diver_id, d.shoulder_width_m,
                                           "clear", dist, ang, r))
    return specs
