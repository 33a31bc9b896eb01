"""The link's failsafe rules on constructed times (no network, no clock)."""

from __future__ import annotations

import math

import pytest

from adroc.bridges.failsafe import Action, Inputs, Supervisor
from adroc.config.vehicle_link import VehicleLinkConfig
from adroc.errors import ConfigError

pytestmark = pytest.mark.mavlink
CFG = VehicleLinkConfig()  # heartbeat 2 s, command 0.5 s, perception 1 s, stall 2 s


def fresh(now: float, **late: float) -> Inputs:
    times = {"heartbeat_at_s": now, "loop_alive_at_s": now, "command_at_s": now,
             "perception_at_s": now}
    times.update({k: now - v for k, v in late.items()})
    return Inputs(now, **times)


def test_fresh_inputs_send_the_command():
    s = Supervisor(CFG)
    assert s.decide(fresh(10.0)) is Action.COMMAND
    assert sum(s.counts.values()) == 0


def test_before_the_first_command_neutral_is_sent_and_nothing_is_counted():
    s = Supervisor(CFG)
    x = Inputs(1.0, 1.0, 1.0, -math.inf, -math.inf)
    assert s.decide(x) is Action.NEUTRAL
    assert sum(s.counts.values()) == 0


def test_a_stale_command_gives_neutral_counted_once_per_episode():
    s = Supervisor(CFG)
    assert s.decide(fresh(10.0, command_at_s=0.51)) is Action.NEUTRAL
    assert s.decide(fresh(10.1, command_at_s=0.61)) is Action.NEUTRAL
    assert s.decide(fresh(10.2)) is Action.COMMAND
    assert s.decide(fresh(10.3, command_at_s=0.6)) is Action.NEUTRAL
    assert s.counts["stale_command"] == 2
    assert s.decide(fresh(10.4, command_at_s=0.5)) is Action.COMMAND  # the limit is inclusive


def test_stale_perception_gives_neutral():
    s = Supervisor(CFG)
    assert s.decide(fresh(10.0, perception_at_s=1.01)) is Action.NEUTRAL
    assert s.counts["stale_perception"] == 1
    assert s.decide(fresh(10.0, perception_at_s=0.99)) is Action.COMMAND


def test_a_stalled_loop_stops_streaming():
    s = Supervisor(CFG)
    x = fresh(10.0, loop_alive_at_s=2.01, command_at_s=2.01)
    assert s.decide(x) is Action.SILENT
    assert s.counts["stall"] == 1 and s.counts["stale_command"] == 0


def test_heartbeat_loss_gives_neutral_and_link_lost_until_it_returns(caplog):
    s = Supervisor(CFG)
    with caplog.at_level("WARNING", logger="adroc.mavlink"):
        assert s.decide(fresh(10.0, heartbeat_at_s=2.01)) is Action.NEUTRAL
        assert not s.link_up
        # Lost link wins over a stalled loop: neutral, not silence.
        assert s.decide(fresh(10.5, heartbeat_at_s=2.51, loop_alive_at_s=3.0)) is Action.NEUTRAL
        assert s.decide(fresh(11.0)) is Action.COMMAND
    assert s.link_up
    assert s.counts["link_lost"] == 1 and s.counts["link_restored"] == 1
    assert "link lost" in caplog.text and "link restored" in caplog.text


def test_the_vehicle_link_section_is_validated():
    with pytest.raises(ConfigError, match="rate_hz must be >= 10"):
        VehicleLinkConfig(rate_hz=5.0)
    with pytest.raises(ConfigError, match="stall_timeout_s"):
        VehicleLinkConfig(stall_timeout_s=0.2, command_timeout_s=0.5)
    with pytest.raises(ConfigError, match="pitch_axis = 'heave'"):
        VehicleLinkConfig(output="rc-override", channel_map="loco", pitch_axis="pitch")


def test_the_vehicle_link_section_loads_from_the_tree():
    from adroc.config import config_from_dict, load_preset

    cfg = load_preset("paper").replace(**{"vehicle_link.rate_hz": 20.0})
    assert cfg.vehicle_link.rate_hz == 20.0
    with pytest.raises(ConfigError, match="vehicle_link.output must be one of"):
        config_from_dict({"vehicle_link": {"output": "servo"}})
    with pytest.raises(ConfigError, match="unknown configuration key 'vehicle_link.port'"):
        config_from_dict({"vehicle_link": {"port": 1}})
