"""Compiled control periods of the MuJoCo walk: the loop's quiet ticks without Python, for any described robot.

:func:`planar_quiet_ticks` runs, in one numba call, the control periods of :class:`~walker_mj.walk.loop.ContactWalk`
in which nothing but physics happens: the state read from ``qpos``/``qvel`` through the layout's maps, the fall, torso
and timeout checks, the guard and scuff checks, arming the swing foot past the guard (:func:`_arm`), the HZD law (the
controller's own compiled law, :func:`~walker_mj.control.flat_law.law_at` on its arrays, the impact-aware correction
armed in them by its ``on_impact``), the motors, peaks, the trajectory sample, the physics steps (MuJoCo's own
``mj_step`` through its C API) and the stance foot's force and flight bookkeeping.  It returns *before* any tick that
needs the loop's Python rules (a fall, a scuff, a foot at the floor at the guard, an impact), that tick's start state
untouched, so the Python tick that follows gives the same records bit for bit (tested).

Fine ticks run here too, one physics step at a time: an armed swing foot near the floor (when its touch sensor fires
inside one, the tick is handed to Python, which finds the same contact in the same physics step) and the ticks of the
impulse window after the switch (the stance foot's force summed as ``Touchdown.update`` does, from MuJoCo's contact 0
by ``mj_contactForce``: the only foot that collides then; the tick in which the window closes is the loop's).  A tick
handed over is rewound first (:func:`_rewind`).  The compliant plant's kernel (:mod:`walker_mj.sim.compliant_kernel`)
inlines this tick's bookkeeping (:func:`tick_state`, :func:`tick_guard`, :func:`tick_motors`,
:func:`foot_bookkeeping`): one quiet tick on either physics.

The arrays (packed in :mod:`walker_mj.sim.mujoco_ticks`): ``st`` the walk's bookkeeping (``ST_*``), ``op`` the
options (``OP_*``), ``ix`` the touch sensors' addresses, foot geoms, reset warnings, integration state's spec, foot
bodies and armed ``contype``; ``mj`` MuJoCo's buffers and views (:func:`planar_quiet_ticks`), the impulse window
``win`` (``W_*``) among them; ``tick`` the arrays both kernels read, ``(law, lay, sat, u, stats, st, op, rows,
spare)``: the flat law's arrays, the layout's (its stance-first rows (2, 2N), A^-1, offset, motor map, the hip's and
the swing foot's coefficients, W), the law's motor maps (T, to_u), the last input (n - 1), its saturation counts,
and the samples ``rows`` (max ticks, the layout's ``traj_columns``).
"""

from __future__ import annotations

import glob
import math
import os

import llvmlite.binding as llvm
import mujoco
import numpy as np
from numba import njit, types

from walker_mj.control import flat_law

NEED_PYTHON, RESET, FULL = 0, 1, 2
"""Return codes: the next tick needs the Python loop; the last tick's physics reset MuJoCo or
moved its clock back (the loop's post-physics check ends the walk); the sample buffer is full."""

ST_STANCE, ST_ARMED, ST_PAST, ST_T0, ST_PEAK_U, ST_PEAK_TAU, ST_PEAK_F, ST_OFF, ST_ON = range(9)
ST_T_SWITCH, ST_BOUNCE_REC, ST_BOUNCES, ST_T_LAST, ST_TICKS, ST_ROWS, ST_PHYSICS, ST_SIZE = range(9, 17)
OP_R, OP_FALL, OP_TORSO, OP_T_MAX, OP_SCUFF, OP_FINE, OP_DT, OP_NSUB = range(8)
OP_IMPACT_MAX, OP_ARM, OP_LIFT, OP_RHO, OP_RECORD, OP_FINE_OK, OP_SIZE = range(8, 15)
"""Indices of ``st`` (stance leg, armed, past the guard, step start [s], peaks of u, tau and the stance force, time
off the floor [s], stance foot on, switch time [s], a bounce record open, bounces, last time [s], ticks, sample rows,
physics steps) and of ``op`` (leg length, fall and torso limits, longest step, scuff depth, fine zone, timestep,
substeps, impact_max, arming distance, lift, foot radius, record samples, fine ticks compiled)."""
IX_TOUCH, IX_GEOM, IX_RESET, IX_SPEC, IX_BODY, IX_CONTYPE = 0, 2, 4, 7, 8, 10
W_OPEN, W_T_FIRST, W_LENGTH, W_IMPULSE, W_SIZE = 0, 1, 2, 3, 5
"""The impulse window's array ``win`` (its second half: the tick's copy): open (1.0) or not, the
:class:`~walker_mj.walk.plant.Touchdown`'s first contact and window length, its impulse (x, z)."""
OP_KP, OP_KD, OP_LIMIT, PLANAR_OP_SIZE = OP_SIZE, OP_SIZE + 1, OP_SIZE + 2, OP_SIZE + 3
"""The planar ticks' options: the common ones (``OP_*``), the law's gains and the motor limit (nan: none)."""


