"""``adroc simulate --mcap`` and ``adroc replay``: the file, read back by mcap's own reader,
holds every channel; the replay is bit-identical; another preset shows the divergence."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("mcap_ros2")
pytest.importorskip("cv2")

from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402

from adroc.cli import main  # noqa: E402
from adroc.replay.rerun import compare, read_run, rerun  # noqa: E402

SIM_CHANNELS = {
    "/adroc/config": "std_msgs/String",
    "/adroc/perception": "adroc_msgs/PerceptionFrame",
    "/adroc/core_step": "adroc_msgs/CoreStep",
    "/adroc/drp": "geometry_msgs/PointStamped",
    "/adroc/state": "std_msgs/String",
    "/adroc/transition": "adroc_msgs/Transition",
    "/adroc/cmd_vel": "geometry_msgs/TwistStamped",
    "/sim/truth": "adroc_msgs/GroundTruth",
    "/sim/vehicle_pose": "geometry_msgs/PoseStamped",
    "/sim/diver_pose": "geometry_msgs/PoseStamped",
    "/sim/camera_view": "sensor_msgs/CompressedImage",
}


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim")
    assert main(["simulate", "--distance", "4", "--time-limit", "8", "--no-figures",
                 "--out", str(out), "--mcap", str(out / "run.mcap")]) == 0
    return out


def test_simulate_mcap_holds_every_channel_as_ros2_cdr_read_by_mcaps_own_reader(sim_log):
    with (sim_log / "run.mcap").open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert reader.get_header().profile == "ros2"
        channels = {c.topic: (summary.schemas[c.schema_id].name, c.message_encoding)
                    for c in summary.channels.values()}
        assert channels == {t: (name.replace("/", "/msg/"), "cdr")
                            for t, name in SIM_CHANNELS.items()}
        counts = summary.statistics.channel_message_counts
        assert all(counts[cid] > 0 for cid in summary.channels)
        decoded = {}
        for _, channel, _, msg in reader.iter_decoded_messages():
            decoded.setdefault(channel.topic, msg)
    assert decoded["/adroc/state"].data in ("INIT", "SEARCH", "APPROACH", "CONCLUDE")
    truth = decoded["/sim/truth"]
    assert 3.0 < truth.distance_m < 5.0 and truth.header.frame_id == "world"
    assert decoded["/sim/camera_view"].format == "jpeg"
    assert decoded["/sim/camera_view"].data[:2] == b"\xff\xd8"  # a JPEG
    summary_json = json.loads((sim_log / "summary.json").read_text())
    transitions = [(t["from"], t["to"]) for t in summary_json["transitions"]]
    assert ("INIT", "APPROACH") in transitions


def test_replay_with_the_recorded_config_is_bit_identical(sim_log, capsys):
    pytest.importorskip("matplotlib")  # the figures
    run = read_run(sim_log / "run.mcap")
    replayed = rerun(run)
    assert len(run.steps) > 50 and replayed == run.steps  # exact floats, every step
    assert compare(run.steps, replayed).first_divergence is None
    out = sim_log / "replay"
    assert main(["replay", str(sim_log / "run.mcap"), "--out", str(out), "--check"]) == 0
    assert capsys.readouterr().out.startswith("bit-identical")
    summary = json.loads((out / "replay.json").read_text())
    assert summary["bit_identical"] and summary["identical_steps"] == summary["steps"]
    assert (out / "timeline.png").stat().st_size > 10_000


def test_replay_with_another_preset_reports_the_first_divergence(sim_log, capsys):
    pytest.importorskip("matplotlib")  # the figures
    out = sim_log / "replay-released"
    code = main(["replay", str(sim_log / "run.mcap"), "--preset", "released-code", "--out",
                 str(out), "--check"])
    assert code == 1
    summary = json.loads((out / "replay.json").read_text())
    d = summary["first_divergence"]
    assert not summary["bit_identical"] and summary["identical_steps"] < summary["steps"]
    assert d["recorded"] != d["replayed"] and d["time_s"] >= 0
    assert "diverges at step" in capsys.readouterr().out
    assert (out / "timeline.png").exists()


def test_replay_of_a_file_that_is_not_a_log_says_so(tmp_path, capsys):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file")
    assert main(["replay", str(bad), "--out", str(tmp_path / "o")]) == 1
    assert "is not a readable MCAP log" in capsys.readouterr().err
    assert main(["replay", str(tmp_path / "missing.mcap"), "--out", str(tmp_path / "o")]) == 1
    assert "does not exist" in capsys.readouterr().err


def test_an_independent_ros2_bag_reader_decodes_every_message(sim_log):
    """rosbags (a ROS 2 bag library without ROS) reads the file; the standard types decode with
    its stock ROS 2 Kilted definitions, so the schemas written are the real ones."""
    rosbags = pytest.importorskip("rosbags.rosbag2")
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    stock = get_typestore(Stores.ROS2_KILTED)
    own = get_typestore(Stores.EMPTY)
    with rosbags.Reader(sim_log / "run.mcap") as reader:
        for c in reader.connections:
            own.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        seen = {}
        for con, _, raw in reader.messages():
            msg = own.deserialize_cdr(raw, con.msgtype)
            if not con.msgtype.startswith("adroc_msgs/"):
                assert repr(stock.deserialize_cdr(raw, con.msgtype)) == repr(msg)
            seen[con.topic] = msg
    assert set(seen) == set(SIM_CHANNELS)
    assert seen["/adroc/cmd_vel"].header.frame_id == "base_link"
    assert seen["/adroc/perception"].image_width == 640
