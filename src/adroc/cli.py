"""The ``adroc`` command: it parses and delegates.

Each sub-command lives in a module of :mod:`adroc.commands` that provides
``register(subparsers)``; that function adds the parser and sets ``func``.
Heavy imports happen inside the commands, so ``adroc --help`` stays fast and
works with no extras installed.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence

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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``adroc`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        code: int = args.func(args)
    except AdrocError as exc:
        print(f"adroc {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"adroc {args.command}: interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
