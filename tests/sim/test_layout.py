"""The declared layouts of the kernels' flat vectors (adroc.sim._layout)."""

from __future__ import annotations

import pytest

from adroc.sim import _jit
from adroc.sim import env_kernel as WK
from adroc.sim._layout import Layout
from adroc.sim.diver import motion as DM
from adroc.sim.perception import state as PS
from adroc.sim.vehicle import dynamics as D
from adroc.sim.vehicle import kernel as VK

# The offsets as they were numbered by hand before the layouts were declared: the
# declared layouts must give exactly these (the compiled kernels and the published
# results depend on them).
FROZEN_PS = {
    "NEXT_EVENT": 0, "NEXT_READY": 1, "STALL_I": 2, "STALL_START": 3, "STALL_END": 4,
    "DET": 5, "POSE": 10, "M_PERIOD": 0, "M_START": 1, "M_SLOT": 2, "M_NEXT": 3,
    "M_LAST_READY": 4, "DET_LAG": 15, "POSE_LAG": 22, "DET_K": 29, "POSE_K": 39, "FP_K": 53,
    "P_NO_FP": 57, "FP_MEAN": 58, "IMG": 59, "LN_C0": 65, "ATTENUATION": 66, "KK": 67,
    "DET_U": 82, "DET_N": 84, "FP_U": 86, "POSE_U": 88, "POSE_N": 90, "DET_FRAMES": 92,
    "POSE_FRAMES": 93, "DET_Q_HEAD": 94, "DET_Q_COUNT": 95, "POSE_Q_HEAD": 96,
    "POSE_Q_COUNT": 97, "DET_SEQ": 98, "POSE_SEQ": 99, "OUTBOX_LEN": 100, "DET_REC": 101,
    "Q_READY": 0, "Q_CAPTURE": 1, "Q_COUNT": 2, "Q_BOXES": 3, "DET_ROW": 108, "POSE_ROW": 9,
    "R_CAPTURE": 0, "R_READY": 1, "R_HAS_TRUE": 2, "R_TRUE": 3, "R_DET_P": 7,
    "R_DET_CONTRAST": 8, "R_DET_RANGE": 9, "R_DET_COUNT": 10, "R_DET_BOXES": 11,
    "DET_RECORD": 116, "R_POSE_WIDTH": 7, "R_POSE_P": 8, "R_POSE_CONTRAST": 9,
    "R_POSE_RANGE": 10, "R_POSE_COUNT": 11, "R_POSE_PAIR": 12, "POSE_RECORD": 18,
    "POSE_REC": 217, "SCRATCH": 235, "N_STATE": 305,
}
FROZEN_WK = {
    "C_UNTIL": 0, "C_T_STOP": 1, "C_FAIL_AT": 2, "C_CURRENT": 3, "C_DT": 6, "C_HALF_WIDTH": 7,
    "C_RADIUS": 8, "C_DET_COVERED": 9, "C_POSE_COVERED": 10, "C_MD_MIN": 11,
    "C_MD_ORIGIN": 12, "C_MD_EVERY": 13, "C_STOP_ON_FRAMES": 14, "C_CAM_R": 15, "C_PUSH_AT": 24,
    "C_TRAJ_ON": 25, "C_TRAJ_ROWS": 26, "N_CONTROL": 27,
    "T_STEP": 0, "T_VEHICLE": 1, "T_DIVER": 13, "N_TRAJECTORY": 49,
}
FROZEN_PARAMS = {
    "P_MASS": 0, "P_RG": 1, "P_INERTIA": 4, "P_ADDED": 7, "P_DLIN": 13, "P_DQUAD": 19,
    "P_WEIGHT": 25, "P_BUOYANCY": 26, "P_RB": 27, "P_MINV": 30, "N_PARAMS": 66,
}
FROZEN_AUX = {
    "A_STEPS": 0, "A_PUSH": 1, "A_PUSH_START": 2, "A_PUSH_STEPS": 3, "A_PUSH_ANGLE": 4,
    "A_YAW_INERTIA": 5, "A_YAW_DLIN": 6, "A_YAW_DQUAD": 7, "A_PITCH_LIMITED": 8, "A_CAM": 9,
    "A_MOUNT": 12, "N_AUX": 21,
}
FROZEN_DIVER = {
    "D_T": 0, "D_EVAL_T": 1, "D_LEG": 2, "D_OU_T": 3, "D_PREV": 4, "D_NEXT": 8, "D_POS": 12,
    "D_PSI": 15, "D_POSTURE": 16, "D_BLOCK": 17, "D_LEFT": 18, "D_DRIFT": 19, "D_STEP": 20,
    "D_OUK": 21, "D_FIN_HZ": 34, "D_FIN_AMP": 35, "N_DIVER_STATE": 36,
}


