"""The one builder for data files (TOML, YAML): read, bound, inherit, merge.

Every data file of the project goes through here: the configuration tree's
presets and files (:mod:`adroc.config.tree`), and the simulator's vehicle,
water and perception profiles.  A family of files is a :class:`DataFiles`:
bundled files in a package folder, found by name, and the user's files, found
by path.  Any file may start from another with one top-level key,
``preset = "<bundled name or path>"``: the named file is loaded (itself
perhaps starting from a third) and this file's keys are laid on top of it,
tables merged key by key.  A relative path is taken from the including file's
folder; a cycle is an error that shows the chain.

Files are untrusted input, so their size and shape are bounded before
anything is built from them: at most :data:`MAX_FILE_BYTES` bytes, tables
and lists nested at most :data:`MAX_DEPTH` deep and at most
:data:`MAX_NODES` values in all, counting every use of a YAML alias (an
"alias bomb" is a few lines that expand to billions of values).  TOML text
is pre-scanned for deep nesting and long dotted keys, which ``tomllib``
parses in time quadratic in their depth.  An inheritance chain is at most
:data:`MAX_CHAIN` files long.
"""

from __future__ import annotations

import functools
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from adroc._validate import short_repr
from adroc.errors import ConfigError

MAX_FILE_BYTES = 1 << 20
"""Largest configuration or profile file read [bytes] (the bundled ones are under 10 kB)."""
MAX_DEPTH = 32
"""Deepest nesting of tables and lists (the configuration tree is 4 deep)."""
MAX_NODES = 100_000
"""Most values (tables, lists and scalars, YAML aliases counted at every use) in one file."""
MAX_CHAIN = 16
"""Most files in one inheritance chain (``preset =`` followed from file to file)."""
INHERIT_KEY = "preset"
"""The one top-level key by which a data file starts from another."""

_BARE_KEY = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-. \t")


def _toml_shape(text: str) -> tuple[int, int]:
    """(deepest bracket nesting, most dots in one dotted run) of TOML text, outside strings.

    A "dotted run" is a stretch of one line made of bare-key characters, dots and
    one-line strings: a dotted key, or a float (one dot).  O(len(text)).
    """
    depth = max_depth = dots = max_dots = 0
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c in "\"'":
            quote = c * 3 if text.startswith(c * 3, i) else c
            i += len(quote)
            while i < n and not text.startswith(quote, i):
                if len(quote) == 1 and text[i] == "\n":
                    break  # an unterminated one-line string: tomllib reports it
                i += 2 if c == '"' and text[i] == "\\" else 1
            i += len(quote)
            if len(quote) == 3:
                dots = 0
            continue
        if c in "[{":
            depth += 1
            max_depth = max(max_depth, depth)
        elif c in "]}":
            depth = max(0, depth - 1)
        elif c == "#":
            end = text.find("\n", i)
            i = n if end < 0 else end
            continue
        if c == ".":
            dots += 1
            max_dots = max(max_dots, dots)
        elif c not in _BARE_KEY:
            dots = 0
        i += 1
    return max_depth, max_dots


def _check_shape(data: Any, what: str, where: str) -> None:
    """Raise ConfigError when ``data`` nests deeper than MAX_DEPTH or holds over MAX_NODES values.

    Iterative, and it stops at the bound, so shared (aliased) or even cyclic YAML
    structures are measured as if expanded, without expanding them.
    """
    stack: list[tuple[Any, int]] = [(data, 0)]
    nodes = 0
    while stack:
        node, depth = stack.pop()
        nodes += 1
        if nodes > MAX_NODES:
            raise ConfigError(f"{what} {where!r} holds more than {MAX_NODES} values "
                              "(counting every use of a YAML alias)")
        if isinstance(node, Mapping | list | tuple):
            if depth >= MAX_DEPTH:
                raise ConfigError(f"{what} {where!r} nests tables or lists more than "
                                  f"{MAX_DEPTH} deep")
            children = node.values() if isinstance(node, Mapping) else node
            stack.extend((child, depth + 1) for child in children)


