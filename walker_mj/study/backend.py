"""The map's one seam to the MuJoCo side: a point of the map -> a walk and an isolated impact.

A *point* is a plain dict (picklable, JSON-ready): ``{"preset": name}`` plus overrides
of the MuJoCo settings, in SI units::

    timestep [s], solref (time constant [s], damping ratio), cone, friction,
    foot_radius [m], integrator, impratio, noslip_iterations, solimp

Everything else stays at the preset's value.  This module is the only place of the
study that knows how the MuJoCo settings are applied; it also states the *effective*
settings of a point, in particular solref's time constant after MuJoCo's safety clamp
(``timeconst >= 2 timestep`` unless the ``refsafe`` flag is disabled) and the control
period actually used (a whole number of physics steps).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from walker_mj.exceptions import WalkerError

OVERRIDE_KEYS = ("timestep", "integrator", "solref", "solimp", "cone", "impratio", "noslip_iterations",
                 "friction", "foot_radius")
"""Keys a point may override (SI units)."""

CONTROL_DT = 1e-3
"""The controller's period when the timestep divides it [s]; otherwise the nearest whole
number of physics steps (at least one) is used and the point says so."""


def _mujoco_defaults() -> dict:
    """MuJoCo's own option and geom defaults, read from an empty :class:`mujoco.MjSpec`."""
    spec = mujoco.MjSpec()
    geom = spec.default.geom
    integ = {int(v): k for k, v in (("euler", mujoco.mjtIntegrator.mjINT_EULER),
                                    ("rk4", mujoco.mjtIntegrator.mjINT_RK4),
                                    ("implicit", mujoco.mjtIntegrator.mjINT_IMPLICIT),
                                    ("implicitfast", mujoco.mjtIntegrator.mjINT_IMPLICITFAST))}
    cone = "elliptic" if int(spec.option.cone) == int(mujoco.mjtCone.mjCONE_ELLIPTIC) else "pyramidal"
    return {"timestep": float(spec.option.timestep), "integrator": integ[int(spec.option.integrator)],
            "cone": cone, "impratio": float(spec.option.impratio),
            "noslip_iterations": int(spec.option.noslip_iterations),
            "solref": [float(x) for x in geom.solref], "solimp": [float(x) for x in geom.solimp],
            "friction": float(geom.friction[0])}


MUJOCO_DEFAULT_FOOT = 0.02
"""Foot radius of the ``mujoco-default`` preset [m]: MuJoCo has no default foot; 2 cm is the
size of the spheres typical MJCF walkers use (the issue's measurement)."""


def presets() -> dict[str, dict]:
    """Named presets as override dicts: ``matched`` (the shipped MJCF) and ``mujoco-default``."""
    md = _mujoco_defaults()
    md["foot_radius"] = MUJOCO_DEFAULT_FOOT
    return {"matched": {}, "mujoco-default": md}


def resolve(point: dict) -> dict:
    """The overrides of ``point`` on top of its preset (lists for tuples)."""
    table = presets()
    name = point.get("preset", "matched")
    if name not in table:
        raise WalkerError(f"unknown preset {name!r} (known: {', '.join(table)})")
    out = dict(table[name])
    for k, v in point.items():
        if k == "preset":
            continue
        if k not in OVERRIDE_KEYS:
            raise WalkerError(f"unknown map setting {k!r}")
        out[k] = list(v) if isinstance(v, (tuple, list)) else v
    return out


def _contact_settings(over: dict):
    from walker_mj.compare.impact import ContactSettings

    kw = {k: (tuple(v) if isinstance(v, list) else v) for k, v in over.items()}
    return ContactSettings(**kw)


def effective(point: dict, params=None) -> dict:
    """The settings MuJoCo actually runs at this point.

    Returns a dict: every contact option as compiled, ``timeconst_requested`` and
    ``timeconst_effective`` [s] (after MuJoCo's clamp to 2 timesteps), ``clamped``,
    ``dampratio``, ``control_dt`` [s], ``substeps`` and ``control_dt_rounded``.
    """
    from walker_mj.compare.impact import CONES, INTEGRATORS

    w = _contact_settings(resolve(point)).walker(params)
    m = w.model
    g = w.foot_geom[0]
    dt = float(m.opt.timestep)
    tc, dr = (float(x) for x in m.geom_solref[g])
    refsafe = not (int(m.opt.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_REFSAFE))
    tc_eff = max(tc, 2.0 * dt) if (tc > 0 and refsafe) else tc
    nsub = max(1, int(round(CONTROL_DT / dt)))
    inv_i = {int(v): k for k, v in INTEGRATORS.items()}
    inv_c = {int(v): k for k, v in CONES.items()}
    return {"timestep": dt, "integrator": inv_i[int(m.opt.integrator)], "cone": inv_c[int(m.opt.cone)],
            "impratio": float(m.opt.impratio), "noslip_iterations": int(m.opt.noslip_iterations),
            "solref": [tc, dr], "solimp": [float(x) for x in m.geom_solimp[g]],
            "friction": float(m.geom_friction[g, 0]), "foot_radius": float(w.foot_radius),
            "timeconst_requested": tc, "timeconst_effective": tc_eff, "dampratio": dr,
            "clamped": bool(tc > 0 and tc_eff != tc), "control_dt": nsub * dt, "substeps": nsub,
            "control_dt_rounded": bool(abs(nsub * dt - CONTROL_DT) > 1e-9 * CONTROL_DT)}


def walk(gait, point: dict, n_steps: int):
    """Walk ``gait`` for ``n_steps`` in MuJoCo at ``point`` (trajectory kept); a RunResult."""
    from walker_mj.compare.closed_loop import run_mujoco_gait

    over = resolve(point)
    eff = effective(point, gait.params)
    return run_mujoco_gait(gait, n_steps, _contact_settings(over), record_traj=True, control_dt=eff["control_dt"])


def impact(gait, point: dict, window: float = 0.08):
    """The isolated impact from the gait's ideal pre-impact state at ``point`` (an ImpactResult)."""
    from walker_mj.compare.impact import gait_impact

    return gait_impact(gait, _contact_settings(resolve(point)), window=window)
