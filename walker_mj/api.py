"""The Python entry points: load a gait, design one, walk it in either engine.

import walker_mj
gait = walker_mj.load_gait("speed-0.80")
run = walker_mj.simulate(gait, engine="mujoco", steps=20)
res = walker_mj.optimize(speed=0.7, name="my-gait")       # the seed's walker; robot="rabbit": any robot
"""

from __future__ import annotations

from walker_mj.robot.description import THREE_LINK

import dataclasses
from pathlib import Path
from typing import Any, Callable
import math
import numbers

from walker_mj import engines
from walker_mj.exceptions import ArgumentError, ArgumentTypeError, GaitError, WalkerError
from walker_mj.gait.gaitfile import Gait, default_gait, seed_gait
from walker_mj.util.arguments import mapping
from walker_mj.control.gains import Gains
from walker_mj.util.limits import check_steps
from walker_mj.control.base import Controller
from walker_mj.control import plugin_controllers
from walker_mj.model.planar import PlanarModel
from walker_mj.params import WalkerParams
from walker_mj.robot import RobotDescription, load_robot
from walker_mj.robot.description import three_link_description

ENGINES = engines.BUILTIN
"""The built-in engines (the registry :mod:`walker_mj.engines` holds any added or installed since)."""


def library_names() -> list[str]:
    """Names :func:`load_gait` accepts besides a file: ``default``, ``seed`` and the shipped library's."""
    from walker_mj.gait.library import gait_dir

    speeds = sorted(p.stem[len("speed_") :] for p in gait_dir().glob("speed_*.json"))
    return ["default", "seed", *(f"speed-{v}" for v in speeds)]


def load_gait(name_or_path: str | Path | Gait) -> Gait:
    """A gait by name (``default``, ``seed``, ``speed-0.40`` .. ``speed-1.00``) or from a gait JSON file.

    Names win over files of the same name; a :class:`Gait` is returned as is.

    Raises:
        GaitError: an unknown name that is no file, or an invalid file (naming the field).
    """
    if isinstance(name_or_path, Gait):
        return name_or_path
    spec = str(name_or_path)
    if spec == "default":
        return default_gait()
    if spec == "seed":
        return seed_gait()
    if spec.startswith("speed-") and spec in library_names():
        from walker_mj.gait.library import gait_dir

        return Gait.load(gait_dir() / f"speed_{spec[len('speed-') :]}.json")
    path = Path(spec)
    if not path.exists() and path.suffix != ".json":
        raise GaitError(f"unknown gait '{spec}': not a file, and not one of {', '.join(library_names())}")
    return Gait.load(path)


def robot_gait_for(gait, robot, allow_other_robot: bool = False):
    """The gait to walk: a three-link :class:`Gait` (``robot`` None or ``"three-link"``), else the described
    robot's :class:`~walker_mj.gait.robot_gait.RobotGait` (``robot``: a name, a description file or a
    :class:`~walker_mj.robot.RobotDescription`; ``gait``: ``default``, a shipped gait's name or a gait file),
    checked to be designed for that robot's physics (:func:`~walker_mj.gait.robot_gait.robot_gait`; with
    ``allow_other_robot`` a gait of other physics is walked on the robot's, its orbit recomputed).

    Raises:
        RobotError: an unknown robot, a bad description or one the engines cannot walk; GaitError: a gait that is
        not the robot's (unless ``allow_other_robot``), or has no orbit on it.
    """
    from walker_mj.gait.robot_gait import RobotGait, as_robot_gait, robot_gait

    if robot is None and isinstance(gait, RobotGait):
        return gait

    if robot is None or (isinstance(robot, str) and robot == THREE_LINK):
        return as_robot_gait(load_gait(gait))

    desc = robot if isinstance(robot, RobotDescription) else load_robot(robot)
    if isinstance(gait, Gait):
        raise GaitError(f"gait: a three-link Gait cannot walk robot '{desc.name}'; give one of its gaits")
    return robot_gait(desc, gait, allow_other_robot=allow_other_robot)


