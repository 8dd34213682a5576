"""Compiled control periods of the MuJoCo walk: the loop's quiet ticks without Python, for any described robot
(:func:`planar_quiet_ticks`; the seed's three-link walker is one).

:func:`planar_quiet_ticks` runs, in one numba call, the control periods of
:class:`~walker_mj.walk.loop.ContactWalk` in which nothing but physics happens: the state read from
``qpos``/``qvel`` through the layout's maps, the fall, torso and timeout checks, the unarmed guard and
scuff checks, the HZD law (the controller's own compiled law), the motors, peaks, the trajectory sample,
the physics steps (MuJoCo's own ``mj_step``, called through its C API) and the stance foot's
force and flight bookkeeping.  It returns *before* any tick that needs the loop's Python
rules (arming, a fall, a scuff, a first contact, an impact), leaving the state of that tick's
start untouched, so the Python tick that follows gives the same records bit for bit (tested).

Fine ticks (an armed swing foot near the floor) run here too, one physics step at a time:
when the swing foot's touch sensor fires inside one, the tick is rewound (MuJoCo's integration
state by ``mj_setState``, the bookkeeping from copies) and handed to Python, which finds the
same contact in the same physics step.

Only :mod:`walker_mj.sim.mujoco_ticks` imports this module, through the compiled kernel's
loader (:func:`walker_mj.sim.compiled.load`: numba's cache folder and its fallbacks).

Layouts (built in :mod:`walker_mj.sim.mujoco_ticks`):

* ``st``: the walk's bookkeeping (indices ``ST_*``), read and written;
* ``op``: the options (indices ``OP_*``);
* ``ix``: touch-sensor addresses and foot geoms of legs 0 and 1, the reset warnings' indices,
  the integration state's spec;
* ``rows``: (max ticks, the layout's ``traj_columns``) trajectory samples.

For a :class:`~walker_mj.walk.layout.PlanarLayout`: the state, the
motors, the guard and the sample's stance foot from the layout's compiled loops, the law the flat law
(:func:`~walker_mj.sim.planar_compiled.law_at`) on the Python controller's own arrays (``law``:
:attr:`CompiledHZD.flat <walker_mj.sim.planar_compiled.CompiledHZD.flat>`, its impact-aware correction armed in
them by the controller's ``on_impact``), ``sat`` its motor maps (T, to_u) and ``stats`` its saturation counts,
``u`` the last input (n - 1), ``lay`` the layout's arrays (its stance-first rows (2, 2N), A^-1, offset, motor map,
the hip's and the swing foot's coefficients, W).
"""

from __future__ import annotations

import glob
import math
import os

import llvmlite.binding as llvm
import mujoco
import numpy as np
from numba import njit, types

from walker_mj.sim import planar_compiled

NEED_PYTHON, RESET, FULL = 0, 1, 2
"""Return codes: the next tick needs the Python loop; the last tick's physics reset MuJoCo or
moved its clock back (the loop's post-physics check ends the walk); the sample buffer is full."""

(
    ST_STANCE,
    ST_ARMED,
    ST_PAST,
    ST_T0,
    ST_PEAK_U,
    ST_PEAK_TAU,
    ST_PEAK_F,
    ST_OFF,
    ST_ON,
    ST_T_SWITCH,
    ST_BOUNCE_REC,
    ST_BOUNCES,
    ST_T_LAST,
    ST_TICKS,
    ST_ROWS,
    ST_U2,
    ST_U3,
    ST_PHYSICS,
    ST_SIZE,
) = range(19)
(
    OP_R,
    OP_FALL,
    OP_TORSO,
    OP_T_MAX,
    OP_SCUFF,
    OP_FINE,
    OP_DT,
    OP_NSUB,
    OP_IMPACT_MAX,
    OP_ARM,
    OP_LIFT,
    OP_RHO,
    OP_RECORD,
    OP_FINE_OK,
    OP_DTHETA,
    OP_SIZE,
) = range(16)
IX_TOUCH, IX_GEOM, IX_RESET, IX_SPEC = 0, 2, 4, 7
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
_JIT = dict(cache=True, nogil=True, error_model="numpy")


@njit(**_JIT)
def _time(mp, dp, tbuf):
    _mj_get_state(mp, dp, tbuf.ctypes.data, 1)  # mjSTATE_TIME
    return tbuf[0]


@njit(**_JIT)
def _stance_force(st, op, ix, sens, gxpos, t, dt):
    """The loop's ``_stance_force``: peak stance force, time off the floor, bounces after the switch."""
    leg = int(st[ST_STANCE])
    f = sens[ix[IX_TOUCH + leg]]
    st[ST_PEAK_F] = max(st[ST_PEAK_F], f)
    on = not (f <= 0.0 and gxpos[ix[IX_GEOM + leg], 2] - op[OP_RHO] > op[OP_LIFT])
    if not on:
        st[ST_OFF] += dt
        if st[ST_ON] != 0.0 and st[ST_BOUNCE_REC] != 0.0 and t - st[ST_T_SWITCH] <= op[OP_IMPACT_MAX]:
            st[ST_BOUNCES] += 1.0
    st[ST_ON] = 1.0 if on else 0.0


