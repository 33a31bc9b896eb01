"""A parallel, resumable trial runner.

Rows are appended to ``DIR/trials.partial.csv`` one line at a time, flushed
and fsync'd as each trial finishes, so a crash loses at most the trials in
flight; a torn last line is discarded on resume.  A re-run with the same
arguments skips trials already recorded.  When all trials are done the rows
are written, in protocol order, to ``DIR/trials.csv`` (through a temporary
file and an atomic rename), so the result does not depend on worker count,
completion order or interruptions.

Nothing is mixed silently: ``DIR/run.json`` records what the results depend on
(:mod:`adroc.experiments.manifest`) and a resume must match it; every recorded
row is checked against the run (a trial of this protocol, with this run's seed,
numbers where numbers belong, no conflicting duplicate) before it is used or
written.

Backends: a process pool on this machine (default), or a ``dask.distributed``
scheduler at an address (extra ``adroc[dask]``).
"""

from __future__ import annotations

import csv
import io
import os
import socket
import sys
from collections.abc import Callable, Collection, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any, TextIO

from adroc._paths import prepare_out_dir
from adroc._validate import short_repr
from adroc.errors import DependencyNotInstalled, InputError
from adroc.experiments.manifest import RunMismatch, check_run_manifest, write_atomic
from adroc.experiments.protocol import TrialSpec
from adroc.experiments.workers import bounded_pool_results

__all__ = ["RunMismatch", "connect", "map_trials", "read_rows", "run_trials", "write_atomic"]

TrialFn = Callable[[TrialSpec, int], dict[str, Any]]
"""Runs one trial: (spec, seed) -> a row (column -> value)."""

DASK_CONNECT_TIMEOUT_S = 10.0
"""How long to try to reach a dask scheduler before giving up [s]."""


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


def read_rows(path: Path, columns: Sequence[str]) -> list[tuple[int, dict[str, str]]]:
    """Complete rows of a partial CSV with their line numbers, skipping a torn line."""
    if not path.exists():
        return []
    rows = []
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                return []
            if list(header) != list(columns):
                raise RunMismatch(f"{path} has columns {short_repr(header, 200)}, expected "
                                  f"{short_repr(list(columns), 200)}")
            for values in reader:
                if len(values) != len(columns):
                    continue  # torn write from a crash
                rows.append((reader.line_num, dict(zip(columns, values, strict=True))))
    except UnicodeDecodeError as exc:
        raise InputError(f"{path} is not UTF-8 text (byte {exc.start}); use another --out "
                         "or delete the folder") from exc
    except csv.Error as exc:
        raise InputError(f"{path} is not a readable CSV file: {exc}") from exc
    return rows


def _bad_cell(row: dict[str, str], numeric: Collection[str]) -> str | None:
    """The first numeric column whose cell is neither empty nor a number, if any."""
    for column in numeric:
        cell = row.get(column, "")
        if cell == "":
            continue
        try:
            float(cell)
        except ValueError:
            return column
    return None


class _RowBook:
    """The run's recorded rows by key, each checked against the run before it is kept."""

    def __init__(self, expected_seeds: dict[str, int], numeric: Collection[str]) -> None:
        self.expected = expected_seeds
        self.numeric = numeric
        self.rows: dict[str, dict[str, str]] = {}
        self._where: dict[str, str] = {}

    def add(self, row: dict[str, str], where: str) -> None:
        """Keep ``row`` (found at ``where``), or raise InputError saying what is wrong with it."""
        key = row.get("key", "")
        if key not in self.expected:
            raise InputError(f"{where}: key {short_repr(key)} is not a trial of this run")
        column = _bad_cell(row, self.numeric)
        if column is not None:
            raise InputError(f"{where} (trial {key}): {column} is not a number: "
                             f"{short_repr(row[column])}")
        if "seed" in row and row["seed"] != str(self.expected[key]):
            raise InputError(f"{where} (trial {key}): seed {short_repr(row['seed'])}, but this "
                             f"run's seed for it is {self.expected[key]}")
        old = self.rows.get(key)
        if old is not None and old != row:
            raise InputError(f"{where} (trial {key}) conflicts with {self._where[key]}, the "
                             "same trial with other results; use another --out or delete the "
                             "folder")
        self.rows.setdefault(key, row)
        self._where.setdefault(key, where)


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


def _local_results(
    fn: TrialFn, todo: Sequence[tuple[TrialSpec, int]], workers: int
) -> Iterator[dict[str, Any]]:
    if workers <= 1:
        for spec, seed in todo:
            yield fn(spec, seed)
        return
    yield from bounded_pool_results(fn, todo, workers)


def _dask_client(scheduler: str) -> Any:
    """A connected ``distributed.Client``; an unreachable or malformed address is an InputError."""
    try:
        from distributed import Client
    except ImportError as exc:
        raise DependencyNotInstalled("dask.distributed", "dask") from exc
    try:
        _probe_tcp(scheduler)  # a refused connection fails now, not after the timeout
        return Client(scheduler, timeout=DASK_CONNECT_TIMEOUT_S)  # type: ignore[no-untyped-call]
    except (OSError, ValueError, TypeError) as exc:  # TimeoutError, a malformed address
        raise InputError(f"--scheduler {short_repr(scheduler)}: cannot connect: "
                         f"{short_repr(str(exc), 200)[1:-1]}") from exc


