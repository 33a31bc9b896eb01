"""Automatic tuning in simulation (``adroc tune``): optuna's TPE over configuration keys.

TPE and optuna: docs/sources.md#plus-exp-statistics.

The objective is the success rate on a *training* set of pool-protocol trials
whose per-trial seeds are disjoint from the evaluation's (``adroc experiment
pool --seed 0``, up to ``--repeats`` :data:`EVALUATION_REPEATS`); an overlap is
refused.  Ties are broken by the mean time of the successes: the score is
``rate - 0.5 / n * mean_time / time_limit``, so time never outweighs one trial.
The study lives in optuna's storage (SQLite by default) and resumes; the
arguments it was made with are stored in it, and a resume with others is refused.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

from adroc._optional import require
from adroc._validate import short_repr
from adroc.config import AdrocConfig, config_to_dict
from adroc.config.files import read_table
from adroc.errors import ConfigError, InputError
from adroc.experiments.manifest import fingerprint, write_atomic
from adroc.experiments.protocol import TrialSpec, pool_protocol
from adroc.experiments.trials import TIME_LIMIT_S, run_trial

EVALUATION_SEED = 0
EVALUATION_REPEATS = 10
"""The evaluation set checked for overlap: ``pool --seed 0`` with up to 10 repeats (810 trials;
its first 162 are the default ``--repeats 2``)."""
FAILED_SCORE = -1.0
"""The score of a candidate whose configuration is invalid (below every real score)."""
ARGUMENTS_ATTR = "adroc_arguments"


@dataclass(frozen=True)
class Dimension:
    """One searched configuration key (dotted) and its range."""

    key: str
    low: float
    high: float
    log: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise ConfigError(f"space {self.key}: needs finite low < high, got "
                              f"{self.low!r}, {self.high!r}")
        if self.log and self.low <= 0:
            raise ConfigError(f"space {self.key}: a log range needs low > 0, got {self.low!r}")


DEFAULT_SPACE: tuple[Dimension, ...] = (
    Dimension("controller.yaw.kp", 0.005, 5.0, log=True),
    Dimension("controller.yaw.kd", 0.0, 1.0),
    Dimension("controller.surge.kp", 0.02, 5.0, log=True),
    Dimension("controller.surge.kd", 0.0, 1.0),
    Dimension("controller.pitch.kp", 0.02, 5.0, log=True),
    Dimension("controller.pitch.kd", 0.0, 1.0),
    Dimension("state_machine.search.yaw", 0.01, 1.0, log=True),
)
"""The controller's gains and the search yaw (commands are fractions of full scale).  The ranges
span three decades: vehicles differ tenfold in how fast one unit of command turns them."""


def _leaf(config: AdrocConfig, key: str) -> Any:
    node: Any = config_to_dict(config)
    for part in key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            raise ConfigError(f"space: {key!r} is not a configuration key")
        node = node[part]
    return node


def check_space(space: Sequence[Dimension], base: AdrocConfig) -> None:
    """Each key names a numeric leaf of the configuration, once."""
    seen = set()
    for d in space:
        value = _leaf(base, d.key)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"space: {d.key!r} is not a number (it is {short_repr(value)})")
        if d.key in seen:
            raise ConfigError(f"space: {d.key!r} is given twice")
        seen.add(d.key)


def load_space(path: Path, base: AdrocConfig) -> tuple[Dimension, ...]:
    """The default space plus (or overridden by) the ``[space."key"]`` tables of ``path``."""
    data = read_table(path, what="space file")
    table = data.get("space")
    if not isinstance(table, Mapping) or set(data) != {"space"}:
        raise ConfigError(f'{path}: needs one [space."dotted.key"] table per key '
                          "(low, high, log), got keys " + ", ".join(sorted(data)))
    dims = {d.key: d for d in DEFAULT_SPACE}
    for key, spec in table.items():
        if not isinstance(spec, Mapping) or not {"low", "high"} <= set(spec) or \
                not set(spec) <= {"low", "high", "log"}:
            raise ConfigError(f"{path}: space.{key} needs low and high (and log), got "
                              f"{short_repr(spec)}")
        low, high, log = spec["low"], spec["high"], spec.get("log", False)
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in (low, high)) \
                or not isinstance(log, bool):
            raise ConfigError(f"{path}: space.{key}: low and high are numbers, log true or "
                              f"false, got {short_repr(spec)}")
        dims[str(key)] = Dimension(str(key), float(low), float(high), log)
    space = tuple(dims.values())
    check_space(space, base)
    return space


def training_specs(repeats: int) -> list[TrialSpec]:
    """The training trials: the pool protocol (its conditions; the seeds make them new)."""
    return pool_protocol(repeats)


def check_disjoint(specs: Sequence[TrialSpec], train_seed: int) -> None:
    """Refuse a training set sharing a per-trial seed with the evaluation set."""
    evaluation = {s.seed(EVALUATION_SEED) for s in pool_protocol(EVALUATION_REPEATS)}
    shared = [s.key for s in specs if s.seed(train_seed) in evaluation]
    if shared:
        raise InputError(f"--train-seed {train_seed}: {len(shared)} training trials share a seed "
                         f"with the evaluation set (adroc experiment pool --seed "
                         f"{EVALUATION_SEED}), e.g. {shared[0]}; choose another "
                         "--train-seed")


def score(rows: Sequence[Mapping[str, Any]]) -> tuple[float, float, float | None]:
    """(score, success rate, mean time of the successes [s]) of a candidate's trial rows."""
    n = len(rows)
    ok = [r for r in rows if str(r["success"]) in ("1", "True")]
    rate = len(ok) / n
    mean_t = sum(float(r["time_s"]) for r in ok) / len(ok) if ok else None
    frac = 1.0 if mean_t is None else min(1.0, mean_t / TIME_LIMIT_S)
    return rate - 0.5 / n * frac, rate, mean_t