@njit(**_JIT)
def _physics(mp, dp, st, op, ix, sens, gxpos, snap, st0, stats, stats0, nsub, dt, fine, swing, tbuf):
    """The tick's physics (coarse, or fine with the rewind at a first contact): the time after it, or -1.0 when the
    tick was rewound for the loop."""
    t_now = 0.0
    if not fine:
        for _ in range(nsub):
            _mj_step(mp, dp)
        st[ST_PHYSICS] += nsub
        t_now = _time(mp, dp, tbuf)
        _stance_force(st, op, ix, sens, gxpos, t_now, nsub * dt)
        return t_now
    for _ in range(nsub):
        _mj_step(mp, dp)
        st[ST_PHYSICS] += 1.0
        if sens[ix[IX_TOUCH + swing]] > 0.0:  # the first contact: the loop's, from this tick's start
            _mj_set_state(mp, dp, snap.ctypes.data, ix[IX_SPEC])
            n_phys = st[ST_PHYSICS]
            st[:] = st0
            st[ST_PHYSICS] = n_phys
            stats[:] = stats0
            return -1.0
        t_now = _time(mp, dp, tbuf)
        _stance_force(st, op, ix, sens, gxpos, t_now, dt)
    return t_now


@njit(**_JIT)
def planar_quiet_ticks(
    mp, dp, qpos, qvel, ctrl, sens, gxpos, warn, law, lay, sat, u, stats, st, op, ix, rows, snap, tbuf, spare
):
    """Run quiet control periods of a described robot (:class:`~walker_mj.walk.layout.PlanarLayout`) until one needs
    the Python loop (see the module docstring); returns a code."""
    lp, li, ws = law
    row_table, Ainv, offset, to_tau, hip_c, swing_c, W_lay = lay
    L_leg, nsub, dt, kp, kd = op[OP_R], int(op[OP_NSUB]), op[OP_DT], op[OP_KP], op[OP_KD]
    n = u.size + 1
    nm = ctrl.size
    st0, stats0 = spare[:ST_SIZE], spare[ST_SIZE : ST_SIZE + 3]
    T, to_u = sat
    limit = op[OP_LIMIT]
    q, dq, un, ddq, tau = np.empty(n), np.empty(n), np.empty(n - 1), np.empty(n), np.empty(nm)
    while int(st[ST_ROWS]) < rows.shape[0]:
        t = _time(mp, dp, tbuf)
        stance = int(st[ST_STANCE])
        swing = 1 - stance
        planar_compiled.layout_state(qpos, qvel, row_table[stance], Ainv, offset, q, dq)
        x, z, pitch = qpos[0], qpos[1], qpos[2]
        finite = math.isfinite(x) and math.isfinite(z) and math.isfinite(pitch)
        for k in range(n):
            finite = finite and math.isfinite(q[k]) and math.isfinite(dq[k])
        if not finite:
            return NEED_PYTHON
        if z + L_leg < op[OP_FALL] * L_leg or abs(pitch) > op[OP_TORSO] or t - st[ST_T0] > op[OP_T_MAX]:
            return NEED_PYTHON
        rho = op[OP_RHO]
        b_swing = gxpos[ix[IX_GEOM + swing], 2] - rho
        fine = False
        if st[ST_ARMED] == 0.0:
            if st[ST_PAST] != 0.0 or planar_compiled.point_xz(swing_c, W_lay, q)[0] >= op[OP_ARM]:
                return NEED_PYTHON  # arming is the loop's
            if math.isfinite(op[OP_SCUFF]):
                b_stance = gxpos[ix[IX_GEOM + stance], 2] - rho
                if min(0.0, b_stance) - b_swing > op[OP_SCUFF]:
                    return NEED_PYTHON
        elif b_swing < op[OP_FINE]:
            if op[OP_FINE_OK] == 0.0:
                return NEED_PYTHON
            fine = True
            st0[:] = st
            _mj_get_state(mp, dp, snap.ctypes.data, ix[IX_SPEC])
        planar_compiled.law_at(q, dq, lp, li, ws, kp, kd, un, ddq)
        for k in range(n - 1):
            if not math.isfinite(un[k]):
                return NEED_PYTHON  # the loop's tick ends the walk as diverged
        stats0[:] = stats
        if math.isfinite(limit):
            planar_compiled.saturate(T, to_u, limit, un, stats)
        planar_compiled.layout_motors(to_tau, un, row_table[stance], tau)
        for k in range(nm):
            ctrl[k] = tau[k]
        for k in range(n - 1):
            u[k] = un[k]
            st[ST_PEAK_U] = max(st[ST_PEAK_U], abs(un[k]))
        for k in range(nm):
            st[ST_PEAK_TAU] = max(st[ST_PEAK_TAU], abs(tau[k]))
        if op[OP_RECORD] != 0.0:
            row = rows[int(st[ST_ROWS])]
            row[0] = t
            row[1 : 1 + n] = q
            row[1 + n : 1 + 2 * n] = dq
            row[1 + 2 * n : 3 * n] = un
            hx, hz = planar_compiled.point_xz(hip_c, W_lay, q)
            row[3 * n], row[3 * n + 1], row[3 * n + 2] = stance, x - hx, z + L_leg - hz
            row[3 * n + 3] = planar_compiled.flat_phase(q, lp, li, ws)
            row[3 * n + 4 :] = qpos
            st[ST_ROWS] += 1.0
        t_now = _physics(mp, dp, st, op, ix, sens, gxpos, snap, st0, stats, stats0, nsub, dt, fine, swing, tbuf)
        if t_now < 0.0:
            return NEED_PYTHON
        if t_now < st[ST_T_LAST] or warn[ix[IX_RESET]] > 0 or warn[ix[IX_RESET + 1]] > 0 or warn[ix[IX_RESET + 2]] > 0:
            return RESET
        st[ST_T_LAST] = t_now
        st[ST_TICKS] += 1.0
    return FULL
