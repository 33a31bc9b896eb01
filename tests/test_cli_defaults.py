"""CLI defaults come from the tree and the dataclasses, choices from the registries (issue 10)."""

from __future__ import annotations

import ast
import typing
from pathlib import Path

import pytest

from adroc.cli import build_parser, main
from adroc.config import DEFAULT_PRESET, VehicleLinkConfig
from adroc.config.vehicle_link import FlightMode, PilotOutput
from adroc.experiments.protocol import POOL_REPEATS
from adroc.perception.registry import DETECTORS, POSE_ESTIMATORS
from adroc.sim.scenario import DIVER_MOTIONS, Scenario
from adroc.sim.vehicle.actuation import ActuationModel

COMMANDS = Path(__file__).resolve().parents[1] / "src" / "adroc" / "commands"


def _action(argv: list[str], dest: str):
    parser = build_parser()
    sub = next(a for a in parser._subparsers._group_actions)  # noqa: SLF001 - argparse's own
    command = sub.choices[argv[0]]
    return next(a for a in command._actions if a.dest == dest)  # noqa: SLF001


def test_simulate_defaults_are_the_scenarios_own():
    args = build_parser().parse_args(["simulate", "--out", "x"])
    s = Scenario()
    assert (args.distance, args.angle, args.pool, args.shoulder_width) == (
        s.distance_m, s.angle_deg, s.pool, s.shoulder_width_m)
    assert (args.motion, args.push, tuple(args.current), args.fail_time) == (
        s.diver_motion, s.push_deg, s.current_ned_m_s, s.thruster_failure_time_s)
    assert (args.vehicle, args.time_limit, args.preset) == (s.vehicle, s.time_limit_s,
                                                            DEFAULT_PRESET)


def test_choices_are_the_types_and_registries_own():
    assert tuple(_action(["simulate"], "motion").choices) == DIVER_MOTIONS
    for cmd in ("simulate", "experiment", "sim-vehicle"):
        assert tuple(_action([cmd], "actuation").choices) == typing.get_args(ActuationModel)
    for cmd in ("mavlink", "ros2"):
        assert tuple(_action([cmd], "mode").choices) == typing.get_args(FlightMode)
        assert tuple(_action([cmd], "output").choices) == typing.get_args(PilotOutput)
    args = build_parser().parse_args(["experiment", "pool", "--out", "x"])
    assert (args.repeats, args.preset, args.vehicle) == (POOL_REPEATS, DEFAULT_PRESET,
                                                         Scenario().vehicle)


def test_the_link_flags_help_shows_the_link_sections_defaults():
    link = VehicleLinkConfig()
    assert f"{link.mode}" in _action(["mavlink"], "mode").help
    assert f"{link.rate_hz:g}" in _action(["ros2"], "rate").help


@pytest.mark.parametrize("flag", ["--detector", "--pose"])
def test_a_backend_name_is_checked_against_the_registry(flag, capsys):
    registry = DETECTORS if flag == "--detector" else POSE_ESTIMATORS
    with pytest.raises(SystemExit) as info:
        main(["video", "in.mp4", "--out", "o", flag, "bogus"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "unknown" in err and "'bogus'" in err
    assert f"registered: {', '.join([*registry.names(), 'none'])}" in err


def test_no_command_lists_choices_of_its_own():
    # Literal lists of choices belong to the types and registries (the experiment's name comes
    # from experiments.registry).  Left: mavlink's --perception, whose one choice is the
    # command's own input mode.
    found = []
    for path in sorted(COMMANDS.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.keyword) and node.arg == "choices" and isinstance(
                    node.value, ast.List | ast.Tuple):
                found.append((path.name, [ast.literal_eval(e) for e in node.value.elts]))
    assert found == [("mavlink.py", ["sim"])]