Objective = Callable[[AdrocConfig], tuple[float, dict[str, Any]]]
"""A candidate configuration -> (score to maximise, attributes to store with it)."""


class PoolObjective:
    """The success rate (tie-broken by time) on the training trials, locally or on dask."""

    def __init__(self, *, vehicle: str, train_seed: int, repeats: int, workers: int | None,
                 client: Any = None, actuation: str | None = None) -> None:
        self.specs = training_specs(repeats)
        check_disjoint(self.specs, train_seed)
        self.todo = [(s, s.seed(train_seed)) for s in self.specs]
        self.vehicle, self.actuation = vehicle, actuation
        self.workers, self.client = workers, client

    def __call__(self, config: AdrocConfig) -> tuple[float, dict[str, Any]]:
        """Run the training trials with ``config``; score them."""
        from adroc.experiments.runner import map_trials

        fn = partial(run_trial, config=config, vehicle=self.vehicle, actuation=self.actuation)
        rows = map_trials(fn, self.todo, workers=self.workers, client=self.client)
        value, rate, mean_t = score(rows)
        return value, {"success_rate": rate, "mean_time_s": mean_t, "n": len(rows)}


def candidate(base: AdrocConfig, params: Mapping[str, float]) -> AdrocConfig:
    """``base`` with the dotted keys of ``params`` set."""
    return base.replace(**dict(params))


@dataclass(frozen=True)
class TuneResult:
    """The study's best candidate."""

    params: dict[str, float]
    value: float
    attrs: dict[str, Any]
    n_complete: int
    study_name: str
    storage: str | None


