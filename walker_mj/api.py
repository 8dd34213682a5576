"""The Python entry points: load a gait, design one, walk it in either engine.

import walker_mj
gait = walker_mj.load_gait("speed-0.80")
run = walker_mj.simulate(gait, engine="mujoco", steps=20)
res = walker_mj.optimize(speed=0.7, name="my-gait")       # the seed's walker; robot="rabbit": any robot
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Callable
import math

from walker_mj import engines
from walker_mj.exceptions import ArgumentError, ArgumentTypeError, WalkerError
from walker_mj.gait.library import design_problem, resolve_gait
from walker_mj.gait.planar_gaitfile import planar_gait_doc
from walker_mj.gait.planar_optimize import GaitProblem, design, summary
from walker_mj.gait.robot_gait import RobotGait, check_walkable
from walker_mj.util.arguments import mapping
from walker_mj.util.jsonfile import is_finite_number
from walker_mj.gait.gains import Gains
from walker_mj.util.limits import check_steps
from walker_mj.control.base import Controller
from walker_mj.control import plugin_controllers
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import RobotDescription, load_robot
from walker_mj.robot.description import THREE_LINK, three_link_description


def load_gait(name_or_path="default", robot=None, allow_other_robot: bool = False):
    """The :class:`~walker_mj.gait.robot_gait.RobotGait` a name, a file or a gait names, for ``robot``
    (:func:`walker_mj.gait.library.resolve_gait`): one of the robot's gait names (``robot`` None: the seed's
    walker's, ``default``, ``seed``, ``speed-0.40`` .. ``speed-1.00``; RABBIT's: ``default``, its files' stems) or a
    gait file of either format; a gait is walked as it is.  ``robot`` (a name, a description file or a
    :class:`~walker_mj.robot.RobotDescription`; None: the gait's design robot) must be the gait's design robot
    (the same sha256 of its physics); ``allow_other_robot``: its design walked on ``robot``'s physics.

    Raises:
        RobotError: an unknown robot or one the engines cannot walk; GaitError: an unknown name that is no file, an
        invalid file (naming the field), a gait of another robot (unless ``allow_other_robot``) or with no orbit.
    """
    if not isinstance(allow_other_robot, bool):
        raise ArgumentTypeError(f"allow_other_robot must be True or False, got {allow_other_robot!r}")
    if allow_other_robot and robot is None:
        raise ArgumentError("allow_other_robot: only with a robot to walk the design on (robot='rabbit' or a file)")
    return resolve_gait(robot, name_or_path, allow_other_robot)


def simulate(
    gait="default",
    engine: str = "ideal",
    steps: int = 10,
    settings: Any = None,
    gains=None,
    controller=None,
    progress: Callable[[str], None] | None = None,
    torque_limit: float | None = None,
    robot=None,
    allow_other_robot: bool = False,
):
    """Walk a gait from its post-impact state in one engine; returns a :class:`~walker_mj.walk.records.RunResult`
    whose ``status`` means the same in every engine (:data:`walker_mj.walk.outcome.STATUSES`).

    Args:
        gait: A gait, one of the robot's gait names or a gait file (see :func:`load_gait`).
        engine: A registered engine (:mod:`walker_mj.engines`): ``"ideal"`` (rigid hybrid model),
            ``"mujoco"`` (MJCF with contacts), ``"drake"`` (the same robot in Drake, needs the
            ``[drake]`` extra) or one you registered.
        steps: Number of steps (touchdowns), an int >= 1 (ValueError otherwise).
        settings: Engine settings: for ``mujoco`` anything :func:`walker_mj.sim.mujoco_sim.mujoco_settings` takes (a
            preset name, a ``MujocoSettings``, a ``MujocoOptions`` or a mapping of their fields);
            for ``ideal`` a mapping of :data:`~walker_mj.sim.robot_engines.IDEAL_SETTINGS`' keys
            (``rtol``, ``atol``, ``t_max_step``, ``method``, ``sample_dt``).
        gains: HZD :class:`~walker_mj.gait.gains.Gains` or (kp, kd) (default: the gait's ``default_gains``, its robot's preset).
        controller: Any :class:`~walker_mj.control.base.Controller` instead of the gait's HZD one,
            or a controller name (``"fl"``, ``"clf-qp"``: :data:`~walker_mj.control.CONTROLLERS`) built
            for the gait with ``gains`` and ``torque_limit``.
        progress: Optional callable(str), called once per step.
        torque_limit: Motor torque limit [N m] of the gait's HZD controller in every engine
            (MuJoCo: also the actuators' forcerange; None: MuJoCo's settings' limit, else none).
        robot, allow_other_robot: The robot walked and whether a gait designed for other physics may be walked on
            it (the CLI's ``--other-robot``), as :func:`load_gait` takes them.
    """
    g = load_gait(gait, robot, allow_other_robot)
    if engine not in engines.names():
        raise ArgumentError(f"engine: unknown engine {engine!r} (choose from {', '.join(engines.names())})")
    runner = engines.get(engine)
    steps = check_steps(steps)
    _check_walk_arguments(torque_limit, progress)
    gains = _gains(gains) if gains is not None else g.default_gains
    if controller is not None:
        controller = _controller(controller, g, gains, torque_limit)
    if engine == "ideal":
        settings = _ideal_settings(settings)
    return runner.run(
        g, steps, settings=settings, gains=gains, controller=controller, torque_limit=torque_limit, progress=progress
    )


def _check_walk_arguments(torque_limit, progress) -> None:
    """Refuse, before any walk, a torque limit that is not a positive finite number (or None) and a
    ``progress`` that cannot be called (:class:`ArgumentError`, as the docs promise)."""
    if torque_limit is not None and not (is_finite_number(torque_limit) and torque_limit > 0):
        raise ArgumentError(f"torque_limit: a positive finite number of N m (or None) is needed, got {torque_limit!r}")
    if progress is not None and not callable(progress):
        raise ArgumentError(f"progress: a callable taking one str (or None) is needed, got {progress!r}")


_IDEAL_SETTINGS = ("rtol", "atol", "t_max_step", "method", "sample_dt", "mu")
"""The ideal engine's settings that ``simulate(settings=...)`` may set: the keys of
:data:`walker_mj.sim.robot_engines.IDEAL_SETTINGS` (their one home, with the defaults; named here so that the API
checks them without importing the engines; tests/test_api.py holds the two equal)."""


def _ideal_settings(settings) -> dict:
    """The ideal engine's settings from ``settings`` (None or a mapping), checked by name and value."""
    kw = mapping("settings", settings, _IDEAL_SETTINGS)
    for name, value in kw.items():
        if name == "method" or (name in ("sample_dt", "mu") and value is None):
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ArgumentError(f"settings: '{name}' must be a positive finite number, got {value!r}")
    return kw


def _gains(gains):
    """``gains`` as :class:`~walker_mj.gait.gains.Gains`: a Gains or a (kp, kd) pair."""
    if isinstance(gains, Gains):
        return gains
    if isinstance(gains, (tuple, list)) and len(gains) == 2:
        try:
            return Gains(*gains)
        except WalkerError as exc:
            raise ArgumentError(f"gains: {exc}") from None
    raise ArgumentTypeError(f"gains must be a Gains or a (kp, kd) pair, got {gains!r}")


CONTROLLERS = ("fl", "clf-qp", "pd")
"""Controller names :func:`simulate` builds from the gait: the output controllers of
:data:`walker_mj.control.CONTROLLERS` (``"hzd"`` is accepted for ``"fl"``) and the model-free PD law."""


def _controller(controller, gait, gains, torque_limit):
    """A Controller or a callable as given; a name of :data:`CONTROLLERS` checked and handed on (the
    engine builds it from ``gait`` with the motor limit it resolves, :func:`walker_mj.engines.build_controller`)."""
    if isinstance(controller, str):
        known = (*CONTROLLERS, *plugin_controllers())
        if controller in (*known, "hzd"):
            return controller
        raise ArgumentError(
            f"controller: unknown controller {controller!r} (choose from {', '.join(known)}, or pass a Controller)"
        )
    if not isinstance(controller, Controller) and not callable(controller):
        raise ArgumentTypeError(
            f"controller must be a Controller, a function (q, dq) -> u or one of "
            f"{', '.join(CONTROLLERS)}, got {type(controller).__name__}"
        )
    return controller


@dataclasses.dataclass
class DesignResult:
    """What :func:`optimize` returns.

    Attributes:
        gait: The designed gait, a :class:`~walker_mj.gait.robot_gait.RobotGait` (walked by :func:`simulate`; its
            gait file's document ``gait.doc``); None: a failed design with no orbit.
        success: SLSQP converged with every constraint held on the design grid.
        message: SLSQP's message.
        metrics: The design's figures on its check grid (:func:`walker_mj.gait.planar_optimize.evaluate`).
        x: The decision vector; n_iter: SLSQP iterations (all runs); seconds: wall time [s].
    """

    gait: Any
    success: bool
    message: str
    metrics: dict
    x: Any
    n_iter: int
    seconds: float


def optimize(
    speed: float | None = None,
    robot=None,
    problem=None,
    params=None,
    name: str = "",
    robust: bool = False,
    maxiter: int = 300,
    progress: Callable[[str], None] | None = None,
    **changes,
) -> DesignResult:
    """Design a gait by the generic design (:func:`walker_mj.gait.planar_optimize.design`: SLSQP on the
    robot-generic HZD, exact complex-step Jacobians), what ``walker-mj optimize`` runs.

    Args:
        speed: Mean speed [m/s] (None: the problem's).
        robot: A name, a description file or a :class:`~walker_mj.robot.RobotDescription` (None: the seed's walker,
            ``three-link``, or the description of ``params``).
        problem: A :class:`~walker_mj.gait.planar_optimize.GaitProblem` instead of the robot's default problem
            (:func:`~walker_mj.gait.library.design_problem`: the seed's walker's is the seed's constraint set, the
            shipped gaits' settings; a robot the index does not list gets FROST's).
        params: :class:`~walker_mj.params.WalkerParams` of a three-link walker to design for (not with ``robot``).
        name: Name of the gait (default ``optimized``).
        robust: The shipped gaits' settings: the seed's walker's default problem already (refused with ``robot``).
        maxiter: SLSQP iteration limit (per run).
        progress: Optional callable(str), given the design's summary when it ends.
        **changes: Any further ``GaitProblem`` fields (e.g. ``torque_max=40``, ``degree=6``).
    """
    if robot is not None and (params is not None or robust):
        raise ArgumentError("optimize: params and robust are a three-link walker's, not with robot")
    if speed is not None:
        if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not math.isfinite(speed) or speed <= 0:
            raise ArgumentError(f"speed must be a positive number [m/s] or None, got {speed!r}")
        changes["speed"] = float(speed)
    mapping("optimize", changes, [f.name for f in dataclasses.fields(GaitProblem)])
    if params is not None:
        desc = three_link_description(params)
    else:
        desc = robot if isinstance(robot, RobotDescription) else load_robot(robot or THREE_LINK)
    try:
        problem = dataclasses.replace(problem if problem is not None else design_problem(desc), **changes)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"optimize: {exc}") from None
    check_walkable(desc)
    r = design(PlanarModel(desc), problem, maxiter=maxiter)
    if progress is not None:
        progress(summary(r, desc.name))
    name, message = str(name) or "optimized", str(r["result"].message)
    try:
        gait = RobotGait(Path(name), given=desc, doc=planar_gait_doc(desc, True, problem, r["x"], r["fine"]["metrics"]))
    except ValueError as exc:  # a failed design's last iterate may have no orbit to write
        gait, message = None, f"{message}; no gait: {exc}"
    return DesignResult(gait, bool(r["ok"]), message, r["fine"]["metrics"], r["x"], r["iterations"], r["wall_s"])
