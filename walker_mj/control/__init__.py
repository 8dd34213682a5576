"""Feedback controllers behind one seam (:class:`Controller`), and their registry.

Besides the built-in names an installed package may add controllers through the entry-point group
``walker_mj.controllers`` (:mod:`walker_mj.plugins`): each names a factory
``make(gait, gains, torque_limit, **options) -> Controller``, built by :func:`build_controller` like the
built-ins and offered by the command line's ``--controller``.
"""

from walker_mj import plugins
from walker_mj.control.base import Controller
from walker_mj.control.hzd import HZDController
from walker_mj.control.hzd_fast import FastHZD
from walker_mj.control.pd import OutputPDController, PDController
from walker_mj.exceptions import WalkerError
from walker_mj.control.gains import DEFAULT_GAINS

CONTROLLERS = ("fl", "clf-qp")
"""The output controllers of a gait by name: ``fl`` feedback linearisation (:class:`HZDController`,
motor torques clipped at a limit), ``clf-qp`` the torque-constrained CLF-QP
(:class:`~walker_mj.control.clf_qp.CLFQPController`)."""


PLUGIN_GROUP = "walker_mj.controllers"
"""The entry-point group of installed controllers (factories, see the module docstring)."""

BUILTIN = ("fl", "clf-qp", "pd", "hzd")
"""Every name :func:`build_controller` knows without plugins (a plugin may not take one)."""


def _is_factory(obj) -> str:
    return "" if callable(obj) else f"expected a factory make(gait, gains, torque_limit) -> Controller, got {obj!r}"


def plugin_controllers() -> dict:
    """The installed controller factories by name (loaded once per process)."""
    return plugins.load(PLUGIN_GROUP, BUILTIN, _is_factory)


def controller_names() -> tuple[str, ...]:
    """The command line's ``--controller`` choices: :data:`CONTROLLERS`, then the installed plugins'."""
    return (*CONTROLLERS, *plugin_controllers())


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
        hzd = getattr(gait, "hzd", None)  # a robot-generic gait: the PD law on its outputs
        return (
            PDController(gait.vc, torque_limit=torque_limit)
            if hzd is None
            else OutputPDController(hzd, torque_limit=torque_limit)
        )
    if controller not in BUILTIN and controller in plugin_controllers():
        return plugin_controllers()[controller](gait, gains, torque_limit, **options)
    kind = "fl" if controller in (None, "hzd") else controller
    return gait.controller(gains, torque_limit=torque_limit, kind=kind, **options)


__all__ = [
    "CONTROLLERS",
    "Controller",
    "FastHZD",
    "HZDController",
    "PDController",
    "build_controller",
    "controller_names",
    "make_controller",
    "plugin_controllers",
]
