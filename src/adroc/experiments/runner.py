"""A parallel, resumable trial runner.

Rows are appended to ``DIR/trials.partial.csv`` one line at a time, flushed
and fsync'd as each trial finishes, so a crash loses at most the trials in
flight; a torn last line is discarded on resume.  A re-run with the same
arguments skips trials already recorded.  When all trials are done the rows
are written, in protocol order, to ``DIR/trials.csv`` (through a temporary
file and an atomic rename), so the result does not depend on worker count,
completion order or interruptions.

Backends: a process pool on this machine (default), or a ``dask.distributed``
scheduler at an address (extra ``adroc[dask]``).
"""

from __future__ import annotations

import csv
import io
import json
import os
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from pathlib import Path
from typing import Any, TextIO

from adroc.errors import AdrocError, DependencyNotInstalled, InputError
from adroc.experiments.protocol import TrialSpec

TrialFn = Callable[[TrialSpec, int], dict[str, Any]]
"""Runs one trial: (spec, seed) -> a row (column -> value)."""


class RunMismatch(AdrocError, ValueError):
    """An output folder holds a run made with other arguments."""


def _progress(total: int, initial: int, desc: str) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the sim extra
        return _PlainProgress(total, initial, desc)
    return tqdm(total=total, initial=initial, desc=desc, unit="trial", file=sys.stderr,
                dynamic_ncols=True, mininterval=0.5)


class _PlainProgress:
    """A minimal progress line for environments without tqdm."""

    def __init__(self, total: int, initial: int, desc: str) -> None:
        self.total, self.n, self.desc = total, initial, desc

    def update(self, n: int = 1) -> None:
        self.n += n
        print(f"\r{self.desc}: {self.n}/{self.total}", end="", file=sys.stderr, flush=True)

    def close(self) -> None:
        print(file=sys.stderr)


def read_rows(path: Path, columns: Sequence[str]) -> list[dict[str, str]]:
    """Read complete rows of a partial CSV, skipping a torn or malformed line."""
    if not path.exists():
        return []
    rows = []
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if header is None:
            return []
        if list(header) != list(columns):
            raise RunMismatch(f"{path} has columns {header}, expected {list(columns)}")
        for values in reader:
            if len(values) != len(columns):
                continue  # torn write from a crash
            rows.append(dict(zip(columns, values, strict=True)))
    return rows


def _format_row(row: dict[str, Any], columns: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_fmt(row.get(c, "")) for c in columns])
    return buf.getvalue()


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return repr(round(value, 6))
    if value is None:
        return ""
    return str(value)


def _append(fh: TextIO, line: str) -> None:
    fh.write(line)
    fh.flush()
    os.fsync(fh.fileno())


def write_atomic(path: Path, text: str, *, newline: str | None = None, fsync: bool = False
                 ) -> None:  # fmt: skip
    """Write ``text`` to ``path`` through ``PATH.tmp`` and an atomic rename.

    Readers see the old file or the whole new one, never a part.  ``newline`` is
    :func:`open`'s; ``fsync`` forces the data to disk before the rename.
    """
    tmp = path.with_suffix(path.suffix + ".tmp")
    with tmp.open("w", encoding="utf-8", newline=newline) as fh:
        fh.write(text)
        if fsync:
            fh.flush()
            os.fsync(fh.fileno())
    os.replace(tmp, path)


def check_run_manifest(out_dir: Path, manifest: dict[str, Any]) -> None:
    """Write ``run.json``, or check that an existing one matches ``manifest``."""
    path = out_dir / "run.json"
    if path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise InputError(f"cannot read {path}: {exc}") from exc
        diff = {k: (old.get(k), v) for k, v in manifest.items() if old.get(k) != v}
        if diff:
            detail = ", ".join(f"{k}: was {a!r}, now {b!r}" for k, (a, b) in diff.items())
            raise RunMismatch(
                f"{out_dir} holds a run made with other arguments ({detail}); "
                "use another --out or delete the folder"
            )
        return
    write_atomic(path, json.dumps(manifest, indent=2, sort_keys=True))