def parse_table(text: str, *, suffix: str, what: str, where: str) -> dict[str, Any]:
    """Parse TOML (``suffix`` '.toml') or YAML ('.yaml'/'.yml') text holding a table."""
    suffix = suffix.lower()
    if len(text) > MAX_FILE_BYTES:
        raise ConfigError(f"{what} {where!r} is larger than {MAX_FILE_BYTES} bytes")
    try:
        if suffix == ".toml":
            depth, dots = _toml_shape(text)
            if depth > MAX_DEPTH or dots >= MAX_DEPTH:
                raise ConfigError(f"{what} {where!r} nests tables or lists more than "
                                  f"{MAX_DEPTH} deep")
            data: Any = tomllib.loads(text)
        elif suffix in (".yaml", ".yml"):
            import yaml

            data = yaml.safe_load(text)
            data = {} if data is None else data
        else:
            raise ConfigError(f"{what} {where!r} must end in .toml, .yaml or .yml")
    except ConfigError:
        raise
    except RecursionError as exc:
        raise ConfigError(f"{what} {where!r} nests tables or lists too deeply") from exc
    except Exception as exc:  # tomllib.TOMLDecodeError, yaml.YAMLError
        raise ConfigError(f"cannot parse {what} {where!r}: {short_repr(str(exc), 300)[1:-1]}"
                          ) from exc
    _check_shape(data, what, where)
    if not isinstance(data, Mapping):
        raise ConfigError(f"{what} {where!r} must hold a table, got {short_repr(data)}")
    return dict(data)


ALL_SUFFIXES = (".toml", ".yaml", ".yml")


def read_table(
    path: str | Path, *, what: str, suffixes: tuple[str, ...] = ALL_SUFFIXES
) -> dict[str, Any]:
    """Read a TOML or YAML file holding a table; errors name ``what`` and the path."""
    p = Path(path)
    if p.suffix.lower() not in suffixes:
        raise ConfigError(f"{what} {str(p)!r} must end in {', '.join(suffixes)}")
    try:
        if not p.is_file():
            kind = "it does not exist" if not p.exists() else "it is not a regular file"
            raise ConfigError(f"cannot read {what} {str(p)!r}: {kind}")
        with p.open("rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {str(p)!r}: {exc.strerror or exc}") from exc
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(f"{what} {str(p)!r} is larger than {MAX_FILE_BYTES} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{what} {str(p)!r} is not UTF-8 text (byte {exc.start})") from exc
    return parse_table(text, suffix=p.suffix, what=what, where=str(p))


def deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``over`` laid on top, tables merged key by key."""
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = value
    return out


@dataclass(frozen=True)
class DataFiles:
    """A family of data files: bundled ones in a package folder, and the user's by path.

    Bundled files are ``<package>/<folder>/<prefix><name>.toml``.  A string with a
    file suffix or a path separator, or a :class:`~pathlib.Path`, is a path; any
    other string is a bundled name.
    """

    what: str
    """What one file is, for messages: 'configuration file', 'water profile'."""
    kind: str
    """What a bundled one is called, for messages: 'preset', 'water profile'."""
    package: str
    """The package holding the bundled files, e.g. 'adroc'."""
    folder: str
    """Their folder inside it, e.g. 'presets' or 'sim/profiles'."""
    prefix: str = ""
    """Bundled file names start with this (e.g. 'water_'); the name is what follows."""
    exclude_prefixes: tuple[str, ...] = ()
    """Bundled files whose names start with one of these belong to another family."""
    suffixes: tuple[str, ...] = ALL_SUFFIXES
    """Suffixes accepted for the user's files."""
    legacy_key: str | None = None
    """A former inheritance key still read, with a DeprecationWarning (e.g. 'base')."""

    def names(self) -> tuple[str, ...]:
        """The bundled names, sorted."""
        return _bundled_names(self)

    def is_path(self, name_or_path: str | Path) -> bool:
        """Whether ``name_or_path`` names a file by path (else a bundled name)."""
        if isinstance(name_or_path, Path):
            return True
        text = str(name_or_path)
        return Path(text).suffix.lower() in ALL_SUFFIXES or "/" in text or "\\" in text

    def bundled(self, name: str) -> dict[str, Any]:
        """The table of bundled file ``name``, as written (its own ``preset`` key kept)."""
        names = self.names()
        if name not in names:
            raise ConfigError(f"unknown {self.kind} {name!r}; available: {', '.join(names)}")
        res = resources.files(self.package).joinpath(*self.folder.split("/"),
                                                     f"{self.prefix}{name}.toml")
        return parse_table(res.read_text(encoding="utf-8"), suffix=".toml", what=self.what,
                           where=name)

    def load(self, name_or_path: str | Path) -> dict[str, Any]:
        """The table of a bundled name or a path, with its inheritance resolved.

        The result holds no ``preset`` key: the file's keys over those of the file
        it names, recursively.  Raises :class:`~adroc.errors.ConfigError` for an
        unknown name, an unreadable, malformed or oversized file, a ``preset`` that
        is not a string, a cycle, or a chain longer than :data:`MAX_CHAIN`.
        """
        return self._load(name_or_path, None, ())

    def _load(self, ref: str | Path, parent_dir: Path | None,
              chain: tuple[str, ...]) -> dict[str, Any]:
        if self.is_path(ref):
            path = Path(ref)
            if parent_dir is not None and not path.is_absolute():
                path = parent_dir / path
            ident, where = str(path.resolve()), str(path)
            data = read_table(path, what=self.what, suffixes=self.suffixes)
            here: Path | None = path.parent
        else:
            ident = where = str(ref)
            data = self.bundled(where)
            here = None  # a bundled file names bundled files only
        if ident in chain:
            loop = " -> ".join([*chain[chain.index(ident):], ident])
            raise ConfigError(f"{self.what} {where!r}: '{INHERIT_KEY} =' makes a cycle: {loop}")
        if len(chain) >= MAX_CHAIN:
            raise ConfigError(f"{self.what} {where!r}: more than {MAX_CHAIN} files in one "
                              f"'{INHERIT_KEY} =' chain")
        parent = self._parent(data, where)
        if parent is None:
            return data
        if here is None and self.is_path(parent):
            raise ConfigError(f"bundled {self.kind} {where!r}: {INHERIT_KEY} must be a bundled "
                              f"name, got {short_repr(parent)}")
        return deep_merge(self._load(parent, here, (*chain, ident)), data)

    def _parent(self, data: dict[str, Any], where: str) -> str | None:
        """Pop the inheritance key (or the legacy one) from ``data``: the parent's reference."""
        parent = data.pop(INHERIT_KEY, None)
        if self.legacy_key is not None and self.legacy_key in data:
            if parent is not None:
                raise ConfigError(f"{self.what} {where!r} has both '{INHERIT_KEY}' and "
                                  f"'{self.legacy_key}': keep '{INHERIT_KEY}'")
            parent = data.pop(self.legacy_key)
            warnings.warn(f"{self.what} {where!r}: '{self.legacy_key} =' is deprecated, write "
                          f"'{INHERIT_KEY} =' instead", DeprecationWarning,
                          stacklevel=4)
        if parent is not None and not isinstance(parent, str):
            raise ConfigError(f"{self.what} {where!r}: {INHERIT_KEY} must be a {self.kind} "
                              f"name or a path, got {short_repr(parent)}")
        return parent


@functools.cache
def _bundled_names(files: DataFiles) -> tuple[str, ...]:
    root = resources.files(files.package).joinpath(*files.folder.split("/"))
    out = []
    for p in root.iterdir():
        name = p.name
        if (name.startswith(files.prefix) and name.endswith(".toml")
                and not name.startswith(files.exclude_prefixes)):
            out.append(name[len(files.prefix) : -len(".toml")])
    return tuple(sorted(out))
