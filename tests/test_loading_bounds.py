"""Configuration files are untrusted: their size and shape are bounded before anything is built."""

from __future__ import annotations

from importlib import resources

import pytest

from adroc.config import load_config
from adroc.config.files import parse_table
from adroc.errors import ConfigError


def _alias_bomb(levels: int) -> str:
    lines = ['l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, levels):
        lines.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_a_yaml_alias_bomb_is_rejected_before_it_is_expanded(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(_alias_bomb(9), encoding="utf-8")  # 9**9 = 387 million strings
    with pytest.raises(ConfigError, match="more than 100000 values") as info:
        load_config(path)
    assert len(str(info.value)) < 300


def test_a_large_offending_value_is_truncated_in_the_message(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text(_alias_bomb(4) + "name: *l3\n", encoding="utf-8")  # 6,561 strings
    with pytest.raises(ConfigError, match="unknown configuration key 'l0'") as info:
        load_config(path)
    assert len(str(info.value)) < 300
    path.write_text("description: " + "[" + ", ".join(["1.5"] * 5000) + "]\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="description must be a string, got") as info:
        load_config(path)
    assert len(str(info.value)) < 300


def test_a_ten_thousand_level_dotted_toml_key_is_a_config_error(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text(".".join(["a"] * 10_000) + " = 1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="more than 32 deep"):
        load_config(path)
    path.write_text(".".join(['"a"'] * 10_000) + " = 1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="more than 32 deep"):
        load_config(path)


@pytest.mark.parametrize("suffix", [".toml", ".yaml"])
def test_deeply_nested_lists_are_a_config_error(tmp_path, suffix):
    path = tmp_path / f"nested{suffix}"
    sep = " = " if suffix == ".toml" else ": "
    path.write_text("name" + sep + "[" * 5000 + "]" * 5000 + "\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="nests tables or lists"):
        load_config(path)


def test_a_non_utf8_config_file_is_a_config_error(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    with pytest.raises(ConfigError, match="is not UTF-8 text"):
        load_config(path)


def test_a_config_path_that_is_a_directory_is_a_config_error(tmp_path):
    path = tmp_path / "dir.toml"
    path.mkdir()
    with pytest.raises(ConfigError, match="it is not a regular file"):
        load_config(path)


def test_every_bundled_data_file_passes_the_bounds():
    root = resources.files("adroc")
    files = [p for d in ("presets", "sim/profiles") for p in _walk(root / d)]
    assert len(files) >= 4
    for f in files:
        parse_table(f.read_text(encoding="utf-8"), suffix=".toml", what="file", where=f.name)


def test_dotted_keys_floats_and_strings_within_the_bounds_still_parse():
    dotted_string = ".".join(["a"] * 40)
    text = (f'a.b.c = 1.5\n[x."y.z"]\nq = "{dotted_string}"\n'
            'r = [[1, 2], [3.25]]  # a.b.c\n')
    data = parse_table(text, suffix=".toml", what="file", where="t")
    assert data["a"]["b"]["c"] == 1.5 and data["x"]["y.z"]["r"] == [[1, 2], [3.25]]


def _walk(node):  # a Traversable tree, files ending in .toml
    for child in node.iterdir():
        if child.is_dir():
            yield from _walk(child)
        elif child.name.endswith(".toml"):
            yield child