def simulate(
    gait: str | Path | Gait = "default",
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
    """Walk a gait from its post-impact state in one engine; returns a :class:`~walker_mj.sim.records.RunResult`
    whose ``status`` means the same in every engine (:data:`walker_mj.sim.outcome.STATUSES`).

    Args:
        gait: A :class:`Gait`, a library name or a gait file (see :func:`load_gait`).
        engine: A registered engine (:mod:`walker_mj.engines`): ``"ideal"`` (rigid hybrid model),
            ``"mujoco"`` (MJCF with contacts), ``"drake"`` (the same robot in Drake, needs the
            ``[drake]`` extra) or one you registered.
        steps: Number of steps (touchdowns), an int >= 1 (ValueError otherwise).
        settings: Engine settings: for ``mujoco`` anything :func:`mujoco_settings` takes (a
            preset name, a ``MujocoSettings``, a ``MujocoOptions`` or a mapping of their fields);
            for ``ideal`` a mapping of :data:`~walker_mj.sim.robot_engines.IDEAL_SETTINGS`' keys
            (``rtol``, ``atol``, ``t_max_step``, ``method``, ``sample_dt``).
        gains: HZD :class:`~walker_mj.control.gains.Gains` (default ``DEFAULT_GAINS``).
        controller: Any :class:`~walker_mj.control.base.Controller` instead of the gait's HZD one,
            or a controller name (``"fl"``, ``"clf-qp"``: :data:`~walker_mj.control.CONTROLLERS`) built
            for the gait with ``gains`` and ``torque_limit``.
        progress: Optional callable(str), called once per step.
        torque_limit: Motor torque limit [N m] of the gait's HZD controller in every engine
            (MuJoCo: also the actuators' forcerange; None: MuJoCo's settings' limit, else none).
        robot: None or ``"three-link"`` (the seed's walker), or a described robot (``"rabbit"``, a description
            file, a :class:`~walker_mj.robot.RobotDescription`): then ``gait`` is one of its gaits
            (``default``: its shipped one) and the gains default to the robot-generic law's
            (:data:`~walker_mj.control.planar.PLANAR_GAINS`); a gait designed for other physics (another sha256
            of the description) is refused unless ``allow_other_robot``.
        allow_other_robot: Walk a gait designed for another robot's physics on ``robot``'s, its orbit recomputed
            for them (the CLI's ``--other-robot``; :func:`robot_gait_for`); only with a described ``robot``.
    """
    if not isinstance(allow_other_robot, bool):
        raise ArgumentTypeError(f"allow_other_robot must be True or False, got {allow_other_robot!r}")
    if allow_other_robot and (robot is None or (isinstance(robot, str) and robot == THREE_LINK)):
        raise ArgumentError("allow_other_robot: only with a described robot (robot='rabbit' or a description)")
    g = robot_gait_for(gait, robot, allow_other_robot=allow_other_robot)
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
    if torque_limit is not None and (
        isinstance(torque_limit, bool)
        or not isinstance(torque_limit, numbers.Real)
        or not math.isfinite(torque_limit)
        or torque_limit <= 0
    ):
        raise ArgumentError(f"torque_limit: a positive finite number of N m (or None) is needed, got {torque_limit!r}")
    if progress is not None and not callable(progress):
        raise ArgumentError(f"progress: a callable taking one str (or None) is needed, got {progress!r}")


def mujoco_settings(settings: Any = None):
    """(MujocoSettings, MujocoOptions) from what :func:`simulate` accepts for the MuJoCo engine
    (:func:`walker_mj.sim.mujoco_sim.mujoco_settings`)."""
    from walker_mj.sim.mujoco_sim import mujoco_settings as read  # imports mujoco: `import walker_mj` does not

    return read(settings)


_IDEAL_SETTINGS = ("rtol", "atol", "t_max_step", "method", "sample_dt")
"""The ideal engine's settings that ``simulate(settings=...)`` may set: the keys of
:data:`walker_mj.sim.robot_engines.IDEAL_SETTINGS` (their one home, with the defaults; named here so that the API
checks them without importing the engines; tests/test_api.py holds the two equal)."""


def _ideal_settings(settings) -> dict:
    """The ideal engine's settings from ``settings`` (None or a mapping), checked by name and value."""
    kw = mapping("settings", settings, _IDEAL_SETTINGS)
    for name, value in kw.items():
        if name == "method" or (name == "sample_dt" and value is None):
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise ArgumentError(f"settings: '{name}' must be a positive finite number, got {value!r}")
    return kw


def _gains(gains):
    """``gains`` as :class:`~walker_mj.control.gains.Gains`: a Gains or a (kp, kd) pair."""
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


def _controller(controller, gait: Gait, gains, torque_limit):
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
        gait: The designed gait: a three-link :class:`Gait` for the seed's walker, else the robot's
            :class:`~walker_mj.gait.robot_gait.RobotGait` (both walk in :func:`simulate`; the file:
            ``gait.save(path)``, a RobotGait's document ``gait.doc``); None: a failed design with no orbit.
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
    robot-generic HZD, exact complex-step Jacobians), what ``walker-mj optimize [--robot]`` runs.

    Args:
        speed: Mean speed [m/s] (None: the problem's, 0.6 for the seed's walker, 0.75 for a described robot).
        robot: None or ``"three-link"``: the seed's walker (``params``) under the seed's constraint set
            (:data:`~walker_mj.gait.seed_design.SEED_PROBLEM`, the shipped gaits' settings); a described robot (a
            name, a description file, a :class:`~walker_mj.robot.RobotDescription`): FROST's problem
            (:class:`~walker_mj.gait.planar_optimize.GaitProblem`'s defaults).
        problem: A :class:`~walker_mj.gait.planar_optimize.GaitProblem` instead of those defaults.
        params: :class:`~walker_mj.params.WalkerParams` of the seed's walker (default: the standard one).
        name: Name of the gait (default ``optimized``).
        robust: The shipped gaits' settings: the seed's walker's default already (refused with a described robot).
        maxiter: SLSQP iteration limit (per run).
        progress: Optional callable(str), given the design's summary when it ends.
        **changes: Any further ``GaitProblem`` fields (e.g. ``torque_max=40``, ``degree=6``).
    """
    # the design loads scipy.optimize and scipy.integrate (about 1 s): on first use, `import walker_mj` stays light
    from walker_mj.gait import planar_optimize as po, seed_design
    from walker_mj.gait.planar_gaitfile import planar_gait_doc
    from walker_mj.gait.robot_gait import RobotGait, check_walkable

    seed = robot is None or (isinstance(robot, str) and robot == THREE_LINK)
    if not seed and (params is not None or robust):
        raise ArgumentError("optimize: params and robust are the seed's walker's (robot=None), not a described robot's")
    if speed is not None:
        if isinstance(speed, bool) or not isinstance(speed, (int, float)) or not math.isfinite(speed) or speed <= 0:
            raise ArgumentError(f"speed must be a positive number [m/s] or None, got {speed!r}")
        changes["speed"] = float(speed)
    mapping("optimize", changes, [f.name for f in dataclasses.fields(po.GaitProblem)])
    base = problem if problem is not None else (seed_design.SEED_PROBLEM if seed else po.GaitProblem())
    try:
        problem = dataclasses.replace(base, **changes)
    except (TypeError, ValueError) as exc:
        raise ArgumentError(f"optimize: {exc}") from None
    params = params or WalkerParams()
    desc = (
        three_link_description(params) if seed else robot if isinstance(robot, RobotDescription) else load_robot(robot)
    )
    check_walkable(desc)
    model = PlanarModel(desc)
    r = po.design(model, problem, maxiter=maxiter)
    if progress is not None:
        progress(po.summary(r, desc.name))
    name, message = str(name) or "optimized", str(r["result"].message)
    try:
        if seed:
            gait = seed_design.designed_gait(model, problem, r, params, name)
        else:
            doc = planar_gait_doc(desc, True, problem, r["x"], r["fine"]["metrics"])
            gait = RobotGait(Path(name), given=desc, doc=doc)
    except ValueError as exc:  # a failed design's last iterate may have no orbit to write
        gait, message = None, f"{message}; no gait: {exc}"
    return DesignResult(gait, bool(r["ok"]), message, r["fine"]["metrics"], r["x"], r["iterations"], r["wall_s"])
