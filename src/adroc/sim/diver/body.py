"""The simulated diver's body: keypoints and silhouette points of each posture, from stature.

Proportions scale with stature (joint heights as fractions of stature from
Drillis & Contini 1966, as tabulated in Winter, *Biomechanics and Motor Control
of Human Movement*).  The arms are sized so that the arm span equals the
stature (docs/sources.md#human-body), and the shoulders sit exactly at the given
biacromial breadth in every posture.  Frames as in :mod:`adroc.sim.diver.model`.
"""

from __future__ import annotations

import functools
import math
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from adroc.sim.diver.motion import POSTURES, Posture

FloatArray = NDArray[np.float64]

KEYPOINT_NAMES: tuple[str, ...] = (
    "head", "neck", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist", "left_hip", "right_hip", "left_knee", "right_knee",
    "left_ankle", "right_ankle", "left_fin_tip", "right_fin_tip",
)
"""Row order of :meth:`Diver.keypoints_ned` (and the first rows of the silhouette)."""
KEYPOINT_INDEX = MappingProxyType({name: i for i, name in enumerate(KEYPOINT_NAMES)})
LEFT_SHOULDER = KEYPOINT_INDEX["left_shoulder"]
RIGHT_SHOULDER = KEYPOINT_INDEX["right_shoulder"]
_LEFT_HIP, _RIGHT_HIP = KEYPOINT_INDEX["left_hip"], KEYPOINT_INDEX["right_hip"]

# Joint heights above the soles as fractions of stature (Drillis & Contini).
_SHOULDER, _HEAD_TOP, _HEAD, _NECK = 0.818, 1.0, 0.936, 0.86
_HIP, _KNEE, _ANKLE = 0.53, 0.285, 0.039
_HIP_BREADTH = 0.191  # hip breadth / stature (Drillis & Contini)
_ARM_SPLIT = (0.426, 0.329, 0.245)  # upper arm, forearm, hand as shares of the arm (same source)
# Assumptions (no public source): body depths and limb radii of a slim adult in swimwear.
_DELTOID_M, _ARM_R_M, _CHEST_DEPTH_M, _KNEE_R_M = 0.05, 0.04, 0.12, 0.06
_FIN_LENGTH_M, _FIN_HALF_WIDTH_M, _FIN_PITCH_RAD = 0.60, 0.10, math.radians(12.0)
_GEAR_WIDEN_M = 0.12  # scuba: BCD and arms resting on it, extra half-width at the torso


