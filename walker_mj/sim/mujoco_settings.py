"""The MuJoCo side's settings: one object, read from the MJCF, overridable, with presets.

:class:`MujocoSettings` holds every MuJoCo option and contact parameter that decides how close MuJoCo comes to the
ideal hybrid model, plus the control period and the motor torque limit: by default the shipped MJCF's own
(:meth:`MujocoSettings.from_mjcf`: nothing in the MJCF is silently replaced), changed from Python
(:meth:`MujocoSettings.replace`), a JSON file (:meth:`MujocoSettings.from_json`) or a preset (:data:`PRESETS`), all
of them in one order by :func:`resolve`.  They are written into the model in ONE place, the robot's generated MJCF
(:func:`walker_mj.robot.mjcf.robot_xml`); :meth:`MujocoSettings.effective` reports what MuJoCo actually uses (the
contact after its priority/mixing rule, the time constant after its ``refsafe`` clamp, the control period rounded to
whole physics steps, and a warning for every such change).

Units: seconds, metres, newton metres; solref is (time constant [s], damping ratio [-]) or MuJoCo's direct form
(-stiffness [1/s^2], -damping [1/s]); solimp is (dmin, dmax, width [m], midpoint, power).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path

from walker_mj.exceptions import SimulationError
from walker_mj.params import short_repr
from walker_mj.robot.mjcf import model_path
from walker_mj.util.jsonfile import is_finite_number, is_number, read_json

# mujoco is imported inside the functions: the command line reads these names before the
# render command has chosen MuJoCo's OpenGL backend (which must precede ``import mujoco``).
INTEGRATORS = ("euler", "rk4", "implicit", "implicitfast")
"""MuJoCo's integrators by their MJCF names (``mjINT_<NAME>``)."""
CONES = ("pyramidal", "elliptic")
"""MuJoCo's friction cones by their MJCF names (``mjCONE_<NAME>``)."""


def _option_values(opt) -> dict:
    """The options of a model's or spec's option struct that are settings: timestep, integrator and cone by their
    MJCF names (``mjINT_<NAME>``, ``mjCONE_<NAME>``), impratio, noslip_iterations."""
    import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

    inv_int = {int(getattr(mujoco.mjtIntegrator, f"mjINT_{k.upper()}")): k for k in INTEGRATORS}
    inv_cone = {int(getattr(mujoco.mjtCone, f"mjCONE_{k.upper()}")): k for k in CONES}
    return {
        "timestep": float(opt.timestep),
        "integrator": inv_int.get(int(opt.integrator), str(int(opt.integrator))),
        "cone": inv_cone.get(int(opt.cone), str(int(opt.cone))),
        "impratio": float(opt.impratio),
        "noslip_iterations": int(opt.noslip_iterations),
    }


CONTROL_DT_NUMERIC = "control_dt"
"""Name of the MJCF ``<custom><numeric>`` that holds the control period [s]."""
DEFAULT_CONTROL_DT = 1e-3
"""Control period [s] when the MJCF has no ``control_dt`` numeric (1 kHz)."""
MAX_TIMESTEP = 0.01
"""Largest accepted physics timestep [s]."""
MAX_NOSLIP_ITERATIONS = 1000
"""Most noslip iterations (MuJoCo's default is 0, the shipped MJCF's 5; each one is a solver pass per step)."""

SHIPPED = "matched"
"""Name of the shipped MJCF's own settings (the ``matched`` preset): one name everywhere."""

FOOT_GEOMS = ("foot_0", "foot_1")
FLOOR_GEOM = "floor"
MOTORS = ("hip_0_motor", "hip_1_motor")

SLOPE_LIMIT_DEG = 30.0
"""Largest ground slope [deg] a setting may ask for (either way)."""


