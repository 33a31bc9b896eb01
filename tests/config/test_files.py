"""The one builder for data files: bundled name or path, one ``preset =`` key, deep merge."""

from __future__ import annotations

import pytest

from adroc.config import AdrocConfig, load_config, load_preset
from adroc.config.files import MAX_CHAIN, DataFiles
from adroc.errors import ConfigError

# The simulator's perception and vehicle profiles as they are bundled (the builder serves every
# family; sim/profile_files.py makes one family a kind).
PERCEPTION = DataFiles(what="perception profile", kind="perception profile", package="adroc",
                       folder="sim/profiles/perception", suffixes=(".toml",), legacy_key="base")
VEHICLES = DataFiles(what="vehicle profile", kind="vehicle profile", package="adroc",
                     folder="sim/profiles/vehicles", suffixes=(".toml",))


def test_bundled_names_of_each_family_are_found_and_kept_apart():
    assert {"clear", "cloudy"} <= set(PERCEPTION.names())
    assert {"loco", "bluerov2"} <= set(VEHICLES.names())
    assert not set(PERCEPTION.names()) & set(VEHICLES.names())


def test_a_file_inherits_from_a_bundled_file_with_preset_and_keeps_its_own_keys(tmp_path):
    path = tmp_path / "harbour.toml"
    path.write_text('preset = "clear"\nname = "harbour"\n[detector]\nrate_hz = 12.0\n')
    data = PERCEPTION.load(path)
    clear = PERCEPTION.load("clear")
    assert "preset" not in data and data["name"] == "harbour"
    assert data["detector"]["rate_hz"] == 12.0
    # the rest of the [detector] table comes from the bundled profile, key by key
    assert {k: v for k, v in data["detector"].items() if k != "rate_hz"} == {
        k: v for k, v in clear["detector"].items() if k != "rate_hz"}


def test_a_chain_of_paths_is_followed_relative_to_each_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "a.toml").write_text('preset = "paper"\n[drp]\nbox_target_ratio = 0.25\n')
    (tmp_path / "b.toml").write_text('preset = "sub/a.toml"\n[drp]\npose_target_ratio = 0.15\n')
    c = load_config(tmp_path / "b.toml")
    assert (c.drp.box_target_ratio, c.drp.pose_target_ratio) == (0.25, 0.15)
    assert c.name == "paper" and c.controller == load_preset("paper").controller


def test_an_inheritance_cycle_is_a_clear_error_that_shows_the_chain(tmp_path):
    (tmp_path / "a.toml").write_text('preset = "b.toml"\n')
    (tmp_path / "b.toml").write_text('preset = "a.toml"\n')
    with pytest.raises(ConfigError, match=r"'preset =' makes a cycle: .*a\.toml -> .*b\.toml -> "
                       r".*a\.toml"):
        load_config(tmp_path / "a.toml")
    (tmp_path / "self.yaml").write_text("preset: self.yaml\n")
    with pytest.raises(ConfigError, match="makes a cycle"):
        load_config(tmp_path / "self.yaml")


def test_an_over_long_chain_is_refused(tmp_path):
    for i in range(MAX_CHAIN + 1):
        (tmp_path / f"f{i}.toml").write_text(f'preset = "f{i + 1}.toml"\n')
    (tmp_path / f"f{MAX_CHAIN + 1}.toml").write_text("")
    with pytest.raises(ConfigError, match=f"more than {MAX_CHAIN} files"):
        load_config(tmp_path / "f0.toml")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("preset = 3\n", r"preset must be a preset name or a path, got 3"),
        ('preset = "nope"\n', r"unknown preset 'nope'; available: .*paper"),
        ('preset = "missing.toml"\n', r"cannot read configuration file .*missing\.toml"),
    ],
)
def test_a_bad_preset_reference_is_named(tmp_path, text, match):
    path = tmp_path / "c.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match):
        load_config(path)


def test_the_legacy_base_key_still_works_with_a_deprecation_message(tmp_path):
    path = tmp_path / "w.toml"
    path.write_text('base = "cloudy"\nname = "old"\n')
    with pytest.warns(DeprecationWarning, match="'base =' is deprecated, write 'preset ='"):
        data = PERCEPTION.load(path)
    assert data["name"] == "old" and "base" not in data
    assert data["detector"] == PERCEPTION.load("cloudy")["detector"]
    path.write_text('base = "cloudy"\npreset = "clear"\n')
    with pytest.raises(ConfigError, match="both 'preset' and 'base'"):
        PERCEPTION.load(path)


def test_a_family_without_a_legacy_key_treats_base_as_an_ordinary_key(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('base = "paper"\n')
    with pytest.raises(ConfigError, match="unknown configuration key 'base'"):
        load_config(path)


def test_a_file_without_preset_starts_from_the_defaults_which_are_the_paper(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(f'name = "paper"\ndescription = "{load_preset("paper").description}"\n')
    assert load_config(path) == load_preset("paper")
    assert AdrocConfig(name="paper", description=load_preset("paper").description) == load_config(
        path)


def test_the_simulators_profiles_inherit_through_the_same_key(tmp_path):
    from adroc.sim.vehicle.profile import load_vehicle_profile
    from adroc.sim.water import load_water_profile

    heavy = tmp_path / "heavy.toml"
    heavy.write_text('preset = "loco"\nname = "heavy-loco"\nmass_kg = 15.0\n')
    loco, p = load_vehicle_profile("loco"), load_vehicle_profile(heavy)
    assert (p.name, p.mass_kg) == ("heavy-loco", 15.0)
    assert p.quadratic_damping == loco.quadratic_damping and p.thrusters == loco.thrusters
    murky = tmp_path / "murky.toml"
    murky.write_text('preset = "clear"\nname = "murky"\nbeam_attenuation_per_m = 0.9\n')
    w = load_water_profile(murky)
    assert (w.name, w.beam_attenuation_per_m) == ("murky", 0.9)
    assert w.perception == load_water_profile("clear").perception
