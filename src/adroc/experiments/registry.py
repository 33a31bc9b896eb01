"""The experiments by name: each one's protocol and how its results are reported.

``adroc experiment NAME`` takes its choices from :data:`EXPERIMENTS`.  An entry
is data: a protocol builder (repeats -> trial specifications), the parts that
change the pool protocol's setting (:mod:`adroc.experiments.variants`), and the
report it writes (``pool``: the paper's Table II; ``limits``: §V-D's table;
``parts``: a table and a figure by part).  ``ablation`` has no protocol of its
own: it runs the pool protocol once per configuration
(:mod:`adroc.experiments.ablation`); ``multi-diver`` has its own runner and report
(:mod:`adroc.experiments.multi_diver_report`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Literal

from adroc.errors import ConfigError
from adroc.experiments.protocol import TrialSpec, limits_protocol, pool_protocol
from adroc.experiments.variants import FAULT_PARTS, MOVING_PARTS, Part, parts_protocol

Report = Literal["pool", "limits", "parts", "ablation", "multi-diver"]


@dataclass(frozen=True)
class ExperimentEntry:
    """One named experiment."""

    name: str
    help: str
    """One line for ``adroc experiment --help``."""
    report: Report
    protocol: Callable[[int], list[TrialSpec]] | None = None
    """repeats -> the trials; None for an experiment made of other runs (ablation)."""
    parts: tuple[Part, ...] = ()


EXPERIMENTS: dict[str, ExperimentEntry] = {
    e.name: e
    for e in (
        ExperimentEntry("pool", "the paper's 162-trial pool protocol (§V-B, Table II)", "pool",
                        pool_protocol),
        ExperimentEntry("limits", "the paper's limitation experiments (§V-D): scuba, push, "
                        "12 and 15 m", "limits", limits_protocol),
        ExperimentEntry("moving", "the pool protocol with a diver who turns, drifts or swims",
                        "parts", partial(parts_protocol, MOVING_PARTS), MOVING_PARTS),
        ExperimentEntry("faults", "the pool protocol under dropout bursts, lag spikes, false "
                        "positives, a thruster failure, a current and a push", "parts",
                        partial(parts_protocol, FAULT_PARTS), FAULT_PARTS),
        ExperimentEntry("ablation", "each addition of a preset switched off in turn, paired on "
                        "the same pool trials (McNemar, bootstrap)", "ablation"),
        ExperimentEntry("multi-diver", "2-3 divers, some crossing; the target approached "
                        "(experiments/multi_diver.py)", "multi-diver"),
    )
}


def experiment_names() -> list[str]:
    """The experiments ``adroc experiment`` offers, in registry order."""
    return list(EXPERIMENTS)


def get_experiment(name: str) -> ExperimentEntry:
    """The entry called ``name``; an unknown name is a ConfigError listing the known ones."""
    try:
        return EXPERIMENTS[name]
    except KeyError:
        raise ConfigError(f"unknown experiment {name!r}; available: "
                          f"{', '.join(EXPERIMENTS)}") from None
