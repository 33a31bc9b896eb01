from __future__ import annotations

import json

from adroc.cli import main


def test_calibrate_prints_the_ratio_and_what_it_assumed(capsys):
    code = main(["calibrate", "--sensor-width-mm", "6.17", "--focal-length-mm", "4.0",
                 "--image-width-px", "1920", "--shoulder-width-mm", "400",
                 "--ideal-distance-mm", "1500"])
    out = capsys.readouterr().out
    assert code == 0
    assert "target_shoulder_ratio = 0.1729" in out
    assert "shoulder width    400 mm" in out and "pinhole" in out


def test_calibrate_from_a_measurement_as_json(capsys):
    assert main(["calibrate", "--measured-shoulder-px", "128", "--image-width-px", "640",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["target_shoulder_ratio"] == 0.2


def test_calibrate_with_missing_figures_names_them(capsys):
    assert main(["calibrate", "--sensor-width-mm", "6.17"]) == 1
    err = capsys.readouterr().err
    assert "--focal-length-mm" in err and "--ideal-distance-mm" in err


def test_bench_core_json_has_tick_us(capsys):
    assert main(["bench", "core", "--json", "--quick"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["tick_us"] > 0 and result["machine"]["cores"] >= 1


def test_no_command_prints_help(capsys):
    assert main([]) == 2
    assert "calibrate" in capsys.readouterr().out
