"""ADROC: Autonomous Diver-Relative Operator Configuration.

A monocular-vision algorithm that lets an underwater robot find a diver and
park itself at an ideal interaction distance, facing them (Fulton, Hong and
Sattar).  The pure algorithm lives in :mod:`adroc.core`; the simulator in
:mod:`adroc.sim`; real perception backends in :mod:`adroc.perception`.
"""

from adroc.config import AdrocConfig as AdrocConfig
from adroc.config import load_config as load_config
from adroc.config import load_preset as load_preset
from adroc.core.adroc import Adroc as Adroc
from adroc.errors import AdrocError as AdrocError
from adroc.errors import ConfigError as ConfigError
from adroc.errors import DependencyNotInstalled as DependencyNotInstalled
from adroc.types import DRP as DRP
from adroc.types import BoundingBox as BoundingBox
from adroc.types import Command as Command
from adroc.types import Keypoint as Keypoint
from adroc.types import PerceptionFrame as PerceptionFrame
from adroc.types import Shoulders as Shoulders
from adroc.types import State as State

__version__ = "0.1.0"
