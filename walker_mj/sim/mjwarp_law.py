"""The HZD law of every world of an MJWarp batch evaluated at once: one compiled call for all the worlds that ask.

The law's source is the one the compiled engines use (:func:`walker_mj.sim.kernel.law`: the controller's own law
:func:`walker_mj.control.hzd_fast.law` on :mod:`walker_mj.model.scalar_form`, compiled by numba, the same
torques as :class:`~walker_mj.control.hzd_fast.FastHZD` to the bit, ``tests/test_mujoco_ticks.py``), looped over
the worlds in one compiled function (:func:`batch_law`).  Each world's parameters are its controller's
(:func:`walker_mj.sim.compiled.law_array`, :func:`~walker_mj.sim.compiled.bezier_array`) with its impact-aware
correction re-armed at every stance switch (:class:`BatchedController`).

A described robot's world (RABBIT's :class:`~walker_mj.control.planar.PlanarHZDController`) joins the batch's
robot-generic compiled law instead (:class:`walker_mj.sim.mjwarp_planar_law.PlanarBatch`): the worlds of both kinds
that ask at one control period are evaluated together, one compiled call per kind (and per law shape).

Where neither can run a world's controller (another law, a motor limit whose saturation statistics the
controller keeps, no numba) that world keeps its own scalar law (:func:`batched`).
"""

from __future__ import annotations

import numpy as np

from walker_mj.sim import compiled, mjwarp_planar_law
from walker_mj.sim.mjwarp_planar_law import PlanarBatch

_batch_law = None
"""The compiled :func:`batch_law` (built on first use: numba's import and compile take seconds)."""


def _compile():
    global _batch_law
    if _batch_law is None:
        from numba import njit  # the [fast] extra; its absence is checked by compiled.why_not

        k = compiled._kernel()
        law = k.law

        @njit(cache=False, nogil=True, error_model="numpy")
        def batch_law(states, lps, bzs, stats, out):  # pragma: no cover  (compiled)
            for i in range(states.shape[0]):
                s = states[i]
                u2, u3 = law(s[0], s[1], s[2], s[3], s[4], s[5], lps[i], bzs[i], stats[i])
                out[i, 0] = u2
                out[i, 1] = u3

        _batch_law = batch_law
    return _batch_law


def why_not(controller) -> str:
    """'' when ``controller`` can join the batch's law, else why it keeps its own."""
    if mjwarp_planar_law.is_planar(controller):
        return mjwarp_planar_law.why_not(controller)
    why = compiled.why_not(controller)
    if why:
        return why
    if controller.torque_limit is not None:
        return "a motor limit: the controller keeps its saturation statistics itself"
    return ""


class BatchLaw:
    """The law of the worlds of one batch: their parameters, and one compiled evaluation for those that ask."""

    def __init__(self, nworld: int) -> None:
        self.lps: list = [None] * nworld
        self.bzs: list = [None] * nworld
        self.planar = PlanarBatch()
        self.calls = 0

    def join(self, world: int, controller) -> None:
        if mjwarp_planar_law.is_planar(controller):
            self.planar.join(world, controller)
            return
        self.lps[world] = compiled.law_array(controller)
        self.bzs[world] = compiled.bezier_array(controller)

    def arm(self, world: int, controller) -> None:
        if world not in self.planar:  # the robot-generic law has no impact-aware correction to re-arm
            compiled.arm_law(self.lps[world], controller)

    def evaluate(self, requests: dict) -> dict:
        """``{world: state}`` -> ``{world: torques}``: the three-link worlds' (q1, q2, q3, d1, d2, d3) -> (u2, u3)
        in one compiled call, the described robots' (q..., dq...) -> (u...) in one per law shape."""
        planar = {w: s for w, s in requests.items() if w in self.planar}
        three = {w: s for w, s in requests.items() if w not in self.planar}
        out = self.planar.evaluate(planar) if planar else {}
        if three:
            out.update(self._three_link(three))
        self.calls += 1
        return out

    def _three_link(self, requests: dict) -> dict:
        worlds = sorted(requests)
        states = np.array([requests[w] for w in worlds], dtype=float)
        lps = np.array([self.lps[w] for w in worlds])
        width = max(self.bzs[w].shape[1] for w in worlds)
        bzs = np.zeros((len(worlds), 6, width))
        for i, w in enumerate(worlds):  # zero-padded at the front: Horner with leading zeros
            bzs[i, :, width - self.bzs[w].shape[1] :] = self.bzs[w]
        stats = np.zeros((len(worlds), 3))
        out = np.empty((len(worlds), 2))
        _compile()(states, lps, bzs, stats, out)
        return {w: (float(out[i, 0]), float(out[i, 1])) for i, w in enumerate(worlds)}


class BatchedController:
    """A world's controller whose scalar law asks the batch (``clock.law``); everything else is the controller's."""

    def __init__(self, controller, world: int, clock, law: BatchLaw) -> None:
        self._c, self._world, self._clock, self._law = controller, world, clock, law
        law.join(world, controller)

    def __getattr__(self, name):
        return getattr(self._c, name)

    def on_impact(self, q_plus, dq_plus) -> None:
        self._c.on_impact(q_plus, dq_plus)
        self._law.arm(self._world, self._c)

    def scalar(self):
        world, clock = self._world, self._clock
        return lambda *state: clock.law(world, state)


def batched(controller, world: int, clock, law: BatchLaw):
    """``controller`` joined to the batch's law where it can be (:func:`why_not`), else itself."""
    return controller if why_not(controller) else BatchedController(controller, world, clock, law)
