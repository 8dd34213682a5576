"""The compliant plant's accelerator: the walk's quiet control periods on its compiled kernel.

:class:`CompliantPlanarTicks` is MuJoCo's :class:`~walker_mj.sim.mujoco_ticks.QuietTicks` (the same packing of
the walk's bookkeeping, and the controller's own flat law, ``compiled.flat``, armed by the loop's ``on_impact``:
nothing allocated per evaluation) with the physics of
:func:`walker_mj.sim.compliant_kernel.planar_quiet_ticks` instead of MuJoCo's: the plant's own compiled steps, its
feet's forces and heights as :class:`~walker_mj.sim.compliant_plant.CompliantFeet` reads them, the swing foot's
arming and the impulse window's close included (the loop's Python ticks: the first contact and the switch, two per
step).  A tick whose physics fails, or in which the armed swing foot first touches, is rewound to its start and left
to the loop; the trajectory rows of a call come back as one block (:meth:`CompliantPlanarTicks._unpack`); the records
are the loop's to the law's rounding (tests/test_compliant_kernel.py).  It runs where the plant's kernel runs (numba, no
``WALKER_MJ_NO_JIT``) for a hook-free walk of a described robot with point feet under a
:class:`~walker_mj.control.planar.PlanarHZDController`, its impact-aware correction included
(:func:`walker_mj.sim.mujoco_ticks.why_not`); else every tick is the loop's.
"""

from __future__ import annotations

import math

import numpy as np

from walker_mj.sim import mujoco_ticks
from walker_mj.walk.layout import PlanarLayout


def accelerator(walk):
    """A :class:`CompliantPlanarTicks` for ``walk`` where it can run, else None."""
    if walk.p.kernel is None or type(walk.lay) is not PlanarLayout or mujoco_ticks.why_not(walk):
        return None
    return CompliantPlanarTicks(walk)


class _Touchdowns:
    """The impact's and the impulse window's ticks on the kernel too (its ``td`` array: the loop's
    :class:`~walker_mj.sim.contact.Touchdown` packed, and unpacked after the call); the ticks that hold an event (a
    first contact, the switch, the window's close) are rewound and left to the loop, so the records stay the loop's."""

    def _touchdown(self):
        """(mode, the Touchdown the ticks follow) of the walk's present state; mode -1: the next tick is the loop's."""
        w, k = self.walk, self.p.kernel
        if w.touch is not None:
            if w.open_imp is not None or w.opt.impact_torque != "zero":
                return -1, None
            return k.IMPACT, w.touch
        if w.open_imp is not None:
            return (-1, None) if w.armed else (k.WINDOW, w.open_imp[0])
        return k.QUIET, None

    def _pack_td(self, mode: int, td) -> None:
        k, a, w = self.p.kernel, self.td, self.walk
        a[k.TD_MODE], a[k.TD_LAST] = mode, len(w.steps) >= w.n_steps
        if td is None:
            return
        a[[k.TD_LEG, k.TD_T_FIRST, k.TD_WINDOW, k.TD_IMPULSE, k.TD_IMPULSE_Z]] = (
            td.leg,
            td.t_first,
            td.impulse_window,
            *td.impulse,
        )
        a[[k.TD_V_APPROACH, k.TD_END_FRACTION, k.TD_SETTLE_FORCE, k.TD_FORCE_FRACTION, k.TD_T_MAX]] = (
            td.v_approach,
            td.end_fraction,
            td.settle_force,
            td.force_fraction,
            td.t_max,
        )
        a[[k.TD_BOUNCES, k.TD_PEAK_PEN, k.TD_PEAK_F, k.TD_IN_CONTACT]] = (
            td.bounces,
            td.peak_penetration,
            td.peak_force,
            td._in_contact,
        )

    def _unpack_td(self, mode: int, td) -> None:
        k, a = self.p.kernel, self.td
        if td is None:
            return
        td.impulse = np.array([a[k.TD_IMPULSE], a[k.TD_IMPULSE_Z]])
        if mode == k.WINDOW and a[k.TD_MODE] == k.QUIET:  # the window closed in the call: the loop's _impulse_window
            self.walk.open_imp[1].impulse = td.impulse.tolist()
            self.walk.open_imp = None
        if mode == k.IMPACT:
            td.bounces, td._in_contact = int(a[k.TD_BOUNCES]), bool(a[k.TD_IN_CONTACT])
            td.peak_penetration, td.peak_force = float(a[k.TD_PEAK_PEN]), float(a[k.TD_PEAK_F])

    def advance(self) -> int:
        mode, td = self._touchdown()
        if mode < 0:
            return self.k.NEED_PYTHON
        counts = dict(mujoco_ticks.COUNTS)  # MuJoCo's work counters are not this plant's
        self._pack()
        self._pack_td(mode, td)
        try:
            code = self._call()
        except ZeroDivisionError:  # the compiled planar law's exact zero pivot: the loop's tick, from its start
            code = self.k.NEED_PYTHON
        finally:
            mujoco_ticks.COUNTS.update(counts)
        self._unpack()
        self._unpack_td(mode, td)
        return int(code)


class CompliantPlanarTicks(_Touchdowns, mujoco_ticks.QuietTicks):
    """The compiled quiet ticks of a described robot's walk on one
    :class:`~walker_mj.sim.compliant_plant.CompliantPlant` (the law's arrays as MuJoCo's planar ticks pack them)."""

    def __init__(self, walk) -> None:
        self._common(walk, True)
        p, c = walk.p, walk.controller
        self.p = p
        self.snaps = (np.zeros(2 * len(p.x) + 1), np.zeros((2, 2)), np.zeros_like(p.warm_sets))
        self.law = c.compiled.flat  # armed by the loop's on_impact, as MuJoCo's ticks and the Python law read it
        # st's and stats' copies, the tick's vectors (q, dq, u, ddq, motor torques), then the plant's motor limit
        self.spare = np.zeros(self.k.ST_SIZE + 3 + 4 * walk.n - 1 + len(p.x) - 3 + 1)
        self.spare[-1] = math.nan if p.torque_limit is None else float(p.torque_limit)
        self.td = np.zeros(2 * p.kernel.TD_SIZE)

    def _unpack(self) -> None:
        """MuJoCo's ticks' unpacking, the arming (the kernel's) and the trajectory rows appended as one block."""
        w, st, k = self.walk, self.st, self.k
        w.armed, w.past_arm = bool(st[k.ST_ARMED]), bool(st[k.ST_PAST])
        self.p.on = self.p.on_flags.tolist()
        n = int(self.st[self.k.ST_ROWS])
        if n:
            self.walk.samples.append(self.rows[:n].copy())
            self.st[self.k.ST_ROWS] = 0.0
        super()._unpack()

    def _call(self) -> int:
        p = self.p
        p.on_flags[:] = p.on
        p.tbuf[0] = p.t
        code = p.kernel.planar_quiet_ticks(
            p.x,
            p.v,
            p.tbuf,
            p.qfrc,
            p.on_flags,
            p.geo,
            p.sc,
            p.warm_sets,
            p.forces,
            p.ws,
            self.snaps,
            self.td,
            self._tick(),
        )
        p.t = float(p.tbuf[0])
        return code
