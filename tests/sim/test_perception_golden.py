"""Golden outputs of the simulated perception: a refactor must not change a single bit.

Each case steps a moving, rotating camera past a diver at the physics rate,
captures and polls every step, and hashes the exact ``repr`` of everything
perception produced: the delivered frames with their arrival times, the
detector's and pose estimator's records (truth, probabilities, ready times)
and the stalls.  A mismatch means the outputs (or the order and number of
random draws) changed.  The hashes were re-recorded when the model moved into
the compiled kernel (``adroc.sim.perception.kernel``): its outputs then agreed
with the earlier pure-Python model's on every event of these cases, to 4e-14
relative (sums of products in another order than numpy's BLAS), with the
same random draws.  Should a change be *meant* to alter the outputs, re-record the
hashes with ``python tests/sim/test_perception_golden.py`` and say why in the
commit.

The kernel's arithmetic is plain IEEE double; the hashes are still only
compared in the project's reference environment (x86-64, the numpy below),
since another numpy may draw other random numbers and another libm may round
``exp`` or ``sin`` differently.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import replace

import numpy as np
import pytest

from adroc.sim.camera import Camera, camera_to_ned
from adroc.sim.diver.model import Diver, DriftParams, Hover, SwimTo, TurnTo
from adroc.sim.perception.model import SimPerception
from adroc.sim.perception.profile import PerceptionProfile, load_perception_profile
from adroc.sim.vehicle.dynamics import rotation_body_to_ned
from adroc.sim.water import WaterProfile, load_water_profile

Pool = tuple[WaterProfile, PerceptionProfile]
"""A water profile and the perception profile it names: what a scenario's pool chooses."""


def _pool(name: str) -> Pool:
    water = load_water_profile(name)
    return water, load_perception_profile(water.perception)


CLEAR, CLOUDY = _pool("clear"), _pool("cloudy")


def _rough(pool: Pool) -> Pool:
    """Many drops, spikes, stalls and false positives, so every branch of the timing runs."""
    water, p = pool
    return water, replace(
        p,
        detector=replace(p.detector, drop_probability=0.2, false_positives_per_frame=0.5),
        pose=replace(p.pose, drop_probability=0.2),
        lag=replace(p.lag, spike_probability=0.2, stall_rate_per_s=0.5),
    )


def _camera_pose(case: str, t: float) -> tuple[np.ndarray, np.ndarray]:
    """A camera that approaches, sways and rotates a little (the edge case pans across)."""
    if case == "edge":  # pans so that the diver crosses the image edge
        pos = [-4.0, 0.0, 2.0]
        yaw, pitch, roll = 0.75 * math.sin(0.5 * t), 0.05 * math.sin(0.9 * t), 0.0
    elif case == "close":  # so close that parts of the diver fall behind the near plane
        pos = [-0.6 + 0.5 * math.sin(0.3 * t), 0.1 * math.sin(t), 2.0]
        yaw, pitch, roll = 0.3 * math.sin(0.4 * t), 0.2 * math.sin(0.7 * t), 0.1
    else:
        pos = [-9.0 + 0.25 * t, 0.3 * math.sin(0.6 * t), 2.0 + 0.1 * math.sin(0.4 * t)]
        yaw, pitch, roll = 0.1 * math.sin(0.8 * t), 0.04 * math.sin(1.3 * t), 0.03 * math.sin(t)
    return np.array(pos), camera_to_ned(rotation_body_to_ned(roll, pitch, yaw))


def _diver(case: str) -> tuple[Diver, Pool, Camera]:
    cam, port = Camera.from_hfov(), Camera.behind_flat_port()
    if case == "clear":
        return Diver((0.0, 0.0, 2.0), math.pi), CLEAR, port
    if case == "cloudy_scuba_turned":
        script = (Hover(3.0), TurnTo(math.pi + 1.2), Hover(2.0, posture="arms_open"))
        d = Diver((0.0, 0.0, 2.0), math.pi, scuba=True, shoulder_width_m=0.33, script=script)
        return d, _rough(CLOUDY), port
    if case == "edge":
        return Diver((0.0, 0.0, 2.0), math.pi, drift=None, posture="arms_open"), CLEAR, cam
    if case == "close":
        return Diver((0.0, 0.0, 2.0), math.pi + 0.3, scuba=True), _rough(CLEAR), cam
    # "swim": finning legs, swimming across the view, rough timing
    swim = (Hover(1.0), SwimTo(((-2.0, 3.0, 2.5), (-4.0, -2.0, 2.0))), Hover())
    drift = DriftParams(step_s=0.05)
    return Diver((0.0, 0.0, 2.0), math.pi, drift=drift, script=swim), _rough(CLEAR), port


