"""The fault campaign's bad inputs, kept as a table: each gives one clear error, never a traceback.

Every case runs ``python -m adroc ...`` in a fresh process and expects exit
status 2 (rejected by the argument parser) or 1 (rejected by the command),
an ``adroc <cmd>: error:`` line on stderr, and no ``Traceback``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

TIMEOUT_S = float(os.environ.get("ADROC_BAD_INPUT_TIMEOUT_S", "120"))
"""Hang guard per case [s] (not a performance bound: the cases take about a second)."""

CALIBRATE = ["calibrate", "--sensor-width-mm", "6.17", "--image-width-px", "1920"]


def _alias_bomb() -> str:
    lines = ['l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]" for i in range(1, 9)]
    return "\n".join(lines) + "\nname: *l8\n"


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("bad")
    (d / "bomb.yaml").write_text(_alias_bomb(), encoding="utf-8")
    (d / "deep.toml").write_text(".".join(["a"] * 10_000) + " = 1\n", encoding="utf-8")
    (d / "latin1.toml").write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    (d / "a_file").write_text("not a folder\n", encoding="utf-8")
    os.mkfifo(d / "camera.fifo")
    (d / "frames" / "000.png").mkdir(parents=True)  # a folder named like a frame
    (d / "list_run" / "run.json").parent.mkdir()
    (d / "list_run" / "run.json").write_text("[1, 2, 3]\n", encoding="utf-8")
    (d / "orphans").mkdir()
    (d / "orphans" / "trials.partial.csv").write_text("key\npool/D1\n", encoding="utf-8")
    _latin1_partial(d / "latin1_run")
    (d / "full_disk").mkdir()
    (d / "full_disk" / "log.csv").symlink_to("/dev/full")  # every write: ENOSPC
    return d


def _latin1_partial(out: Path) -> None:
    """A run folder whose manifest matches `experiment pool --repeats 1`, with a non-UTF-8 CSV."""
    from adroc.config import load_preset
    from adroc.experiments import experiment
    from adroc.experiments.protocol import pool_protocol
    from adroc.experiments.trials import TRIAL_COLUMNS

    out.mkdir()
    manifest = {}
    if hasattr(experiment, "run_manifest"):  # (the code before issue 9 had no such function)
        manifest = experiment.run_manifest("pool", load_preset("paper"), pool_protocol(1),
                                           seed=0, repeats=1, vehicle="loco")
    (out / "run.json").write_text(json.dumps(manifest), encoding="utf-8")
    (out / "trials.partial.csv").write_bytes(",".join(TRIAL_COLUMNS).encode() + b"\n\xe9\xff\n")


SIM = ["simulate", "--no-figures", "--time-limit", "2"]
EXP = ["experiment", "pool", "--repeats", "1", "--quiet", "--no-figures"]
LONG = "x" * 5000

CASES = [
    # defect 5: configuration files
    ("yaml_alias_bomb", [*SIM, "--config", "{d}/bomb.yaml", "--out", "{d}/o1"], 1,
     "more than 100000 values"),
    ("toml_10000_level_key", [*SIM, "--config", "{d}/deep.toml", "--out", "{d}/o2"], 1,
     "more than 32 deep"),
    ("non_utf8_config", [*SIM, "--config", "{d}/latin1.toml", "--out", "{d}/o3"], 1,
     "is not UTF-8 text"),
    # defect 7: video
    ("video_fps_inf", ["video", "{d}/frames", "--out", "{d}/v", "--fps", "inf"], 2, "--fps"),
    ("video_fps_nan", ["video", "{d}/frames", "--out", "{d}/v", "--fps", "nan"], 2, "--fps"),
    ("video_fps_zero", ["video", "{d}/frames", "--out", "{d}/v", "--fps", "0"], 2, "--fps"),
    ("video_fps_negative", ["video", "{d}/frames", "--out", "{d}/v", "--fps=-5"], 2, "--fps"),
    ("video_fps_huge", ["video", "{d}/frames", "--out", "{d}/v", "--fps", "1e9"], 2, "--fps"),
    ("video_max_frames_negative", ["video", "{d}/frames", "--out", "{d}/v", "--max-frames=-1"],
     2, "--max-frames"),
    ("video_max_frames_zero", ["video", "{d}/frames", "--out", "{d}/v", "--max-frames", "0"], 2,
     "--max-frames"),
    ("video_fifo_input", ["video", "{d}/camera.fifo", "--out", "{d}/v"], 1,
     "is not a regular file"),
    ("video_folder_named_png", ["video", "{d}/frames", "--out", "{d}/v"], 1, "holds no images"),
    ("video_out_empty", ["video", "{d}/frames", "--out", ""], 2, "--out"),
    # defect 8: results integrity
    ("experiment_seed_negative", [*EXP, "--seed=-1", "--out", "{d}/e1"], 2, "--seed"),
    ("experiment_vehicle_nope", [*EXP, "--vehicle", "nope", "--out", "{d}/e2"], 1,
     "unknown vehicle profile 'nope'"),
    ("experiment_run_json_list", [*EXP, "--out", "{d}/list_run"], 1, "must hold a JSON object"),
    ("experiment_trials_without_run_json", [*EXP, "--out", "{d}/orphans"], 1,
     "holds trials but no run.json"),
    ("experiment_non_utf8_csv", [*EXP, "--out", "{d}/latin1_run"], 1, "is not UTF-8 text"),
    # defect 10: ranges
    ("experiment_repeats_20000", [*EXP, "--repeats", "20000", "--out", "{d}/e3"], 2,
     "--repeats"),
    ("simulate_time_limit_1e8", [*SIM, "--time-limit", "1e8", "--out", "{d}/o4"], 1,
     "scenario.time_limit_s must be in"),
    # defect 11: ordinary OS errors and absurd numbers
    ("simulate_out_is_a_file", [*SIM, "--out", "{d}/a_file"], 1, "exists and is not a folder"),
    ("simulate_out_too_long", [*SIM, "--out", "{d}/" + LONG], 1, "too long"),
    ("simulate_out_cannot_be_created", [*SIM, "--out", "/proc/adroc-no/such"], 1,
     "cannot write there"),
    ("simulate_out_not_permitted", [*SIM, "--out", "/sys/adroc-test"], 1, "cannot write there"),
    ("simulate_out_empty", [*SIM, "--out", ""], 2, "--out"),
    ("simulate_disk_full", [*SIM, "--out", "{d}/full_disk"], 1,
     "log.csv': No space left on device"),
    ("simulate_distance_1e300", [*SIM, "--distance", "1e300", "--out", "{d}/o5"], 1,
     "scenario.distance_m must be in"),
    ("experiment_out_is_a_file", [*EXP, "--out", "{d}/a_file"], 1, "exists and is not a folder"),
    ("calibrate_ratio_above_one", [*CALIBRATE, "--focal-length-mm", "400",
                                   "--ideal-distance-mm", "1"], 1, "outside (0, 1]"),
    ("calibrate_ratio_infinite", ["calibrate", "--sensor-width-mm", "1e-300",
                                  "--focal-length-mm", "1e300", "--image-width-px", "1920",
                                  "--ideal-distance-mm", "1", "--json"], 1, "outside (0, 1]"),
]


def _check(result: subprocess.CompletedProcess[str], code: int, message: str, cmd: str) -> None:
    out = result.stdout + result.stderr
    assert "Traceback" not in out, out[-2000:]
    assert result.returncode == code, out[-2000:]
    lines = [line for line in result.stderr.splitlines() if f"adroc {cmd}: error:" in line]
    assert lines, result.stderr[-2000:]
    assert any(message in line for line in lines), result.stderr[-2000:]
    assert len(result.stderr) < 2000, "error output must stay short"


@pytest.mark.parametrize(("argv", "code", "message"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_bad_input_gives_one_clear_error_and_no_traceback(files, argv, code, message):
    args = [a.replace("{d}", str(files)) for a in argv]
    result = subprocess.run([sys.executable, "-m", "adroc", *args], capture_output=True,
                            text=True, timeout=TIMEOUT_S, cwd=files, stdin=subprocess.DEVNULL)
    _check(result, code, message, args[0])
    assert "Infinity" not in result.stdout
    if "--vehicle" in argv:
        assert not (files / "e2").exists(), "a refused run must write nothing"


def test_an_unreachable_scheduler_is_a_clear_error_that_writes_nothing(tmp_path):
    out = tmp_path / "run"
    result = subprocess.run([sys.executable, "-m", "adroc", *EXP, "--scheduler",
                             "tcp://127.0.0.1:9", "--out", str(out)], capture_output=True,
                            text=True, timeout=TIMEOUT_S, stdin=subprocess.DEVNULL)
    _check(result, 1, "--scheduler 'tcp://127.0.0.1:9': cannot connect", "experiment")
    assert not out.exists()


def test_stdout_on_a_full_device_is_a_clear_error():
    with open("/dev/full", "w") as full:
        result = subprocess.run([sys.executable, "-m", "adroc", "calibrate",
                                 "--measured-shoulder-px", "128", "--image-width-px", "640"],
                                stdout=full, stderr=subprocess.PIPE, text=True,
                                timeout=TIMEOUT_S)
    result.stdout = ""
    _check(result, 1, "No space left on device", "calibrate")


def test_a_closed_stdout_pipe_is_a_clear_error():
    proc = subprocess.Popen([sys.executable, "-m", "adroc", "bench", "core", "--quick"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader is gone before anything is written, as with `| head -c0`
    err = proc.stderr.read()
    code = proc.wait(timeout=TIMEOUT_S)
    _check(subprocess.CompletedProcess(proc.args, code, "", err), 1, "broken pipe", "bench")


def test_simulate_checks_its_output_folder_before_computing(tmp_path):
    # An hour of simulated time would take minutes; the refusal comes first.
    (tmp_path / "taken").write_text("x", encoding="utf-8")
    result = subprocess.run([sys.executable, "-m", "adroc", "simulate", "--time-limit", "3600",
                             "--out", str(tmp_path / "taken")], capture_output=True, text=True,
                            timeout=TIMEOUT_S)
    _check(result, 1, "exists and is not a folder", "simulate")
    assert "success" not in result.stdout and "failure" not in result.stdout


def test_the_video_commands_fps_bound_is_the_sources():
    from adroc.commands import video
    from adroc.perception import sources

    assert video.MAX_FPS == sources.MAX_FPS
