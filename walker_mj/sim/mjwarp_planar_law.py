"""The robot-generic HZD law of every world of an MJWarp batch in one compiled call, impact-aware correction included.

Every gait is a :class:`~walker_mj.gait.robot_gait.RobotGait` (the seed's walker through ``three_link.json``), its
controller a :class:`~walker_mj.control.planar.PlanarHZDController` whose law is the compiled feedback linearisation
of :mod:`walker_mj.sim.planar_compiled` (``_closed_loop`` on the packed arrays of
:attr:`~walker_mj.sim.planar_compiled.CompiledHZD.law`) and, while an impact-aware correction is armed (the seed's
walker's s_c = 0.2 by default), :func:`walker_mj.sim.planar_corrected.corrected_closed_loop` on the packed
correction (:attr:`PlanarHZDController.corr_packed`).  :class:`PlanarBatch` keeps each joined world's packed law,
gains and armed correction, stacks them (world first) for the worlds that ask at one control period, and
evaluates them all in one compiled loop (:func:`_compile`) that calls those same two functions per world: the same
arithmetic as each world's scalar law (``tests/test_mjwarp_law.py`` checks it to round-off).

Worlds whose laws have different array shapes (another robot, another Bezier degree) cannot share one stacked call;
they are evaluated in one call per shape.  A controller whose law is not the compiled one (no numba, feet with a
radius, the CLF-QP) or that clips at a motor limit (it keeps its saturation statistics itself) keeps its own
scalar law (:func:`why_not`).
"""

from __future__ import annotations

import numpy as np

from walker_mj.control.planar import PlanarHZDController
from walker_mj.sim import planar_compiled, planar_corrected

_batch = None
"""The compiled batch loop (built on first use: numba compiles it in seconds)."""


def _compile():
    global _batch
    if _batch is None:
        from numba import njit  # the [fast] extra: why_not refuses a world without it

        closed_loop, corrected = planar_compiled._closed_loop, planar_corrected.corrected_closed_loop

        @njit(cache=False, nogil=True)
        def batch_closed_loop(  # pragma: no cover  (compiled)
            q, dq, W, P, p, Drot, g, c, L, tp, dth, a0, a1, a2, kp, kd, armed, corr, u
        ):
            ddq = np.empty(q.shape[1])
            for i in range(q.shape[0]):
                if armed[i]:
                    law = (W[i], P[i], p[i], Drot[i], g[i], c[i], L[i], tp[i], dth[i], a0[i], a1[i], a2[i])
                    corrected(q[i], dq[i], law, corr[i], kp[i], kd[i], u[i], ddq)
                else:
                    closed_loop(
                        q[i], dq[i], W[i], P[i], p[i], Drot[i], g[i], c[i], L[i], tp[i], dth[i], a0[i], a1[i], a2[i],
                        kp[i], kd[i], u[i], ddq,
                    )  # fmt: skip

        _batch = batch_closed_loop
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


def _shape(law: tuple) -> tuple:
    return tuple(np.shape(a) for a in law)


class PlanarBatch:
    """The packed laws, gains and armed corrections of the worlds of one batch; one compiled call per law shape."""

    def __init__(self) -> None:
        self.laws: dict[int, tuple] = {}
        self.gains: dict[int, tuple[float, float]] = {}
        self.corr: dict[int, np.ndarray | None] = {}
        self._stacks: dict[tuple, tuple] = {}

    def join(self, world: int, controller) -> None:
        self.laws[world] = controller.compiled.law
        self.gains[world] = (controller.kp, controller.kd)
        self.corr[world] = None
        self._stacks.clear()

    def arm(self, world: int, controller) -> None:
        """World ``world``'s correction as its controller armed it at the last impact (None: the plain law)."""
        self.corr[world] = controller.corr_packed

    def __contains__(self, world: int) -> bool:
        return world in self.laws

    def _stacked(self, worlds: tuple) -> tuple:
        """The worlds' packed laws and gains stacked world first (kept for the next period of the same worlds)."""
        if worlds not in self._stacks:
            cols = zip(*(self.laws[w] for w in worlds))
            law = tuple(np.ascontiguousarray(np.stack([np.asarray(a, dtype=float) for a in col])) for col in cols)
            kp = np.array([self.gains[w][0] for w in worlds])
            kd = np.array([self.gains[w][1] for w in worlds])
            self._stacks[worlds] = (*law, kp, kd)
        return self._stacks[worlds]

    def _corrections(self, worlds: list[int], n: int) -> tuple[np.ndarray, np.ndarray]:
        """(armed flags, packed corrections [s0, 1/L, e (k), v L (k)]; zeros where unarmed) of the worlds."""
        armed = np.array([self.corr[w] is not None for w in worlds])
        corr = np.zeros((len(worlds), 2 * n))
        for i, w in enumerate(worlds):
            if armed[i]:
                corr[i] = self.corr[w]
        return armed, corr

    def evaluate(self, requests: dict) -> dict:
        """``{world: (q..., dq...)}`` -> ``{world: (u...)}``: one compiled call per law shape."""
        groups: dict[tuple, list[int]] = {}
        for w in sorted(requests):
            groups.setdefault(_shape(self.laws[w]), []).append(w)
        out = {}
        for worlds in groups.values():
            states = np.array([requests[w] for w in worlds], dtype=float)
            n = states.shape[1] // 2
            q, dq = np.ascontiguousarray(states[:, :n]), np.ascontiguousarray(states[:, n:])
            u = np.empty((len(worlds), n - 1))
            _compile()(q, dq, *self._stacked(tuple(worlds)), *self._corrections(worlds, n), u)
            out.update({w: tuple(u[i].tolist()) for i, w in enumerate(worlds)})
        return out
