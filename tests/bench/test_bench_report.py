"""``adroc bench``: the human table (rounded, with verdicts), ``--json`` keys, a closed stdout."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from adroc.bench.report import Row, at_least, at_most, format_table, rounded
from adroc.cli import main

CORE_JSON_KEYS = {"benchmark", "tick_us", "ticks", "repeats", "statistic", "target_tick_us",
                  "machine", "tick_us_adroc_plus"}
SIM_JSON_KEYS = {"benchmark", "realtime_factor", "realtime_factor_median", "realtime_factor_cpu",
                 "simulated_s", "wall_s", "realtime_factor_with_log", "repeats", "numba",
                 "statistic", "target_realtime_factor", "machine",
                 "realtime_factor_3_divers"}  # multi-sim: the several-diver world's speed


def test_figures_are_rounded_to_three_significant_digits():
    assert rounded(9.635468449999962) == "9.64"
    assert rounded(0.8999999999999999) == "0.900"
    assert rounded(2745.0790569007127) == "2745"
    assert rounded(0.000123456) == "0.000123"
    assert rounded(20000) == "20 000" and rounded(True) == "yes" and rounded(None) == "-"


def test_a_target_row_says_pass_or_fail():
    assert at_most("tick", 9.6, 50.0, "µs").passed is True
    assert at_most("tick", 60.0, 50.0, "µs").passed is False
    assert at_least("rate", 900.0, 1000.0, "x").target == ">= 1000 x"
    text = format_table("t", [at_most("tick", 60.0, 50.0, "µs"), Row("note", "x")])
    assert "FAIL" in text and "<= 50 µs" in text and "60.0 µs" in text


def test_bench_core_prints_a_short_table_with_a_verdict(capsys):
    assert main(["bench", "core", "--quick"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"one tick .* µs +<= 50 µs +(PASS|FAIL)", out)
    assert not re.search(r"\d\.\d{4,}", out)  # no unrounded figures
    assert "machine:" in out


def test_bench_json_keys_are_unchanged(capsys):
    assert main(["bench", "core", "--json", "--quick"]) == 0
    assert set(json.loads(capsys.readouterr().out)) == CORE_JSON_KEYS
    assert main(["bench", "sim", "--json", "--quick"]) == 0
    assert set(json.loads(capsys.readouterr().out)) == SIM_JSON_KEYS


def test_bench_sim_table_checks_the_realtime_target(capsys):
    assert main(["bench", "sim", "--quick"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"realtime factor, 60 s LoCO approach \(fastest\) +\d+ x +>= 1000 x "
                     r"+(PASS|FAIL)", out)


def test_a_closed_stdout_is_reported_in_one_line_not_a_traceback():
    proc = subprocess.Popen([sys.executable, "-m", "adroc", "bench", "core", "--quick"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader goes away before the table is written
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 1
    assert "Traceback" not in err
    assert "adroc bench: error: stdout is closed (broken pipe); the core results" in err


@pytest.mark.slow
def test_bench_compile_measures_a_cold_and_a_cached_compile(capsys):
    assert main(["bench", "compile", "--json", "--quick"]) == 0
    result = json.loads(capsys.readouterr().out)
    if result["numba"]:
        assert result["cold_s"] > result["cached_s"] > 0
    assert result["target_cold_s"] == 10.0