def _setting(
    default=dataclasses.MISSING,
    *,
    flag: str | None = None,
    kind: str = "positive",
    text: str = "",
    choices: tuple = (),
    bounds: tuple = (0.0, math.inf),
    written: str = "always",
):
    """A :class:`MujocoSettings` field with what its validation, the command line and JSON files need to know of it.

    ``flag``: its single-value command-line flag (None: none here); ``kind``: how its value is checked
    (:data:`_CHECKS`) and its flag's text read (``positive``: in ``(lo, hi]`` of ``bounds``, ``number``: in
    ``[lo, hi]``, ``count``: an integer in ``[lo, hi]``, ``choice``: one of ``choices``, ``floats2``: solref,
    ``floats5``: solimp); ``text``: its help; ``written``: ``always`` or ``nonzero`` (left out of
    :meth:`MujocoSettings.to_dict` at 0, so older files and reports stay as they were).
    """
    meta = {"flag": flag, "kind": kind, "help": text, "choices": tuple(choices), "bounds": bounds, "written": written}
    return dataclasses.field(default=default, metadata=meta)


def _num(name: str, v, meta: dict, strict: bool = True) -> float:
    """``v`` as a float in ``meta``'s bounds, ``(lo, hi]`` (``strict``) or ``[lo, hi]``."""
    lo, hi = meta["bounds"]
    if not is_finite_number(v):
        raise SimulationError(f"setting '{name}' must be a finite number, got {short_repr(v)}")
    if (v <= lo if strict else v < lo) or v > hi:
        rng = f"({lo:g}, {hi:g}]" if strict else f"[{lo:g}, {hi:g}]"
        raise SimulationError(f"setting '{name}' must be in {rng}, got {v!r}")
    return float(v)


def _count(name: str, v, meta: dict) -> int:
    lo, hi = meta["bounds"]
    if not is_number(v) or not lo <= v <= hi or not float(v).is_integer():
        raise SimulationError(f"setting '{name}' must be an integer in [{lo}, {hi}], got {short_repr(v)}")
    return int(v)


def _choice(name: str, v, meta: dict) -> str:
    if v not in meta["choices"]:
        raise SimulationError(f"setting '{name}' must be one of {', '.join(meta['choices'])}, got {v!r}")
    return v


def _tuple(name: str, v, n: int) -> tuple:
    """``v`` as ``n`` finite floats: a list, tuple or array of numbers (no strings, no booleans)."""
    items = list(v) if isinstance(v, (list, tuple)) or hasattr(v, "__array__") else None
    if items is None or len(items) != n or not all(is_finite_number(x) for x in items):
        raise SimulationError(f"setting '{name}' must be {n} finite numbers, got {short_repr(v)}")
    return tuple(float(x) for x in items)


def _solref(name: str, v, meta: dict) -> tuple:
    sr = _tuple(name, v, 2)
    if not (sr[0] > 0 and sr[1] > 0) and not (sr[0] <= 0 and sr[1] <= 0 and sr[0] < 0):
        raise SimulationError(
            f"setting '{name}' must be (time constant > 0, damping ratio > 0) or "
            f"(-stiffness < 0, -damping <= 0), got {v!r}"
        )
    return sr


def _solimp(name: str, v, meta: dict) -> tuple:
    si = _tuple(name, v, 5)
    if not (0.0 < si[0] <= si[1] < 1.0 and si[2] >= 0.0 and 0.0 < si[3] < 1.0 and si[4] >= 1.0):
        raise SimulationError(
            f"setting '{name}' must satisfy 0 < dmin <= dmax < 1, width >= 0, 0 < midpoint < 1, power >= 1, got {v!r}"
        )
    return si


_CHECKS = {
    "positive": _num,
    "number": lambda name, v, meta: _num(name, v, meta, strict=False),
    "count": _count,
    "choice": _choice,
    "floats2": _solref,
    "floats5": _solimp,
}
"""Each field kind's check: ``check(name, value, metadata) -> the value normalised``, or a one-line SimulationError."""