def _local_results(
    fn: TrialFn, todo: Sequence[tuple[TrialSpec, int]], workers: int
) -> Iterator[dict[str, Any]]:
    if workers <= 1:
        for spec, seed in todo:
            yield fn(spec, seed)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        pending: set[Future[dict[str, Any]]] = {pool.submit(fn, s, seed) for s, seed in todo}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                yield fut.result()


def _dask_results(
    fn: TrialFn, todo: Sequence[tuple[TrialSpec, int]], scheduler: str
) -> Iterator[dict[str, Any]]:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:
        raise DependencyNotInstalled("dask.distributed", "dask") from exc
    with Client(scheduler) as client:  # type: ignore[no-untyped-call]
        futures = client.map(fn, [s for s, _ in todo], [seed for _, seed in todo], pure=False)
        for fut in as_completed(futures):  # type: ignore[no-untyped-call]
            yield fut.result()


def run_trials(
    specs: Sequence[TrialSpec],
    fn: TrialFn,
    out_dir: Path,
    *,
    columns: Sequence[str],
    experiment_seed: int,
    manifest: dict[str, Any],
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    limit: int | None = None,
) -> list[dict[str, str]]:
    """Run every trial not yet recorded in ``out_dir``; return all rows in protocol order.

    Parameters
    ----------
    specs
        The protocol.
    fn
        Runs one trial; must be picklable for the process pool (a module-level
        function or a ``functools.partial`` of one).
    out_dir
        Output folder; created if missing.
    columns
        CSV columns; each row ``fn`` returns must have them (``key`` included).
    experiment_seed
        The seed trials' seeds derive from.
    manifest
        The arguments that define the run; a resumed run must match them.
    workers
        Worker processes (default: all cores).  Ignored with ``scheduler``.
    scheduler
        Address of a dask.distributed scheduler, to run there instead.
    progress
        Show a progress bar on stderr.
    limit
        Run at most this many new trials, then stop (for tests and smoke runs).
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    check_run_manifest(out_dir, manifest)
    partial = out_dir / "trials.partial.csv"
    _drop_torn_tail(partial)
    done_rows = read_rows(partial, columns)
    done = {r["key"] for r in done_rows}
    keys = [s.key for s in specs]
    if len(set(keys)) != len(keys):
        raise ValueError("protocol has duplicate trial keys")
    todo = [(s, s.seed(experiment_seed)) for s in specs if s.key not in done]
    if limit is not None:
        todo = todo[:limit]
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    if not partial.exists() or partial.stat().st_size == 0:
        partial.write_text(_format_row({c: c for c in columns}, columns), encoding="utf-8")
    label = str(manifest.get("experiment", "trials"))
    bar = _progress(len(specs), len(done), label) if progress else None
    results: Iterable[dict[str, Any]] = (
        _dask_results(fn, todo, scheduler) if scheduler else _local_results(fn, todo, n_workers)
    )
    with partial.open("a", encoding="utf-8", newline="") as fh:
        for row in results:
            _append(fh, _format_row(row, columns))
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    rows = {r["key"]: r for r in read_rows(partial, columns)}
    ordered = [rows[k] for k in keys if k in rows]
    if len(ordered) == len(specs):
        _write_final(out_dir / "trials.csv", ordered, columns)
    return ordered


def _drop_torn_tail(path: Path) -> None:
    """Cut a last line that a crash left without its newline, so appends start clean."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("r+b") as fh:
            fh.truncate(data.rfind(b"\n") + 1)


def _write_final(path: Path, rows: Sequence[dict[str, str]], columns: Sequence[str]) -> None:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for r in rows:
        writer.writerow([r[c] for c in columns])
    write_atomic(path, buf.getvalue(), newline="", fsync=True)
