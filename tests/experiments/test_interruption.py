"""SIGTERM and SIGKILL of an experiment's main process leave no worker behind.

Each test starts the run in its own session (so its process group is its pid),
waits until the workers are busy, signals the main process only, and then
checks by process group that every process of the run has gone.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).parent
WAIT_S = 20.0
"""Bound on every wait here [s]: a worker that is still there after it has been orphaned."""


def _group_members(pgid: int) -> list[int]:
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="utf-8") as fh:
                stat = fh.read()
        except OSError:
            continue  # gone meanwhile
        fields = stat[stat.rindex(")") + 2 :].split()
        state, pgrp = fields[0], int(fields[2])
        if pgrp == pgid and state != "Z":
            pids.append(int(entry))
    return pids


def _wait_for(predicate, what: str) -> None:
    deadline = time.monotonic() + WAIT_S
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _rows(path: Path) -> int:
    return max(0, len(path.read_text().splitlines()) - 1) if path.exists() else 0


def _start(out: Path, delay_s: float, started: Path | None = None, trials: int = 40,
           repeats: int = 2) -> subprocess.Popen[bytes]:
    script = f"""\
import signal, sys; sys.path.insert(0, {str(HERE)!r})
from functools import partial
from pathlib import Path
from fake_trials import COLUMNS, fake_trial
from adroc.experiments.protocol import pool_protocol
from adroc.experiments.runner import run_trials

def on_term(signum, frame):  # what the adroc command does with SIGTERM
    raise KeyboardInterrupt
signal.signal(signal.SIGTERM, on_term)
try:
    fn = partial(fake_trial, delay_s={delay_s}, started_dir={str(started) if started else None!r})
    run_trials(pool_protocol({repeats})[:{trials}], fn, Path({str(out)!r}),
               columns=COLUMNS, experiment_seed=3, manifest={{'experiment': 'test'}},
               workers=2, progress=False)
except KeyboardInterrupt:
    sys.exit(143)
"""
    return subprocess.Popen([sys.executable, "-c", script], start_new_session=True)


def _kill_group(pgid: int) -> None:
    try:
        os.killpg(pgid, signal.SIGKILL)  # clean up whatever a failing test left
    except ProcessLookupError:
        pass


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL],
                         ids=["SIGINT", "SIGTERM", "SIGKILL"])
def test_killing_the_main_process_leaves_no_worker(tmp_path, sig):
    out = tmp_path / "run"
    # 200 trials of 0.3 s on two workers take 30 s: on a loaded machine the signal still
    # lands mid-run (with 40, the run had sometimes ended first, exiting 0)
    proc = _start(out, delay_s=0.3, trials=200, repeats=4)
    try:
        _wait_for(lambda: _rows(out / "trials.partial.csv") >= 2, "the first rows")
        assert len(_group_members(proc.pid)) >= 3, "the main process and its two workers"
        os.kill(proc.pid, sig)
        code = proc.wait(timeout=WAIT_S)
        assert code == (-signal.SIGKILL if sig == signal.SIGKILL else 143)
        assert _rows(out / "trials.partial.csv") < 200, "the signal must land mid-run"
        _wait_for(lambda: not _group_members(proc.pid), "every worker to exit")
    finally:
        _kill_group(proc.pid)


def test_a_run_stopped_by_sigterm_resumes_to_the_uninterrupted_result(tmp_path):
    from fake_trials import COLUMNS, fake_trial

    from adroc.experiments.protocol import pool_protocol
    from adroc.experiments.runner import run_trials

    out, started = tmp_path / "run", tmp_path / "started"
    started.mkdir()
    proc = _start(out, delay_s=0.1, started=started)
    try:
        _wait_for(lambda: _rows(out / "trials.partial.csv") >= 4, "the first rows")
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=WAIT_S) == 143
    finally:
        _kill_group(proc.pid)
    recorded = _rows(out / "trials.partial.csv")
    assert 4 <= recorded < 40, "the signal must land mid-way"
    # Only the trials in flight at the signal were started and lost: the rest never began.
    assert len(list(started.iterdir())) <= recorded + 4 + 2
    assert not (out / "trials.csv").exists()
    kw = dict(columns=COLUMNS, experiment_seed=3, manifest={"experiment": "test"}, workers=1,
              progress=False)
    run_trials(pool_protocol()[:40], fake_trial, out, **kw)
    run_trials(pool_protocol()[:40], fake_trial, tmp_path / "clean", **kw)
    assert (out / "trials.csv").read_bytes() == (tmp_path / "clean" / "trials.csv").read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_the_experiment_command_leaves_no_worker_when_killed(tmp_path, sig):
    out = tmp_path / "pool"
    proc = subprocess.Popen(
        [sys.executable, "-m", "adroc", "experiment", "pool", "--repeats", "1", "--workers",
         "2", "--quiet", "--no-figures", "--out", str(out)],
        start_new_session=True, stderr=subprocess.PIPE,
    )
    try:
        # The first rows come once the workers have loaded (or compiled) the kernels.
        deadline = time.monotonic() + 240.0
        while _rows(out / "trials.partial.csv") < 1 and time.monotonic() < deadline:
            assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
            time.sleep(0.1)
        assert _rows(out / "trials.partial.csv") >= 1
        assert len(_group_members(proc.pid)) >= 3
        os.kill(proc.pid, sig)
        code = proc.wait(timeout=WAIT_S)
        _wait_for(lambda: not _group_members(proc.pid), "every worker to exit")
        if sig == signal.SIGTERM:
            assert code == 143
            err = proc.stderr.read().decode() if proc.stderr else ""
            assert "terminated (SIGTERM)" in err and "Traceback" not in err
    finally:
        _kill_group(proc.pid)