@dataclasses.dataclass(frozen=True)
class MujocoSettings:
    """Every MuJoCo setting the walker's agreement with the ideal model depends on (each field's range is its
    ``bounds``, its unit in its help text).

    Attributes:
        timestep, integrator, cone, impratio, noslip_iterations: MuJoCo's options (``noslip_iterations``:
            post-processing passes removing soft-contact slip).
        solref: Foot contact (time constant [s], damping ratio), both > 0, or the direct form
            (-stiffness [1/s^2], -damping [1/s]), both <= 0; solimp: (dmin, dmax, width [m], midpoint, power).
        friction: Foot sliding friction coefficient [-]; torsional and rolling stay the MJCF's (condim 3 ignores them).
        foot_radius: Foot collision sphere radius [m] (the loader also checks < r/10).
        control_dt: Requested control period [s]; the loop uses whole physics steps (:meth:`control_substeps`).
        torque_limit: Motor torque limit [N m], both hip actuators' ``forcerange`` and ``ctrlrange`` (None: unlimited).
        slope_deg: Ground slope [deg], positive uphill: gravity tilted by it about the y axis (its magnitude kept);
            written to JSON only when not 0.
        name: Where the values came from (a preset's name -- the shipped MJCF's are "matched" --, "file:NAME" for a
            settings file) and, after a "+", the fields changed since (:func:`settings_name`); not part of equality.
    """

    timestep: float = _setting(flag="--timestep", text="physics timestep [s]", bounds=(0.0, MAX_TIMESTEP))
    integrator: str = _setting(
        flag="--integrator", kind="choice", choices=INTEGRATORS, text=f"one of {', '.join(INTEGRATORS)}"
    )
    cone: str = _setting(flag="--cone", kind="choice", choices=CONES, text=f"friction cone: {', '.join(CONES)}")
    impratio: float = _setting(flag="--impratio", text="frictional-to-normal impedance ratio")
    noslip_iterations: int = _setting(
        flag="--noslip", kind="count", text="noslip iterations (0: off)", bounds=(0, MAX_NOSLIP_ITERATIONS)
    )
    solref: tuple = _setting(
        flag="--solref", kind="floats2", text="foot contact solref 'TIMECONST DAMPRATIO' [s, -] (or direct '-K -B')"
    )
    solimp: tuple = _setting(flag="--solimp", kind="floats5", text="foot contact solimp 'DMIN DMAX WIDTH MID POWER'")
    friction: float = _setting(flag="--friction", text="foot sliding friction coefficient")
    foot_radius: float = _setting(flag="--foot-radius", text="foot sphere radius [m]", bounds=(0.0, 0.5))
    control_dt: float = _setting(
        DEFAULT_CONTROL_DT,
        flag="--control-dt",
        text="control period [s] (rounded to whole timesteps; the run states what was used)",
        bounds=(0.0, 0.1),
    )
    torque_limit: float | None = _setting(None, text="motor torque limit [N m] (the common --torque-limit flag)")
    slope_deg: float = _setting(
        0.0,
        kind="number",
        text="ground slope [deg], positive uphill (gravity tilted about the y axis)",
        bounds=(-SLOPE_LIMIT_DEG, SLOPE_LIMIT_DEG),
        written="nonzero",
    )
    name: str = dataclasses.field(default="custom", compare=False)

    def __post_init__(self) -> None:
        for f in SETTING_FIELDS:  # each value checked and normalised by its field's kind (frozen: set once here)
            value = getattr(self, f.name)
            if value is not None or f.default is not None:  # None: only where it is the default (no motor limit)
                object.__setattr__(self, f.name, _CHECKS[f.metadata["kind"]](f.name, value, f.metadata))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mjcf(cls) -> MujocoSettings:
        """The settings written in the shipped MJCF (``models/scene.xml``, the ``matched`` preset): its ``<option>``
        element, the foot geoms (``foot_0``/``foot_1``, after their default classes), the ``control_dt`` custom
        numeric and the hip motors' ``forcerange``.

        Raises:
            SimulationError: the file cannot be read, the feet differ, or a value is invalid.
        """
        import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

        p = model_path(scene=True)
        try:
            spec = mujoco.MjSpec.from_file(str(p))
        except Exception as exc:
            raise SimulationError(f"cannot load '{p}': {exc}") from None
        feet = [spec.geom(n) for n in FOOT_GEOMS]
        if any(f is None for f in feet):
            raise SimulationError(f"the MJCF lacks the foot geoms {', '.join(FOOT_GEOMS)}")
        vals = [
            (float(f.size[0]), tuple(map(float, f.solref)), tuple(map(float, f.solimp)), float(f.friction[0]))
            for f in feet
        ]
        if vals[0] != vals[1]:
            raise SimulationError(
                f"the two foot geoms of the MJCF differ (radius, solref, solimp, friction): {vals[0]} vs {vals[1]}"
            )
        foot = dict(zip(("foot_radius", "solref", "solimp", "friction"), vals[0]))
        num = spec.numeric(CONTROL_DT_NUMERIC)
        control_dt = float(num.data[0]) if num is not None and len(num.data) else DEFAULT_CONTROL_DT
        limit = _spec_torque_limit(spec)
        return cls(**_option_values(spec.option), **foot, control_dt=control_dt, torque_limit=limit, name=SHIPPED)

    @classmethod
    def from_dict(cls, data: dict, base: MujocoSettings | None = None, name: str = "custom") -> MujocoSettings:
        """``base`` (default: the MJCF's settings, or ``data["preset"]``) with the fields of ``data``.

        Raises:
            SimulationError: an unknown field or preset, or an invalid value.
        """
        if not isinstance(data, dict):
            raise SimulationError(f"settings must be a JSON object, got {type(data).__name__}")
        data = {k: v for k, v in data.items() if k != "name"}
        pre = data.pop("preset", None)
        if pre is not None:
            base = preset(pre)
        bad = sorted(set(data) - set(FIELDS))
        if bad:
            raise SimulationError(f"unknown setting '{bad[0]}' (known: {', '.join(FIELDS)})")
        base = base if base is not None else cls.from_mjcf()
        if not data:
            return base
        return dataclasses.replace(base, **data, name=name if name != "custom" else f"{base.name}+custom")

    @classmethod
    def from_json(cls, path: str | Path, base: MujocoSettings | None = None) -> MujocoSettings:
        """Settings from a JSON file (see :meth:`from_dict`), read like a gait file
        (:func:`walker_mj.util.jsonfile.read_json`: a regular file, size and depth capped); errors name the file."""
        p = Path(path)
        data = read_json(p, "settings file", SimulationError)
        try:
            return cls.from_dict(data, base=base, name=f"file:{p.name}")
        except SimulationError as exc:
            raise SimulationError(f"settings file '{p}': {exc}") from None

    def replace(self, name: str | None = None, **changes) -> MujocoSettings:
        """A copy with ``changes`` (validated); renamed ``<name>+field,...`` unless ``name`` is given."""
        if not changes:
            return self
        bad = sorted(set(changes) - set(FIELDS))
        if bad:
            raise SimulationError(f"unknown setting '{bad[0]}' (known: {', '.join(FIELDS)})")
        new = dataclasses.replace(self, **changes)
        moved = [k for k in changes if getattr(new, k) != getattr(self, k)]
        return dataclasses.replace(new, name=name or settings_name(self.name, moved))

    # ------------------------------------------------------------------ views
    def to_dict(self) -> dict:
        """JSON-ready dict of every field (a settings file that reproduces these settings)."""
        out = {
            f.name: getattr(self, f.name)
            for f in SETTING_FIELDS
            if f.metadata["written"] == "always" or getattr(self, f.name)
        }
        out["solref"], out["solimp"] = list(self.solref), list(self.solimp)
        return out | {"name": self.name}

    def changes(self, base: MujocoSettings | None = None) -> dict:
        """Fields that differ from ``base`` (default: the MJCF's settings)."""
        base = base if base is not None else MujocoSettings.from_mjcf()
        a, b = self.to_dict(), base.to_dict()
        return {k: a.get(k, 0.0) for k in FIELDS if a.get(k, 0.0) != b.get(k, 0.0)}

    def text(self) -> str:
        """One line naming every value (for reports)."""
        tl = "none" if self.torque_limit is None else f"{self.torque_limit:g} N m"
        return (
            f"timestep {self.timestep:g} s, {self.integrator}, {self.cone} cone, impratio {self.impratio:g}, "
            f"noslip {self.noslip_iterations}, solref {'/'.join(f'{x:g}' for x in self.solref)}, solimp "
            f"{'/'.join(f'{x:g}' for x in self.solimp)}, friction {self.friction:g}, foot radius "
            f"{1e3 * self.foot_radius:g} mm, control period {1e3 * self.control_dt:g} ms, torque limit {tl}"
            + (f", slope {self.slope_deg:g} deg" if self.slope_deg else "")
        )

    def control_substeps(self) -> tuple[int, float, str]:
        """Physics steps per control period: (n = round(control_dt / timestep), at least 1; the control period used
        [s]; a note where n * timestep differs from the requested period (relative 1e-9), else "")."""
        n = max(1, int(round(self.control_dt / self.timestep)))
        used = n * self.timestep
        note = ""
        if abs(used - self.control_dt) > 1e-9 * self.control_dt:
            note = (
                f"control period {1e3 * self.control_dt:g} ms is not a whole number of {1e3 * self.timestep:g} ms "
                f"timesteps: using {n} step(s) = {1e3 * used:g} ms"
            )
        return n, used, note

    def effective(self, model) -> dict:
        """What MuJoCo uses for the compiled ``model`` (built from these settings), JSON-ready: every option as
        compiled; ``contact`` -- the foot-floor contact after MuJoCo's priority/solmix rule, ``timeconst`` [s] after
        the ``refsafe`` clamp (``timeconst_requested`` before); ``substeps``, ``control_dt`` (used) and
        ``control_dt_requested`` [s]; ``settings`` (this object's dict); ``warnings`` (empty when nothing changed)."""
        import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

        o = model.opt
        contact = foot_floor_contact(model)
        dt = float(o.timestep)
        warnings = []
        sr = contact["solref"]
        refsafe = not (int(o.disableflags) & int(mujoco.mjtDisableBit.mjDSBL_REFSAFE))
        if sr[0] > 0:
            tc = max(sr[0], 2.0 * dt) if refsafe else sr[0]
            contact.update(timeconst_requested=sr[0], timeconst=tc, dampratio=sr[1])
            if tc != sr[0]:
                warnings.append(
                    f"MuJoCo's safety clamp raises the contact time constant from {1e3 * sr[0]:g} ms to "
                    f"2 timesteps = {1e3 * tc:g} ms: a stiffer solref has no effect at this timestep"
                )
        else:
            contact["timeconst_requested"] = contact["timeconst"] = None
            contact["stiffness"], contact["damping"] = -sr[0], -sr[1]
        n, used, note = self.control_substeps()
        if note:
            warnings.append(note)
        return {
            **_option_values(o),
            "contact": contact,
            "substeps": n,
            "control_dt": used,
            "control_dt_requested": self.control_dt,
            "torque_limit": self.torque_limit,
            "foot_radius": _compiled_foot_radius(model, self.foot_radius),
            "settings": self.to_dict(),
            "warnings": warnings,
        }


