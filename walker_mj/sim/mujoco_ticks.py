"""The MuJoCo plant's accelerator: the walk's quiet control periods on the compiled kernel.

:class:`QuietTicks` packs a :class:`~walker_mj.walk.loop.ContactWalk`'s bookkeeping, the HZD law and the MuJoCo arrays
for :func:`walker_mj.sim.mujoco_kernel.planar_quiet_ticks`, runs it, and unpacks the result; the loop then takes the
tick the kernel handed back in Python.  The records are the Python loop's bit for bit (tests/test_mujoco_ticks.py).

It runs (else every tick is the loop's) where numba imports (the ``fast`` extra), ``WALKER_MJ_NO_JIT`` is unset, the
controller is a :class:`~walker_mj.control.planar.PlanarHZDController` (with or without its torque limit: the flat law
of :class:`~walker_mj.control.flat_law.CompiledHZD` on the Python controller's arrays, its impact-aware correction
armed in them) on a robot with point feet, and the walk has no perturbation hook and no measurement model.  With
MuJoCo's RK4 the fine ticks near a touchdown stay in Python (its contact check recomputes the kinematics).  The impulse
window's ticks run compiled once MuJoCo has detected a contact (``QuietTicks._contact0``) while the swing foot is
unarmed; the impact itself (first contact to switch) is the loop's.
"""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np

from walker_mj.control.planar import PlanarHZDController
from walker_mj.sim import compiled
from walker_mj.sim.contact import LIFT
from walker_mj.walk.records import ARM_DISTANCE
from walker_mj.walk.layout import PlanarLayout

BLOCK = 4096
"""Control periods per kernel call at most (the trajectory buffer's rows)."""

COUNTS = {"ticks": 0, "physics_steps": 0}
"""Control periods and physics steps this process has run on the kernel (rewound fine steps included), for the
benches that count MuJoCo's work."""

RESET_WARNINGS = ("mjWARN_BADQACC", "mjWARN_BADQVEL", "mjWARN_BADQPOS")
"""The warnings MuJoCo raises when it resets the data (the state became non-finite or huge); the plant's
``was_reset`` and the kernel's post-physics check read the same three."""
_PACKED = "stance armed past_arm t_step_start peak_u peak_tau peak_f off_time stance_on t_switch".split()
"""The walk's attributes in ``st``'s first places (``ST_STANCE`` to ``ST_T_SWITCH``)."""
_mk = None
_WHY = ""


def _module():
    """The compiled module, or None (the reason in ``_WHY``)."""
    global _mk, _WHY
    if _mk is None and not _WHY:
        _mk, _WHY = compiled.load("mujoco_kernel")
    return _mk


def why_not(walk) -> str:
    """'' when :class:`QuietTicks` can run ``walk``, else the reason."""
    if walk.hook is not None or walk.measure is not None:
        return "the walk has a perturbation hook or a measurement model"
    if type(walk.lay) is not PlanarLayout:
        return f"the compiled ticks know PlanarLayout only (a described robot), not {type(walk.lay).__name__}"
    return planar_why_not(walk.controller, walk.lay)


def planar_why_not(controller, layout: PlanarLayout) -> str:
    """'' when a hook-free walk of a described robot under ``controller`` runs on the compiled ticks, else why."""
    if os.environ.get("WALKER_MJ_NO_JIT"):
        return "WALKER_MJ_NO_JIT is set"
    if type(controller) is not PlanarHZDController:
        return f"the compiled ticks run the robot-generic HZD law only, not {type(controller).__name__}"
    if controller.compiled is None or not layout.compiled:
        return "the compiled law needs numba and point feet"
    return "" if _module() is not None else _WHY


def accelerator(walk):
    """A :class:`QuietTicks` for ``walk`` where it can run (:func:`why_not`), else None."""
    return None if why_not(walk) else QuietTicks(walk)


