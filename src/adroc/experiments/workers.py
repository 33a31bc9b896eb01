"""Worker processes that cannot outlive their parent, and a pool that stops cleanly.

A trial worker blocked on its task queue would wait for ever once the main
process is gone (killed with SIGKILL, or with SIGTERM before it could shut the
pool down), holding its memory.  Each worker therefore

* asks Linux to send it SIGKILL when its parent dies (``prctl(PR_SET_PDEATHSIG)``), and
* runs a watchdog thread that ends the process when the parent's pid changes (the
  portable check, and the one that covers a parent that died before ``prctl``) or when
  the parent asks the workers to stop.

:func:`bounded_pool_results` submits work in bounded batches (so a huge
protocol costs memory for a few tasks, not all of them) and, when the consumer
stops early (an interruption, SIGTERM turned into :class:`KeyboardInterrupt`
by the ``adroc`` command, or an error), cancels what has not started and stops
the workers, so nothing is left running.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, TypeVar

T = TypeVar("T")

PR_SET_PDEATHSIG = 1
"""``prctl`` option from <linux/prctl.h>."""
WATCH_PERIOD_S = 0.2
"""How often a worker's watchdog checks its parent [s] (wall clock: this is process plumbing)."""
IN_FLIGHT_PER_WORKER = 2
"""Tasks submitted ahead per worker: enough to keep every worker busy."""


def _set_parent_death_signal() -> None:
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - no prctl: the watchdog remains
        pass


def _watch(parent_pid: int, stop: Any) -> None:
    while not stop.wait(WATCH_PERIOD_S):
        if os.getppid() != parent_pid:
            os._exit(1)
    os._exit(1)


def init_worker(parent_pid: int, stop: Any, direct_child: bool) -> None:
    """Initializer of every worker: die with the parent, leave SIGINT and SIGTERM to it.

    ``direct_child``: the worker was started by the main process itself (fork, spawn);
    with forkserver its parent is the server, which exits when the main process does.
    """
    _set_parent_death_signal()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C goes to the whole process group
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's handler, inherited by fork
    parent = os.getppid()
    if direct_child and parent != parent_pid:  # the parent died before prctl took effect
        os._exit(1)
    threading.Thread(target=_watch, args=(parent, stop), daemon=True,
                     name="adroc-parent-watch").start()


def bounded_pool_results(
    fn: Callable[..., T], tasks: Iterable[tuple[Any, ...]], workers: int
) -> Iterator[T]:
    """``fn(*task)`` for every task, in completion order, on ``workers`` processes.

    At most ``workers * IN_FLIGHT_PER_WORKER`` tasks are submitted at a time, and
    ``tasks`` is read only as far as that needs (it may be a generator).
    """
    ctx = multiprocessing.get_context()
    stop = ctx.Event()
    direct = ctx.get_start_method() in ("fork", "spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=init_worker,
                               initargs=(os.getpid(), stop, direct))
    limit = max(1, workers * IN_FLIGHT_PER_WORKER)
    pending: set[Future[T]] = set()
    queue = iter(tasks)
    finished = False
    try:
        while True:
            for task in queue:
                pending.add(pool.submit(fn, *task))
                if len(pending) >= limit:
                    break
            if not pending:
                break
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                yield fut.result()
        finished = True
    finally:
        if not finished:  # interrupted or failed: drop the rest, stop the workers now
            for fut in pending:
                fut.cancel()
            stop.set()
        pool.shutdown(wait=True, cancel_futures=not finished)