SETTING_FIELDS: tuple[dataclasses.Field, ...] = tuple(f for f in dataclasses.fields(MujocoSettings) if f.compare)
"""The one field list of the MuJoCo settings (every field but ``name``), with each field's flag and help in
its ``metadata``: :mod:`walker_mj.cli.mujoco_args` makes the flags from it, :meth:`MujocoSettings.from_dict`
and :meth:`MujocoSettings.to_dict` read and write JSON by it, and the study's points may override any of it."""
FIELDS: tuple[str, ...] = tuple(f.name for f in SETTING_FIELDS)
"""The settings' field names, in order."""


def settings_name(name: str, fields) -> str:
    """The one naming rule of settings: ``ROOT+field,field`` (each changed field once, sorted), ``name`` the current
    name (``ROOT`` or ``ROOT+fields``), ``fields`` the ones changed now:
    ``settings_name("mujoco-default+torque_limit", ["torque_limit"])`` is ``"mujoco-default+torque_limit"``."""
    root, _, tail = name.partition("+")
    moved = sorted({f for f in tail.split(",") if f} | set(fields))
    return f"{root}+{','.join(moved)}" if moved else root


def _spec_torque_limit(spec) -> float | None:
    """The hip motors' symmetric force limit [N m] in a spec (None when unlimited)."""
    import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

    lims = []
    for n in MOTORS:
        a = spec.actuator(n)
        if a is None:
            raise SimulationError(f"the MJCF lacks the motor '{n}'")
        lo, hi = float(a.forcerange[0]), float(a.forcerange[1])
        limited = a.forcelimited == mujoco.mjtLimited.mjLIMITED_TRUE or (
            a.forcelimited == mujoco.mjtLimited.mjLIMITED_AUTO and (lo != 0.0 or hi != 0.0)
        )
        if limited and (lo != -hi or hi <= 0):
            raise SimulationError(f"motor '{n}': forcerange {lo:g} {hi:g} is not symmetric (torque_limit needs -L L)")
        lims.append(hi if limited else None)
    if lims[0] != lims[1]:
        raise SimulationError(f"the two hip motors have different force limits: {lims}")
    return lims[0]