def _options(k, walk, fine_ok: bool | None = None) -> np.ndarray:
    """The kernel's ``op`` array of ``walk`` (the kernels' common options, then room for the law's gains and motor
    limit); ``fine_ok``: whether the fine ticks may run compiled (default: MuJoCo's integrator is not RK4)."""
    opt = walk.opt
    op = np.zeros(k.PLANAR_OP_SIZE)
    op[[k.OP_R, k.OP_FALL, k.OP_TORSO, k.OP_T_MAX]] = walk.r, opt.fall_height, opt.torso_limit, opt.t_max_step
    op[[k.OP_FINE, k.OP_DT, k.OP_NSUB, k.OP_IMPACT_MAX]] = opt.fine_zone, walk.dt, walk.nsub, opt.impact_max
    op[[k.OP_ARM, k.OP_LIFT, k.OP_RHO]] = ARM_DISTANCE, LIFT, walk.rho
    op[k.OP_SCUFF] = math.nan if opt.scuff_depth is None else opt.scuff_depth
    op[k.OP_RECORD] = 1.0 if opt.record_traj else 0.0
    if fine_ok is None:
        fine_ok = walk.p.m.opt.integrator != mujoco.mjtIntegrator.mjINT_RK4
    op[k.OP_FINE_OK] = 1.0 if fine_ok else 0.0
    return op


def _indices(walk) -> np.ndarray:
    """The kernel's ``ix``: touch sensors, foot geoms, the reset warnings, the integration state's spec."""
    w = walk.p.walker
    resets = (int(getattr(mujoco.mjtWarning, n)) for n in RESET_WARNINGS)
    spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
    return np.array([*w.touch_adr, *w.foot_geom, *resets, spec, *w.leg_body, w._contype], dtype=np.int64)