def _library() -> str:
    """Path of the MuJoCo shared library that the ``mujoco`` package loaded."""
    root = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        found = sorted(glob.glob(os.path.join(root, pattern)))
        if found:
            return found[0]
    raise ImportError(f"no MuJoCo shared library found in {root}")


llvm.load_library_permanently(_library())  # the same library the bindings use: its symbols for the calls below
_mj_step = types.ExternalFunction("mj_step", types.void(types.uintp, types.uintp))
_mj_get_state = types.ExternalFunction("mj_getState", types.void(types.uintp, types.uintp, types.uintp, types.intc))
_mj_set_state = types.ExternalFunction("mj_setState", types.void(types.uintp, types.uintp, types.uintp, types.intc))
_mj_contact_force = types.ExternalFunction(
    "mj_contactForce", types.void(types.uintp, types.uintp, types.intc, types.uintp)
)
_JIT = dict(cache=True, nogil=True, error_model="numpy")
_INLINE = dict(_JIT, inline="always")


@njit(**_JIT)
def _time(mp, dp, tbuf):
    _mj_get_state(mp, dp, tbuf.ctypes.data, 1)  # mjSTATE_TIME
    return tbuf[0]


@njit(**_INLINE)
def foot_bookkeeping(st, op, f, on, t, dt):
    """The loop's ``_stance_force`` after a period ``dt`` ending at ``t``, the stance foot's force ``f`` and contact
    ``on`` given: peak stance force, time off the floor, bounces after the switch (both kernels')."""
    st[ST_PEAK_F] = max(st[ST_PEAK_F], f)
    if not on:
        st[ST_OFF] += dt
        if st[ST_ON] != 0.0 and st[ST_BOUNCE_REC] != 0.0 and t - st[ST_T_SWITCH] <= op[OP_IMPACT_MAX]:
            st[ST_BOUNCES] += 1.0
    st[ST_ON] = 1.0 if on else 0.0


@njit(**_INLINE)
def tick_state(pos, vel, lay, stance, st, op, t, q, dq):
    """The tick's state in the layout's coordinates into ``q``, ``dq``; False where the loop takes the tick (a
    non-finite state, a fall, the torso's limit, the step's timeout)."""
    flat_law.layout_state(pos, vel, lay[0][stance], lay[1], lay[2], q, dq)
    x, z, pitch = pos[0], pos[1], pos[2]
    finite = math.isfinite(x) and math.isfinite(z) and math.isfinite(pitch)
    for k in range(q.size):
        finite = finite and math.isfinite(q[k]) and math.isfinite(dq[k])
    L_leg = op[OP_R]
    return finite and not (z + L_leg < op[OP_FALL] * L_leg or abs(pitch) > op[OP_TORSO] or t - st[ST_T0] > op[OP_T_MAX])


@njit(**_INLINE)
def tick_guard(st, op, lay, q, b_swing, b_stance):
    """The unarmed swing foot's arming and scuff checks, the armed one's fine zone from the feet's heights above the
    floor: -1 where the loop takes the tick, 1 for a fine tick, 0 for a coarse one."""
    if st[ST_ARMED] == 0.0:
        if st[ST_PAST] != 0.0 or flat_law.point_xz(lay[5], lay[6], q)[0] >= op[OP_ARM]:
            return -1  # arming is the loop's
        if math.isfinite(op[OP_SCUFF]) and min(0.0, b_stance) - b_swing > op[OP_SCUFF]:
            return -1
        return 0
    if b_swing < op[OP_FINE]:
        return 1 if op[OP_FINE_OK] != 0.0 else -1
    return 0


@njit(**_INLINE)
def tick_motors(un, sat, limit, lay, stance, stats, u, st, tau):
    """The law's input ``un`` (False where not finite: the loop's tick ends the walk as diverged) saturated where
    ``limit`` is finite, its motor torques into ``tau``, the last input ``u`` and the peaks."""
    for k in range(un.size):
        if not math.isfinite(un[k]):
            return False
    if math.isfinite(limit):
        flat_law.saturate(sat[0], sat[1], limit, un, stats)
    flat_law.layout_motors(lay[3], un, lay[0][stance], tau)
    for k in range(un.size):
        u[k] = un[k]
        st[ST_PEAK_U] = max(st[ST_PEAK_U], abs(un[k]))
    for k in range(tau.size):
        st[ST_PEAK_TAU] = max(st[ST_PEAK_TAU], abs(tau[k]))
    return True


