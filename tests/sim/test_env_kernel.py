"""The compiled world loop gives what stepping one physics step at a time gives, logged or not."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from adroc.config import load_preset
from adroc.sim import _jit
from adroc.sim import env_kernel as WK
from adroc.sim.closed_loop import SimResult, run_adroc
from adroc.sim.env import DiverApproachEnv
from adroc.sim.perception import state as PS
from adroc.sim.perception.profile import load_perception_profile
from adroc.sim.scenario import Scenario
from adroc.sim.water import load_water_profile
from adroc.types import Command

CASES = [
    (Scenario(distance_m=9.0, angle_deg=0.0), "paper", 1),
    (Scenario(distance_m=6.0, angle_deg=90.0, pool="cloudy", shoulder_width_m=0.33), "paper", 2),
    (Scenario(distance_m=3.0, angle_deg=45.0, scuba=True, push_deg=30.0, push_delay_s=1.0),
     "released-code", 3),
    (Scenario(distance_m=12.0, angle_deg=90.0, diver_motion="swim",
              current_ned_m_s=(0.1, 0.2, 0.0)), "paper", 4),
    (Scenario(distance_m=6.0, vehicle="bluerov2", time_limit_s=30.0), "paper", 5),
    (Scenario(distance_m=6.0, thruster_failure=0, thruster_failure_time_s=2.0,
              time_limit_s=20.0), "paper", 6),
]


def _result(scenario: Scenario, preset: str, seed: int, log: bool) -> dict[str, object]:
    r = run_adroc(scenario, load_preset(preset), seed=seed, log=log)
    assert (r.log is not None) == log
    fields = {name: getattr(r, name) for name in SimResult.__dataclass_fields__ if name != "log"}
    fields["outcome"] = r.outcome
    return fields


@pytest.mark.parametrize(("scenario", "preset", "seed"), CASES)
def test_a_logged_and_an_unlogged_run_give_the_same_result(scenario, preset, seed):
    # Both run the world to ADROC's next command tick in one compiled call; the logged
    # run also records every step's state into the trajectory buffer and replays the
    # truth from it. Recording must change nothing else.
    assert _result(scenario, preset, seed, log=False) == _result(scenario, preset, seed, True)


def test_the_kernel_records_each_step_as_the_world_is_then():
    env = DiverApproachEnv(Scenario(distance_m=5.0, diver_motion="swim", warmup_s=0.0))
    env.reset(seed=3)
    env.record_trajectory(rows=7)  # fills up several times in one call
    env.advance_until(Command(0.4, 0.2, 0.0), 2.0, stop_on_frames=False)
    rows = env.take_trajectory()
    assert rows[:, WK.T_STEP].tolist() == [float(k) for k in range(1, 101)]
    # the last row is the world now, bit for bit, and so is the truth computed from it
    assert rows[-1].tobytes() == env.snapshot().tobytes()
    assert env.truth_at(rows[-1]) == env.truth()
    assert env.take_trajectory().shape == (0, WK.N_TRAJECTORY)
    env.advance(Command.zero())
    assert env.take_trajectory()[:, WK.T_STEP].tolist() == [101.0]


def test_a_small_trajectory_buffer_changes_no_row():
    runs = []
    for rows in (1, 500):
        env = DiverApproachEnv(Scenario(distance_m=5.0, warmup_s=0.0))
        env.reset(seed=4)
        env.record_trajectory(rows=rows)
        env.advance_until(Command(0.3, -0.1, 0.0), 3.0, stop_on_frames=False)
        runs.append(env.take_trajectory())
    assert runs[0].shape == (150, WK.N_TRAJECTORY)
    assert runs[0].tobytes() == runs[1].tobytes()


def test_the_camera_views_sit_on_the_logged_ticks():
    view_every_s = 0.07  # not a multiple of the physics step
    r = run_adroc(Scenario(distance_m=4.0, angle_deg=30.0, time_limit_s=6.0), load_preset("paper"),
                  seed=2, view_every_s=view_every_s)
    assert r.log is not None and r.log.view
    times = r.log.column("time_s").tolist()
    states, surge = r.log.text_column("state"), r.log.column("cmd_surge")
    for k, v in enumerate(r.log.view):
        i = times.index(v.time_s)  # a view is taken at a logged tick ...
        assert times[i] + 1e-9 >= k * view_every_s > times[i] - 0.02  # ... the first one due
        assert v.state == states[i] and v.command[0] == pytest.approx(surge[i], abs=1e-6)
        assert v.keypoints_uv.shape[1] == 2 and np.isfinite(v.keypoints_uv).any()


def _per_step(env: DiverApproachEnv, cmd: Command, t_stop: float) -> list[tuple[float, object]]:
    out = []
    while True:
        t, frames = env.advance(cmd)
        out += [(t, f) for f in frames]
        if t >= t_stop:
            return out


def _rough_env(seed: int, **water: float) -> DiverApproachEnv:
    env = DiverApproachEnv(Scenario(distance_m=5.0, time_limit_s=200.0, warmup_s=0.0))
    w = env.perception_profile
    env.perception_profile = replace(
        w,
        detector=replace(w.detector, false_positives_per_frame=water.get("fp", 2.0),
                         latency_s=water.get("latency", w.detector.latency_s)),
        lag=replace(w.lag, stall_rate_per_s=0.3, spike_probability=0.3),
    )
    env.reset(seed=seed)
    return env


def test_one_long_call_delivers_the_frames_of_many_steps_in_the_same_order():
    # 90 s in one call: the queues, the outbox, the random blocks and the stall schedule
    # all run out and are refilled on the way; many false positives, spikes and stalls.
    a, b = _rough_env(3), _rough_env(3)
    cmd = Command(0.05, 0.02, 0.0)
    t_a, timed = a.run_until(cmd, 90.0)
    stepped = _per_step(b, cmd, 90.0)
    assert t_a == b.vehicle.time_s
    assert len(timed) == len(stepped) > 1500
    assert timed == stepped  # same frames, same arrival steps, same order
    assert a.perception.stalls == b.perception.stalls and a.perception.stalls


def test_frames_held_up_by_a_long_latency_grow_the_queue():
    env = _rough_env(1, latency=8.0, fp=0.0)  # ~120 detector frames in flight at once
    rows = len(env.perception.det_queue)
    t, timed = env.run_until(Command.zero(), 20.0)
    assert len(env.perception.det_queue) > rows
    assert timed and all(arrival <= t for arrival, _ in timed)
    assert env.perception.pending > 64


def test_advance_until_stops_when_frames_arrive_unless_told_not_to():
    env = DiverApproachEnv(Scenario(distance_m=5.0, warmup_s=0.0))
    env.reset(seed=0)
    t, frames = env.advance_until(Command.zero(), 30.0)
    assert frames and t < 1.0
    t2, frames2 = env.advance_until(Command.zero(), 30.0, stop_on_frames=False)
    assert t2 == pytest.approx(30.0, abs=0.021) and len(frames2) > 100


def test_step_times_are_the_physics_grid():
    env = DiverApproachEnv(Scenario())
    assert env.step_time_s(0.05) == 3 * 0.02
    assert env.step_time_s(0.06) == 3 * 0.02
    assert env.step_time_s(0.0600001) == 4 * 0.02
    assert env.step_time_s(-1.0) == 0.0


def test_the_kernel_cache_is_named_after_every_kernel_source(tmp_path, monkeypatch):
    monkeypatch.setenv("ADROC_CACHE_DIR", str(tmp_path))
    path = _jit.cache_dir()
    assert path.parent == tmp_path and path.name == f"numba-{_jit.kernel_fingerprint()}"
    assert _jit.kernel_fingerprint() == _jit.kernel_fingerprint()
    # every file with compiled or jitable code is hashed (a moved kernel must not be missed)
    root = Path(_jit.__file__).parent
    kernels = {f.relative_to(root).as_posix() for f in root.rglob("*.py")
               if "@jitable" in f.read_text(encoding="utf-8")
               or "= compiled(" in f.read_text(encoding="utf-8")}
    assert {"perception/kernel.py", "env_kernel.py"} <= kernels <= set(_jit.KERNEL_SOURCES)


_FALLBACK = """
import json, sys
from adroc.config import load_preset
from adroc.sim.scenario import Scenario
from adroc.sim.closed_loop import run_adroc
from adroc.sim import _jit
r = run_adroc(Scenario(distance_m=6.0, angle_deg=45.0, time_limit_s=15.0),
              load_preset("paper"), seed=7, log=False)