class QuietTicks:
    """The compiled quiet ticks of one described robot's walk on one :class:`~walker_mj.sim.mujoco_plant.MujocoPlant`
    (:func:`~walker_mj.sim.mujoco_kernel.planar_quiet_ticks`): the layout's compiled maps and the controller's
    compiled law, their arrays as they are."""

    def __init__(self, walk) -> None:
        self._common(walk, None)
        self.m, self.d = walk.p.m, walk.p.d
        self.ix = _indices(walk)
        snap = np.zeros(mujoco.mj_stateSize(self.m, int(mujoco.mjtState.mjSTATE_INTEGRATION)))
        self.win = np.zeros(2 * self.k.W_SIZE)
        con = (np.zeros(2, dtype=np.int32), np.zeros(9), np.zeros(6))  # contact 0's views once one is detected
        self.mj = [snap, np.zeros(1), self.win, con, np.zeros_like(self.d.geom_xpos), np.zeros_like(self.d.sensordata)]
        self.mj.append((self.m.geom_contype, self.m.body_contype))  # the kernel arms the swing foot's collision
        self._seen = False
        self.law = walk.controller.compiled.flat  # armed by the loop's on_impact, as the Python law reads it
        self.spare = np.zeros(self.k.ST_SIZE + 3)

    def _contact0(self) -> bool:
        """Whether ``mj`` holds views of MuJoCo's contact 0 (its geoms and frame, where the arena keeps it: checked
        against the present contacts), for the impulse window's foot force; False while none was ever detected."""
        d = self.d
        if d.ncon:
            con = d.contact
            if not self._seen or con.frame.ctypes.data != self.mj[3][1].ctypes.data:
                self.mj[3] = (con.geom[0], con.frame[0], self.mj[3][2])
                self._seen = True
        return self._seen

    def _common(self, walk, fine_ok: bool | None) -> None:
        """The arrays both plants' ticks read: the bookkeeping ``st`` and ``stats``, the samples, the layout's maps,
        the options (:func:`_options`, the law's gains and motor limit), the law's motor maps and last input."""
        k, lay, c = _module(), walk.lay, walk.controller
        self.k, self.walk = k, walk
        self.stats, self.st = np.zeros(3), np.zeros(k.ST_SIZE)
        self.rows = np.zeros((BLOCK, lay.traj_columns))
        self.lay = (lay.row_table, lay.Ainv, lay.offset, lay.to_tau, lay.hip_coef, lay.swing_coef, lay.W)
        self.op = _options(k, walk, fine_ok)
        self.op[[k.OP_KP, k.OP_KD, k.OP_LIMIT]] = c.kp, c.kd, math.nan if c.torque_limit is None else c.torque_limit
        self.sat = (c._T, c._to_u)
        self.u = np.zeros(lay.n_u)

    def _call(self) -> int:
        d = self.d
        buffers = (d.qpos, d.qvel, d.ctrl, d.sensordata, d.geom_xpos, d.warning.number)
        return self.k.planar_quiet_ticks(self.m._address, d._address, *buffers, self.ix, tuple(self.mj), self._tick())

    def _tick(self) -> tuple:
        """Both kernels' ``tick`` arrays."""
        return self.law, self.lay, self.sat, self.u, self.stats, self.st, self.op, self.rows, self.spare

    def _pack(self) -> None:
        """The walk's bookkeeping into ``st`` (``_PACKED`` in its ``ST_*`` order), the counters zeroed."""
        w, st, k = self.walk, self.st, self.k
        st[:] = 0.0
        st[: k.ST_BOUNCE_REC] = [getattr(w, name) for name in _PACKED]
        st[k.ST_BOUNCE_REC], st[k.ST_T_LAST] = w.bounce_rec is not None, w.t_last
        self.stats[:] = 0.0
        self.u[:] = w.u

    def _unpack(self) -> None:
        w, st, k = self.walk, self.st, self.k
        w.peak_u, w.peak_tau, w.peak_f = float(st[k.ST_PEAK_U]), float(st[k.ST_PEAK_TAU]), float(st[k.ST_PEAK_F])
        w.off_time, w.stance_on, w.t_last = float(st[k.ST_OFF]), bool(st[k.ST_ON]), float(st[k.ST_T_LAST])
        w.armed, w.past_arm = bool(st[k.ST_ARMED]), bool(st[k.ST_PAST])
        w.ticks += int(st[k.ST_TICKS])
        COUNTS["ticks"] += int(st[k.ST_TICKS])
        COUNTS["physics_steps"] += int(st[k.ST_PHYSICS])
        if st[k.ST_BOUNCES] and w.bounce_rec is not None:
            w.bounce_rec.bounces += int(st[k.ST_BOUNCES])
        n = int(st[k.ST_ROWS])
        if n:
            w.samples.append(self.rows[:n].copy())  # a block of samples (ContactWalk.sample_array)
        w.u = tuple(self.u.tolist())
        c = w.controller
        c.n_saturated += int(self.stats[1])
        if c.torque_limit is not None and self.stats[2] > c.demand_peak:
            c.demand_peak = float(self.stats[2])

    def _pack_window(self):
        """The open impulse window's Touchdown into ``win`` (or the window closed), returned."""
        td = None if self.walk.open_imp is None else self.walk.open_imp[0]
        if td is None:
            self.win[self.k.W_OPEN] = 0.0
        else:
            self.win[: self.k.W_SIZE] = 1.0, td.t_first, td.impulse_window, *td.impulse
        return td

    def advance(self) -> int:
        """Run quiet ticks from the walk's present state; returns the kernel's code (``NEED_PYTHON``, ``RESET``
        after a tick whose physics failed, ``FULL``); an impact in progress, or an armed foot in an open impulse
        window, is the loop's."""
        w = self.walk
        if w.touch is not None or (w.open_imp is not None and (w.armed or not self._contact0())):
            return self.k.NEED_PYTHON
        self._pack()
        td = self._pack_window()
        try:
            code = self._call()
        except ZeroDivisionError:  # the compiled planar law's exact zero pivot: the loop's tick, from its start
            code = self.k.NEED_PYTHON
        self._unpack()
        if td is not None:
            td.impulse = self.win[self.k.W_IMPULSE : self.k.W_IMPULSE + 2].copy()
        return int(code)
