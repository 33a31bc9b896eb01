"""No run can silently mix results: resumes are checked against what made the folder's trials."""

from __future__ import annotations

import dataclasses
import inspect
import json
import stat
from pathlib import Path

import pytest
from fake_trials import COLUMNS, fake_trial

from adroc.cli import main
from adroc.config import load_preset
from adroc.errors import AdrocError, InputError
from adroc.experiments.experiment import run_experiment
from adroc.experiments.protocol import pool_protocol
from adroc.experiments.runner import RunMismatch, run_trials, write_atomic

NUMERIC = ("seed", "value", "success", "time_s")


def _run(out: Path, n: int = 6, fn=fake_trial, manifest=None, **kw):
    if "numeric_columns" in inspect.signature(run_trials).parameters:
        kw["numeric_columns"] = NUMERIC
    return run_trials(pool_protocol()[:n], fn, out, columns=COLUMNS, experiment_seed=3,
                      manifest=manifest or {"experiment": "test"}, workers=1, progress=False,
                      **kw)


def _specs_in(pool: str, n: int = 2):
    return [dataclasses.replace(s, pool=pool) for s in pool_protocol(repeats=1)[:n]]


def test_a_rerun_after_a_data_file_changed_is_refused_naming_only_that(tmp_path):
    water = tmp_path / "water.toml"
    water.write_text('base = "clear"\nbeam_attenuation_per_m = 0.13\n', encoding="utf-8")
    out = tmp_path / "run"
    specs = _specs_in(str(water))
    first = run_experiment("pool", load_preset("paper"), out, workers=1, progress=False,
                           figures=False, specs=specs)
    assert first.complete
    again = run_experiment("pool", load_preset("paper"), out, workers=1, progress=False,
                           figures=False, specs=specs)  # unchanged: resumes, same bytes
    assert again.rows == first.rows
    water.write_text('base = "clear"\nbeam_attenuation_per_m = 0.5\n', encoding="utf-8")
    with pytest.raises(RunMismatch, match="data_sha256") as info:
        run_experiment("pool", load_preset("paper"), out, workers=1, progress=False,
                       figures=False, specs=specs)
    message = str(info.value)
    assert "config" not in message and "code_sha256" not in message and len(message) < 400


def test_a_changed_configuration_is_refused_listing_only_the_changed_keys(tmp_path):
    out = tmp_path / "run"
    specs = pool_protocol(repeats=1)[:1]
    paper = load_preset("paper")
    run_experiment("pool", paper, out, workers=1, progress=False, figures=False, specs=specs)
    changed = paper.replace(**{"drp.box_target_ratio": 0.25})
    with pytest.raises(RunMismatch) as info:
        run_experiment("pool", changed, out, workers=1, progress=False, figures=False,
                       specs=specs)
    message = str(info.value)
    assert "config.drp.box_target_ratio: was 0.3, now 0.25" in message
    assert "controller" not in message and len(message) < 300


def test_the_manifest_records_version_code_data_and_seeds(tmp_path):
    out = tmp_path / "run"
    run_experiment("pool", load_preset("paper"), out, workers=1, progress=False, figures=False,
                   specs=pool_protocol(repeats=1)[:1])
    manifest = json.loads((out / "run.json").read_text(encoding="utf-8"))
    for key in ("adroc_version", "code_sha256", "data_sha256", "trial_seeds_sha256", "seed",
                "config", "vehicle", "repeats"):
        assert key in manifest, key
    assert "sim/profiles/vehicles/loco.toml" in manifest["data_sha256"]
    assert "presets/paper.toml" in manifest["data_sha256"]


def test_trials_without_a_run_json_are_refused(tmp_path):
    _run(tmp_path, limit=3)
    (tmp_path / "run.json").unlink()
    with pytest.raises(RunMismatch, match="holds trials but no run.json"):
        _run(tmp_path)


def test_a_run_json_that_is_not_an_object_is_an_input_error(tmp_path):
    _run(tmp_path, limit=1)
    (tmp_path / "run.json").write_text("[1, 2]", encoding="utf-8")
    with pytest.raises(InputError, match="must hold a JSON object"):
        _run(tmp_path)


def _partial_lines(out: Path) -> list[str]:
    return (out / "trials.partial.csv").read_text(encoding="utf-8").splitlines(keepends=True)


def test_conflicting_duplicate_rows_are_an_error_naming_the_rows(tmp_path):
    _run(tmp_path, limit=3)
    lines = _partial_lines(tmp_path)
    cells = lines[1].split(",")
    cells[3] = "0.123"  # the same trial, another value
    with (tmp_path / "trials.partial.csv").open("a", encoding="utf-8") as fh:
        fh.write(",".join(cells))
    with pytest.raises(InputError, match=r"line 5 \(trial pool/D1.*\) conflicts with .*line 2"):
        _run(tmp_path)


