"""Former home of the data-file reader, now :mod:`adroc.config.files` (the one builder).

Kept only so that the simulator's profile loaders, which another change is
moving, keep importing until they read their files through
:class:`adroc.config.files.DataFiles`; remove it then.
"""

from __future__ import annotations

from adroc.config.files import ALL_SUFFIXES as ALL_SUFFIXES
from adroc.config.files import MAX_DEPTH as MAX_DEPTH
from adroc.config.files import MAX_FILE_BYTES as MAX_FILE_BYTES
from adroc.config.files import MAX_NODES as MAX_NODES
from adroc.config.files import deep_merge as deep_merge
from adroc.config.files import parse_table as parse_table
from adroc.config.files import read_table as read_table
