"""Feedback controllers behind one seam (:class:`Controller`), and their registry."""

from walker_mj.control.base import Controller
from walker_mj.control.hzd import HZDController
from walker_mj.control.hzd_fast import FastHZD
from walker_mj.control.pd import PDController
from walker_mj.exceptions import WalkerError
from walker_mj.control.gains import DEFAULT_GAINS

CONTROLLERS = ("fl", "clf-qp")
"""The output controllers of a gait by name: ``fl`` feedback linearisation (:class:`HZDController`,
motor torques clipped at a limit), ``clf-qp`` the torque-constrained CLF-QP
(:class:`~walker_mj.control.clf_qp.CLFQPController`)."""


def make_controller(
    kind: str, model, constraints, gains=None, torque_limit: float | None = None, **options
) -> Controller:
    """The controller ``kind`` (:data:`CONTROLLERS`) of virtual constraints on ``model``.

    ``gains`` (a :class:`~walker_mj.control.gains.Gains`, default ``DEFAULT_GAINS``) are the
    output gains (the CLF-QP's ``pd`` reference); ``options`` go to the controller's constructor
    (e.g. ``correction_phase``, or the CLF-QP's ``eps``, ``penalty``, ``friction``).
    """
    g = DEFAULT_GAINS if gains is None else gains
    if kind == "fl":
        return HZDController(model, constraints, kp=g.kp, kd=g.kd, torque_limit=torque_limit, **options)
    if kind == "clf-qp":
        from walker_mj.control.clf_qp import CLFQPController

        return CLFQPController(model, constraints, torque_limit=torque_limit, kp=g.kp, kd=g.kd, **options)
    raise WalkerError(f"unknown controller {kind!r} (choose from {', '.join(CONTROLLERS)})")


def build_controller(gait, gains, controller, torque_limit, **options):
    """``controller`` itself, or the gait's controller of that name (None or ``"hzd"``: ``"fl"``, feedback
    linearisation; ``"clf-qp"``; ``"pd"``, the model-free PD law) with the gains and the motor limit [N m]
    (``options``: further constructor arguments of an output controller, e.g. ``correction_phase``).
    The one place a gait's controller is built."""
    if controller is not None and not isinstance(controller, str):
        return controller
    if controller == "pd":
        return PDController(gait.vc, torque_limit=torque_limit)
    kind = "fl" if controller in (None, "hzd") else controller
    return gait.controller(gains, torque_limit=torque_limit, kind=kind, **options)


__all__ = [
    "CONTROLLERS",
    "Controller",
    "FastHZD",
    "HZDController",
    "PDController",
    "build_controller",
    "make_controller",
]
