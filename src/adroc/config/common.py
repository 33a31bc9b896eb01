"""What the configuration's sections share: the choices of their Literal fields, the rate bound."""

from __future__ import annotations

from typing import Literal

TargetPointMode = Literal["mean", "pose_only"]
StabilityPolicyName = Literal["mean_error", "window", "filtered"]
FilterKind = Literal["none", "kalman"]
PoseForeshortening = Literal["fuse", "nearer"]
LabelMatch = Literal["contains", "exact", "any"]
MissPolicy = Literal["clear", "hold"]
AgeFrom = Literal["capture", "arrival"]
DRPAgeFrom = Literal["observation", "estimate"]
TargetRounding = Literal["none", "truncate"]
EdgeBoxPD = Literal["use", "ignore"]
ControllerUpdate = Literal["on_drp", "every_tick"]
DerivativeForm = Literal["filtered", "released"]
DeadzoneOn = Literal["error", "output"]
ApproachChecks = Literal["visible_first", "stable_first"]
PilotMode = Literal["hold", "relay"]
ConcludeBehaviour = Literal["stop", "hold"]

MAX_RATE_HZ = 1000.0
"""Upper bound of every component rate [Hz]: with ``watchdog.max_clock_jump_s`` it bounds
the ticks one :meth:`Adroc.step <adroc.core.adroc.Adroc.step>` can run."""
