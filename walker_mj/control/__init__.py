"""Feedback controllers behind one seam (:class:`Controller`), and their registry.

Besides the built-in names an installed package may add controllers through the entry-point group
``walker_mj.controllers`` (:mod:`walker_mj.plugins`): each names a factory
``make(gait, gains, torque_limit, **options) -> Controller``, built by :func:`build_controller` like the
built-ins and offered by the command line's ``--controller``.
"""

from walker_mj import plugins
from walker_mj.control.base import Controller
from walker_mj.control.pd import OutputPDController, PDController
from walker_mj.control.planar import PlanarHZDController
from walker_mj.control.planar_clf_qp import PlanarCLFQPController
from walker_mj.exceptions import GaitError

CONTROLLERS = ("fl", "clf-qp")
"""The output controllers of a gait by name: ``fl`` feedback linearisation
(:class:`~walker_mj.control.planar.PlanarHZDController`, motor torques clipped at a limit), ``clf-qp`` the
torque-constrained CLF-QP (:class:`~walker_mj.control.planar_clf_qp.PlanarCLFQPController`); the gait builds
them (:func:`controller_for`)."""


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


def controller_for(gait, gains=None, torque_limit: float | None = None, kind: str = "fl", **options):
    """The controller of a :class:`~walker_mj.gait.robot_gait.RobotGait`: ``fl`` (or ``hzd``), the feedback-linearising
    HZD law, motors clipped at the limit; ``clf-qp``, the RES-CLF QP with the motor box (:class:`PlanarCLFQPController`,
    ``options``: its ``eps``, ``penalty``, ``reference``, ``friction``, ``min_normal_force``); both take
    ``correction_phase``, the outputs' impact-aware correction (default: none); ``gains`` default to the gait's
    ``default_gains`` (its options to its ``controller_defaults``)."""
    g = gains or gait.default_gains
    options = gait.controller_defaults | options
    if kind == "clf-qp":
        return PlanarCLFQPController(gait.hzd, g.kp, g.kd, torque_limit=torque_limit, **options)
    other = sorted(set(options) - {"correction_phase"})
    if kind not in ("fl", "hzd") or other:
        raise GaitError(
            f"controller: a described robot's gait takes 'fl' (option: correction_phase) or 'clf-qp', got {kind!r}"
            + (f" with {other}" if other else "")
        )
    return PlanarHZDController(gait.hzd, g.kp, g.kd, torque_limit=torque_limit, **options)


def build_controller(gait, gains, controller, torque_limit, **options):
    """``controller`` itself, or the gait's controller of that name (None or ``"hzd"``: ``"fl"``, feedback
    linearisation; ``"clf-qp"``; ``"pd"``, the model-free PD law) with the gains and the motor limit [N m]
    (``options``: further constructor arguments of an output controller, e.g. ``correction_phase``).
    The one place a gait's controller is built."""
    if controller is not None and not isinstance(controller, str):
        return controller
    if controller == "pd":  # the model-free PD law on the gait's outputs
        return OutputPDController(gait.hzd, torque_limit=torque_limit)
    if controller not in BUILTIN and controller in plugin_controllers():
        return plugin_controllers()[controller](gait, gains, torque_limit, **options)
    kind = "fl" if controller in (None, "hzd") else controller
    return controller_for(gait, gains, torque_limit=torque_limit, kind=kind, **options)


__all__ = [
    "CONTROLLERS",
    "Controller",
    "PDController",
    "build_controller",
    "controller_for",
    "controller_names",
    "plugin_controllers",
]