def _compiled_foot_radius(model, default: float) -> float:
    """The compiled foot sphere's radius [m] (a described robot's arc foot is its own sphere, whatever the settings'
    ``foot_radius``); ``default`` where the model has no foot geom."""
    import mujoco  # on use, as in MujocoSettings.effective

    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FOOT_GEOMS[0])
    return float(model.geom_size[g, 0]) if g >= 0 else default


def foot_floor_contact(model) -> dict:
    """solref, solimp and friction of a foot-floor contact as MuJoCo combines them (its documented rule: the geom of
    higher ``priority``; at equal priority solref and solimp mixed with weights solmix_1 / (solmix_1 + solmix_2), the
    larger friction)."""
    import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

    foot = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FOOT_GEOMS[0])
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM)
    one = lambda i, src: {  # noqa: E731  (the contact of one geom's parameters)
        "solref": [float(x) for x in model.geom_solref[i]],
        "solimp": [float(x) for x in model.geom_solimp[i]],
        "friction": float(model.geom_friction[i, 0]),
        "source": src,
    }
    if floor < 0 or model.geom_priority[foot] > model.geom_priority[floor]:
        return one(foot, "foot" if floor >= 0 else "foot (no floor in the model)")
    if model.geom_priority[floor] > model.geom_priority[foot]:
        return one(floor, "floor")
    m1, m2 = float(model.geom_solmix[foot]), float(model.geom_solmix[floor])
    w = 0.5 if m1 + m2 <= 0 else m1 / (m1 + m2)
    mix = lambda a: [w * x + (1 - w) * y for x, y in zip(a[foot], a[floor])]  # noqa: E731
    return {
        "solref": mix(model.geom_solref),
        "solimp": mix(model.geom_solimp),
        "friction": float(max(model.geom_friction[foot, 0], model.geom_friction[floor, 0])),
        "source": f"mixed (solmix weight {w:g} on the foot)",
    }


