"""The simulated world with several divers: the target of the one-diver env plus others.

:class:`CrowdEnv` is :class:`~adroc.sim.env.DiverApproachEnv` (whose diver is the target,
seen by the compiled one-diver perception exactly as alone) with the scenario's
:attr:`~adroc.sim.scenario.Scenario.others` added: each is a
:class:`~adroc.sim.diver.model.Diver` with its own script and its own random streams
(seeded from the run's seed and its index, so adding divers never shifts the target's
numbers), projected into every image the perception captures, hiding or hidden by the
others, detected and posed by :mod:`adroc.sim.perception.crowd`.  The world then steps one
physics step per kernel call (the batched path needs the camera pose at every capture),
so it is slower than the one-diver env; a scenario without others gets that env itself
(:func:`make_env`).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from adroc.sim.camera import Camera
from adroc.sim.diver.model import Diver, DriftParams, Hover, SwimTo
from adroc.sim.env import DiverApproachEnv, Observation, _posture_changes
from adroc.sim.perception import crowd as C
from adroc.sim.perception import state as S
from adroc.sim.scenario import DiverSpec, Scenario
from adroc.sim.vehicle import kernel as VK
from adroc.types import BoundingBox, Command, PerceptionFrame, Shoulders

_KEEP_S = 10.0
"""Captures older than this are forgotten (no frame is delivered that late) [s]."""


def other_start(s: Scenario, spec: DiverSpec) -> tuple[float, float, float]:
    """NED start of an other diver: ``range_m`` from the vehicle's start at ``bearing_deg``."""
    b = math.radians(spec.bearing_deg)
    return (-s.distance_m + spec.range_m * math.cos(b), spec.range_m * math.sin(b), s.depth_m)


def make_other(s: Scenario, spec: DiverSpec, rng: np.random.Generator) -> Diver:
    """The diver ``spec`` describes, facing the vehicle's start, reset with ``rng``."""
    n, e, d = other_start(s, spec)
    facing = math.atan2(0.0 - e, -s.distance_m - n)
    script: tuple[Any, ...]
    if spec.motion == "cross":
        h = math.radians(spec.heading_deg)
        end = (n + spec.cross_m * math.cos(h), e + spec.cross_m * math.sin(h), d)
        wait = (Hover(spec.delay_s, "arms_side"),) if spec.delay_s > 0.0 else ()
        script = (*wait, SwimTo((end,), speed_m_s=spec.speed_m_s), Hover(posture="arms_side"))
    elif spec.motion == "static":
        script = (Hover(posture="arms_side"),)
    else:
        script = tuple(_posture_changes(s, rng))
    diver = Diver((n, e, d), facing, height_m=spec.height_m,
                  shoulder_width_m=spec.shoulder_width_m, scuba=s.scuba,
                  drift=None if spec.motion == "static" else DriftParams(),
                  script=script)
    diver.reset(rng)
    return diver


