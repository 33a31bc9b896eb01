"""The closed-loop world's physics steps, between two visits to Python, as one kernel.

:func:`run_ticks` steps the vehicle, moves the diver, offers every image to
the simulated perception and tracks the closest approach, until something
needs Python: a given time comes (the core's next tick, a scripted push, the
end), a frame arrives (if asked to stop for that), a thruster failure is
due, or a random-number block or queue row is missing (the owner supplies it
and calls again; nothing has changed in that case).  When asked, it records
each step's vehicle and diver state into a trajectory buffer (:data:`TRAJECTORY`),
so that a logged run takes the same batched path.  One call replaces many
``DiverApproachEnv.advance`` calls with the same result; numba compiles it,
and under ``NUMBA_DISABLE_JIT=1`` the same code runs as plain Python.
"""

from __future__ import annotations

import math

from adroc.sim._jit import compiled, jitable
from adroc.sim._layout import Layout
from adroc.sim.diver.motion import (
    D_POS,
    D_POSTURE,
    D_PSI,
    D_T,
    N_DIVER_STATE,
    DiverArrays,
    drift_normals_short,
    evaluate_motion_compiled,
    leg_swing,
)
from adroc.sim.perception import kernel as PK
from adroc.sim.perception import state as PS
from adroc.sim.vehicle import kernel as VK
from adroc.sim.vehicle.dynamics import Buffer, FloatArray

# Return codes of run_ticks.
DONE = 0
"""The requested number of steps was made."""
FRAMES = 1
"""Frames have arrived (poll the perception); only with ``ctl[C_STOP_ON_FRAMES]``."""
TIME = 2
"""The step reached ``t_stop``."""
FAILURE_DUE = 3
"""The thruster failure is due before the next step (fail it, call again)."""
SHORT_NORMALS = 4
"""The diver's drift needs more normals (``Diver.ensure_normals``, call again)."""
PUSH_DUE = 5
"""The scenario's push is due before the next step (start it, call again)."""
TRAJECTORY_FULL = 6
"""The trajectory buffer is full (read its rows, set ``ctl[C_TRAJ_ROWS]`` to 0, call again)."""
SHORT_PERCEPTION = 10
"""Plus a ``perception_state.SHORT_*`` code: supply it (``SimPerception.supply``), call again."""

# The control vector ``ctl``: the call's arguments and the world's own state.
_CTL = Layout("ctl")
C_UNTIL = _CTL.field("C_UNTIL")  # step to stop at
C_T_STOP = _CTL.field("C_T_STOP")  # time to stop at [s]
C_FAIL_AT = _CTL.field("C_FAIL_AT")  # thruster failure due [s]
C_CURRENT = _CTL.field("C_CURRENT", 3)  # current, NED [m/s]
C_DT = _CTL.field("C_DT")  # physics step [s]
C_HALF_WIDTH = _CTL.field("C_HALF_WIDTH")  # diver half shoulder width [m]
C_RADIUS = _CTL.field("C_RADIUS")  # diver reach [m]
C_DET_COVERED = _CTL.field("C_DET_COVERED")  # frames the random blocks drawn so far cover
C_POSE_COVERED = _CTL.field("C_POSE_COVERED")
C_MD_MIN = _CTL.field("C_MD_MIN")  # closest approach [m]
C_MD_ORIGIN = _CTL.field("C_MD_ORIGIN")  # from step
C_MD_EVERY = _CTL.field("C_MD_EVERY")  # every so many steps
C_STOP_ON_FRAMES = _CTL.field("C_STOP_ON_FRAMES")  # 1.0: return when frames arrive; 0.0: wait
C_CAM_R = _CTL.field("C_CAM_R", 9)  # scratch: camera-to-NED rotation, row-major
C_PUSH_AT = _CTL.field("C_PUSH_AT")  # the scenario's push due [s] (inf: none scheduled)
C_TRAJ_ON = _CTL.field("C_TRAJ_ON")  # 1.0: record every step into the trajectory buffer
C_TRAJ_ROWS = _CTL.field("C_TRAJ_ROWS")  # rows of the trajectory buffer filled so far
N_CONTROL = _CTL.size
_CTL.check(globals())

# One row of the trajectory buffer: the world after one physics step.
TRAJECTORY = Layout("trajectory")
T_STEP = TRAJECTORY.field("T_STEP")  # physics steps since reset
T_VEHICLE = TRAJECTORY.field("T_VEHICLE", 12)  # the vehicle's (eta, nu)
T_DIVER = TRAJECTORY.field("T_DIVER", N_DIVER_STATE)  # the diver's state, evaluated at the step
N_TRAJECTORY = TRAJECTORY.size
TRAJECTORY.check(globals())


