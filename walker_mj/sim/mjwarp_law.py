"""The HZD law of every world of an MJWarp batch evaluated at once: one compiled call for all the worlds that ask.

Every world walks a :class:`~walker_mj.gait.robot_gait.RobotGait` (the seed's walker through its description,
RABBIT, any described robot); its controller's law joins the batch's robot-generic compiled law
(:class:`walker_mj.sim.mjwarp_planar_law.PlanarBatch`: the controller's own arrays, in which its ``on_impact`` arms
the impact-aware correction at every stance switch; :class:`BatchedController`): the worlds that ask at one control
period are evaluated together, one compiled call per law size.

Where the batch cannot run a world's controller (another law such as the CLF-QP, a motor limit whose saturation
statistics the controller keeps, no numba) that world keeps its own scalar law (:func:`batched`).
"""

from __future__ import annotations

from walker_mj.sim.mjwarp_planar_law import PlanarBatch, why_not

__all__ = ["BatchLaw", "BatchedController", "batched", "why_not"]


class BatchLaw:
    """The law of the worlds of one batch: their parameters, and one compiled evaluation for those that ask."""

    def __init__(self, nworld: int) -> None:
        self.nworld = nworld
        self.planar = PlanarBatch()
        self.calls = 0

    def join(self, world: int, controller) -> None:
        self.planar.join(world, controller)

    def evaluate(self, requests: dict) -> dict:
        """``{world: (q..., dq...)}`` -> ``{world: (u...)}`` in one compiled call per law size."""
        out = self.planar.evaluate(requests) if requests else {}
        self.calls += 1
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
