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

from walker_mj import engines
from walker_mj.exceptions import GaitError, WalkerError
from walker_mj.gait.gaitfile import Gait, default_gait, seed_gait

ENGINES = engines.names()
"""The built-in engines (the registry :mod:`walker_mj.engines` holds any added since)."""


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
        engine: A registered engine (:mod:`walker_mj.engines`): ``"ideal"`` (rigid hybrid model),
            ``"mujoco"`` (MJCF with contacts), ``"drake"`` (the same robot in Drake, needs the
            ``[drake]`` extra) or one you registered.
        steps: Number of steps (touchdowns).
        settings: Engine settings: for ``mujoco`` anything :func:`mujoco_settings` takes (a
            preset name, a ``MujocoSettings``, a ``MujocoOptions`` or a mapping of their fields);
            for ``ideal`` a mapping of :func:`~walker_mj.sim.ideal.simulate_ideal`'s keywords
            (``rtol``, ``atol``, ``t_max_step``, ``sample_dt``).
        gains: HZD :class:`~walker_mj.control.gains.Gains` (default ``DEFAULT_GAINS``).
        controller: Any :class:`~walker_mj.control.base.Controller` instead of the gait's HZD one.
        progress: Optional callable(str), called once per step.
        torque_limit: Motor torque limit [N m] of the gait's HZD controller in every engine
            (MuJoCo: also the actuators' forcerange; None: MuJoCo's settings' limit, else none).
    """
    from walker_mj.control.gains import DEFAULT_GAINS

    g = load_gait(gait)
    runner = engines.get(engine)
    gains = DEFAULT_GAINS if gains is None else gains
    return runner.run(g, steps, settings=settings, gains=gains, controller=controller, torque_limit=torque_limit,
                      progress=progress)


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


