"""Import an optional dependency, or say which extra installs it.

The one place the "try the import, else :class:`~adroc.errors.DependencyNotInstalled`"
pattern lives; a base module (like :mod:`adroc.errors`), so every room may use it.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from adroc.errors import DependencyNotInstalled


def require(module: str, extra: str, what: str, *, name_module: bool = False) -> ModuleType:
    """The module ``module``, imported; DependencyNotInstalled naming ``extra`` if it cannot be.

    The message starts ``"{what} ({error})"``, or ``"{what} ({module}: {error})"`` with
    ``name_module`` (for a library whose import name differs from its name, like OpenCV's
    ``cv2``), then says ``pip install 'adroc[{extra}]'``.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        detail = f"{module}: {exc}" if name_module else str(exc)
        raise DependencyNotInstalled(f"{what} ({detail})", extra) from exc