def mujoco_defaults() -> dict:
    """MuJoCo's own defaults, read from a fresh :class:`mujoco.MjSpec` (never copied numbers): the option values
    (:func:`_option_values`) and the default geom's solref, solimp and sliding friction."""
    import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

    spec = mujoco.MjSpec()
    g = spec.default.geom
    return {
        **_option_values(spec.option),
        "solref": tuple(float(x) for x in g.solref),
        "solimp": tuple(float(x) for x in g.solimp),
        "friction": float(g.friction[0]),
    }


MENAGERIE_QUADRUPED = {
    "cone": "elliptic",
    "impratio": 100.0,
    "solimp": (0.015, 1.0 - 1e-4, 0.031, 0.5, 2.0),
    "friction": 0.8,
    "foot_radius": 0.022,
}
"""Foot contact of the MuJoCo Menagerie quadrupeds ``unitree_go2/go2.xml`` and ``anybotics_anymal_c/anymal_c.xml``
(read for this preset): both set ``<option cone="elliptic" impratio="100"/>`` and leave timestep (2 ms), integrator
(Euler) and noslip (0) at MuJoCo's defaults; their foot spheres (priority 1, condim 6) have ``solimp="0.015 1
0.031"`` (midpoint and power default), ``friction="0.8 0.02 0.01"``, MuJoCo's default solref 0.02/1, and radius
0.022 m (Go2; ANYmal C: 0.03 m).  dmax = 1 is held at 0.9999 (MuJoCo clamps solimp to [0.0001, 0.9999] anyway)."""

