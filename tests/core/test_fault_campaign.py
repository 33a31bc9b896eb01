"""The fault campaign, kept: a hypothesis state machine drives Adroc as an adversary would.

Any interleaving of ``observe`` and ``step`` with arbitrary clocks (jumps both ways,
NaN, nanosecond stamps, huge integers, numpy scalars) and arbitrary payloads must
keep three promises:

* every call returns, and in bounded time (a hang guard, not a benchmark);
* every command is finite, a Python float, and within the speed cap;
* once no frame has been stamped within the perception timeout, the command is
  zero within one command period.
"""

from __future__ import annotations

import math
import signal

import numpy as np
from conftest import PLUS_CONTROL
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule

from adroc.config import load_preset
from adroc.core.adroc import Adroc
from adroc.core.drp import as_time
from adroc.types import BoundingBox, Command, Keypoint, PerceptionFrame, Shoulders

PRESETS = {name: load_preset(name) for name in ("paper", "released-code", "adroc-plus")}
PRESETS["paper+filter"] = load_preset("paper").replace(**{  # plus-filter: ADROC+ items 1-3
    "filter.kind": "kalman", "filter.max_predict_s": 0.5, "calibration.online": True,
    "state_machine.stability.policy": "filtered",
    "state_machine.stability.require_calibrated_box": True,
})
PRESETS["plus-control"] = PLUS_CONTROL  # every ADROC+ controller and search behaviour
CALL_BOUND_S = 1.0
"""Far above any real call (tens of microseconds): only a hang or a linear-in-jump loop fails."""

numbers = st.one_of(
    st.floats(-2000, 2000),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**400), 10**400),
    st.sampled_from([0, 10**400, -(10**400), 1e308, 5e-324]),
    st.floats(-2000, 2000).map(np.float32),
    st.integers(-5000, 5000).map(np.int64),
)
confidence = st.one_of(st.floats(0, 1), numbers)
boxes = st.builds(BoundingBox, numbers, numbers, numbers, numbers, confidence,
                  st.sampled_from(["diver", "fish", ""]))
# Plausible boxes too, so that approaches happen and the cap and timeout are exercised.
good_boxes = st.builds(
    lambda cx, w, c: BoundingBox(cx - w, 100.0, cx + w, 400.0, c),
    st.floats(100, 540), st.floats(10, 90), st.floats(0.3, 1),
)
joints = st.builds(Keypoint, numbers, numbers, confidence)
good_joints = st.builds(Keypoint, st.floats(1, 639), st.floats(1, 479), st.floats(0.3, 1))
poses = st.builds(Shoulders, st.one_of(joints, good_joints), st.one_of(joints, good_joints))
sizes = st.one_of(st.just(640), st.just(480), numbers, st.integers(-5, 10**9).map(np.int64))


class AdversarialRun(RuleBasedStateMachine):
    """One Adroc, a model of its perception horizon, and the promises checked after every call."""

    @initialize(preset=st.sampled_from(sorted(PRESETS)))
    def start(self, preset: str) -> None:
        self.config = PRESETS[preset]
        self.adroc = Adroc(self.config)
        self.cap = self.config.controller.speed_cap
        self.t = 0.0
        self.clock_s = 0.0  # the last accepted step
        self.clock_known = False
        self.stamps: list[float] = []  # the model: frames accepted on this clock
        self.command = Command.zero()

    def _timed(self, call, *args):
        def _hang(signum, frame_):  # noqa: ARG001
            raise AssertionError(f"{call.__name__}{args!r} did not return in {CALL_BOUND_S} s")

        old = signal.signal(signal.SIGALRM, _hang)
        signal.setitimer(signal.ITIMER_REAL, CALL_BOUND_S)
        try:
            return call(*args)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, old)

    def _observe(self, frame: PerceptionFrame, received: object = None) -> None:
        if self._timed(self.adroc.observe, frame, received):
            stamp = as_time(frame.timestamp_s)
            assert stamp is not None
            if received is not None:
                assert as_time(received) is not None, f"arrival {received!r} was accepted"
            if self.config.drp.age_from == "arrival":  # aged from its arrival
                if received is not None:
                    stamp = as_time(received)
                elif self.clock_known:
                    stamp = self.clock_s  # the runner's clock
            self.stamps.append(stamp)

    @rule(dt=st.floats(0.0, 0.3), boxes=st.lists(good_boxes, max_size=2),
          poses=st.lists(st.builds(Shoulders, good_joints, good_joints), max_size=1),
          lag=st.floats(0.0, 0.4))
    def plausible_frame(self, dt, boxes, poses, lag):
        self.t += dt
        self._observe(PerceptionFrame(self.t - lag, 640, 480, tuple(boxes), tuple(poses)))

    @rule(stamp=st.one_of(numbers, st.floats(-5, 5)), w=sizes, h=sizes,
          boxes=st.one_of(st.none(), st.lists(boxes, max_size=3).map(tuple)),
          poses=st.one_of(st.none(), st.lists(poses, max_size=2).map(tuple)),
          relative=st.booleans(), received=st.one_of(st.none(), numbers))
    def hostile_frame(self, stamp, w, h, boxes, poses, relative, received):
        if relative and isinstance(stamp, float) and math.isfinite(stamp):
            stamp = self.t + stamp  # near the clock: out of order, slightly future, ...
        self._observe(PerceptionFrame(stamp, w, h, boxes, poses), received)

    @rule(dt=st.one_of(st.floats(0.0, 0.3), st.floats(-2, 2), st.floats(1, 1e9),
                       st.sampled_from([1e5, -1e5, 1.7e18, math.nan, math.inf, 10**400]),
                       st.floats(-1, 1).map(np.float32)))
    def step(self, dt):
        try:
            target = self.t + dt
        except OverflowError:
            target = dt  # a huge int: hand it in as it is
        before = dict(self.adroc.faults.counts)
        cmd = self._timed(self.adroc.step, target)
        for v in (cmd.surge, cmd.yaw, cmd.pitch):
            assert type(v) is float and math.isfinite(v) and -self.cap <= v <= self.cap
        after = self.adroc.faults.counts

        def grew(*keys: str) -> bool:
            return any(after.get(k, 0) > before.get(k, 0) for k in keys)

        if grew("time_invalid", "time_backwards"):
            assert cmd == Command.zero()
            return
        now = as_time(target)
        assert now is not None, f"{target!r} was accepted as a time"
        if grew("clock_jump_forwards", "clock_jump_backwards"):
            assert cmd == Command.zero()
            self.t, self.stamps, self.clock_known = now, [], True
            self.clock_s = now
            return
        self.clock_known = True
        self.t = self.clock_s = now
        # Perception is alive at most until the newest frame whose time has come.
        newest = max((s for s in self.stamps if s <= now), default=-math.inf)
        self.stamps = [s for s in self.stamps if s >= now - 10.0]
        period = min(1.0 / self.config.controller.rate_hz, 1.0 / self.config.state_machine.rate_hz)
        if now - newest > self.config.watchdog.perception_timeout_s + period:
            assert cmd == Command.zero(), f"{cmd} at {now}, last frame {newest}: stale"

    @invariant()
    def the_command_is_always_safe(self):
        cmd = self.adroc.command
        assert all(math.isfinite(v) and abs(v) <= self.cap for v in (cmd.surge, cmd.yaw, cmd.pitch))


AdversarialRun.TestCase.settings = settings(
    max_examples=150, stateful_step_count=60, deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
test_an_adversarial_run_keeps_every_promise = AdversarialRun.TestCase