def test_an_identical_duplicate_row_is_harmless(tmp_path):
    _run(tmp_path, limit=3)
    lines = _partial_lines(tmp_path)
    with (tmp_path / "trials.partial.csv").open("a", encoding="utf-8") as fh:
        fh.write(lines[1])
    rows = _run(tmp_path)
    assert rows == _run(tmp_path / "clean")
    clean = tmp_path / "clean" / "trials.csv"
    assert (tmp_path / "trials.csv").read_bytes() == clean.read_bytes()


def test_a_non_numeric_cell_in_the_recorded_rows_is_an_error_naming_row_and_column(tmp_path):
    _run(tmp_path, limit=3)
    lines = _partial_lines(tmp_path)
    cells = lines[2].split(",")
    cells[3] = "oops"
    lines[2] = ",".join(cells)
    (tmp_path / "trials.partial.csv").write_text("".join(lines), encoding="utf-8")
    with pytest.raises(InputError, match="line 3 .*value is not a number: 'oops'"):
        _run(tmp_path)


def _bad_trial(spec, seed):
    row = fake_trial(spec, seed)
    row["time_s"] = "not a time"
    return row


def test_a_trial_returning_a_non_numeric_cell_is_refused_before_it_is_written(tmp_path):
    with pytest.raises(InputError, match="time_s is not a number: 'not a time'"):
        _run(tmp_path, fn=_bad_trial)
    assert len(_partial_lines(tmp_path)) == 1  # the header only
    assert len(_run(tmp_path)) == 6  # and the folder is still usable


def test_rows_of_another_protocol_or_seed_are_refused(tmp_path):
    _run(tmp_path, n=6)
    with pytest.raises(InputError, match="is not a trial of this run"):
        _run(tmp_path, n=3)
    lines = _partial_lines(tmp_path)
    cells = lines[1].split(",")
    cells[2] = "12345"
    lines[1] = ",".join(cells)
    (tmp_path / "trials.partial.csv").write_text("".join(lines), encoding="utf-8")
    with pytest.raises(InputError, match="seed '12345', but this run's seed for it is"):
        _run(tmp_path, n=6)


def test_a_non_utf8_partial_csv_is_an_input_error(tmp_path):
    _run(tmp_path, limit=1)
    with (tmp_path / "trials.partial.csv").open("ab") as fh:
        fh.write(b"\xff\xfe,\n")
    with pytest.raises(InputError, match="is not UTF-8 text"):
        _run(tmp_path)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"vehicle": "nope"}, "unknown vehicle profile 'nope'"),
    ({"seed": -1}, r"--seed must be an integer in \[0, "),
    ({"repeats": 0}, r"--repeats must be an integer in \[1, "),
    ({"workers": 0}, r"--workers must be an integer in \[1, "),
])
def test_a_run_that_fails_validation_writes_nothing(tmp_path, kwargs, match):
    out = tmp_path / "run"
    with pytest.raises(AdrocError, match=match):
        run_experiment("pool", load_preset("paper"), out, progress=False, figures=False,
                       specs=pool_protocol(repeats=1)[:1], **kwargs)
    assert not out.exists()
    run_experiment("pool", load_preset("paper"), out, workers=1, progress=False, figures=False,
                   specs=pool_protocol(repeats=1)[:1])  # the folder is not poisoned
    assert (out / "trials.csv").exists()


def test_the_cli_refuses_a_negative_seed_without_a_traceback(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        main(["experiment", "pool", "--out", str(tmp_path / "x"), "--seed", "-1"])
    assert info.value.code == 2
    assert "argument --seed: must be an integer in [0, " in capsys.readouterr().err
    assert main(["experiment", "pool", "--out", str(tmp_path / "v"), "--vehicle", "nope"]) == 1
    assert "unknown vehicle profile 'nope'" in capsys.readouterr().err
    assert not (tmp_path / "v").exists()


def test_write_atomic_uses_a_unique_temporary_file_and_ordinary_permissions(tmp_path):
    target = tmp_path / "trials.csv"
    (tmp_path / "trials.csv.tmp").mkdir()  # a fixed temporary name would collide with this
    write_atomic(target, "a,b\n")
    assert target.read_text(encoding="utf-8") == "a,b\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["trials.csv", "trials.csv.tmp"]
    mode = stat.S_IMODE(target.stat().st_mode)
    assert mode & 0o044 == (tmp_path / "trials.csv.tmp").stat().st_mode & 0o044  # as umask gives

