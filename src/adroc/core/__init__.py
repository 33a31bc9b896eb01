"""The ADROC algorithm, pure: no I/O, no wall clock, no threads, no optional dependency."""

from adroc.core.adroc import Adroc as Adroc
from adroc.core.controller import ApproachController as ApproachController
from adroc.core.drp import DRPEstimator as DRPEstimator
from adroc.core.drp import pseudo_distance as pseudo_distance
from adroc.core.pid import PID as PID
from adroc.core.state_machine import StateMachine as StateMachine
