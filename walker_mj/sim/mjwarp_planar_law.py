"""The robot-generic HZD law of every world of an MJWarp batch in one compiled call, impact-aware correction included.

Every gait is a :class:`~walker_mj.gait.robot_gait.RobotGait` (the seed's walker through ``three_link.json``), its
controller a :class:`~walker_mj.control.planar.PlanarHZDController` whose law is the one flat law of
:mod:`walker_mj.sim.planar_compiled` (:func:`~walker_mj.sim.planar_compiled._flat_law` on the controller's own packed
arrays, :attr:`~walker_mj.sim.planar_compiled.CompiledHZD.flat`, in which its ``on_impact`` arms the impact-aware
correction: the seed's walker's s_c = 0.2 by default).  :class:`PlanarBatch` keeps each joined world's arrays and
gains, stacks them (world first) for the worlds that ask at one control period, and evaluates them all in one
compiled loop (:func:`_compile`) that calls that same function per world: each world's scalar law to the bit
(``tests/test_mjwarp_law.py``).

Worlds whose laws have different array sizes (another robot, another Bezier degree) cannot share one stacked call;
they are evaluated in one call per size.  A controller whose law is not the compiled one (no numba, feet with a
radius, the CLF-QP) or that clips at a motor limit (it keeps its saturation statistics itself) keeps its own
scalar law (:func:`why_not`).
"""

from __future__ import annotations

import numpy as np

from walker_mj.control.planar import PlanarHZDController
from walker_mj.sim import planar_compiled

_batch = None
"""The compiled batch loop (built on first use: numba compiles it in seconds)."""


def _compile():
    global _batch
    if _batch is None:
        from numba import njit  # the [fast] extra: why_not refuses a world without it

        flat_law = planar_compiled._flat_law

        @njit(cache=False, nogil=True)
        def batch_flat_law(y, lp, li, ws, kp, kd, u, f):  # pragma: no cover  (compiled)
            for i in range(y.shape[0]):
                flat_law(y[i], f[i], u[i], lp[i], li[i], ws[i], kp[i], kd[i])

        _batch = batch_flat_law
    return _batch


def why_not(controller) -> str:
    """'' when ``controller`` can join the batch's law, else why it keeps its own."""
    if not isinstance(controller, PlanarHZDController):
        return f"{type(controller).__name__}: not the feedback-linearising HZD law the batch compiles"
    if getattr(controller, "compiled", None) is None:
        return "no compiled robot-generic law (numba missing, or feet with a radius)"
    if controller.torque_limit is not None:
        return "a motor limit: the controller keeps its saturation statistics itself"
    return ""


class PlanarBatch:
    """The worlds' controllers' flat laws (armed by their own ``on_impact``) and gains; one call per array size."""

    def __init__(self) -> None:
        self.flat: dict[int, tuple] = {}
        self.gains: dict[int, tuple[float, float]] = {}

    def join(self, world: int, controller) -> None:
        self.flat[world] = controller.compiled.flat
        self.gains[world] = (controller.kp, controller.kd)

    def __contains__(self, world: int) -> bool:
        return world in self.flat

    def evaluate(self, requests: dict) -> dict:
        """``{world: (q..., dq...)}`` -> ``{world: (u...)}``: one compiled call per law size."""
        groups: dict[tuple, list[int]] = {}
        for w in sorted(requests):
            groups.setdefault(tuple(a.size for a in self.flat[w]), []).append(w)
        out = {}
        for worlds in groups.values():
            y = np.array([requests[w] for w in worlds], dtype=float)
            lp, li, ws = (np.stack(col) for col in zip(*(self.flat[w] for w in worlds)))
            kp, kd = (np.array(col) for col in zip(*(self.gains[w] for w in worlds)))
            u, f = np.empty((len(worlds), y.shape[1] // 2 - 1)), np.empty_like(y)
            _compile()(y, lp, li, ws, kp, kd, u, f)
            out.update({w: tuple(u[i].tolist()) for i, w in enumerate(worlds)})
        return out