@njit(**_INLINE)
def tick_record(rows, st, op, lay, t, q, dq, un, stance, pos, phase):
    """The tick's trajectory sample (the layout's ``traj_columns``) into the next row of ``rows``."""
    n = q.size
    row = rows[int(st[ST_ROWS])]
    row[0] = t
    row[1 : 1 + n] = q
    row[1 + n : 1 + 2 * n] = dq
    row[1 + 2 * n : 3 * n] = un
    hx, hz = flat_law.point_xz(lay[4], lay[6], q)
    row[3 * n], row[3 * n + 1], row[3 * n + 2] = stance, pos[0] - hx, pos[1] + op[OP_R] - hz
    row[3 * n + 3] = phase
    row[3 * n + 4 :] = pos
    st[ST_ROWS] += 1.0


@njit(**_JIT)
def _stance_force(st, op, ix, sens, gxpos, t, dt):
    """The loop's ``_stance_force`` on MuJoCo's touch sensor and foot geom."""
    leg = int(st[ST_STANCE])
    f = sens[ix[IX_TOUCH + leg]]
    foot_bookkeeping(st, op, f, not (f <= 0.0 and gxpos[ix[IX_GEOM + leg], 2] - op[OP_RHO] > op[OP_LIFT]), t, dt)


@njit(**_JIT)
def _arm(st, ix, b_swing, swing, contype):
    """The loop's ``_arm`` past the guard (a tick of an unarmed swing foot past it): its floor collision switched
    on (its geom's and leg body's ``contype``, as ``RobotWalker.set_foot_collision``) where the foot is above the
    floor (no ground strike then); False where the loop takes the tick (a foot at or under the floor: a ground
    strike, or ``may_arm`` reads its velocity)."""
    if not b_swing > 0.0:
        return False
    st[ST_PAST] = st[ST_ARMED] = 1.0
    geom_contype, body_contype = contype
    geom_contype[ix[IX_GEOM + swing]] = body_contype[ix[IX_BODY + swing]] = ix[IX_CONTYPE]
    return True


@njit(**_JIT)
def _save(mp, dp, st, st0, ix, saved, mj):
    """The tick's start (MuJoCo's integration state, the feet's positions and sensors, the bookkeeping, the window)
    for :func:`_rewind`."""
    snap, _, win, _, gsave, ssave, _ = mj
    st0[:] = st
    _mj_get_state(mp, dp, snap.ctypes.data, ix[IX_SPEC])
    gsave[:] = saved[0]
    ssave[:] = saved[1]
    win[W_SIZE:] = win[:W_SIZE]


@njit(**_JIT)
def _rewind(mp, dp, st, st0, stats, stats0, ix, saved, mj):
    """Back to the tick's start saved by :func:`_save` (the physics steps taken stay counted): the loop takes it."""
    snap, _, win, _, gsave, ssave, _ = mj
    _mj_set_state(mp, dp, snap.ctypes.data, ix[IX_SPEC])
    saved[0][:] = gsave
    saved[1][:] = ssave
    n_phys = st[ST_PHYSICS]
    st[:] = st0
    st[ST_PHYSICS] = n_phys
    stats[:] = stats0
    win[:W_SIZE] = win[W_SIZE:]


@njit(**_JIT)
def _foot_force(mp, dp, geom, touch, con):
    """The loop's ``geom_force`` of the stance foot in the impulse window, where its foot is the only one that
    collides (the old stance foot released, the swing foot unarmed; a sphere on the floor plane: one contact, contact
    0, while it presses: the touch sensor ``touch`` > 0; else no force): (fx, fz), or (nan, nan) where contact 0 is
    not that foot's."""
    cgeom, cframe, cbuf = con
    fx = fz = 0.0
    if touch > 0.0:
        g1, g2 = cgeom[0], cgeom[1]
        if g1 != geom and g2 != geom:
            return math.nan, math.nan
        _mj_contact_force(mp, dp, 0, cbuf.ctypes.data)
        f = cframe
        sign = 1.0 if g2 == geom else -1.0
        fx += sign * (f[0] * cbuf[0] + f[3] * cbuf[1] + f[6] * cbuf[2])
        fz += sign * (f[2] * cbuf[0] + f[5] * cbuf[1] + f[8] * cbuf[2])
    return fx, fz


