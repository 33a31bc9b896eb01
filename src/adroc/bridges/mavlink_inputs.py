"""What feeds ADROC when it flies a vehicle: real video, or a camera simulated from its pose.

* :class:`VideoProducer`: a video file, an image folder or a camera through
  the real perception pipeline (:class:`~adroc.replay.pipeline.Pipeline`,
  at the configured module rates, as ``adroc video --replay`` runs it).  A file
  is played in real time: frame k is due at ``k / fps`` after the start, and a
  frame already one period late when it is read is dropped (counted), as a
  live camera would drop it.
* :class:`SimProducer`: the simulator's diver, water and perception models,
  looking through the vehicle's camera at the pose the vehicle reports over
  MAVLink (ATTITUDE, and LOCAL_POSITION_NED relative to its start), as Gazebo
  renders a camera for ArduSub SITL.  The vehicle's start is placed where the
  scenario puts it (``--distance``, ``--angle`` from the diver).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from adroc.bridges.mavlink import Produced
from adroc.bridges.mavlink_link import VehicleStatus
from adroc.config import AdrocConfig
from adroc.core.adroc import Adroc
from adroc.types import State


def core_summary(adroc: Adroc) -> dict[str, Any]:
    """What the core decided, for the run's summary.

    Its transitions, thruster-fault events, how many PDs ``controller.max_recede_per_s``
    held nearer than they read, and what the DRP filter refused or restarted on, by reason
    (``pd_not_positive``: its estimate ran past every distance).
    """
    return {
        "transitions": [{"time_s": round(t.time_s, 3), "from": t.from_state.value,
                         "to": t.to_state.value, "reason": t.reason}
                        for t in adroc.state_machine.transitions],
        "thruster_fault_events": [{"time_s": round(t, 3), "event": what}
                                  for t, what in adroc.thruster_fault_events],
        "recede_limited": adroc.controller.recede_limited,
        "filter_rejections": adroc.drp_filter.rejections.by_reason(),
    }


class SimProducer:
    """ADROC on simulated perception rendered from the vehicle's reported pose.

    Parameters
    ----------
    config
        The ADROC configuration.
    scenario
        A :class:`~adroc.sim.scenario.Scenario`: the diver, the water, the vehicle's
        start and its profile (for the camera mount).
    seed
        Seed of the perception and diver randomness.
    period_s
        How often the camera is offered to the perception models [s].
    """

    def __init__(self, config: AdrocConfig, scenario: Any, *, seed: int = 0,
                 period_s: float = 0.02) -> None:
        from adroc.sim.env import DiverApproachEnv, ideal_distance_m

        self.period_s = period_s
        self.scenario = scenario
        self.env = DiverApproachEnv(scenario, truth_in_info=False)
        self.env.reset(seed=seed)
        _compile(DiverApproachEnv(scenario, truth_in_info=False))
        self.adroc = Adroc(config)
        s = scenario
        self._adroc_from_s: float | None = None
        self._start = (-s.distance_m, 0.0, s.depth_m, s.start_heading_rad)
        self.ideal_distance_m = ideal_distance_m(self.env.camera, s.shoulder_width_m,
                                                 config.drp.pose_target_ratio)
        self.frames = 0
        self.poses = 0
        self.trace: list[tuple[Any, ...]] | None = None
        """Set to a list to record (time, true distance, world pose..., state) per frame poll."""
        self.distance_at_conclude_m: float | None = None
        self.min_distance_m = math.inf

    def world_pose(self, vehicle: VehicleStatus) -> list[float] | None:
        """The vehicle's NED pose in the scenario's world, or None before its first report."""
        if vehicle.attitude is None or vehicle.position_ned_m is None:
            return None
        n0, e0, d0, psi0 = self._start
        x, y, z = vehicle.position_ned_m
        c, s = math.cos(psi0), math.sin(psi0)
        roll, pitch, yaw = vehicle.attitude
        return [n0 + c * x - s * y, e0 + s * x + c * y, d0 + z, roll, pitch, psi0 + yaw]

    def produce(self, now_s: float, vehicle: VehicleStatus) -> Produced:
        """Render, perceive and step ADROC at ``now_s``."""
        env, adroc = self.env, self.adroc
        assert env.diver is not None and env.perception is not None
        eta = self.world_pose(vehicle)
        arrived: float | None = None
        if eta is not None:
            if self._adroc_from_s is None:
                # Perception is up for the scenario's warm-up before ADROC starts, as in
                # adroc simulate.
                self._adroc_from_s = now_s + self.scenario.warmup_s
            self.poses += 1
            env.vehicle.reset(eta)
            env.diver.update(now_s)
            if now_s >= env.perception.next_capture_s:
                env.perception.capture(now_s, np.array(env.vehicle.camera_position_ned()),
                                       env.vehicle.camera_to_ned(), env.diver)
            frames = env.perception.poll(now_s)
            if self.trace is not None:
                self.trace.append((now_s, env.distance_m(), *eta, adroc.state.value))
            for frame in frames:
                adroc.observe(frame)
                arrived = frame.timestamp_s
            self.frames += len(frames)
            self.min_distance_m = min(self.min_distance_m, env.distance_m())
        if self._adroc_from_s is None or now_s < self._adroc_from_s:
            return Produced(None, arrived, None)
        command = adroc.step(now_s)
        concluded = adroc.state is State.CONCLUDE
        if concluded and eta is not None and self.distance_at_conclude_m is None:
            self.distance_at_conclude_m = env.truth()[0]
        return Produced(command, arrived, adroc.state, finished=concluded)

    def summary(self) -> dict[str, Any]:
        """Transitions, distances and counts."""
        return {
            **core_summary(self.adroc),
            "adroc_start_s": self._adroc_from_s,
            "frames": self.frames,
            "poses": self.poses,
            "distance_at_conclude_m": self.distance_at_conclude_m,
            "ideal_distance_m": self.ideal_distance_m,
            "min_distance_m": None if self.min_distance_m == math.inf else self.min_distance_m,
            "search_entries_after_approach": self.adroc.state_machine.search_entries_after_approach,
            "rejected_inputs": dict(self.adroc.estimator.rejections.counts),
        }


def _compile(env: Any) -> None:
    """Run the perception kernels once on a throwaway world, so the first real call is fast."""
    env.reset(seed=0)
    env.perception.capture(0.0, np.array(env.vehicle.camera_position_ned()),
                           env.vehicle.camera_to_ned(), env.diver)
    env.perception.poll(1.0)
    env.distance_m()


class VideoProducer:
    """ADROC on real perception of a video file, an image folder or a camera.

    Parameters
    ----------
    pipeline
        A :class:`~adroc.replay.pipeline.Pipeline` built with ``replay=True``.
    source
        A :class:`~adroc.perception.sources.FrameSource`.
    live
        True for a camera (frames are timed when read); False for a file or folder
        (played at its frame rate).
    """

    def __init__(self, pipeline: Any, source: Any, *, live: bool) -> None:
        if pipeline.adroc is None:
            raise ValueError("the pipeline must be built with replay=True")
        self.pipeline, self.source, self.live = pipeline, source, live
        self.period_s = 0.0 if live else 1.0 / source.fps
        self._frames = iter(source)
        self._t0: float | None = None
        self.read = self.processed = self.dropped_late = self.skipped = 0

    def produce(self, now_s: float, vehicle: VehicleStatus) -> Produced:
        """Read the next usable frame, run what is due on it, step ADROC."""
        from adroc.perception.images import FrameError, to_rgb

        adroc = self.pipeline.adroc
        for raw in self._frames:
            self.read += 1
            if self._t0 is None:
                self._t0 = now_s - raw.timestamp_s
            t = now_s if self.live else self._t0 + raw.timestamp_s
            if not self.live and now_s - t > self.period_s:
                self.dropped_late += 1
                continue
            try:
                image = to_rgb(raw.image, order="bgr")
            except FrameError:
                self.skipped += 1
                continue
            result = self.pipeline.process(now_s, image)  # ADROC's time: when it is processed
            self.processed += 1
            return Produced(result.command, now_s, result.state,
                            finished=result.state is State.CONCLUDE)
        return Produced(adroc.step(now_s), None, adroc.state, finished=True)

    def summary(self) -> dict[str, Any]:
        """Frame counts and the core's transitions."""
        return {
            "frames_read": self.read, "frames_processed": self.processed,
            "frames_dropped_late": self.dropped_late, "frames_skipped": self.skipped,
            "detector_runs": self.pipeline.detector_runs, "pose_runs": self.pipeline.pose_runs,
            **core_summary(self.pipeline.adroc),
        }