@pytest.mark.parametrize(
    ("module", "frozen"),
    [(PS, FROZEN_PS), (WK, FROZEN_WK), (D, FROZEN_PARAMS), (VK, FROZEN_AUX), (DM, FROZEN_DIVER)],
)
def test_declared_offsets_equal_the_hand_numbered_ones(
    module: object, frozen: dict[str, int]
) -> None:
    got = {name: getattr(module, name) for name in frozen}
    assert got == frozen
    assert all(type(v) is int for v in got.values())  # plain ints: numba folds them


def _assert_contiguous(layout: Layout) -> None:
    """Fields tile 0..size with no gap and no overlap."""
    at = 0
    for name, (offset, size) in layout.fields.items():
        assert offset == at, (layout.name, name)
        assert size >= 1
        at += size
    assert at == layout.size


def test_every_declared_layout_tiles_its_vector() -> None:
    for layout in (*PS.LAYOUTS, WK._CTL, WK.TRAJECTORY, D._PARAMS, VK._AUX, DM._DS):
        _assert_contiguous(layout)
    assert PS._PS.size == PS.N_STATE and WK._CTL.size == WK.N_CONTROL
    assert WK.TRAJECTORY.size == WK.N_TRAJECTORY == 1 + 12 + DM.N_DIVER_STATE
    assert D._PARAMS.size == D.N_PARAMS and VK._AUX.size == VK.N_AUX
    assert DM._DS.size == DM.N_DIVER_STATE
    # The kernels read a queue's count at its head offset + 1 and a record's fields at
    # the same offsets in both records.
    assert (PS.DET_Q_COUNT, PS.POSE_Q_COUNT) == (PS.DET_Q_HEAD + 1, PS.POSE_Q_HEAD + 1)
    assert PS.DET_ROW == PS.Q_BOXES + PS.BOX * PS.MAX_BOXES


def test_layout_offsets_sizes_and_errors() -> None:
    lay = Layout("demo")
    assert (lay.field("A"), lay.field("B", 5), lay.field("C")) == (0, 1, 6)
    assert lay.size == 7 and lay.offsets() == {"A": 0, "B": 1, "C": 6}
    ext = Layout("ext", base=lay)
    assert ext.field("D", 2) == 7 and ext.size == 9 and lay.size == 7
    with pytest.raises(ValueError, match="declared twice"):
        lay.field("A")
    for bad in (0, -1, 2.0):
        with pytest.raises(ValueError, match="size >= 1"):
            lay.field("E", bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="not an identifier"):
        lay.field("1x")


def test_check_catches_a_name_bound_to_the_wrong_offset() -> None:
    lay = Layout("demo")
    a, b = lay.field("A"), lay.field("B", 3)
    lay.check({"A": a, "B": b})
    with pytest.raises(ValueError, match="B is 2, its declared offset is 1"):
        lay.check({"A": a, "B": 2})
    with pytest.raises(ValueError, match="B is None"):
        lay.check({"A": a})


def test_the_layout_module_is_a_kernel_source() -> None:
    """Offsets are baked into compiled kernels: a change must start a fresh cache."""
    assert "_layout.py" in _jit.KERNEL_SOURCES
