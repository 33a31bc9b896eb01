"""One rate schedule: ticks at ``t0 + k / rate``, re-anchored when the clock jumps.

Every fixed-rate thing in adroc keeps its time with a :class:`RateSchedule`:
the runner's DRP estimator, state machine, controller and pilot relay
(:class:`adroc.core.adroc.Adroc`), the video pipeline's detector and pose
estimator (:mod:`adroc.replay.pipeline`) and the ROS 2 node's controller ticks.
A slot's time is always computed as ``t0 + k * period`` (never by adding
periods up), so two schedules with one ``t0`` and one rate agree exactly on
every slot.  A time reaches a slot when it is at least the slot's time less the
schedule's ``tolerance_s``:

* 0 (the default) where the caller steps to times computed by that same formula
  (the runner, driven by the simulator or the ROS 2 node at slot times): a slot is
  due exactly at its time, the rule the published results were made with;
* :data:`SLOT_TOLERANCE_S` where the times are sample stamps from outside (a
  video's frames, stamped ``i / fps`` in decimal), so that a frame at exactly
  ``k / rate`` is not missed to rounding.
"""

from __future__ import annotations

import math

SLOT_TOLERANCE_S = 1e-9
"""For schedules driven by sample stamps: a stamp this much before a slot has reached it [s]
(far below any rate's period; the simulated perception's slots use the same figure)."""


class RateSchedule:
    """Slots ``t0 + k / rate_hz`` for k = 0, 1, 2, ...; unanchored until :meth:`anchor`.

    Two ways of consuming it:

    * every slot runs (the runner): while :meth:`reached` for the time, :meth:`advance`,
      which returns the slot's time;
    * at most one run per sample (the pipeline's frames): :meth:`take`, which says
      whether the sample reached a slot and then skips every slot up to the sample.
    """

    __slots__ = ("period_s", "tolerance_s", "t0_s", "k", "due_s")

    def __init__(self, rate_hz: float, *, tolerance_s: float = 0.0) -> None:
        self.period_s = 1.0 / rate_hz
        """Time between slots [s]."""
        self.tolerance_s = tolerance_s
        """A time this much before a slot has reached it [s] (see the module docstring)."""
        self.t0_s: float | None = None
        """Slot 0's time [s] (None until anchored)."""
        self.k = 0
        """The index of the next slot."""
        self.due_s = math.inf
        """The next slot's time [s] (``inf`` until anchored)."""

    def anchor(self, t0_s: float, *, first_at_t0: bool = True) -> None:
        """Start afresh from ``t0_s``: the first slot is ``t0_s`` itself, or one period later."""
        self.t0_s = t0_s
        self.k = 0 if first_at_t0 else 1
        self.due_s = t0_s + self.k * self.period_s

    def reached(self, t: float) -> bool:
        """Whether time ``t`` [s] has reached the next slot (never before anchoring)."""
        return t >= self.due_s - self.tolerance_s

    def advance(self) -> float:
        """Consume the next slot; return its time [s] (call only when anchored)."""
        tick_s = self.due_s
        k = self.k = self.k + 1
        t0 = self.t0_s
        assert t0 is not None, "the schedule is not anchored"
        self.due_s = t0 + k * self.period_s  # self.slot_s(k), written out (a method is a call)
        return tick_s

    def slot_s(self, k: int) -> float:
        """The time of slot ``k`` [s] (call only when anchored)."""
        assert self.t0_s is not None, "the schedule is not anchored"
        return self.t0_s + k * self.period_s

    def take(self, t: float) -> bool:
        """A sample at ``t`` [s]: True if it reached a slot, and then skip every slot up to it.

        The first sample anchors the schedule (slot 0 is the sample's time).
        """
        if self.t0_s is None:
            self.anchor(t)
        if not self.reached(t):
            return False
        t0 = self.t0_s
        assert t0 is not None
        self.k = math.floor((t + self.tolerance_s - t0) / self.period_s) + 1
        self.due_s = self.slot_s(self.k)
        return True

    def __repr__(self) -> str:
        return f"RateSchedule(period_s={self.period_s!r}, t0_s={self.t0_s!r}, k={self.k})"
