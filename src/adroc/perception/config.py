"""The perception backends' settings: the ``perception`` section of the one configuration tree.

Defined in :mod:`adroc.config.perception` (so :mod:`adroc.config` can hold it);
re-exported here for the backends.
"""

from adroc.config.perception import DetectorConfig as DetectorConfig
from adroc.config.perception import PerceptionConfig as PerceptionConfig
from adroc.config.perception import PoseConfig as PoseConfig