def fingerprint(case: str, seed: int, duration_s: float = 20.0, dt_s: float = 0.02) -> str:
    """sha256 of the repr of every frame, record and stall of one case (see module doc)."""
    diver, water, camera = _diver(case)
    sp = SimPerception(camera, *water, np.random.default_rng(seed))
    diver.reset(np.random.default_rng(seed + 100))
    h = hashlib.sha256()
    last_det = last_pose = None
    for k in range(round(duration_s / dt_s)):
        t = k * dt_s
        diver.update(t)
        pos, r = _camera_pose(case, t)
        sp.capture(t, pos, r, diver)
        if sp.last_detection is not last_det:
            last_det = sp.last_detection
            h.update(repr(last_det).encode())
        if sp.last_pose is not last_pose:
            last_pose = sp.last_pose
            h.update(repr(last_pose).encode())
        for frame in sp.poll(t):
            h.update(f"{t!r}:{frame!r}".encode())
    h.update(repr(sp.stalls).encode())
    return h.hexdigest()


GOLDEN = {
    ('clear', 1): 'c233172ce6a813d19ac3ee85803f47696a75cefa5bde9b04c8bff6cf2316de26',
    ('clear', 7): '28edac6294ce96df9b5a77afe0fe6ee6b78d5e0e2e49e78e4c52a1c2be1ddc5b',
    ('close', 4): '1ce7504485361b127c2971aecb61cf5709b879e88b2474209448608b0adba803',
    ('cloudy_scuba_turned', 2): '729c8d8c57146dba7bd86403e8cf19aefd80e030156e7efa5c852095b13d8b5f',
    ('edge', 3): 'd0534f7cca38377633b34857c9438e60a68798728ada7cd89940ffe4f9e2eb34',
    ('swim', 5): '1f1e65bdb78d71d4325d8be095b824c8c9c6839ef0814226c184305721bf8cb0',
    ('swim', 6): 'd08d75252762ef61d218910be1f5025b24e5730cdef2b54cdd1422c0d3463a14',
}


REFERENCE_NUMPY = "2.4.6"
"""The numpy the hashes were recorded with (its Generator streams and build); they are only
compared under this one."""


@pytest.mark.parametrize(("case", "seed"), sorted(GOLDEN))
def test_perception_outputs_are_bit_identical_to_the_recorded_ones(case: str, seed: int) -> None:
    if np.__version__ != REFERENCE_NUMPY:
        pytest.skip(f"hashes recorded with numpy {REFERENCE_NUMPY}, this is {np.__version__}")
    assert fingerprint(case, seed) == GOLDEN[(case, seed)]


def test_the_cases_exercise_every_branch() -> None:
    """Guard the golden cases themselves: each kind of event happens somewhere."""
    seen: set[str] = set()
    for case, seed in GOLDEN:
        diver, water, camera = _diver(case)
        sp = SimPerception(camera, *water, np.random.default_rng(seed))
        diver.reset(np.random.default_rng(seed + 100))
        for k in range(1000):
            t = k * 0.02
            diver.update(t)
            pos, r = _camera_pose(case, t)
            sp.capture(t, pos, r, diver)
            det, pose = sp.last_detection, sp.last_pose
            if det is not None and det.capture_s == t:
                seen.add("det_dropped" if det.ready_s is None else "det_delivered")
                seen |= {"box"} if det.true_box_px and det.boxes else set()
                seen |= {"missed"} if det.true_box_px and not det.boxes else set()
                seen |= {"edge"} if det.true_box_px and 640.0 in det.true_box_px else set()
                seen |= {"fp"} if len(det.boxes) > 1 else set()
                seen |= {"out_of_view"} if det.true_box_px is None else set()
                depth = camera.to_camera_frame(diver.silhouette_ned(), pos, r)[:, 2]
                seen |= {"partly_behind"} if (depth < camera.near_m).any() and det.boxes else set()
            if pose is not None and pose.capture_s == t:
                seen |= {"shoulders"} if pose.shoulders else set()
                seen |= {"no_shoulders"} if pose.true_shoulders_px is None else set()
            sp.poll(t)
        seen |= {"stall"} if sp.stalls else set()
    assert seen >= {
        "det_dropped", "det_delivered", "box", "missed", "edge", "fp", "out_of_view",
        "shoulders", "no_shoulders", "stall", "partly_behind",
    }


if __name__ == "__main__":  # re-record (only when a change is meant to alter the outputs)
    for key in sorted(GOLDEN):
        print(f"    {key!r}: {fingerprint(*key)!r},")
