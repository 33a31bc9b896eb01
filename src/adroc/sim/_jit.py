"""Numba plumbing for the simulator's kernels: optional import, jitable helpers, a safe cache.

Kernels are plain Python functions on flat arrays.  :func:`jitable` lets a
compiled caller inline one; :func:`compiled` (the one decorator the kernel
modules use) compiles an entry point with numba on its first call and caches
the machine code on disk; at import it does nothing but wrap the function.
numba is the one execution model: plain Python runs only where numba is
missing or disabled (``NUMBA_DISABLE_JIT=1``).

Numba keys its disk cache on the entry point's own file only, so a change to
a kernel it calls in another file would leave stale machine code in use.
The cache therefore lives in a directory named after a hash of every kernel
source file (and the numba version): any change to any of them starts a
fresh cache.  The directory is ``$ADROC_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/adroc`` or ``~/.cache/adroc``; where it cannot be written,
numba falls back to its usual ``__pycache__`` locations.

A cache file that cannot be read back (truncated by a full disk or a killed
process, or overwritten) would make numba raise ``UnpicklingError`` on every
run.  Loading is therefore guarded: such an error wipes the cache directory,
says so in one line on stderr, and the kernel is compiled afresh (and cached
again).
"""

from __future__ import annotations

import hashlib
import importlib
import os
import pickle
import shutil
import sys
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

KERNEL_SOURCES = (
    "vehicle/dynamics.py", "vehicle/thrusters.py", "vehicle/kernel.py", "diver/motion.py",
    "perception/state.py", "perception/detector_kernel.py", "perception/kernel.py",
    "env_kernel.py", "_layout.py",
)
"""The files of ``adroc.sim`` whose code (or offsets: ``_layout.py``) compiled kernels contain."""


def _load_numba() -> Any:
    try:
        return importlib.import_module("numba")
    except ImportError:
        return None


_numba = _load_numba()
NUMBA_AVAILABLE: bool = _numba is not None and not _numba.config.DISABLE_JIT
"""True when numba is importable (and not disabled with NUMBA_DISABLE_JIT=1)."""


def jitable(fn: F) -> F:
    """Let jitted callers compile ``fn``; ``fn`` itself stays plain Python."""
    if _numba is not None:
        importlib.import_module("numba.extending").register_jitable(fn)
    return fn