@njit(**_JIT)
def _physics(mp, dp, st, op, ix, sens, gxpos, nsub, dt, fine, swing, mj):
    """The tick's physics (coarse; fine, watching the armed swing foot's first contact; or in the impulse window,
    its impulse summed as the loop's ``Touchdown.update``): the time after it, or -1.0 where the tick holds an event
    (a first contact, the window's close) and must be rewound for the loop."""
    _, tbuf, win, con, _, _, _ = mj
    t_now = 0.0
    if not fine:
        for _ in range(nsub):
            _mj_step(mp, dp)
        st[ST_PHYSICS] += nsub
        t_now = _time(mp, dp, tbuf)
        _stance_force(st, op, ix, sens, gxpos, t_now, nsub * dt)
        return t_now
    window, leg = win[W_OPEN] != 0.0, int(st[ST_STANCE])
    for _ in range(nsub):
        _mj_step(mp, dp)
        st[ST_PHYSICS] += 1.0
        if not window and sens[ix[IX_TOUCH + swing]] > 0.0:  # the first contact: the loop's, from this tick's start
            return -1.0
        t_now = _time(mp, dp, tbuf)
        _stance_force(st, op, ix, sens, gxpos, t_now, dt)
        if window:
            if (t_now - dt) - win[W_T_FIRST] < win[W_LENGTH]:
                fx, fz = _foot_force(mp, dp, ix[IX_GEOM + leg], sens[ix[IX_TOUCH + leg]], con)
                if not math.isfinite(fx):
                    return -1.0
                win[W_IMPULSE] += fx * dt
                win[W_IMPULSE + 1] += fz * dt
            if not t_now - win[W_T_FIRST] < win[W_LENGTH]:
                return -1.0  # the window closes in this tick: the loop's
    return t_now


@njit(**_JIT)
def planar_quiet_ticks(mp, dp, qpos, qvel, ctrl, sens, gxpos, warn, ix, mj, tick):
    """Run quiet control periods of a described robot (:class:`~walker_mj.walk.layout.PlanarLayout`) until one needs
    the Python loop (see the module docstring); returns a code.  ``mj``: ``(snap, tbuf, win, con, gsave, ssave,
    contype)``, the integration state's and the time's buffers, the impulse window (``W_*``), contact 0's views (geoms,
    frame, a force buffer), copies of ``gxpos`` and ``sens``, the model's geom and body ``contype``; ``tick``: both
    kernels' arrays."""
    law, lay, sat, u, stats, st, op, rows, spare = tick
    tbuf, win = mj[1], mj[2]
    lp, li, ws = law
    nsub, dt, kp, kd = int(op[OP_NSUB]), op[OP_DT], op[OP_KP], op[OP_KD]
    n = u.size + 1
    st0, stats0 = spare[:ST_SIZE], spare[ST_SIZE : ST_SIZE + 3]
    q, dq, un, ddq, tau = np.empty(n), np.empty(n), np.empty(n - 1), np.empty(n), np.empty(ctrl.size)
    while int(st[ST_ROWS]) < rows.shape[0]:
        t = _time(mp, dp, tbuf)
        stance = int(st[ST_STANCE])
        swing = 1 - stance
        if not tick_state(qpos, qvel, lay, stance, st, op, t, q, dq):
            return NEED_PYTHON
        rho = op[OP_RHO]
        b_swing, b_stance = gxpos[ix[IX_GEOM + swing], 2] - rho, gxpos[ix[IX_GEOM + stance], 2] - rho
        if st[ST_ARMED] == 0.0 and (st[ST_PAST] != 0.0 or flat_law.point_xz(lay[5], lay[6], q)[0] >= op[OP_ARM]):
            if not _arm(st, ix, b_swing, swing, mj[6]):
                return NEED_PYTHON
        guard = tick_guard(st, op, lay, q, b_swing, b_stance)
        window = win[W_OPEN] != 0.0
        if guard < 0 or (window and guard == 1):
            return NEED_PYTHON
        fine = guard == 1 or window
        if fine:
            _save(mp, dp, st, st0, ix, (gxpos, sens), mj)
        flat_law.law_at(q, dq, lp, li, ws, kp, kd, un, ddq)
        stats0[:] = stats
        if not tick_motors(un, sat, op[OP_LIMIT], lay, stance, stats, u, st, tau):
            return NEED_PYTHON
        for k in range(ctrl.size):
            ctrl[k] = tau[k]
        if op[OP_RECORD] != 0.0:
            tick_record(rows, st, op, lay, t, q, dq, un, stance, qpos, flat_law.flat_phase(q, lp, li, ws))
        t_now = _physics(mp, dp, st, op, ix, sens, gxpos, nsub, dt, fine, swing, mj)
        if t_now < 0.0:
            _rewind(mp, dp, st, st0, stats, stats0, ix, (gxpos, sens), mj)
            return NEED_PYTHON
        if t_now < st[ST_T_LAST] or warn[ix[IX_RESET]] > 0 or warn[ix[IX_RESET + 1]] > 0 or warn[ix[IX_RESET + 2]] > 0:
            return RESET
        st[ST_T_LAST] = t_now
        st[ST_TICKS] += 1.0
    return FULL
