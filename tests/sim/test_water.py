"""Water profiles: bundled values, the strict loader, the link to a perception profile, contrast."""

from __future__ import annotations

import dataclasses
import math
import re
from importlib import resources
from pathlib import Path

import pytest

from adroc.errors import ConfigError
from adroc.sim.perception.profile import load_perception_profile
from adroc.sim.water import load_water_profile, water_profile_names

PROFILE_DIR = resources.files("adroc") / "sim" / "profiles"
SOURCED = ("source", "assumption", "calibration", "paper", "as clear", "default camera",
           "perception")


def write(tmp_path: Path, text: str, name: str = "pool.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_clear_and_cloudy_are_bundled_with_their_attenuations() -> None:
    assert {"clear", "cloudy"} <= set(water_profile_names())
    clear, cloudy = load_water_profile("clear"), load_water_profile("cloudy")
    assert clear.beam_attenuation_per_m == 0.13  # docs/sources.md#water: clear / tap water
    assert 0.35 <= cloudy.beam_attenuation_per_m <= 0.6
    assert (clear.perception, cloudy.perception) == ("clear", "cloudy")


def test_the_water_profile_holds_only_water() -> None:
    fields = {f.name for f in dataclasses.fields(load_water_profile("clear"))}
    assert fields == {"name", "description", "beam_attenuation_per_m", "inherent_contrast",
                      "perception"}


def test_contrast_decays_exponentially_with_range() -> None:
    water = load_water_profile("cloudy")
    c = water.beam_attenuation_per_m
    for range_m in (0.0, 1.0, 4.5, 12.0):
        assert water.contrast(range_m) == pytest.approx(math.exp(-c * range_m))
    assert water.black_target_visibility_m == pytest.approx(4.6 / c)


@pytest.mark.parametrize("kind", ["water", "perception"])
@pytest.mark.parametrize("name", ["clear", "cloudy"])
def test_every_bundled_value_states_its_source_or_assumption(kind: str, name: str) -> None:
    lines = (PROFILE_DIR / kind / f"{name}.toml").read_text(encoding="utf-8").splitlines()
    for line in lines:
        if re.match(r"^\s*\w+\s*=", line) and not re.match(r"^(name|description)\b", line):
            comment = line.partition("#")[2].lower()
            assert any(w in comment for w in SOURCED), line


def test_a_user_profile_on_a_base_overrides_only_what_it_names(tmp_path: Path) -> None:
    path = write(tmp_path, 'base = "clear"\nname = "harbour"\nbeam_attenuation_per_m = 0.6\n')
    harbour, clear = load_water_profile(path), load_water_profile("clear")
    assert harbour.name == "harbour" and harbour.beam_attenuation_per_m == 0.6
    assert harbour.perception == clear.perception == "clear"
    assert load_water_profile(str(path)) == harbour


def test_a_full_profile_loads_without_a_base(tmp_path: Path) -> None:
    text = (PROFILE_DIR / "water" / "clear.toml").read_text(encoding="utf-8")
    assert load_water_profile(write(tmp_path, text)) == load_water_profile("clear")


def test_a_perception_path_is_relative_to_the_water_file(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    write(tmp_path / "sub", 'base = "clear"\nname = "dim"\n[detector]\nrate_hz = 7.5\n',
          "dim.toml")
    water = load_water_profile(write(tmp_path, 'base = "cloudy"\nperception = "sub/dim.toml"\n'))
    assert Path(water.perception) == tmp_path / "sub" / "dim.toml"
    assert load_perception_profile(water.perception).detector.rate_hz == 7.5


def test_the_old_combined_profile_is_refused_with_where_its_sections_went(tmp_path: Path) -> None:
    path = write(tmp_path, 'base = "clear"\n[detector]\nrate_hz = 15.0\n')
    with pytest.raises(ConfigError, match=r"detector no longer belong in a water profile.*"
                                          r"perception"):
        load_water_profile(path)


def test_unknown_and_bad_keys_are_named_with_their_values(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="unknown key turbidity"):
        load_water_profile(write(tmp_path, 'base = "clear"\nturbidity = 3\n', "b.toml"))
    path = write(tmp_path, 'base = "clear"\nbeam_attenuation_per_m = "murky"\n', "d.toml")
    with pytest.raises(
        ConfigError, match="beam_attenuation_per_m must be a finite number, got 'murky'"
    ):
        load_water_profile(path)
    with pytest.raises(ConfigError, match="perception must be a string, got 3"):
        load_water_profile(write(tmp_path, 'base = "clear"\nperception = 3\n', "e.toml"))


def test_a_missing_key_without_a_base_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="missing key"):
        load_water_profile(write(tmp_path, 'name = "x"\n'))


def test_unknown_names_unreadable_files_and_bad_toml_are_config_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="unknown water profile 'soup'; available: clear"):
        load_water_profile("soup")
    with pytest.raises(ConfigError, match="cannot read"):
        load_water_profile(tmp_path / "absent.toml")
    with pytest.raises(ConfigError, match="cannot parse"):
        load_water_profile(write(tmp_path, "name = = 3\n"))
    with pytest.raises(ConfigError, match="unknown water profile 'soup'"):
        load_water_profile(write(tmp_path, 'base = "soup"\n', "e.toml"))


def test_profiles_are_frozen() -> None:
    water = load_water_profile("clear")
    with pytest.raises(dataclasses.FrozenInstanceError):
        water.beam_attenuation_per_m = 1.0  # type: ignore[misc]
