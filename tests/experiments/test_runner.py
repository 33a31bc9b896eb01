from __future__ import annotations

import os
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import pytest
from fake_trials import COLUMNS, fake_trial

from adroc.experiments.protocol import pool_protocol
from adroc.experiments.runner import RunMismatch, run_trials

HERE = Path(__file__).parent


def _run(out: Path, workers: int, specs=None, **kw):
    specs = specs if specs is not None else pool_protocol()[:20]
    return run_trials(specs, fake_trial, out, columns=COLUMNS, experiment_seed=3,
                      manifest={"experiment": "test"}, workers=workers, progress=False, **kw)


def test_results_do_not_depend_on_the_worker_count(tmp_path):
    one = _run(tmp_path / "w1", 1)
    two = _run(tmp_path / "w2", 2)
    assert one == two
    w1, w2 = (tmp_path / d / "trials.csv" for d in ("w1", "w2"))
    assert w1.read_bytes() == w2.read_bytes()


def test_a_rerun_skips_finished_trials_and_a_torn_line_is_rerun(tmp_path):
    out = tmp_path / "run"
    _run(out, 1, limit=7)
    assert not (out / "trials.csv").exists()
    with (out / "trials.partial.csv").open("a") as fh:
        fh.write("pool/D9/torn,")  # a crash mid-write
    calls = []

    def counting(spec, seed):
        calls.append(spec.key)
        return fake_trial(spec, seed)

    run_trials(pool_protocol()[:20], counting, out, columns=COLUMNS, experiment_seed=3,
               manifest={"experiment": "test"}, workers=1, progress=False)
    assert len(calls) == 13
    full = _run(tmp_path / "full", 1)
    assert (out / "trials.csv").read_bytes() == (tmp_path / "full" / "trials.csv").read_bytes()
    assert len(full) == 20


def test_a_folder_with_another_runs_arguments_is_refused(tmp_path):
    _run(tmp_path, 1, limit=1)
    with pytest.raises(RunMismatch, match="experiment: was 'test', now 'other'"):
        run_trials(pool_protocol()[:2], fake_trial, tmp_path, columns=COLUMNS,
                   experiment_seed=3, manifest={"experiment": "other"}, progress=False)


def test_a_killed_run_resumes_to_the_same_trials_csv_as_an_uninterrupted_one(tmp_path):
    out = tmp_path / "killed"
    script = f"""\
import sys; sys.path.insert(0, {str(HERE)!r})
from functools import partial
from pathlib import Path
from fake_trials import COLUMNS, fake_trial
from adroc.experiments.protocol import pool_protocol
from adroc.experiments.runner import run_trials
run_trials(pool_protocol()[:24], partial(fake_trial, delay_s=0.05), Path({str(out)!r}),
           columns=COLUMNS, experiment_seed=3, manifest={{'experiment': 'test'}},
           workers=2, progress=False)
"""
    proc = subprocess.Popen([sys.executable, "-c", script], start_new_session=True)
    partial_csv = out / "trials.partial.csv"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if partial_csv.exists() and len(partial_csv.read_text().splitlines()) >= 6:
            break
        time.sleep(0.02)
    os.killpg(proc.pid, 9)
    proc.wait()
    recorded = len(partial_csv.read_text().splitlines()) - 1
    assert 5 <= recorded < 24, "the kill must land mid-way"
    assert not (out / "trials.csv").exists()
    specs = pool_protocol()[:24]
    run_trials(specs, partial(fake_trial), out, columns=COLUMNS, experiment_seed=3,
               manifest={"experiment": "test"}, workers=2, progress=False)
    _run(tmp_path / "clean", 1, specs=specs)
    assert (out / "trials.csv").read_bytes() == (tmp_path / "clean" / "trials.csv").read_bytes()


def test_the_dask_backend_gives_the_same_rows(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=":0") as cluster:
        via_dask = run_trials(pool_protocol()[:8], fake_trial, tmp_path / "dask", columns=COLUMNS,
                              experiment_seed=3, manifest={"experiment": "test"},
                              scheduler=cluster.scheduler_address, progress=False)
    local = _run(tmp_path / "local", 1, specs=pool_protocol()[:8])
    assert via_dask == local
