"""The ``adroc`` command: it parses and delegates.

Each sub-command lives in a module of :mod:`adroc.commands` that provides
``register(subparsers)``; that function adds the parser and sets ``func``.
Heavy imports happen inside the commands, so ``adroc --help`` stays fast and
works with no extras installed.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import pkgutil
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

from adroc import __version__
from adroc.errors import AdrocError


def _command_modules() -> list[str]:
    import adroc.commands

    return sorted(m.name for m in pkgutil.iter_modules(adroc.commands.__path__))


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser."""
    parser = argparse.ArgumentParser(
        prog="adroc",
        description="ADROC: monocular diver approach for underwater robots.",
    )
    parser.add_argument("--version", action="version", version=f"adroc {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _command_modules():
        module = importlib.import_module(f"adroc.commands.{name}")
        module.register(sub)
    return parser


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: stop as an interruption does (partial results kept, resumable)."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise Terminated()


def _describe_os_error(exc: OSError) -> str:
    reason = exc.strerror or str(exc)
    if exc.errno == errno.ENAMETOOLONG:
        reason = "file name too long"
    if exc.filename is not None:
        name = os.fsdecode(exc.filename)
        if len(name) > 120:
            name = name[:60] + "..." + name[-57:]
        return f"{reason}: {name!r}"
    return reason


def _silence_stdout() -> None:
    """Make stdout a sink once it has failed, so the exit-time flush cannot fail again."""
    try:
        sys.stdout.flush()
        return  # stdout still works: the error was elsewhere
    except OSError:
        pass
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):  # pragma: no cover - no real stdout
        pass


def _run(args: argparse.Namespace) -> int:
    code: int = args.func(args)
    sys.stdout.flush()  # a full or closed stdout fails here, inside the handlers below
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``adroc`` console script.

    Errors a user can cause (bad input, a bad path, a full disk, a closed
    stdout) end with one ``adroc <cmd>: error: ...`` line and exit status 1;
    SIGTERM and Ctrl-C end with "interrupted" and 143 or 130.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    where = f"adroc {args.command}"
    previous = signal.getsignal(signal.SIGTERM)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return _run(args)
    except AdrocError as exc:
        print(f"{where}: error: {exc}", file=sys.stderr)
        return 1
    except Terminated:
        print(f"{where}: terminated (SIGTERM); finished work is kept", file=sys.stderr)
        return 128 + signal.SIGTERM
    except KeyboardInterrupt:
        print(f"{where}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _silence_stdout()
        print(f"{where}: error: standard output was closed (broken pipe)", file=sys.stderr)
        return 1
    except OSError as exc:
        _silence_stdout()
        print(f"{where}: error: {_describe_os_error(exc)}", file=sys.stderr)
        return 1
    except UnicodeDecodeError as exc:
        print(f"{where}: error: a file is not UTF-8 text: {exc.reason} at byte {exc.start}",
              file=sys.stderr)
        return 1
    finally:
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
