"""Output folders: made and checked before any work is done.

So a bad ``--out`` (a file, a read-only or full file system, a name too long)
costs nothing, and the error names the flag.
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from adroc._validate import short_repr
from adroc.errors import OutputError


def prepare_out_dir(path: Path, flag: str = "--out") -> Path:
    """Create ``path`` (and parents) if needed and check that files can be written in it.

    Raises :class:`~adroc.errors.OutputError` naming ``flag`` when it is a file,
    cannot be created, is read-only, has no space left or its name is too long.
    """
    try:
        if path.exists() and not path.is_dir():
            raise OutputError(f"{flag} {short_repr(str(path))} exists and is not a folder")
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".adroc-write-test-", dir=path)
        try:
            os.write(fd, b"x")
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(probe)
    except OutputError:
        raise
    except OSError as exc:
        reason = exc.strerror or str(exc)
        if exc.errno == errno.ENAMETOOLONG:
            reason = "the path is too long"
        raise OutputError(f"{flag} {short_repr(str(path))}: cannot write there: {reason}"
                         ) from exc
    return path