def run_ticks(
    ctl: FloatArray, vehicle: VK.VehicleArrays, diver: DiverArrays, perception: PS.PerceptionArrays,
    trajectory: FloatArray,
) -> int:
    """Step the world until step ``ctl[C_UNTIL]`` or an event (the module's return codes).

    One step is what ``DiverApproachEnv.advance`` does: the vehicle steps at
    ``dt`` [s] in the current, the diver moves to the new time, the perception
    captures if a module is due, frames ready by the new time arrive (they wait
    in the outbox for ``SimPerception.poll``), and every ``ctl[C_MD_EVERY]`` steps from
    ``ctl[C_MD_ORIGIN]`` the camera-to-diver distance updates ``ctl[C_MD_MIN]``.
    The vehicle, diver and perception arrays are their owners' (``kernel_arrays``).
    With ``ctl[C_TRAJ_ON]``, each step also evaluates the diver and appends one
    :data:`TRAJECTORY` row to ``trajectory`` (rows, :data:`N_TRAJECTORY`) at
    ``ctl[C_TRAJ_ROWS]``.
    """
    state, aux = vehicle.state, vehicle.aux
    ds, legs, normals = diver.state, diver.legs, diver.normals
    ps = perception.ps
    until_steps, t_stop, fail_at_s = ctl[C_UNTIL], ctl[C_T_STOP], ctl[C_FAIL_AT]
    push_at_s = ctl[C_PUSH_AT]
    cur_n, cur_e, cur_d, dt = ctl[C_CURRENT], ctl[C_CURRENT + 1], ctl[C_CURRENT + 2], ctl[C_DT]
    half_width, radius = ctl[C_HALF_WIDTH], ctl[C_RADIUS]
    det_covered, pose_covered = int(ctl[C_DET_COVERED]), int(ctl[C_POSE_COVERED])
    cam_r = ctl[C_CAM_R : C_CAM_R + 9]
    n_normal_rows = normals.shape[0]
    n_fp_rows = perception.fp_u.shape[0]
    recording = ctl[C_TRAJ_ON] != 0.0
    while aux[VK.A_STEPS] < until_steps:
        if recording and ctl[C_TRAJ_ROWS] >= trajectory.shape[0]:
            return TRAJECTORY_FULL
        if aux[VK.A_STEPS] * dt >= fail_at_s:
            return FAILURE_DUE
        if aux[VK.A_STEPS] * dt >= push_at_s:
            return PUSH_DUE
        t_next = (aux[VK.A_STEPS] + 1.0) * dt
        if t_next >= ps[PS.NEXT_EVENT]:
            short = PS.shortage(perception, det_covered, pose_covered, n_fp_rows, t_next)
            if short:
                return SHORT_PERCEPTION + short
        if drift_normals_short(ds, n_normal_rows, t_next):
            return SHORT_NORMALS
        VK.vehicle_step_compiled(vehicle, cur_n, cur_e, cur_d, dt)
        t = aux[VK.A_STEPS] * dt
        ds[D_T] = t
        if recording:
            _record(trajectory, ctl, aux[VK.A_STEPS], state, diver)
        if t >= ps[PS.NEXT_EVENT]:
            evaluate_motion_compiled(ds, legs, normals)
            cm, sn = leg_swing(ds)
            c0, c1, c2 = VK.camera_position_compiled(state, aux)
            VK.camera_rotation_compiled(state, aux, cam_r)
            camera = PS.CameraPose(c0, c1, c2, cam_r)
            n, e, d, psi = ds[D_POS], ds[D_POS + 1], ds[D_POS + 2], ds[D_PSI]
            posture = int(ds[D_POSTURE])
            seen = PS.DiverPose(n, e, d, psi, posture, cm, sn, half_width, radius, diver.columns)
            PK.capture_compiled(perception, t, camera, seen)
        every = ctl[C_MD_EVERY]
        if every > 0.0 and (aux[VK.A_STEPS] - ctl[C_MD_ORIGIN]) % every == 0.0:
            evaluate_motion_compiled(ds, legs, normals)
            x, y, z = VK.camera_position_compiled(state, aux)
            n, e, d = ds[D_POS], ds[D_POS + 1], ds[D_POS + 2]
            dist = math.sqrt((n - x) ** 2 + (e - y) ** 2 + (d - z) ** 2)
            if dist < ctl[C_MD_MIN]:
                ctl[C_MD_MIN] = dist
        if t >= ps[PS.NEXT_READY]:
            PS.mark_arrivals_compiled(perception, t)
            if ctl[C_STOP_ON_FRAMES] != 0.0:
                return FRAMES
        if t >= t_stop:
            return TIME
    return DONE


@jitable
def _record(trajectory: FloatArray, ctl: FloatArray, step: float, state: Buffer,
            diver: DiverArrays) -> None:
    """Evaluate the diver at the step's time and append the step's row to ``trajectory``."""
    ds = diver.state
    evaluate_motion_compiled(ds, diver.legs, diver.normals)
    row = trajectory[int(ctl[C_TRAJ_ROWS])]
    row[T_STEP] = step
    for i in range(12):
        row[T_VEHICLE + i] = state[i]
    for i in range(N_DIVER_STATE):
        row[T_DIVER + i] = ds[i]
    ctl[C_TRAJ_ROWS] += 1.0


run_ticks_compiled = compiled(run_ticks)
""":func:`run_ticks` compiled by numba (on first call, cached on disk)."""