logged = run_adroc(Scenario(distance_m=6.0, angle_deg=45.0, time_limit_s=3.0),
                   load_preset("paper"), seed=7, log=True).log
json.dump({"jit": _jit.NUMBA_AVAILABLE, "end": [r.end_reason, r.end_time_s],
           "d": [r.final_distance_m, r.min_distance_m],
           "tr": [[t.time_s, t.to_state.value] for t in r.transitions],
           "log": logged.column("distance_m").tolist()}, sys.stdout)
"""


@pytest.mark.slow
@pytest.mark.skipif(not _jit.NUMBA_AVAILABLE, reason="compares the compiled and plain runs")
def test_the_plain_python_kernels_give_the_compiled_result():
    runs = {}
    for disable in ("0", "1"):
        env = {**os.environ, "NUMBA_DISABLE_JIT": disable}
        out = subprocess.run([sys.executable, "-c", _FALLBACK], env=env, check=True,
                             capture_output=True, text=True, timeout=600).stdout
        runs[disable] = json.loads(out)
    assert runs["0"]["jit"] and not runs["1"]["jit"]
    assert runs["0"]["end"] == runs["1"]["end"] and runs["0"]["tr"] == runs["1"]["tr"]
    assert runs["0"]["d"] == pytest.approx(runs["1"]["d"], rel=1e-9)
    assert len(runs["0"]["log"]) == len(runs["1"]["log"]) > 100  # the recorded trajectory
    assert runs["0"]["log"] == pytest.approx(runs["1"]["log"], rel=1e-9)


def test_shortage_reports_what_the_arrays_lack():
    env = DiverApproachEnv(Scenario())
    env.reset(seed=0)
    p = env.perception
    det, pose, fp = p.coverage

    def short(t: float, det_cov: int = det, pose_cov: int = pose, n_fp: int = fp) -> int:
        return PS.shortage(p.kernel_arrays, det_cov, pose_cov, n_fp, t)

    assert short(0.1) == 0
    assert short(0.1, det_cov=int(p.state[PS.DET_FRAMES])) == PS.SHORT_DET
    assert short(0.1, pose_cov=int(p.state[PS.POSE_FRAMES])) == PS.SHORT_POSE
    assert short(0.1, n_fp=int(p.state[PS.FP_U]) + 1) == PS.SHORT_FP
    assert short(math.inf) == PS.SHORT_STALLS


def test_water_profiles_are_parsed_once_and_shared():
    assert load_water_profile("clear") is load_water_profile("clear")
    assert np.isfinite(load_water_profile("cloudy").beam_attenuation_per_m)


def test_bad_times_and_poses_are_refused_before_the_kernels_see_them():
    from adroc.errors import InputError
    from adroc.sim.camera import Camera
    from adroc.sim.diver.model import Diver
    from adroc.sim.perception.model import SimPerception

    diver = Diver((0.0, 0.0, 2.0), math.pi, drift=None)
    with pytest.raises(InputError, match="finite"):
        diver.update(math.inf)
    sp = SimPerception(Camera.from_hfov(), load_water_profile("clear"),
                       load_perception_profile("clear"), np.random.default_rng(0))
    eye = np.eye(3)
    with pytest.raises(InputError, match="capture time must be finite"):
        sp.capture(math.nan, np.zeros(3), eye, diver)
    with pytest.raises(InputError, match="camera pose"):
        sp.capture(0.0, np.array([0.0, math.nan, 0.0]), eye, diver)
    with pytest.raises(InputError, match="camera pose"):
        sp.capture(0.0, np.zeros(2), eye, diver)


def test_a_long_gap_between_captures_skips_the_missed_slots_at_once():
    from adroc.sim.camera import Camera, camera_to_ned
    from adroc.sim.diver.model import Diver
    from adroc.sim.perception.model import SimPerception

    diver = Diver((0.0, 0.0, 2.0), math.pi, drift=None)
    sp = SimPerception(Camera.from_hfov(), load_water_profile("clear"),
                       load_perception_profile("clear"), np.random.default_rng(0))
    look = camera_to_ned(np.eye(3))
    pos = np.array([-5.0, 0.0, 2.0])
    sp.capture(0.0, pos, look, diver)
    diver.update(1e7)  # 116 days later: one capture, not 1.5e8 loop turns
    sp.capture(1e7, pos, look, diver)
    assert sp.last_detection is not None and sp.last_detection.capture_s == 1e7
    assert sp.next_capture_s > 1e7