def _body_template(
    h: float, width_m: float, posture: Posture, scuba: bool
) -> tuple[FloatArray, tuple[str, ...], list[int], list[int]]:
    """Silhouette points in the diver's body frame, their names and the rows of each leg."""
    s2, arm = 0.5 * width_m, 0.5 * (h - width_m)  # arm span = stature
    up, fore, hand = (arm * k for k in _ARM_SPLIT)

    def z(frac: float) -> float:
        return (_SHOULDER - frac) * h

    fin_x = _FIN_LENGTH_M * math.sin(_FIN_PITCH_RAD)
    fin_z = _FIN_LENGTH_M * math.cos(_FIN_PITCH_RAD)
    pts = {"head": (0.02, 0.0, z(_HEAD)), "neck": (0.0, 0.0, z(_NECK))}
    # Outline points beyond the joints: these make the detector's box.
    pts |= {"head_top": (0.0, 0.0, z(_HEAD_TOP)), "chest_front": (_CHEST_DEPTH_M, 0.0, 0.15)}
    pts |= {"back": (-_CHEST_DEPTH_M, 0.0, 0.15), "belly_front": (0.10, 0.0, z(0.6))}
    pts |= {"buttock_back": (-0.12, 0.0, z(_HIP))}
    if scuba:
        pts["tank_back"] = (-0.34, 0.0, 0.2)
    for side, sy in (("left", -1.0), ("right", 1.0)):
        if posture == "arms_open":  # abducted to the horizontal (T pose)
            ex, ey, ez = 0.0, sy * (s2 + up), 0.0
            wx, wy, wz = 0.0, sy * (s2 + up + fore), 0.0
            arm_pts = {"elbow_a": (ex, ey, -_ARM_R_M), "elbow_b": (ex, ey, _ARM_R_M)}
            arm_pts |= {"wrist_a": (wx, wy, -0.03), "wrist_b": (wx, wy, 0.03)}
            arm_pts |= {"fingertip": (wx, sy * (s2 + arm), wz)}
        else:  # hanging relaxed at the sides
            ex, ey, ez = 0.0, sy * (s2 + 0.02), up
            wx, wy, wz = 0.02, sy * (s2 + 0.03), up + fore
            arm_pts = {"elbow_a": (ex, ey + sy * _ARM_R_M, ez), "elbow_b": (ex - _ARM_R_M, ey, ez)}
            arm_pts |= {"wrist_a": (wx, wy + sy * 0.03, wz), "wrist_b": (wx + 0.03, wy, wz)}
            arm_pts |= {"fingertip": (wx + 0.02, wy, wz + hand)}
        ay, ky, fy = sy * 0.04 * h, sy * 0.045 * h, sy * _FIN_HALF_WIDTH_M  # ankle, knee y
        part = {"shoulder": (0.0, sy * s2, 0.0), "elbow": (ex, ey, ez), "wrist": (wx, wy, wz)}
        part |= {"hip": (0.0, sy * 0.05 * h, z(_HIP)), "knee": (0.0, ky, z(_KNEE))}
        part |= {"ankle": (0.0, ay, z(_ANKLE)), "fin_tip": (fin_x, ay, z(_ANKLE) + fin_z)}
        part |= {"fin_edge_in": (fin_x, ay - fy, z(_ANKLE) + fin_z)}
        part |= {"fin_edge_out": (fin_x, ay + fy, z(_ANKLE) + fin_z)}
        part |= {"knee_outer": (0.0, ky + sy * _KNEE_R_M, z(_KNEE))}
        part |= {"head_side": (0.02, sy * 0.08, z(_HEAD))}
        part |= {"deltoid": (0.0, sy * (s2 + _DELTOID_M), 0.06)}
        part |= {"hip_outer": (0.0, sy * 0.5 * _HIP_BREADTH * h, z(_HIP))} | arm_pts
        if scuba:  # BCD at chest and waist; tank behind the back
            part |= {"bcd_chest": (0.0, sy * (s2 + _GEAR_WIDEN_M), 0.15)}
            part |= {"bcd_waist": (0.0, sy * (s2 + _GEAR_WIDEN_M), 0.40)}
            part |= {"tank_top": (-0.25, sy * 0.09, -0.12), "tank_bottom": (-0.25, sy * 0.09, 0.55)}
        pts |= {f"{side}_{name}": xyz for name, xyz in part.items()}
    names = KEYPOINT_NAMES + tuple(n for n in pts if n not in KEYPOINT_INDEX)
    legs: dict[str, list[int]] = {"left": [], "right": []}
    for i, name in enumerate(names):
        side = name.partition("_")[0]
        if side in legs and any(k in name for k in ("knee", "ankle", "fin_")):
            legs[side].append(i)
    return np.array([pts[n] for n in names], dtype=np.float64), names, legs["left"], legs["right"]


def _leg_basis(tpl: FloatArray, left: list[int], right: list[int]) -> FloatArray:
    """Rows [p | A | B | 1]; a leg swung by phi about its hip moves by (cos - 1) A + sin B.

    A leg point at d = p - hip rotated about the lateral (y) axis goes to
    (dx cos + dz sin, dy, -dx sin + dz cos); the right leg swings by -phi.
    """
    out = np.zeros((tpl.shape[0], 10))
    out[:, :3] = tpl
    out[:, 9] = 1.0
    for rows, hip, sign in ((left, _LEFT_HIP, 1.0), (right, _RIGHT_HIP, -1.0)):
        d = tpl[rows] - tpl[hip]
        out[rows, 3], out[rows, 5] = d[:, 0], d[:, 2]
        out[rows, 6], out[rows, 8] = sign * d[:, 2], -sign * d[:, 0]
    return out


_Body = tuple[dict[str, FloatArray], FloatArray, float, tuple[str, ...]]


@functools.lru_cache(maxsize=64)
def _body(height_m: float, shoulder_width_m: float, scuba: bool) -> _Body:
    """A body's posture templates, their kernel stack, its reach and the point names.

    Each posture's template basis (S, 10), the kernel's (3, 10, S) stack of
    their transposes (padded with copies of the first point), the bounding
    radius [m] and the names of the points.  Built once
    per body; the arrays are read-only, shared by every diver of that body.
    """
    templates: dict[str, FloatArray] = {}
    radius = 0.0
    names: tuple[str, ...] = ()
    for name in POSTURES:
        tpl, names, left, right = _body_template(height_m, shoulder_width_m, name, scuba)
        templates[name] = _leg_basis(tpl, left, right)
        reach = np.linalg.norm(tpl, axis=1)
        for rows, hip in ((left, _LEFT_HIP), (right, _RIGHT_HIP)):  # legs swing about hips
            reach[rows] = np.linalg.norm(tpl[rows] - tpl[hip], axis=1) + np.linalg.norm(tpl[hip])
        radius = max(radius, float(reach.max()))
    width = max(t.shape[0] for t in templates.values())
    stack = np.stack([
        np.concatenate([t.T, np.repeat(t.T[:, :1], width - t.shape[0], axis=1)], axis=1)
        for t in (templates[name] for name in POSTURES)
    ])
    for a in (*templates.values(), stack):
        a.setflags(write=False)
    return templates, stack, radius, names
