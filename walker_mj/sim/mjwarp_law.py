"""The HZD law of every world of an MJWarp batch evaluated at once: one compiled call for all the worlds that ask.

A world's :class:`~walker_mj.control.planar.PlanarHZDController` runs the one flat law
(:func:`~walker_mj.control.flat_law._flat_law` on the controller's own arrays,
:attr:`~walker_mj.control.flat_law.CompiledHZD.flat`, in which its ``on_impact`` arms the impact-aware correction).
:class:`BatchLaw` keeps each joined world's arrays and gains, stacks them (world first) for the worlds that ask at one
control period, and evaluates them in one compiled loop (:func:`_compile`) calling that same function per world: each
world's scalar law to the bit (``tests/test_mjwarp_law.py``).  Laws of different array sizes (another robot, another
Bezier degree) are evaluated in one call per size.  Where the batch cannot run a world's controller (another law such
as the CLF-QP, feet with a radius, no numba, or a motor limit whose saturation statistics the controller keeps) that
world keeps its own scalar law (:func:`batched`, :func:`why_not`).
"""

from __future__ import annotations

import numpy as np

from walker_mj.control.planar import PlanarHZDController
from walker_mj.control import flat_law

__all__ = ["BatchLaw", "BatchedController", "batched", "why_not"]

_batch = None
"""The compiled batch loop (built on first use: numba compiles it in seconds)."""


def _compile():
    global _batch
    if _batch is None:
        from numba import njit  # the [fast] extra: why_not refuses a world without it

        law = flat_law._flat_law

        @njit(cache=False, nogil=True)
        def batch_flat_law(y, lp, li, ws, kp, kd, u, f):  # pragma: no cover  (compiled)
            for i in range(y.shape[0]):
                law(y[i], f[i], u[i], lp[i], li[i], ws[i], kp[i], kd[i])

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


class BatchLaw:
    """The law of the worlds of one batch: their controllers' flat laws (armed by their own ``on_impact``) and gains,
    and one compiled evaluation per array size for those that ask (``calls``: the evaluations)."""

    def __init__(self, nworld: int) -> None:
        self.nworld = nworld
        self.flat: dict[int, tuple] = {}
        self.gains: dict[int, tuple[float, float]] = {}
        self.calls = 0

    def join(self, world: int, controller) -> None:
        self.flat[world] = controller.compiled.flat
        self.gains[world] = (controller.kp, controller.kd)

    def evaluate(self, requests: dict) -> dict:
        """``{world: (q..., dq...)}`` -> ``{world: (u...)}`` in one compiled call per law size."""
        self.calls += 1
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


class BatchedController:
    """A world's controller whose scalar law asks the batch (``clock.law``); everything else is the controller's."""

    def __init__(self, controller, world: int, clock, law: BatchLaw) -> None:
        self._c, self._world, self._clock, self._law = controller, world, clock, law
        law.join(world, controller)

    def __getattr__(self, name):
        return getattr(self._c, name)

    def scalar(self):
        world, clock = self._world, self._clock
        return lambda *state: clock.law(world, state)


def batched(controller, world: int, clock, law: BatchLaw):
    """``controller`` joined to the batch's law where it can be (:func:`why_not`), else itself."""
    return controller if why_not(controller) else BatchedController(controller, world, clock, law)
