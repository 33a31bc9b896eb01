"""What a run's results depend on, recorded in ``run.json``, and the check on resume.

A resumed run may only add trials to a folder whose trials were made by the
same code, data and arguments; anything else would silently mix results.
:func:`fingerprint` records the package version, a hash of the code
(every ``adroc/**/*.py``) and of every data file (the bundled presets and
profiles, and any profile given by path); the caller adds its arguments, the
configuration and the seeds.  :func:`check_run_manifest` refuses a folder
whose ``run.json`` differs, naming only the keys that differ.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import os
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from adroc._validate import short_repr
from adroc.errors import AdrocError, InputError, OutputError

PACKAGE_ROOT = Path(__file__).resolve().parents[1]
"""The ``adroc`` package folder, whose sources and data files are hashed."""
MANIFEST_NAME = "run.json"
MAX_LISTED_KEYS = 8
"""A refusal lists at most this many differing keys (and says how many more)."""


class RunMismatch(AdrocError, ValueError):
    """An output folder holds a run made with other arguments, code or data."""


def _sha256_of(paths: Iterable[Path], root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(paths):
        h.update(p.relative_to(root).as_posix().encode() + b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def code_sha256() -> str:
    """sha256 over the package's Python sources (path and content of each ``*.py``)."""
    return _sha256_of(PACKAGE_ROOT.rglob("*.py"), PACKAGE_ROOT)


def file_sha256(path: str | Path) -> str:
    """sha256 of one file's bytes; an unreadable file is an :class:`InputError`."""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as exc:
        raise InputError(f"cannot read {str(path)!r}: {exc.strerror or exc}") from exc


def fingerprint(profile_paths: Iterable[str | Path] = ()) -> dict[str, Any]:
    """Package version, code hash, and the hashes of the bundled and the given data files."""
    root = PACKAGE_ROOT
    bundled = sorted(
        p for d in ("presets", "sim/profiles") if (root / d).is_dir()
        for p in (root / d).rglob("*") if p.suffix in (".toml", ".yaml", ".yml", ".json")
    )
    data = {p.relative_to(root).as_posix(): file_sha256(p) for p in bundled}
    for path in profile_paths:
        data[str(Path(path).resolve())] = file_sha256(path)
    return {"adroc_version": _version(), "code_sha256": code_sha256(),
            "data_sha256": data}


def _version() -> str:
    try:
        return importlib.metadata.version("adroc")
    except importlib.metadata.PackageNotFoundError:  # run from a source tree
        return "unknown"


def _flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, Mapping) and data:
        out: dict[str, Any] = {}
        for k, v in data.items():
            out.update(_flatten(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: data}


def manifest_differences(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """``'key: was A, now B'`` for each (dotted) key whose value differs, keys sorted."""
    a, b = _flatten(old), _flatten(new)
    keys = sorted(k for k in a.keys() | b.keys() if a.get(k, _MISSING) != b.get(k, _MISSING))
    return [f"{k}: was {_show(a.get(k, _MISSING))}, now {_show(b.get(k, _MISSING))}"
            for k in keys]


class _Missing:
    def __repr__(self) -> str:
        return "(absent)"


_MISSING = _Missing()


def _show(value: Any) -> str:
    return short_repr(value, 40)


def read_manifest(out_dir: Path) -> dict[str, Any] | None:
    """The ``run.json`` in ``out_dir`` (None if there is none); a bad one is an InputError."""
    path = out_dir / MANIFEST_NAME
    if not path.exists():
        return None
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:  # UnicodeDecodeError and JSONDecodeError too
        raise InputError(f"cannot read {path}: {short_repr(str(exc), 200)[1:-1]}") from exc
    if not isinstance(old, dict):
        raise InputError(f"{path} must hold a JSON object, got a {type(old).__name__}; "
                         "use another --out or delete the folder")
    return old


def check_run_manifest(out_dir: Path, manifest: dict[str, Any], *, has_trials: bool) -> None:
    """Write ``run.json``, or check that an existing one matches ``manifest``.

    ``has_trials``: the folder already holds trial rows; without a ``run.json``
    nothing says what made them, so the folder is refused.
    """
    old = read_manifest(out_dir)
    if old is None:
        if has_trials:
            raise RunMismatch(f"{out_dir} holds trials but no {MANIFEST_NAME}, so what made them "
                              "is unknown; use another --out or delete the folder")
        write_atomic(out_dir / MANIFEST_NAME, json.dumps(manifest, indent=2, sort_keys=True))
        return
    diff = manifest_differences(old, manifest)
    if diff:
        more = len(diff) - MAX_LISTED_KEYS
        detail = "; ".join(diff[:MAX_LISTED_KEYS]) + (f"; and {more} more" if more > 0 else "")
        raise RunMismatch(f"{out_dir} holds a run made with other arguments, code or data "
                          f"({detail}); use another --out or delete the folder")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: Path, text: str, *, newline: str | None = None, fsync: bool = False
                 ) -> None:
    """Write ``text`` to ``path`` through a uniquely named temporary file and an atomic rename.

    Readers see the old file or the whole new one, never a part; two writers
    never share a temporary file.  ``newline`` is :func:`open`'s; ``fsync``
    forces the data to disk before the rename.  A failure (a full disk, a
    read-only folder) is an :class:`~adroc.errors.OutputError` naming ``path``.
    """
    try:
        _write_atomic(path, text, newline=newline, fsync=fsync)
    except OutputError:
        raise
    except OSError as exc:
        raise OutputError(f"cannot write {str(path)!r}: {exc.strerror or exc}") from exc


def _write_atomic(path: Path, text: str, *, newline: str | None, fsync: bool) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline=newline) as fh:
            os.fchmod(fh.fileno(), 0o666 & ~_umask())  # as open() makes files, not 0600
            fh.write(text)
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
