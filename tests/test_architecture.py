"""The rooms' import rules (ARCHITECTURE.md): arrows point down, the core is pure."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "adroc"
BASE = {"adroc.types", "adroc.config", "adroc.config_perception", "adroc.errors",
        "adroc._validate", "adroc._loading", "adroc._optional", "adroc._paths",
        "adroc.config_vehicle_link", "adroc.record", "adroc.config_targeting"}

# room -> adroc modules (prefixes) it may import, beyond itself
ALLOWED = {
    "core": BASE,
    "sim": BASE | {"adroc.core"},
    "viz": BASE | {"adroc.core"},
    "perception": BASE,  # backends only: image -> PerceptionFrame, no application glue
    "experiments": BASE | {"adroc.core", "adroc.sim", "adroc.viz"},
    # Application glue: the video pipeline, video replay, MCAP field logs and their replay.
    "replay": BASE | {"adroc.core", "adroc.perception", "adroc.viz", "adroc.sim"},
    # The robot-facing ends (ROS 2, MAVLink, the simulated ArduSub vehicle): above the glue,
    # whose pipeline, recording and ROS conventions (adroc.replay.flu) they use.
    "bridges": BASE | {"adroc.core", "adroc.sim", "adroc.perception", "adroc.viz",
                       "adroc.replay"},
}
STDLIB_ONLY_IN_CORE = {"numpy", "scipy", "cv2", "mediapipe", "onnxruntime", "matplotlib",
                       "numba", "distributed", "dask", "yaml", "tqdm"}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _room_files(room: str) -> list[Path]:
    return sorted((SRC / room).rglob("*.py"))


@pytest.mark.parametrize("room", sorted(ALLOWED))
def test_each_room_imports_only_the_rooms_below_it(room):
    allowed = ALLOWED[room] | {f"adroc.{room}"}
    bad = []
    for path in _room_files(room):
        for name in _imports(path):
            if name == "adroc" or name.startswith("adroc."):
                if not any(name == a or name.startswith(a + ".") for a in allowed):
                    bad.append(f"{path.relative_to(SRC)} imports {name}")
    assert not bad, "\n".join(bad)


def test_the_core_imports_no_optional_or_heavy_library():
    bad = [
        f"{p.relative_to(SRC)} imports {n}"
        for p in _room_files("core")
        for n in _imports(p)
        if n.split(".")[0] in STDLIB_ONLY_IN_CORE
    ]
    assert not bad, "\n".join(bad)


def test_the_import_scan_sees_imports_inside_functions_too():
    # Not vacuous: the scan finds the sim's lazy import of the water profile loader, say.
    found = set().union(*(_imports(p) for p in _room_files("sim")))
    assert "adroc.core.adroc" in found and "adroc.sim.water" in found
    lazy = set().union(*(_imports(p) for p in _room_files("replay")))
    assert "adroc.viz.video" in lazy  # drawn only when a video is written