def kernel_fingerprint() -> str:
    """A hash of the kernel sources and the numba version (names the cache directory)."""
    h = hashlib.sha256(str(getattr(_numba, "__version__", "")).encode())
    here = Path(__file__).parent
    for name in KERNEL_SOURCES:
        h.update(name.encode())
        h.update((here / name).read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Where compiled kernels are cached (see the module docstring)."""
    root = os.environ.get("ADROC_CACHE_DIR")
    if root:
        base = Path(root)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        base = (Path(xdg) if xdg else Path.home() / ".cache") / "adroc"
    return base / f"numba-{kernel_fingerprint()}"


def argument_types(spec: str, namespace: Mapping[str, Any] | None = None) -> tuple[Any, ...]:
    """Numba argument types from a compact spec; needs numba.

    Tokens, space-separated: ``f`` float64, ``i`` int64, ``b`` boolean,
    ``a1``/``a2``/``a3`` a C-contiguous float64 array of that many dimensions,
    ``r1``/``r2``/``r3`` the same, read-only, and ``Name(tokens)`` the
    ``typing.NamedTuple`` class ``namespace[Name]`` holding those types.
    """
    if _numba is None:
        raise RuntimeError("argument_types needs numba")
    out, rest = _parse_types(spec, spec.replace("(", " ( ").replace(")", " ) ").split(),
                             namespace or {})
    if rest:
        raise ValueError(f"unbalanced ')' in {spec!r}")
    return tuple(out)


def _parse_types(spec: str, tokens: list[str], namespace: Mapping[str, Any]
                 ) -> tuple[list[Any], list[str]]:
    """The types of ``tokens`` up to an unmatched ``)`` (see :func:`argument_types`), the rest."""
    t = _numba.types
    scalars = {"f": t.float64, "i": t.int64, "b": t.boolean}
    out: list[Any] = []
    while tokens:
        token = tokens.pop(0)
        if token == ")":
            return out, [token, *tokens]
        if token in scalars:
            out.append(scalars[token])
        elif len(token) == 2 and token[0] in "ar" and token[1] in "123":
            out.append(t.Array(t.float64, int(token[1]), "C", readonly=token[0] == "r"))
        elif tokens[:1] == ["("] and isinstance(namespace.get(token), type):
            fields, tokens = _parse_types(spec, tokens[1:], namespace)
            if tokens[:1] != [")"]:
                raise ValueError(f"unclosed '(' after {token!r} in {spec!r}")
            tokens = tokens[1:]
            out.append(t.BaseTuple.from_types(fields, namespace[token]))
        else:
            raise ValueError(f"unknown argument type {token!r} in {spec!r}")
    return out, []


def compiled(fn: F) -> F:
    """``fn`` compiled by numba (see :func:`jit_compile`) when numba is available, else ``fn``.

    Kernel modules name their entry points with it, so that one compiled
    kernel calling another links the callee's machine code instead of
    compiling the callee's source a second time.
    """
    return jit_compile(fn) if NUMBA_AVAILABLE else fn


CORRUPT_CACHE_ERRORS: tuple[type[BaseException], ...] = (
    pickle.UnpicklingError, EOFError, ValueError, TypeError, AttributeError, ImportError,
    IndexError, KeyError,
)
"""What unpickling a damaged cache file raises (ValueError covers UnicodeDecodeError)."""

_reported: set[str] = set()


def reset_corrupt_cache(directory: Path, exc: BaseException) -> None:
    """Wipe ``directory`` after a failed cache load, and say so once per process on stderr."""
    shutil.rmtree(directory, ignore_errors=True)
    if str(directory) not in _reported:
        _reported.add(str(directory))
        print(f"adroc: the compiled-kernel cache {str(directory)!r} could not be read "
              f"({type(exc).__name__}: {str(exc)[:80]}); cleared it, recompiling",
              file=sys.stderr)


def _guard_cache_loads(compiled: Any, directory: Path) -> None:
    """Make a damaged cache file a cache miss (after :func:`reset_corrupt_cache`), not a crash."""
    cache: Any = getattr(compiled, "_cache", None)  # numba's FunctionCache of this dispatcher
    load = getattr(cache, "load_overload", None)
    if load is None:  # pragma: no cover - another numba layout: loads stay unguarded
        return

    def guarded_load(sig: Any, target_context: Any) -> Any:
        try:
            return load(sig, target_context)
        except CORRUPT_CACHE_ERRORS as exc:
            reset_corrupt_cache(directory, exc)
            return None  # numba compiles, then saves a fresh cache file

    cache.load_overload = guarded_load


def jit_compile(fn: F) -> F:
    """``fn`` compiled by numba on its first call (cached on disk); needs numba.

    Nothing happens at import: the dispatcher is made without a cache, and the
    cache (whose directory names a hash of the kernel sources) is attached
    just before the first compilation, which then loads the machine code from
    it when it is there.  A call from another compiled kernel counts as a
    first call too (numba compiles the callee through the same method).
    """
    if _numba is None:
        raise RuntimeError("jit_compile needs numba")
    dispatcher: Any = _numba.njit(cache=False)(fn)
    first_compile = dispatcher.compile

    def compile_with_cache(sig: Any) -> Any:
        del dispatcher.compile  # from now on numba's own method, straight
        config = _numba.core.config
        saved = config.CACHE_DIR
        directory = cache_dir()
        config.CACHE_DIR = str(directory)  # read once, when the dispatcher sets up its cache
        try:
            dispatcher.enable_caching()
        finally:
            config.CACHE_DIR = saved
        _guard_cache_loads(dispatcher, directory)
        return first_compile(sig)

    dispatcher.compile = compile_with_cache
    compiled_fn: F = dispatcher
    return compiled_fn