def _probe_tcp(address: str) -> None:
    """Open and close a TCP connection to a ``tcp://host:port`` (or ``host:port``) address."""
    rest = address[len("tcp://"):] if address.startswith("tcp://") else address
    host, sep, port = rest.rpartition(":")
    if "://" in rest or not sep or not port.isdigit():
        return  # another protocol or form: left to distributed
    with socket.create_connection((host.strip("[]"), int(port)), DASK_CONNECT_TIMEOUT_S):
        pass


def _dask_results(
    fn: TrialFn, todo: Sequence[tuple[TrialSpec, int]], client: Any
) -> Iterator[dict[str, Any]]:
    with client:
        yield from _dask_stream(fn, todo, client)


def _dask_stream(
    fn: TrialFn, todo: Sequence[tuple[TrialSpec, int]], client: Any
) -> Iterator[dict[str, Any]]:
    from distributed import as_completed

    # Bounded batches, as on the local pool: a few tasks per worker thread in flight.
    limit = max(4, 2 * sum(client.nthreads().values()))
    queue = iter(todo)
    first = [client.submit(fn, s, seed, pure=False) for s, seed in _take(queue, limit)]
    running = as_completed(first)  # type: ignore[no-untyped-call]
    for fut in running:
        yield fut.result()
        for s, seed in _take(queue, 1):
            running.add(client.submit(fn, s, seed, pure=False))  # type: ignore[no-untyped-call]


def connect(scheduler: str) -> Any:
    """A ``distributed.Client`` of the scheduler at ``scheduler``, for :func:`map_trials`."""
    return _dask_client(scheduler)


def map_trials(fn: TrialFn, todo: Sequence[tuple[TrialSpec, int]], *, workers: int | None = None,
               client: Any = None) -> list[dict[str, Any]]:
    """``fn(spec, seed)`` for every item of ``todo``, in memory, in ``todo``'s order.

    On ``workers`` local processes (default: all cores), or on a connected
    dask ``client`` (:func:`connect`; left open, so one client serves many calls).
    """
    n = workers if workers is not None else (os.cpu_count() or 1)
    stream = _dask_stream(fn, todo, client) if client is not None else _local_results(fn, todo, n)
    by_key = {row["key"]: row for row in stream}
    return [by_key[spec.key] for spec, _ in todo]


def _take(queue: Iterator[tuple[TrialSpec, int]], n: int) -> list[tuple[TrialSpec, int]]:
    out = []
    for item in queue:
        out.append(item)
        if len(out) >= n:
            break
    return out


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
    numeric_columns: Collection[str] = (),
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
        Output folder; created if missing, and checked to be writable first.
    columns
        CSV columns; each row ``fn`` returns must have them (``key`` included).
    experiment_seed
        The seed trials' seeds derive from.
    manifest
        What the run depends on (:mod:`adroc.experiments.manifest`); a resumed run
        must match it, and a folder with trials but no manifest is refused.
    workers
        Worker processes (default: all cores).  Ignored with ``scheduler``.
    scheduler
        Address of a dask.distributed scheduler, to run there instead.
    progress
        Show a progress bar on stderr.
    limit
        Run at most this many new trials, then stop (for tests and smoke runs).
    numeric_columns
        Columns whose cells must be numbers (or empty); a row that breaks this,
        names a trial not in ``specs``, carries another seed than the run gives
        that trial, or conflicts with an earlier row of the same trial is an
        :class:`~adroc.errors.InputError` naming the row, and is not recorded.
    """
    keys = [s.key for s in specs]
    if len(set(keys)) != len(keys):
        raise ValueError("protocol has duplicate trial keys")
    client = _dask_client(scheduler) if scheduler else None  # reachable before anything is written
    try:
        return _run_trials(specs, fn, out_dir, client, columns=columns, keys=keys,
                           experiment_seed=experiment_seed, manifest=manifest, workers=workers,
                           progress=progress, limit=limit, numeric_columns=numeric_columns)
    finally:
        if client is not None:
            client.close()


def _run_trials(specs: Sequence[TrialSpec], fn: TrialFn, out_dir: Path, client: Any, *,
                columns: Sequence[str], keys: list[str], experiment_seed: int,
                manifest: dict[str, Any], workers: int | None, progress: bool,
                limit: int | None, numeric_columns: Collection[str]) -> list[dict[str, str]]:
    prepare_out_dir(out_dir, "output folder")
    partial = out_dir / "trials.partial.csv"
    has_trials = (out_dir / "trials.csv").exists() or (
        partial.exists() and partial.stat().st_size > 0
    )
    check_run_manifest(out_dir, manifest, has_trials=has_trials)
    _drop_torn_tail(partial)
    book = _RowBook({s.key: s.seed(experiment_seed) for s in specs}, numeric_columns)
    for number, recorded in read_rows(partial, columns):
        book.add(recorded, f"{partial.name} line {number}")
    todo = [(s, book.expected[s.key]) for s in specs if s.key not in book.rows]
    if limit is not None:
        todo = todo[:limit]
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    if not partial.exists() or partial.stat().st_size == 0:
        partial.write_text(_format_row({c: c for c in columns}, columns), encoding="utf-8")
    label = str(manifest.get("experiment", "trials"))
    bar = _progress(len(specs), len(book.rows), label) if progress else None
    results: Iterable[dict[str, Any]] = (
        _dask_results(fn, todo, client) if client else _local_results(fn, todo, n_workers)
    )
    try:
        with partial.open("a", encoding="utf-8", newline="") as fh:
            for result in results:
                line = _format_row(result, columns)
                row = dict(zip(columns, next(csv.reader([line])), strict=True))
                book.add(row, f"the result of trial {short_repr(result.get('key'))}")
                _append(fh, line)
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    ordered = [book.rows[k] for k in keys if k in book.rows]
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
