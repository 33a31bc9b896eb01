"""Across processes: ``adroc ros2`` on a clip played at 15 fps with /clock in step commands,
Twist for Twist, what ``adroc video --replay`` commands on the same clip."""

from __future__ import annotations

import csv

import pytest

pytest.importorskip("rclpy")
cv2 = pytest.importorskip("cv2")
pytest.importorskip("mediapipe")

from ros2_helpers import FPS, Peer, start_node, stop_node, write_clip  # noqa: E402

from adroc.bridges.ros2.convert import command_to_flu  # noqa: E402
from adroc.cli import main  # noqa: E402
from adroc.config import load_preset  # noqa: E402
from adroc.perception.images import to_rgb  # noqa: E402
from adroc.perception.registry import make_pose_estimator  # noqa: E402
from adroc.replay.pipeline import Pipeline  # noqa: E402

pytestmark = [pytest.mark.ros2, pytest.mark.slow]
DOMAIN_ID = 41


def _video_replay_commands(paths):
    """Per-frame commands of the pipeline ``adroc video --replay`` runs (exact floats)."""
    config = load_preset("paper")
    pose = make_pose_estimator(config.perception.pose)
    pose.setup()
    try:
        pipeline = Pipeline(config, None, pose, replay=True)
        out = []
        for i, path in enumerate(paths):
            image = to_rgb(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), order="bgr")
            out.append((i / FPS, pipeline.process(i / FPS, image).command))
        return out
    finally:
        pose.shutdown()


def _at_control_ticks(per_frame, rate_hz):
    """The command after each controller tick t0 + k / rate: the command of the first frame
    at or after the tick (frames are closer together than ticks, so no tick is skipped)."""
    t0, period, last = per_frame[0][0], 1.0 / rate_hz, per_frame[-1][0]
    out, k, f = [], 0, 0
    while t0 + k * period <= last:
        tick = t0 + k * period
        while per_frame[f][0] < tick:
            f += 1
        out.append(per_frame[f][1])
        k += 1
    return out


def test_node_commands_equal_video_replay_twist_for_twist(tmp_path):
    paths = write_clip(tmp_path / "clip")
    frames = [cv2.imread(str(p), cv2.IMREAD_UNCHANGED) for p in paths]
    log = tmp_path / "run.mcap"
    proc = start_node(DOMAIN_ID, "--record", str(log), "--record-images-hz", "5",
                      "--ros-args", "-p", "use_sim_time:=true",
                      "-p", "image_reliable:=true", "-p", "queue_size:=100",
                      log=tmp_path / "node.log")
    peer = Peer(DOMAIN_ID)
    try:
        peer.wait_for_node()
        assert peer.call("start").success
        last = peer.play(frames, 0.0)
        # Keep the clock going a little (under the watchdog timeout) so the last ticks run.
        peer.run_clock(last, last + 0.3, 1.0 / FPS)
        per_frame = _video_replay_commands(paths)
        expected = _at_control_ticks(per_frame, load_preset("paper").controller.rate_hz)
        assert peer.spin_until(lambda: len(peer.twists) >= len(expected), 20.0), (
            len(peer.twists), len(expected), (tmp_path / "node.log").read_text()[-2000:])
        peer.spin(0.3)
    finally:
        peer.close()
        assert stop_node(proc) == 0
    got = [tw for _, tw in peer.twists]
    assert len(got) == len(expected) == 30
    want = [(c.surge, 0.0, 0.0, 0.0, command_to_flu(c).angular_y, command_to_flu(c).angular_z)
            for c in expected]
    assert got == want  # bit for bit
    assert sum(1 for c in expected if c.surge != 0 and c.yaw != 0 and c.pitch != 0) > 20
    # And the command line itself, at the 3 decimals of its CSV.
    out = tmp_path / "video"
    assert main(["video", str(tmp_path / "clip"), "--out", str(out), "--fps", str(FPS),
                 "--replay", "--no-video"]) == 0
    with (out / "drp.csv").open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    from_csv = _at_control_ticks([(float(r["time_s"]), r) for r in rows], 10.0)
    for row, tw in zip(from_csv, got, strict=True):
        for column, value in (("cmd_surge", tw[0]), ("cmd_yaw", -tw[5]), ("cmd_pitch", -tw[4])):
            assert abs(float(row[column]) - value) <= 0.0005 + 1e-12, (column, row, tw)
    _check_the_recording(log, got, len(paths))


def _check_the_recording(log, got, frames):
    """``--record`` wrote the core's calls: its replay is bit-identical, and its steps at the
    controller ticks are the Twists the node published."""
    from adroc.bridges.ros2.convert import command_to_flu as flu
    from adroc.replay.rerun import read_run, rerun

    run = read_run(log)
    assert run.topics["/adroc/perception"] == frames and run.topics["/adroc/image"] >= 10
    assert run.topics["/adroc/cmd_vel"] > 0 and run.topics["/adroc/drp"] > 0
    assert rerun(run) == run.steps
    ticks = [k * (1.0 / 10.0) for k in range(len(got))]  # t0 = 0 + k / 10 Hz, the core's slots
    first = {}
    for step in run.steps:  # a tick's step comes first; a step to the newest frame may follow
        first.setdefault(step.time_s, step.command)
    at_ticks = [first[t] for t in ticks]
    assert [(c.surge, flu(c).angular_y, flu(c).angular_z) for c in at_ticks] == [
        (tw[0], tw[4], tw[5]) for tw in got]
