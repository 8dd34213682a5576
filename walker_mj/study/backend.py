"""The map's one seam to the MuJoCo side: a point of the map -> settings, a walk and an isolated impact.

A *point* is a plain dict (picklable, JSON-ready): ``{"preset": name}`` (default ``matched``, see
:data:`walker_mj.sim.mujoco_settings.PRESETS`) plus overrides of :class:`~walker_mj.sim.mujoco_settings.MujocoSettings`
fields, in SI units::

    timestep [s], solref (time constant [s], damping ratio), cone, friction,
    foot_radius [m], integrator, impratio, noslip_iterations, solimp, control_dt [s]

Everything else stays at the preset's value.  :func:`effective_of` states what MuJoCo actually runs, from
:meth:`MujocoSettings.effective`: solref's time constant after MuJoCo's safety clamp (``timeconst >= 2 timestep``
unless ``refsafe`` is disabled) and the control period actually used (a whole number of physics steps).
"""

from __future__ import annotations

from walker_mj import engines
from walker_mj.exceptions import WalkerError
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_settings import FIELDS, PRESETS, MujocoSettings, preset, resolve
from walker_mj.walk.rules import WalkOptions

OVERRIDE_KEYS = tuple(f for f in FIELDS if f != "torque_limit")
"""Keys a point may override (SI units): every MuJoCo setting but the motor limit, which the map leaves to
the gait's controller."""


def presets() -> dict[str, dict]:
    """Every named preset as the fields it changes against the MJCF (``matched``: none)."""
    mjcf = MujocoSettings.from_mjcf()
    return {name: preset(name).changes(mjcf) for name in PRESETS}


def settings(point: dict) -> MujocoSettings:
    """The :class:`MujocoSettings` of a point (its preset with its overrides)."""
    name = point.get("preset", "matched")
    if name not in PRESETS:
        raise WalkerError(f"unknown preset {name!r} (known: {', '.join(PRESETS)})")
    bad = sorted(set(point) - {"preset", *OVERRIDE_KEYS})
    if bad:
        raise WalkerError(f"unknown map setting {bad[0]!r}")
    return resolve(point)


def robot_walker(point: dict, robot) -> RobotWalker:
    """A fresh :class:`RobotWalker` of ``robot`` (a description) at ``point``."""
    return RobotWalker(robot, settings(point))


def effective_of(w) -> dict:
    """What MuJoCo runs in walker ``w`` (a :class:`RobotWalker` at a point; flat, JSON-ready).

    Keys: every option as compiled (timestep, integrator, cone, impratio, noslip_iterations), the foot-floor contact's
    ``solref``, ``solimp``, ``friction`` (after MuJoCo's priority rule), ``foot_radius`` [m], ``timeconst_requested``
    and ``timeconst_effective`` [s] (after the clamp), ``clamped``, ``dampratio``, ``control_dt`` [s] (used),
    ``substeps``, ``control_dt_rounded`` and MuJoCo-side ``warnings``.
    """
    e = w.effective
    c = e["contact"]
    tc_req, tc = c.get("timeconst_requested"), c.get("timeconst")
    return {k: e[k] for k in ("timestep", "integrator", "cone", "impratio", "noslip_iterations")} | {
        "solref": list(c["solref"]),
        "solimp": list(c["solimp"]),
        "friction": c["friction"],
        "foot_radius": e["foot_radius"],
        "timeconst_requested": tc_req,
        "timeconst_effective": tc,
        "clamped": bool(tc_req is not None and tc != tc_req),
        "dampratio": c.get("dampratio"),
        "control_dt": e["control_dt"],
        "substeps": e["substeps"],
        "control_dt_rounded": abs(e["control_dt"] - e["control_dt_requested"]) > 1e-9 * e["control_dt_requested"],
        "warnings": list(e["warnings"]),
    }


def walk(gait, point: dict, n_steps: int):
    """Walk ``gait`` (a :class:`~walker_mj.gait.robot_gait.RobotGait`) for ``n_steps`` in MuJoCo at ``point``: the
    request the registered engine runs, from its post-impact state at its own gains and controller defaults
    (trajectory kept)."""
    return engines.run(engines.Request(gait, n_steps, settings=settings(point), options=WalkOptions(record_traj=True)))
