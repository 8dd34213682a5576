"""The engine registry: every way to walk a gait, by name (dm_control's ``SUITE`` is the pattern).

An engine is a runner ``run(gait, steps, *, settings, gains, controller, torque_limit, progress)
-> RunResult``.  :func:`walker_mj.simulate`, the command line (``--engine NAME``) and the
studies look engines up here, so a new engine is one module plus one :func:`register` call.
A contact engine needs only a :class:`~walker_mj.walk.plant.ContactPlant` factory:
:func:`contact_engine` wraps it in the one walking loop::

    from walker_mj import engines
    engines.register("myengine", engines.contact_engine(lambda gait, settings: MyPlant(gait.params)))
"""

from __future__ import annotations

import dataclasses
from typing import Callable

from walker_mj.control import build_controller  # noqa: F401  (re-exported: the engines' controllers)
from walker_mj.exceptions import WalkerError


@dataclasses.dataclass(frozen=True)
class Engine:
    """One registered engine.

    Attributes:
        name: Its name (``--engine NAME``).
        run: The runner (see the module docstring).
        takes_settings: Whether it takes MuJoCo settings (``--contact``, ``--timestep``, ...).
        doc: One line for help texts.
    """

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


def unregister(name: str) -> None:
    """Remove an engine (tests register toy engines and remove them again)."""
    ENGINES.pop(name, None)


def get(name: str) -> Engine:
    """The engine called ``name``, else a :class:`WalkerError` naming the known ones."""
    if name not in ENGINES:
        raise WalkerError(f"unknown engine '{name}' (choose from {', '.join(ENGINES)})")
    return ENGINES[name]


def names() -> tuple[str, ...]:
    """The registered engines' names, in registration order."""
    return tuple(ENGINES)


def contact_engine(make_plant: Callable, options: Callable | None = None) -> Callable:
    """A runner walking ``make_plant(gait, settings)`` in the one loop (the gait's orbit as reference).

    ``options(settings)`` gives the loop's :class:`~walker_mj.walk.rules.WalkOptions` (default: the defaults).
    """

    def run(gait, steps, *, settings=None, gains, controller=None, torque_limit=None, progress=None):
        from walker_mj.walk.loop import walk
        from walker_mj.walk.rules import OrbitReference

        plant = make_plant(gait, settings)
        ctrl = build_controller(gait, gains, controller, torque_limit)
        q0, dq0 = gait.post_impact_state()
        return walk(
            plant,
            ctrl,
            q0,
            dq0,
            steps,
            options(settings) if options else None,
            progress=progress,
            reference=OrbitReference.from_gait(gait),
        )

    return run


def described(gait) -> bool:
    """Whether ``gait`` is a described robot's (:class:`~walker_mj.gait.robot_gait.RobotGait`), walked by
    :mod:`walker_mj.sim.robot_engines`, rather than a three-link :class:`~walker_mj.gait.gaitfile.Gait`."""
    from walker_mj.gait.robot_gait import RobotGait  # engines import lazily: the registry loads nothing it does not run

    return isinstance(gait, RobotGait)


def _run_ideal(gait, steps, *, settings=None, gains, controller=None, torque_limit=None, progress=None):
    if described(gait):
        from walker_mj.control.planar import PlanarHZDController
        from walker_mj.sim import robot_engines

        robot_engines.refuse_settings("ideal", settings)
        ctrl = build_controller(gait, gains, controller, torque_limit)
        if not isinstance(ctrl, PlanarHZDController) or ctrl.torque_limit is not None:
            raise WalkerError("controller: the ideal engine of a described robot runs the gait's HZD law, unlimited")
        return robot_engines.run_ideal(gait, steps, ctrl, progress)
    from walker_mj.sim.ideal import simulate_ideal
    from walker_mj.sim.outcome import OrbitReference

    ctrl = build_controller(gait, gains, controller, torque_limit)
    q0, dq0 = gait.post_impact_state()
    kw = {"reference": OrbitReference.from_gait(gait)} | dict(settings or {})
    return simulate_ideal(gait.model(), ctrl, q0, dq0, steps, progress=progress, **kw)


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
    params=None,
    options=None,
    start=None,
    hook=None,
    measure=None,
    controller_options=None,
):
    """The MuJoCo engine; besides the runner's keywords (the module docstring) the front doors of the
    studies may give :func:`~walker_mj.sim.mujoco_sim.mujoco_setup`'s ``changes``, ``params``, ``options`` and ``controller_options``, a ``start``
    state (q0, dq0) (then no orbit is judged: the walk starts off the designed one) and the loop's ``hook``
    and ``measure`` (:func:`walker_mj.walk.loop.walk`)."""
    from walker_mj.sim.mujoco_sim import mujoco_setup, run_mujoco  # imports mujoco: `import walker_mj` does not
    from walker_mj.walk.rules import OrbitReference

    if described(gait):
        from walker_mj.sim import robot_engines
        from walker_mj.sim.mujoco_sim import mujoco_settings

        if any(v is not None for v in (changes, params, start, measure, controller_options)):
            raise WalkerError(
                "a described robot's MuJoCo walk takes settings, gains, a controller, a torque "
                "limit and a hook only (no other study keywords yet)"
            )
        st, opt = mujoco_settings(settings)
        st = st.replace(**({} if torque_limit is None else {"torque_limit": float(torque_limit)}))
        return robot_engines.run_mujoco(
            gait,
            steps,
            build_controller(gait, gains, controller, st.torque_limit),
            st,
            options if options is not None else opt,
            progress,
            hook,
        )
    walker, opt, ctrl = mujoco_setup(
        gait,
        settings,
        changes=changes,
        gains=gains,
        controller=controller,
        torque_limit=torque_limit,
        params=params,
        options=options,
        controller_options=controller_options,
    )
    if start is None:
        q0, dq0 = gait.post_impact_state()
        reference = OrbitReference.from_gait(gait)
    else:
        (q0, dq0), reference = start, None
    return run_mujoco(
        walker, ctrl, q0, dq0, steps, opt, progress=progress, hook=hook, measure=measure, reference=reference
    )


def _run_drake(gait, steps, *, settings=None, gains, controller=None, torque_limit=None, progress=None):
    from walker_mj.sim.drake_sim import simulate_drake

    if settings is not None:
        raise WalkerError("the drake engine takes its own contact settings (mapped from the MJCF), not MuJoCo's")
    if described(gait):
        from walker_mj.sim import robot_engines

        return robot_engines.run_drake(gait, steps, build_controller(gait, gains, controller, torque_limit), progress)
    return simulate_drake(
        gait, steps, progress=progress, controller=build_controller(gait, gains, controller, torque_limit)
    )


def _run_mjwarp(gait, steps, **kw):
    from walker_mj.sim.mjwarp_engine import run  # imports mujoco (and, on use, the [warp] extra)

    return run(gait, steps, **kw)


register("ideal", _run_ideal, doc="the ideal hybrid model (rigid pinned foot, instantaneous impact)")
register("mujoco", _run_mujoco, takes_settings=True, doc="MuJoCo with contacts (the shipped MJCF)")
register("drake", _run_drake, doc="Drake with contacts (the [drake] extra), contact mapped from the MJCF")
register("mjwarp", _run_mjwarp, takes_settings=True, doc="MuJoCo Warp (the [warp] extra): the MJCF on a Warp device")
