"""The Python entry points: load a gait, design one, walk it in either engine.

    import walker_mj
    gait = walker_mj.load_gait("speed-0.80")
    run = walker_mj.simulate(gait, engine="mujoco", steps=20)
    res = walker_mj.optimize(speed=0.7, name="my-gait")
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Callable

from walker_mj.exceptions import GaitError, WalkerError
from walker_mj.gait.gaitfile import Gait, default_gait, seed_gait

ENGINES = ("ideal", "mujoco", "drake")


def library_names() -> list[str]:
    """Names :func:`load_gait` accepts besides a file: ``default``, ``seed`` and the shipped library's."""
    from walker_mj.gait.library import gait_dir

    speeds = sorted(p.stem[len("speed_"):] for p in gait_dir().glob("speed_*.json"))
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

        return Gait.load(gait_dir() / f"speed_{spec[len('speed-'):]}.json")
    path = Path(spec)
    if not path.exists() and path.suffix != ".json":
        raise GaitError(f"unknown gait '{spec}': not a file, and not one of {', '.join(library_names())}")
    return Gait.load(path)


def simulate(gait: str | Path | Gait = "default", engine: str = "ideal", steps: int = 10, settings: Any = None,
             gains=None, controller=None, progress: Callable[[str], None] | None = None,
             torque_limit: float | None = None):
    """Walk a gait from its post-impact state in one engine; returns a :class:`~walker_mj.sim.records.RunResult`.

    Args:
        gait: A :class:`Gait`, a library name or a gait file (see :func:`load_gait`).
        engine: ``"ideal"`` (rigid hybrid model), ``"mujoco"`` (MJCF with contacts) or
            ``"drake"`` (the same robot in Drake, needs the ``[drake]`` extra).
        steps: Number of steps (touchdowns).
        settings: Engine settings: for ``mujoco`` anything :func:`mujoco_settings` takes (a
            preset name, a ``MujocoSettings``, a ``MujocoOptions`` or a mapping of their fields);
            for ``ideal`` a mapping of :func:`~walker_mj.sim.ideal.simulate_ideal`'s keywords
            (``rtol``, ``atol``, ``t_max_step``, ``sample_dt``).
        gains: HZD :class:`~walker_mj.control.gains.Gains` (default ``DEFAULT_GAINS``).
        controller: Any :class:`~walker_mj.control.base.Controller` instead of the gait's HZD one,
            or a controller name (``"fl"``, ``"clf-qp"``: :data:`~walker_mj.control.CONTROLLERS`) built
            for the gait with ``gains`` and ``torque_limit``.
        progress: Optional callable(str), called once per step.
        torque_limit: Motor torque limit [N m] of the gait's HZD controller in every engine
            (MuJoCo: also the actuators' forcerange; None: MuJoCo's settings' limit, else none).
    """
    from walker_mj.control.gains import DEFAULT_GAINS

    g = load_gait(gait)
    if engine not in ENGINES:
        raise WalkerError(f"unknown engine '{engine}' (choose from {', '.join(ENGINES)})")
    gains = DEFAULT_GAINS if gains is None else gains
    q0, dq0 = g.post_impact_state()
    if engine == "ideal":
        from walker_mj.sim.ideal import simulate_ideal

        kw = dict(settings or {})
        ctrl = _controller(g, controller, gains, torque_limit)
        return simulate_ideal(g.model(), ctrl, q0, dq0, steps, progress=progress, **kw)
    if engine == "drake":
        from walker_mj.sim.drake_sim import simulate_drake

        if settings is not None:
            raise WalkerError("the drake engine takes its own contact settings")
        if torque_limit is not None and not isinstance(controller, str):
            raise WalkerError("the drake engine has no torque limit yet (a named controller takes one)")
        ctrl = None if controller is None else _controller(g, controller, gains, torque_limit)
        return simulate_drake(g, steps, kp=gains.kp, kd=gains.kd, progress=progress, controller=ctrl)
    from walker_mj.sim.mujoco_model import MujocoWalker
    from walker_mj.sim.mujoco_sim import OrbitReference, plant_settings, run_mujoco

    st, opt = mujoco_settings(settings)
    st = plant_settings(g.params, st, **({} if torque_limit is None else {"torque_limit": float(torque_limit)}))
    ctrl = _controller(g, controller, gains, st.torque_limit)
    walker = MujocoWalker(g.params, scene=True, settings=st)
    return run_mujoco(walker, ctrl, q0, dq0, steps, opt, progress=progress, reference=OrbitReference.from_gait(g))


def _controller(gait: Gait, controller, gains, torque_limit: float | None):
    """``controller`` itself, or the gait's controller of that name (None: ``"fl"``) with the gains and limit."""
    from walker_mj.control.base import Controller

    if isinstance(controller, Controller):
        return controller
    if controller is not None and not isinstance(controller, str):
        raise TypeError(f"controller must be a Controller or a controller name, got {type(controller).__name__}")
    return gait.controller(gains, torque_limit=torque_limit, kind=controller or "fl")


def mujoco_settings(settings: Any = None):
    """(MujocoSettings, MujocoOptions) from what :func:`simulate` accepts for the MuJoCo engine.

    ``settings``: None (the MJCF's own), a preset name (``"matched"``, ``"mujoco-default"``, ...),
    a :class:`~walker_mj.sim.mujoco_settings.MujocoSettings`, a
    :class:`~walker_mj.sim.mujoco_sim.MujocoOptions`, or a mapping of the fields of either.
    """
    from walker_mj.sim.mujoco_settings import MujocoSettings, default_settings, preset
    from walker_mj.sim.mujoco_sim import MujocoOptions, split_overrides

    if isinstance(settings, MujocoSettings):
        st, opt = settings, MujocoOptions()
    elif isinstance(settings, MujocoOptions):
        st, opt = default_settings(), settings
    elif isinstance(settings, str):
        st, opt = preset(settings), MujocoOptions()
    else:
        set_kw, opt_kw = split_overrides(dict(settings or {}))
        st, opt = default_settings().replace(**set_kw), MujocoOptions(**opt_kw)
    opt.validate()
    return st, opt


def optimize(speed: float | None = None, settings=None, params=None, name: str = "", robust: bool = False,
             maxiter: int = 300, progress: Callable[[str], None] | None = None, **changes):
    """Design a gait (SLSQP on the closed-form zero dynamics); returns an ``OptimizeResult``.

    Args:
        speed: Required average speed [m/s] (None: free).
        settings: A :class:`~walker_mj.gait.constraints.DesignSettings` (default: its defaults, or
            the shipped gaits' ``ROBUST_SETTINGS`` with ``robust=True``).
        params: :class:`~walker_mj.params.WalkerParams` (default: the standard robot).
        name: Name written into the gait.
        maxiter: SLSQP iteration limit.
        progress: Optional callable(str), one line per iteration.
        **changes: Any further ``DesignSettings`` fields (e.g. ``torque_limit=40``).

    ``result.success`` says whether every constraint holds; ``result.gait`` is the gait.
    """
    from walker_mj.gait.constraints import DesignSettings
    from walker_mj.gait.library import ROBUST_SETTINGS
    from walker_mj.gait.optimize import optimize_gait

    base = settings if settings is not None else (ROBUST_SETTINGS if robust else DesignSettings())
    if speed is not None:
        changes["speed"] = float(speed)
    try:
        st = dataclasses.replace(base, **changes)
    except TypeError as exc:
        raise WalkerError(f"optimize: {exc}") from None
    res = optimize_gait(params, st, maxiter=maxiter, progress=progress)
    if name:
        res.gait = dataclasses.replace(res.gait, name=str(name))
    return res