def tune(base: AdrocConfig, space: Sequence[Dimension], objective: Objective, *,
         storage: str | None, study_name: str, n_trials: int, timeout_s: float | None = None,
         sampler_seed: int = 0, arguments: Mapping[str, Any] | None = None,
         progress: bool = True) -> TuneResult:
    """Run (or resume) the study until it holds ``n_trials`` complete candidates.

    ``storage``: an optuna storage URL (``sqlite:///file.db``), or None for one in memory.
    """
    optuna = require("optuna", "tune", "adroc tune needs optuna")
    optuna.logging.set_verbosity(optuna.logging.ERROR)  # no per-trial chatter
    check_space(space, base)
    record = {"base": config_to_dict(base), "space": [vars(d) for d in space],
              "sampler_seed": sampler_seed, **(arguments or {})}
    study = _open_study(optuna, storage, study_name, record)
    done = _complete(optuna, study)
    study.sampler = optuna.samplers.TPESampler(seed=sampler_seed + len(study.trials))

    def run_one(trial: Any) -> float:
        params = {d.key: trial.suggest_float(d.key, d.low, d.high, log=d.log) for d in space}
        try:
            config = candidate(base, params)
        except ConfigError as exc:
            trial.set_user_attr("error", str(exc))
            return FAILED_SCORE
        value, attrs = objective(config)
        for k, v in attrs.items():
            trial.set_user_attr(k, v)
        return value

    todo = max(0, n_trials - done)
    bar = _bar(n_trials, done) if progress else None
    try:
        if todo:
            study.optimize(run_one, n_trials=todo, timeout=timeout_s, callbacks=[
                lambda st, tr: _tick(bar, st)])
    finally:
        if bar is not None:
            bar.close()
    best = study.best_trial
    return TuneResult(dict(best.params), float(best.value), dict(best.user_attrs),
                      _complete(optuna, study), study_name, storage)


def _complete(optuna: Any, study: Any) -> int:
    return len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,)))


def _open_study(optuna: Any, storage: str | None, study_name: str,
                record: Mapping[str, Any]) -> Any:
    """Create the study, or load it and check it was made with the same arguments."""
    import json

    prints = fingerprint()  # the presets are left out: the base is recorded whole, and a
    prints["data_sha256"] = {k: v for k, v in prints["data_sha256"].items()  # tuned preset
                             if not k.startswith("presets/")}  # written later must not block
    want = json.loads(json.dumps({**record, **prints}, sort_keys=True))
    try:
        study = optuna.create_study(storage=storage, study_name=study_name,
                                    direction="maximize", load_if_exists=True)
    except (ValueError, ImportError, optuna.exceptions.OptunaError) as exc:
        raise InputError(f"--storage {short_repr(storage)}: {short_repr(str(exc), 200)[1:-1]}"
                         ) from exc
    old = study.user_attrs.get(ARGUMENTS_ATTR)
    if old is None:
        if study.trials:
            raise InputError(f"study {study_name!r} in {storage} holds trials but no record of "
                             "its arguments; use another --study-name")
        study.set_user_attr(ARGUMENTS_ATTR, want)
        return study
    from adroc.experiments.manifest import manifest_differences

    diff = manifest_differences(old, want)
    if diff:
        raise InputError(f"study {study_name!r} in {storage} was made with other arguments, "
                         f"code or data ({'; '.join(diff[:6])}"
                         f"{'; ...' if len(diff) > 6 else ''}); use another --study-name or "
                         "--storage")
    return study


def _bar(total: int, initial: int) -> Any:
    import sys

    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc="tune", unit="candidate", file=sys.stderr,
                dynamic_ncols=True, mininterval=0.5)


def _tick(bar: Any, study: Any) -> None:
    if bar is None:
        return
    bar.update(1)
    try:
        bar.set_postfix(best=f"{study.best_value:.4f}")
    except ValueError:  # no complete trial yet
        pass


def _toml_value(value: Any) -> str:
    return repr(float(value)) if isinstance(value, float) else repr(value)


def preset_text(base_name: str, params: Mapping[str, float], *, name: str,
                header: Sequence[str]) -> str:
    """A preset file: ``preset = base`` plus the tuned keys, under a header comment."""
    lines = [f"# {h}" for h in header]
    lines += [f'preset = "{base_name}"', f'name = "{name}"',
              f'description = "{base_name} with gains tuned by adroc tune"']
    sections: dict[str, list[tuple[str, float]]] = {}
    for key in sorted(params):
        section, _, leaf = key.rpartition(".")
        sections.setdefault(section, []).append((leaf, params[key]))
    for section, items in sections.items():
        lines += ["", f"[{section}]"] if section else []
        lines += [f"{leaf} = {_toml_value(v)}" for leaf, v in items]
    return "\n".join(lines) + "\n"


def write_preset(path: Path, text: str) -> None:
    """Write the preset file atomically."""
    write_atomic(path, text)