MENAGERIE_OP3 = {"solref": (0.004, 1.0)}
"""The MuJoCo Menagerie humanoid ``robotis_op3/op3.xml``: every geom ``solref=".004 1"`` (a 4 ms critically damped
contact), everything else at MuJoCo's defaults (its box feet are not spheres: the foot radius stays the MJCF's)."""

_PRESET_CHANGES = {"menagerie-quadruped": MENAGERIE_QUADRUPED, "menagerie-op3": MENAGERIE_OP3}
"""What each Menagerie preset changes on top of MuJoCo's defaults."""

PRESETS = ("matched", "mujoco-default", "menagerie-quadruped", "menagerie-op3")
"""Named presets: ``matched`` -- the shipped MJCF setting, tuned to the ideal model (0.2 ms, implicitfast, pyramidal,
noslip 5, solref 0.5 ms / 6, friction 2, 1 mm foot); ``mujoco-default`` -- every option and contact parameter at
MuJoCo's own default (read from MuJoCo), the foot radius and control period the MJCF's (geometry and controller, not
MuJoCo parameters; the 1 ms control period becomes one 2 ms step, stated by :meth:`MujocoSettings.effective`);
``menagerie-quadruped`` and ``menagerie-op3`` -- MuJoCo's defaults with the foot contact of the Menagerie's Go2 and
ANYmal C (:data:`MENAGERIE_QUADRUPED`) or OP3's solref (:data:`MENAGERIE_OP3`)."""


def preset(name: str) -> MujocoSettings:
    """The named preset (one of :data:`PRESETS`).

    Raises:
        SimulationError: for an unknown name.
    """
    mjcf = MujocoSettings.from_mjcf()
    if name == SHIPPED:
        return mjcf
    if name not in PRESETS:
        raise SimulationError(f"unknown contact preset '{name}' (choose from {', '.join(PRESETS)})")
    base = dataclasses.replace(mjcf, **mujoco_defaults())
    return dataclasses.replace(base, **_PRESET_CHANGES.get(name, {}), name=name)


def default_settings() -> MujocoSettings:
    """The settings used when none are given: the MJCF's own (:meth:`MujocoSettings.from_mjcf`)."""
    return MujocoSettings.from_mjcf()


def resolve(settings=None, *, params=None, file=None, torque_limit: float | None = None, **changes) -> MujocoSettings:
    """The one resolver of MuJoCo settings: every way in (Python, command line, studies, sweeps) ends here.

    Order of precedence, last wins: ``settings`` -- None (the MJCF's own), a preset name, a :class:`MujocoSettings`
    or a mapping of its fields (optionally ``"preset"`` as the base) --, then the JSON settings ``file``, then
    ``changes`` (fields), then the foot: with arc feet (``params.foot_radius > 0``) and no ``foot_radius`` change, the
    foot sphere gets the arc's radius (one number drives every engine), then ``torque_limit`` [N m] when given.
    Changed fields are named by :func:`settings_name`.

    Raises:
        SimulationError: an unknown preset or field, an unreadable file or an invalid value (one line).
    """
    if settings is None:
        base = default_settings()
    elif isinstance(settings, MujocoSettings):
        base = settings
    elif isinstance(settings, str):
        base = preset(settings)
    elif isinstance(settings, Mapping):
        data = {k: v for k, v in settings.items() if k != "name"}
        base = preset(data.pop("preset")) if "preset" in data else default_settings()
        changes = data | changes
    else:
        raise SimulationError(
            f"settings must be a MujocoSettings, a preset name, a mapping of its fields or None, "
            f"got {type(settings).__name__}"
        )
    if file is not None:
        base = MujocoSettings.from_json(file, base=base)
    if params is not None and params.foot_radius > 0 and "foot_radius" not in changes:
        changes["foot_radius"] = params.foot_radius
    if torque_limit is not None:
        changes["torque_limit"] = float(torque_limit)
    return base.replace(**changes)