class CrowdEnv(DiverApproachEnv):
    """The one-diver env plus the scenario's other divers (see the module docs)."""

    def __init__(self, scenario: Scenario, *, camera: Camera | None = None,
                 truth_in_info: bool = True) -> None:
        super().__init__(scenario, camera=camera, truth_in_info=truth_in_info)
        self.others: list[Diver] = []
        self.owners = C.OwnerBook()
        """Who each delivered box and pair belongs to (0: the target, i: ``others[i - 1]``)."""
        self._streams: list[np.random.Generator] = []
        self._scenes: dict[float, tuple[list[C.SeenDiver], list[tuple[int, Any]]]] = {}
        self._seq = (0.0, 0.0)
        self._min_others: list[float] = []
        self._md_every = 0
        self._md_origin = 0.0
        self.hidden_target_boxes = 0
        """The target's detections dropped because a nearer diver hid them."""
        self.clipped_target_boxes = 0
        """The target's detections cut to their visible part."""

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[Observation, dict[str, Any]]:
        """Start a new episode: the target's as alone, then the others from their own streams."""
        obs, info = super().reset(seed=seed, options=options)
        s = self.scenario
        base = 0 if seed is None else seed
        self.others, self._streams = [], []
        for i, spec in enumerate(s.others, start=1):
            ss = np.random.SeedSequence([base, 7919, i])  # one stream per diver
            motion_rng, sense_rng = (np.random.default_rng(x) for x in ss.spawn(2))
            self.others.append(make_other(s, spec, motion_rng))
            self._streams.append(sense_rng)
        self.owners = C.OwnerBook()
        self._scenes = {}
        self._seq = (0.0, 0.0)
        self._min_others = [math.inf] * len(self.others)
        self._md_every = 0
        self.hidden_target_boxes = self.clipped_target_boxes = 0
        self._after_step(0.0)
        obs.frames = [self._crowded(f) for f in obs.frames]
        return obs, info

    # -- the step loop ------------------------------------------------------------------
    def _run(self, action: Command, until_steps: float, t_stop_s: float, stop_on_frames: bool
             ) -> tuple[float, list[tuple[float, PerceptionFrame]]]:
        if not self.others:
            return super()._run(action, until_steps, t_stop_s, stop_on_frames)
        aux = self.vehicle.kernel_arrays.aux
        out: list[tuple[float, PerceptionFrame]] = []
        while True:
            t, timed = super()._run(action, aux[VK.A_STEPS] + 1.0, math.inf, True)
            self._after_step(t)
            out.extend((a, self._crowded(f)) for a, f in timed)
            if aux[VK.A_STEPS] >= until_steps or t >= t_stop_s or (stop_on_frames and timed):
                return t, out

    def track_closest_approach(self, every_steps: int = 5) -> None:
        """As the one-diver env's, for every diver (:attr:`closest_approach_each_m`)."""
        super().track_closest_approach(every_steps)
        self._md_every = every_steps
        self._md_origin = float(self.vehicle.kernel_arrays.aux[VK.A_STEPS])
        self._min_others = [self.other_distance_m(i) for i in range(len(self.others))]

    @property
    def closest_approach_each_m(self) -> list[float]:
        """Closest approach to every diver (the target first) since tracking began [m]."""
        return [self.closest_approach_m, *self._min_others]

    def scene_at(self, capture_s: float) -> list[C.SeenDiver]:
        """Every diver (the target first) as the image captured at ``capture_s`` saw them.

        Kept for the last :data:`_KEEP_S` seconds; a KeyError for any other time.
        """
        return list(self._scenes[capture_s][0])

    def closest_each_m(self) -> tuple[float, ...]:
        """As the one-diver env's, for every diver (the target first) [m]."""
        now = (self.distance_m(), *(self.other_distance_m(i) for i in range(len(self.others))))
        return tuple(min(a, b) for a, b in zip(self.closest_approach_each_m, now, strict=True))

    def other_distance_m(self, i: int) -> float:
        """True camera-to-shoulder-midpoint distance to ``others[i]`` [m]."""
        diver = self.others[i]
        n, e, d, _ = diver.state()
        x, y, z = self.vehicle.camera_position_ned()
        return math.sqrt((n - x) ** 2 + (e - y) ** 2 + (d - z) ** 2)

    def _after_step(self, t: float) -> None:
        """Move the others to ``t``; snapshot the scene if a module captured this step."""
        for diver in self.others:
            diver.update(t)
        if self._md_every:
            steps = self.vehicle.kernel_arrays.aux[VK.A_STEPS]
            if (steps - self._md_origin) % self._md_every == 0.0:
                for i in range(len(self.others)):
                    self._min_others[i] = min(self._min_others[i], self.other_distance_m(i))
        assert self.perception is not None
        ps = self.perception.state
        seq = (float(ps[S.DET_SEQ]), float(ps[S.POSE_SEQ]))
        if seq == self._seq:
            return
        det_new, pose_new = seq[0] != self._seq[0], seq[1] != self._seq[1]
        self._seq = seq
        self._scenes = {k: v for k, v in self._scenes.items() if k >= t - _KEEP_S}
        self._scenes[t] = self._snapshot(t, det_new, pose_new)

    def _snapshot(self, t: float, det_new: bool, pose_new: bool
                  ) -> tuple[list[C.SeenDiver], list[tuple[int, Any]]]:
        """Every diver as seen at ``t``, the target's box and the others' drawn outputs."""
        assert self.diver is not None and self.perception is not None
        pos, r = self._camera_pose()
        cam = self.camera
        self.diver.update(t)
        scene = [C.project(cam, self.diver, 0, pos, r)]
        scene += [C.project(cam, d, i, pos, r) for i, d in enumerate(self.others, start=1)]
        w, h = float(cam.width_px), float(cam.height_px)
        prof, water = self.perception.profile, self.water
        scale = cam.width_px / prof.reference_image_width_px
        drawn: list[tuple[int, Any]] = []
        if det_new:
            det_u, det_n = self.perception.streams[:2]
            drawn.append((0, C.target_box(self.perception.state, det_u, det_n, w, h)))
        for seen, rng in zip(scene[1:], self._streams, strict=True):
            u, z = rng.random(2), rng.standard_normal(11)  # a fixed count per image
            if det_new and seen.box is not None:
                frac, vis = C.visible_part(seen.box, C._nearer(scene, seen))
                if frac >= C.MIN_VISIBLE_FRACTION and vis is not None:
                    box = C.draw_box(vis, seen.range_m, float(u[0]), z[:5], prof, water,
                                     scale, w, h)
                    if box is not None:
                        drawn.append((seen.index, box))
            if pose_new and seen.shoulders is not None:
                if not C.pair_hidden(seen.shoulders, C._nearer(scene, seen)):
                    pair = C.draw_pair(seen.shoulders, seen.range_m, float(u[1]), z[5:],
                                       prof, water, scale, w, h)
                    if pair is not None:
                        drawn.append((-seen.index, pair))
        return scene, drawn

    def _crowded(self, frame: PerceptionFrame) -> PerceptionFrame:
        """The frame as the scene with the others gives it; owners go to :attr:`owners`."""
        if not self.others:
            return frame
        t = frame.timestamp_s
        scene, drawn = self._scenes[t]
        target = scene[0]
        occluders = C._nearer(scene, target)
        if frame.boxes is not None:
            return replace(frame, boxes=self._boxes(t, frame.boxes, target, occluders, drawn))
        if frame.shoulders is not None:
            return replace(frame, shoulders=self._pairs(t, frame.shoulders, target, occluders,
                                                        drawn))
        return frame

    def _boxes(self, t: float, boxes: tuple[BoundingBox, ...], target: C.SeenDiver,
               occluders: list[C.Box], drawn: list[tuple[int, Any]]
               ) -> tuple[BoundingBox, ...]:
        mine = next((b for i, b in drawn if i == 0), None)
        out: list[tuple[int, BoundingBox]] = []
        for b in boxes:
            if mine is None or target.box is None or C.box_key(b) != mine:
                out.append((C.FALSE_POSITIVE, b))
                continue
            frac, vis = C.visible_part(target.box, occluders)
            if frac < C.MIN_VISIBLE_FRACTION or vis is None:
                self.hidden_target_boxes += 1
                continue  # hidden behind a nearer diver
            if vis == target.box:
                out.append((0, b))  # in full view: the box as the one-diver world gives it
                continue
            self.clipped_target_boxes += 1
            tb = target.box  # the noise rides on the visible part's corners
            out.append((0, replace(b, x_min=max(0.0, vis[0] + b.x_min - tb[0]),
                                   y_min=max(0.0, vis[1] + b.y_min - tb[1]),
                                   x_max=min(self.camera.width_px, vis[2] + b.x_max - tb[2]),
                                   y_max=min(self.camera.height_px, vis[3] + b.y_max - tb[3]))))
        out += [(i, b) for i, b in drawn if i > 0]
        out.sort(key=lambda ob: -ob[1].confidence)  # stable, as the detector kernel's
        for owner, b in out:
            self.owners.add_box(t, b, owner)
        return tuple(b for _, b in out)

    def _pairs(self, t: float, pairs: tuple[Shoulders, ...], target: C.SeenDiver,
               occluders: list[C.Box], drawn: list[tuple[int, Any]]
               ) -> tuple[Shoulders, ...]:
        out: list[tuple[int, Shoulders]] = []
        if target.shoulders is None or not C.pair_hidden(target.shoulders, occluders):
            out += [(0, p) for p in pairs]
        out += [(-i, p) for i, p in drawn if i < 0]
        assert self.perception is not None
        out.sort(key=lambda op: -math.hypot(op[1].right.x_px - op[1].left.x_px,
                                            op[1].right.y_px - op[1].left.y_px))
        out = out[: self.perception.profile.pose.max_people]
        for owner, p in out:
            self.owners.add_pair(t, p, owner)
        return tuple(p for _, p in out)


def make_env(scenario: Scenario, *, camera: Camera | None = None, truth_in_info: bool = True
             ) -> DiverApproachEnv:
    """The env for ``scenario``: a :class:`CrowdEnv` when it has other divers."""
    if scenario.others:
        return CrowdEnv(scenario, camera=camera, truth_in_info=truth_in_info)
    return DiverApproachEnv(scenario, camera=camera, truth_in_info=truth_in_info)


__all__ = ["CrowdEnv", "make_env", "make_other", "other_start"]
