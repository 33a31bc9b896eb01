"""The simulator's compiled kernels, and compiling them up front with visible progress.

Numba compiles a kernel on its first call, and the first run in a fresh
environment spends several seconds there (``adroc bench compile`` measures
it); later runs load the machine code from the disk cache
(:func:`adroc.sim._jit.cache_dir`).  :func:`prepare_kernels` does that work
at a moment of the caller's choosing: an experiment calls it before it
starts its workers, so the compile happens once, is announced ("compiling
the simulator's kernels, first run only") with its own progress bar, and the
trial bar that follows measures trials only.  The workers inherit the
compiled code (or load it from the cache the parent wrote).

Each entry point is compiled for one explicit signature, the one the world
calls it with; the compiled world kernel links the others' machine code
instead of compiling their source again.
"""

from __future__ import annotations

import importlib
import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from adroc.sim import _jit

ANNOUNCEMENT = "compiling the simulator's kernels, first run only"


@dataclass(frozen=True, slots=True)
class EntryPoint:
    """One compiled kernel: where it is, its argument types, its share of the compile time."""

    name: str
    module: str
    attribute: str
    arguments: str
    """Argument types, :func:`adroc.sim._jit.argument_types` notation (classes: :func:`bundles`)."""
    weight: float
    """Relative compile time (seconds measured on a 2-core Xeon VM; for the progress bar only)."""

    def dispatcher(self) -> Any:
        """The numba dispatcher (or, without numba, the plain function)."""
        return getattr(importlib.import_module(self.module), self.attribute)


ENTRY_POINTS: tuple[EntryPoint, ...] = (
    EntryPoint("thruster mixer", "adroc.sim.vehicle.thrusters", "set_thrust_compiled",
               "a2 a2 a2 f f f b", 0.6),
    EntryPoint("camera pose", "adroc.sim.vehicle.kernel", "camera_position_compiled",
               "a1 a1", 0.15),
    EntryPoint("camera rotation", "adroc.sim.vehicle.kernel", "camera_rotation_compiled",
               "a1 a1 a1", 0.1),
    EntryPoint("vehicle dynamics", "adroc.sim.vehicle.kernel", "vehicle_step_compiled",
               "VehicleArrays(a1 a2 a2 a1 a1 a1 a2) f f f f", 1.3),
    EntryPoint("diver motion", "adroc.sim.diver.motion", "evaluate_motion_compiled",
               "a1 a2 a2", 0.5),
    EntryPoint("simulated perception", "adroc.sim.perception.kernel", "capture_compiled",
               "PerceptionArrays(a1 a2 a2 a2 a1 a2 a2 a2 a2 a2) f CameraPose(f f f a1) "
               "DiverPose(f f f f i f f f f r3)", 3.1),
    EntryPoint("frame delivery", "adroc.sim.perception.state", "mark_arrivals_compiled",
               "PerceptionArrays(a1 a2 a2 a2 a1 a2 a2 a2 a2 a2) f", 0.4),
    EntryPoint("world loop", "adroc.sim.env_kernel", "run_ticks_compiled",
               "a1 VehicleArrays(a1 a2 a2 a1 a1 a1 a2) DiverArrays(a1 a2 a2 r3) "
               "PerceptionArrays(a1 a2 a2 a2 a1 a2 a2 a2 a2 a2) a2", 1.1),
)
"""Every kernel the simulator compiles, in compile order (callees before their callers)."""

_MARKER = "compiled.json"


def bundles() -> dict[str, type]:
    """The NamedTuples of arrays the kernels take, by name (for the argument specs)."""
    from adroc.sim.diver import motion as diver_motion
    from adroc.sim.perception import state as perception_state
    from adroc.sim.vehicle import kernel as vehicle_kernel

    classes: list[type] = [
        vehicle_kernel.VehicleArrays, diver_motion.DiverArrays, perception_state.PerceptionArrays,
        perception_state.CameraPose, perception_state.DiverPose,
    ]
    return {c.__name__: c for c in classes}


def _stamp() -> dict[str, Any]:
    """What numba's cache index checks: each kernel source's mtime and size, and Python."""
    here = Path(__file__).parent
    files = {name: [st.st_mtime, st.st_size] for name in _jit.KERNEL_SOURCES
             for st in [os.stat(here / name)]}
    return {"python": list(sys.version_info[:2]), "files": files}


def kernels_cached() -> bool:
    """Whether the disk cache holds every kernel for these sources (so no compile is due)."""
    try:
        marker = json.loads((_jit.cache_dir() / _MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return bool(marker == _stamp())


def compile_kernels(on_kernel: Callable[[EntryPoint, bool], None] | None = None) -> float:
    """Compile (or load from the cache) every kernel now; the seconds it took.

    ``on_kernel(entry, done)`` is called before (``done`` False) and after
    (True) each one.  Without numba this does nothing.
    """
    start = time.perf_counter()
    if not _jit.NUMBA_AVAILABLE:
        return 0.0
    for entry in ENTRY_POINTS:
        if on_kernel is not None:
            on_kernel(entry, False)
        entry.dispatcher().compile(_jit.argument_types(entry.arguments, bundles()))
        if on_kernel is not None:
            on_kernel(entry, True)
    try:
        path = _jit.cache_dir() / _MARKER
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(_stamp()), encoding="utf-8")
    except OSError:  # a read-only cache: numba falls back to its own places; nothing to mark
        pass
    return time.perf_counter() - start


def prepare_kernels(*, progress: bool = True) -> float | None:
    """Compile the kernels before a run; announce it with a progress bar on a cold cache.

    Returns the seconds spent compiling on a cold cache, None when the kernels
    were cached (they are loaded then, in well under a second) or numba is
    not installed.  The progress bar goes to stderr.
    """
    if not _jit.NUMBA_AVAILABLE:
        return None
    if kernels_cached():
        compile_kernels()
        return None
    if not progress:
        return compile_kernels()
    total = sum(e.weight for e in ENTRY_POINTS)
    bar = _bar(total)
    try:
        seconds = compile_kernels(bar.kernel)
    finally:
        bar.close()
    return seconds


class _PlainBar:
    """The compile progress as lines, where tqdm is missing."""

    def __init__(self, total: float) -> None:
        self.total, self.done = total, 0.0
        print(f"{ANNOUNCEMENT} ...", file=sys.stderr, flush=True)

    def kernel(self, entry: EntryPoint, done: bool) -> None:
        if done:
            self.done += entry.weight
            print(f"  {100 * self.done / self.total:3.0f} % {entry.name}", file=sys.stderr,
                  flush=True)

    def close(self) -> None:
        pass


class _TqdmBar:
    """The compile progress as a tqdm bar in percent, naming the kernel in the works."""

    def __init__(self, total: float) -> None:
        from tqdm import tqdm

        self._bar = tqdm(total=total, desc=ANNOUNCEMENT, file=sys.stderr, dynamic_ncols=True,
                         bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}{postfix}",
                         mininterval=0.0)
        self._bar.refresh()

    def kernel(self, entry: EntryPoint, done: bool) -> None:
        if done:
            self._bar.update(entry.weight)
        else:
            self._bar.set_postfix_str(entry.name)

    def close(self) -> None:
        self._bar.close()


def _bar(total: float) -> _PlainBar | _TqdmBar:
    try:
        importlib.import_module("tqdm")
    except ImportError:  # pragma: no cover - tqdm is in the sim extra, with numba
        return _PlainBar(total)
    return _TqdmBar(total)
