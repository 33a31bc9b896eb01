"""``adroc video`` and ``adroc bench perception`` end to end."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from perception_helpers import astronaut, letterbox_by_hand, tiny_darknet

cv2 = pytest.importorskip("cv2")
pytest.importorskip("mediapipe")

from adroc.cli import main  # noqa: E402
from adroc.perception.synthetic import zoom_frame  # noqa: E402

REQUIRED = ["frame", "time_s", "drp_target_x", "drp_target_y", "drp_pseudo_distance",
            "drp_pd_source"]


def _approach_video(path, frames=24, size=(640, 480)):
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, size)
    photo = astronaut()
    for k in range(frames):
        f = zoom_frame(photo, 0.5 + 0.6 * k / frames, (210.0, 300.0), *size)
        writer.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    writer.release()
    return path


def _rows(out):
    with (out / "drp.csv").open(encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_video_command_replays_adroc_with_pose_alone_and_writes_video_and_csv(tmp_path, capsys):
    video = _approach_video(tmp_path / "approach.mp4")
    out = tmp_path / "out"
    assert main(["video", str(video), "--out", str(out), "--replay", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["frames_processed"] == 24 and summary["frames_skipped"] == 0
    assert summary["pose_runs"] == 8 and summary["detector"] is None
    rows = _rows(out)
    assert all(c in rows[0] for c in REQUIRED + ["state", "cmd_surge", "cmd_yaw", "cmd_pitch"])
    assert len(rows) == 24 and all(r["drp_pd_source"] == "pose" for r in rows)
    assert {r["state"] for r in rows} == {"APPROACH"}
    cap = cv2.VideoCapture(str(out / "annotated.mp4"))
    count = 0
    while cap.read()[0]:
        count += 1
    assert count == 24 and int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) == 640


def test_image_folder_with_broken_empty_gray_rgba_and_odd_frames_skips_and_counts(tmp_path, capsys):
    folder = tmp_path / "frames"
    folder.mkdir()
    photo = astronaut()
    cv2.imwrite(str(folder / "00.png"), cv2.cvtColor(photo, cv2.COLOR_RGB2BGR))
    cv2.imwrite(str(folder / "01.png"), cv2.cvtColor(photo, cv2.COLOR_RGB2GRAY))
    cv2.imwrite(str(folder / "02.png"), cv2.cvtColor(photo, cv2.COLOR_RGB2BGRA))
    (folder / "03.jpg").write_bytes(b"\xff\xd8\xff\xe0 not really a jpeg")
    (folder / "04.png").write_bytes(b"")
    cv2.imwrite(str(folder / "05.png"), cv2.resize(photo, (333, 517))[:, :, ::-1])
    out = tmp_path / "out"
    assert main(["video", str(folder), "--out", str(out), "--fps", "10", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["frames_read"] == 6
    assert summary["frames_skipped"] == 2 and summary["skipped_by_reason"] == {"undecodable": 2}
    rows = _rows(out)
    bad = "skipped:undecodable"
    assert [r["status"] for r in rows] == ["ok", "ok", "ok", bad, bad, "ok"]
    assert all(r["drp_pseudo_distance"] for r in rows if r["status"] == "ok")


def test_video_command_runs_a_darknet_detector_without_pose(tmp_path, capsys):
    video = _approach_video(tmp_path / "v.mp4", frames=6, size=(320, 240))
    expected = (100.0, 40.0, 220.0, 200.0)
    cfg, weights, _ = tiny_darknet(tmp_path, letterbox_by_hand(expected, 320, 240))
    out = tmp_path / "out"
    args = ["video", str(video), "--out", str(out), "--detector", "darknet", "--cfg", str(cfg),
            "--weights", str(weights), "--pose", "none", "--json"]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["detector_runs"] == 3  # 15 Hz on a 30-fps video
    rows = _rows(out)
    assert {r["drp_pd_source"] for r in rows} == {"box"}
    assert float(rows[0]["drp_target_x"]) == pytest.approx(160.0, abs=1.0)
    assert float(rows[0]["drp_pseudo_distance"]) == pytest.approx(120.0 / (320 * 0.3), abs=0.01)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--detector", "onnx", "--pose", "onnx", "--model", "m.onnx"], "--model is ambiguous"),
        (["--model", "m.onnx"], "--model 'm.onnx' needs --detector onnx or --pose onnx"),
        (["--detector", "darknet", "--cfg", "missing.cfg", "--weights", "w"],
         "'missing.cfg' does not exist"),
        (["--pose", "onnx", "--model", "nowhere.onnx"], "'nowhere.onnx' does not exist"),
    ],
)
def test_bad_command_lines_fail_with_a_message_naming_the_problem(tmp_path, capsys, extra,
                                                                  message):
    video = _approach_video(tmp_path / "v.mp4", frames=2, size=(160, 120))
    assert main(["video", str(video), "--out", str(tmp_path / "o"), *extra]) == 1
    assert message in capsys.readouterr().err


def test_missing_and_undecodable_inputs_are_errors_naming_the_file(tmp_path, capsys):
    assert main(["video", str(tmp_path / "nope.mp4"), "--out", str(tmp_path / "o")]) == 1
    assert "'" + str(tmp_path / "nope.mp4") + "' does not exist" in capsys.readouterr().err
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"\x00" * 100)
    assert main(["video", str(junk), "--out", str(tmp_path / "o")]) == 1
    assert "junk.mp4' is not a video OpenCV can decode" in capsys.readouterr().err


def test_truncated_weights_on_the_command_line_is_an_error_naming_the_file(tmp_path, capsys):
    video = _approach_video(tmp_path / "v.mp4", frames=2, size=(160, 120))
    cfg, weights, _ = tiny_darknet(tmp_path, (10, 10, 40, 40))
    weights.write_bytes(weights.read_bytes()[:-8])
    args = ["video", str(video), "--out", str(tmp_path / "o"), "--detector", "darknet",
            "--cfg", str(cfg), "--weights", str(weights)]
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "tiny.weights" in err and "truncated: 8 bytes (2 parameters) missing" in err


def test_bench_perception_prints_one_json_object_with_the_pipeline_rate(capsys):
    assert main(["bench", "perception", "--json", "--quick"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["pipeline_fps"] > 0
    backends = result["backends"]
    assert backends["darknet_yolov4_tiny_320_1class_random_weights"]["median_ms"] > 0
    assert backends["mediapipe_blazepose_full_tracking"]["fps"] > 0
    assert np.isfinite(result["every_frame_fps"])
    from adroc.bench.perception import rows

    table = rows(result)  # the human view: the target row carries the verdict
    assert table[0].target == ">= 15 fps"
    assert table[0].passed == (result["pipeline_fps"] >= 15.0)
    assert table[1].passed is None  # "keeps up with a 30-fps camera" is no target
