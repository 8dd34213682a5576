"""The engine registry: every way to walk a gait, by name (dm_control's ``SUITE`` is the pattern).

An engine is a runner ``run(gait, steps, *, settings, gains, controller, torque_limit, progress)
-> RunResult``; a walk is one :class:`Request` (robot and gait, steps, start, settings, controller, hook, measure)
that :func:`run` hands to its registered engine.  :func:`walker_mj.simulate`, the command line (``--engine NAME``) and the
studies look engines up here, so a new engine is one module plus one :func:`register` call, or
an installed package's entry point in the group ``walker_mj.engines`` (:mod:`walker_mj.plugins`), read
the first time the engines are looked up.  A contact engine needs only a
:class:`~walker_mj.walk.plant.ContactPlant` factory: :func:`contact_engine` wraps it in the one walking
loop (docs/extending.md shows one, MuJoCo stepped in Python ticks only)::

    from walker_mj import engines
    from walker_mj.sim.mujoco_plant import MujocoPlant
    from walker_mj.sim.mujoco_robot import RobotWalker
    engines.register("mymujoco", engines.contact_engine(lambda gait, settings: MujocoPlant(RobotWalker(gait.plant))))
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, Callable

from walker_mj import plugins
from walker_mj.control import build_controller  # noqa: F401  (re-exported: the engines' controllers)
from walker_mj.exceptions import WalkerError
from walker_mj.gait.robot_gait import as_robot_gait, orbit_reference

# The engines' own modules (sim.robot_engines, sim.mujoco_sim, walk.loop, the MJWarp and compliant engines) import
# mujoco: they load in the runner that walks, so that `import walker_mj` (which imports this registry) loads no
# mujoco before the render command has chosen MuJoCo's GL backend (MUJOCO_GL).

PLUGIN_GROUP = "walker_mj.engines"
"""The entry-point group of installed engines: each names an :class:`Engine` or a runner."""


@dataclasses.dataclass(frozen=True)
class Engine:
    """One registered engine: its ``name`` (``--engine NAME``), its runner ``run`` (the module docstring), whether it
    ``takes_settings`` (MuJoCo's: ``--contact``, ``--timestep``, ...) and a one-line ``doc`` for help texts."""

    name: str
    run: Callable
    takes_settings: bool = False
    doc: str = ""


ENGINES: dict[str, Engine] = {}


def register(name: str, run: Callable, takes_settings: bool = False, doc: str = "") -> Engine:
    """Add (or replace) an engine under ``name``; returns it."""
    if not isinstance(name, str) or not name.isidentifier():
        raise WalkerError(f"engine name must be an identifier, got {name!r}")
    ENGINES[name] = Engine(name, run, takes_settings, doc)
    return ENGINES[name]


def _is_engine(obj) -> str:
    """Why an entry point's object is no engine ("" when it is one)."""
    return "" if isinstance(obj, Engine) or callable(obj) else f"expected an engines.Engine or a runner, got {obj!r}"


def _load_plugins() -> None:
    """Add the installed engines (:data:`PLUGIN_GROUP`) not registered yet, once per process."""
    for name, obj in plugins.load(PLUGIN_GROUP, BUILTIN, _is_engine).items():
        if name.isidentifier() and name not in ENGINES:
            ENGINES[name] = dataclasses.replace(obj, name=name) if isinstance(obj, Engine) else Engine(name, obj)


def get(name: str) -> Engine:
    """The engine called ``name``, else a :class:`WalkerError` naming the known ones."""
    _load_plugins()
    if name not in ENGINES:
        raise WalkerError(f"unknown engine '{name}' (choose from {', '.join(ENGINES)})")
    return ENGINES[name]


def names() -> tuple[str, ...]:
    """The registered engines' names, in registration order (the installed plugins' after the built-ins)."""
    _load_plugins()
    return tuple(ENGINES)


def contact_engine(make_plant: Callable, options: Callable | None = None) -> Callable:
    """A runner walking ``make_plant(gait, settings)`` in the one loop (the gait's orbit as reference).

    ``options(settings)`` gives the loop's :class:`~walker_mj.walk.rules.WalkOptions` (default: the defaults);
    ``start``: a state (q0, dq0) off the designed one (then no orbit is judged), as the built-in engines take it.
    """

    def run(gait, steps, *, settings=None, gains, controller=None, torque_limit=None, progress=None, start=None):
        from walker_mj.walk.loop import walk  # imports mujoco: see the note at the imports

        plant = make_plant(gait, settings)
        ctrl = build_controller(gait, gains, controller, torque_limit)
        q0, dq0 = gait.post_impact_state() if start is None else start
        rules, reference = options(settings) if options else None, orbit_reference(gait) if start is None else None
        return walk(plant, ctrl, q0, dq0, steps, rules, progress=progress, reference=reference)

    return run


@dataclasses.dataclass
class Request:
    """One walk, as a registered engine runs it (:func:`run`).

    Attributes:
        gait: The gait walked (any: :func:`~walker_mj.gait.robot_gait.as_robot_gait`); its plant is the robot.
        steps: Steps to walk.
        engine: The registered engine's name.
        start: A state (q0, dq0) off the designed one (None: the gait's post-impact state, its orbit judged).
        settings: The engine's settings (MuJoCo's, the ideal engine's dict; None: its defaults).
        controller: A built controller or a controller's name (None: the gait's).
        torque_limit: The motor limit [N m] (None: none, or the settings').
        gains: The output gains (None: the gait's ``default_gains``).
        hook: ``hook(walker, n_done, s)`` every control period (a push), contact engines.
        measure: ``measure(*state) -> state`` given to the controller (noise), contact engines.
        options: The loop's :class:`~walker_mj.walk.rules.WalkOptions`, contact engines.
        changes: Settings fields set on top of ``settings`` (a slope), MuJoCo.
    """

    gait: Any
    steps: int
    engine: str = "mujoco"
    start: tuple | None = None
    settings: Any = None
    controller: Any = None
    torque_limit: float | None = None
    gains: Any = None
    hook: Callable | None = None
    measure: Callable | None = None
    options: Any = None
    changes: dict | None = None

    def keywords(self) -> dict:
        """The runner's keywords: the gains and every other field set (an engine takes only what it is given)."""
        extra = ("start", "settings", "controller", "torque_limit", "hook", "measure", "options", "changes")
        kw = {k: getattr(self, k) for k in extra if getattr(self, k) is not None}
        return kw | {"gains": self.gains if self.gains is not None else self.gait.default_gains}


def run(request: Request):
    """Walk ``request`` in its registered engine; returns the engine's :class:`~walker_mj.walk.records.RunResult`."""
    return get(request.engine).run(request.gait, int(request.steps), **request.keywords())


def _run_ideal(gait, steps, *, settings=None, gains, controller=None, torque_limit=None, progress=None, start=None):
    """The ideal engine (:func:`walker_mj.sim.robot_engines.run_ideal`; ``settings``: its rtol, atol, t_max_step,
    method, sample_dt; ``start``: see :class:`Request`)."""
    from walker_mj.sim import robot_engines  # imports mujoco: see the note at the imports

    gait = as_robot_gait(gait)  # any gait: the engines walk a RobotGait
    ctrl = build_controller(gait, gains, controller, torque_limit)
    return robot_engines.run_ideal(gait, steps, ctrl, progress, start=start, settings=settings)


def _run_mujoco(
    gait,
    steps,
    *,
    settings=None,
    gains,
    controller=None,
    torque_limit=None,
    progress=None,
    changes=None,
    options=None,
    start=None,
    hook=None,
    measure=None,
):
    """The MuJoCo engine on the robot's generated MJCF (:func:`walker_mj.sim.robot_engines.run_mujoco`), taking every
    field of a :class:`Request`; a mismatched plant is a description of its own."""
    from walker_mj.sim import robot_engines  # imports mujoco: see the note at the imports
    from walker_mj.sim.mujoco_sim import mujoco_settings

    gait = as_robot_gait(gait)  # any gait: the engines walk a RobotGait
    st, opt = mujoco_settings(settings)
    st = st.replace(**(dict(changes or {}) | ({} if torque_limit is None else {"torque_limit": float(torque_limit)})))
    ctrl = build_controller(gait, gains, controller, st.torque_limit)
    opt = options if options is not None else opt
    return robot_engines.run_mujoco(gait, steps, ctrl, st, opt, progress, hook, start=start, measure=measure)


def _run_drake(gait, steps, *, settings=None, gains, controller=None, torque_limit=None, progress=None, defaults=False):
    """Drake on the robot's generated MJCF, its contact mapped from it (``defaults``: Drake's own,
    ``MultibodyPlantConfig()``; :func:`walker_mj.sim.robot_engines.run_drake`)."""
    from walker_mj.sim import robot_engines  # imports mujoco: see the note at the imports

    if settings is not None:
        raise WalkerError("the drake engine takes its own contact settings (mapped from the MJCF), not MuJoCo's")
    gait = as_robot_gait(gait)  # any gait: the engines walk a RobotGait
    ctrl = build_controller(gait, gains, controller, torque_limit)
    return robot_engines.run_drake(gait, steps, ctrl, progress, defaults=defaults)


def _run_mjwarp(gait, steps, **kw):
    from walker_mj.sim.mjwarp_engine import run  # imports mujoco (and, on use, the [warp] extra)

    return run(gait, steps, **kw)


register("ideal", _run_ideal, doc="the ideal hybrid model (rigid pinned foot, instantaneous impact)")
register("mujoco", _run_mujoco, takes_settings=True, doc="MuJoCo with contacts (the robot's generated MJCF)")
register("drake", _run_drake, doc="Drake with contacts (the [drake] extra), contact mapped from the MJCF")
register(
    "drake_defaults",
    functools.partial(_run_drake, defaults=True),
    doc="Drake at its own defaults (MultibodyPlantConfig(): 1 ms, lagged contact), the MJCF's foot and friction",
)
register("mjwarp", _run_mjwarp, takes_settings=True, doc="MuJoCo Warp (the [warp] extra): the MJCF on a Warp device")


def _run_compliant(gait, steps, *, discrete=False, **kw):
    from walker_mj.sim.compliant_engine import run  # imports mujoco for the compiled model's inputs

    return run(gait, steps, discrete=discrete, **kw)


register(
    "compliant",
    _run_compliant,
    takes_settings=True,
    doc="compliant-contact theory: MuJoCo's documented soft contact on the analytic model (continuous time)",
)
register(
    "compliant_discrete",
    functools.partial(_run_compliant, discrete=True),
    takes_settings=True,
    doc="compliant-contact theory at MuJoCo's timestep (its semi-implicit Euler step)",
)

BUILTIN = tuple(ENGINES)
"""The engines walker_mj ships (a plugin may not take their names)."""
