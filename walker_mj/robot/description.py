"""A planar biped as data: the validated robot description and its JSON format.

The family: a torso and two identical legs of N rigid links each, hinged at one hip point, every joint in the
sagittal plane, point or arc feet.  A description holds:

* ``torso``: a :class:`Link` whose ``com`` is measured from the hip towards the torso's top (``length``: drawn only);
* ``leg``: N links from the hip down (femur, tibia, ...), ``com`` measured from the link's proximal joint towards
  its distal end;
* ``joints``: N hinges, ``joints[k]`` between ``leg[k]`` and its parent (the torso for k = 0), each with a gear
  ratio, a rotor inertia (reflected: :attr:`Joint.armature`) and optional limits on the joint angle ``psi`` = child
  angle - parent angle, counter-clockwise seen from -y, 0 = the leg straight below an upright torso (MuJoCo's);
* ``foot``: ``point`` or ``arc`` (radius rho, centred on the last link's axis at ``length - rho`` from its proximal
  joint); ``gravity``.

Every number in the JSON file is ``{"value": x, "source": "where it comes from"}``; units are SI and the file says
so (``"units"``).  docs/robots.md documents the format.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Mapping
import json

from walker_mj import plugins
from walker_mj.exceptions import ParamsError, RobotError
from walker_mj.params import WalkerParams, real_number
from walker_mj.util.atomic import atomic_write_text
from walker_mj.util.jsonfile import read_json

UNITS = {"length": "m", "mass": "kg", "inertia": "kg m^2", "angle": "rad", "gravity": "m/s^2"}
"""The units every description uses (the file must state exactly these)."""

_LINK_KEYS = ("mass", "length", "com", "inertia")
_JOINT_KEYS = ("gear", "rotor_inertia", "lower", "upper")
_TOP_KEYS = ("name", "description", "units", "gravity", "torso", "leg", "joints", "foot")


@dataclasses.dataclass(frozen=True)
class Link:
    """One rigid link: ``name`` (unique in the robot), ``mass`` [kg] > 0, ``length`` [m] > 0 (proximal to distal
    joint; torso: hip to its top), ``com`` [m] along its axis from its proximal joint, ``inertia`` [kg m^2] >= 0 about
    the centre of mass, normal to the plane."""

    name: str
    mass: float
    length: float
    com: float
    inertia: float

    def __post_init__(self) -> None:
        _as_floats(self, _LINK_KEYS)


@dataclasses.dataclass(frozen=True)
class Joint:
    """One actuated hinge of a leg: ``name`` ("hip", "knee", ...), ``gear`` > 0 (motor turns per joint turn),
    ``rotor_inertia`` [kg m^2] >= 0 about the motor's own axis, ``lower``, ``upper``: limits on psi [rad] (None: none)."""

    name: str
    gear: float
    rotor_inertia: float
    lower: float | None
    upper: float | None

    def __post_init__(self) -> None:
        _as_floats(self, _JOINT_KEYS, optional=("lower", "upper"))

    @property
    def armature(self) -> float:
        """Reflected rotor inertia gear^2 * rotor_inertia [kg m^2] on the joint angle."""
        return self.gear**2 * self.rotor_inertia


@dataclasses.dataclass(frozen=True)
class Foot:
    """The foot at the end of each leg: ``kind`` "point" or "arc" with ``radius`` [m]."""

    kind: str = "point"
    radius: float = 0.0

    def __post_init__(self) -> None:
        _as_floats(self, ("radius",))


@dataclasses.dataclass(frozen=True)
class RobotDescription:
    """A validated planar biped (see the module docstring); ``sources`` maps each value's key to its source."""

    name: str
    torso: Link
    leg: tuple[Link, ...]
    joints: tuple[Joint, ...]
    foot: Foot
    gravity: float
    description: str = ""
    sources: Mapping[str, str] = dataclasses.field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        _as_floats(self, ("gravity",))
        _check_robot(self)

    @property
    def n_links(self) -> int:
        """Links per leg N."""
        return len(self.leg)

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return self.torso.mass + 2.0 * sum(link.mass for link in self.leg)

    @property
    def leg_length(self) -> float:
        """Hip to foot with the leg straight [m]."""
        return sum(link.length for link in self.leg)

    def to_dict(self) -> dict[str, Any]:
        """The JSON form (every number with its source)."""

        def val(key: str, value: float | None) -> dict[str, Any]:
            return {"value": value, "source": self.sources.get(key, "")}

        def entry(prefix: str, obj: Link | Joint, keys: tuple[str, ...] = _LINK_KEYS) -> dict[str, Any]:
            return {"name": obj.name, **{k: val(f"{prefix}.{k}", getattr(obj, k)) for k in keys}}

        foot: dict[str, Any] = {"type": self.foot.kind, "source": self.sources.get("foot.type", "")}
        if self.foot.kind == "arc":
            foot["radius"] = val("foot.radius", self.foot.radius)
        return {
            "name": self.name,
            "description": self.description,
            "units": dict(UNITS),
            "gravity": val("gravity", self.gravity),
            "torso": entry("torso", self.torso),
            "leg": [entry(f"leg[{i}]", ln) for i, ln in enumerate(self.leg)],
            "joints": [entry(f"joints[{i}]", j, _JOINT_KEYS) for i, j in enumerate(self.joints)],
            "foot": foot,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "RobotDescription":
        """Build and validate a description from its JSON form.

        Raises:
            RobotError: naming the first offending field.
        """
        _require_object(data, "robot description")
        _no_unknown(data, _TOP_KEYS, "robot description")
        for key in ("name", "units", "gravity", "torso", "leg", "joints", "foot"):
            if key not in data:
                raise RobotError(f"robot description: missing '{key}'")
        if data["units"] != UNITS:
            raise RobotError(f"robot description: 'units' must be exactly {UNITS} (SI), got {data['units']!r}")
        sources: dict[str, str] = {}
        reader = _Reader(sources)
        legs, joints = data["leg"], data["joints"]
        for key, seq in (("leg", legs), ("joints", joints)):
            if not isinstance(seq, list) or not seq:
                raise RobotError(f"robot description: '{key}' must be a non-empty list")
        return cls(
            name=_name(data["name"], "name"),
            description=str(data.get("description", "")),
            gravity=reader.number(data["gravity"], "gravity"),
            torso=reader.link(data["torso"], "torso"),
            leg=tuple(reader.link(ln, f"leg[{i}]") for i, ln in enumerate(legs)),
            joints=tuple(reader.joint(j, f"joints[{i}]") for i, j in enumerate(joints)),
            foot=reader.foot(data["foot"]),
            sources=sources,
        )

    def to_json(self) -> str:
        """The JSON text of :meth:`to_dict`."""
        return json.dumps(self.to_dict(), indent=2) + "\n"

    def save(self, path: str | Path) -> Path:
        """Write :meth:`to_json` to ``path`` (atomically); return the path."""
        return atomic_write_text(path, self.to_json())

    @classmethod
    def from_json(cls, path: str | Path) -> "RobotDescription":
        """Load a description file, or a three-link parameter file (:class:`WalkerParams` JSON, ``r``, ``l``, ...: its
        :func:`three_link_description`); errors name the file and the field."""
        data = read_json(path, "robot description", RobotError)
        try:
            if isinstance(data, Mapping) and "r" in data and "torso" not in data:
                return three_link_description(WalkerParams.from_dict(data))
            return cls.from_dict(data)
        except (RobotError, ParamsError) as exc:
            raise RobotError(f"robot description '{path}': {exc}") from None


class _Reader:
    """Reads the ``{"value", "source"}`` objects of a description, recording the sources."""

    def __init__(self, sources: dict[str, str]) -> None:
        self.sources = sources

    def number(self, obj: Any, key: str, optional: bool = False) -> float | None:
        _require_object(obj, f"'{key}'")
        _no_unknown(obj, ("value", "source"), f"'{key}'")
        self._source(obj, key, key, "value")
        if "value" not in obj:
            raise RobotError(f"'{key}' has no 'value'")
        if obj["value"] is None and optional:
            return None
        return real_number(obj["value"], f"'{key}'", RobotError)

    def _source(self, obj: Mapping[str, Any], what: str, key: str, of: str) -> None:
        """Record ``obj``'s source under ``key`` (RobotError naming ``what`` without a non-empty one)."""
        source = obj.get("source")
        if not isinstance(source, str) or not source.strip():
            raise RobotError(f"'{what}' needs a non-empty 'source' naming where its {of} comes from")
        self.sources[key] = source

    def _named(self, obj: Any, key: str, keys: tuple[str, ...]) -> str:
        """Check a link or joint object's keys; return its name."""
        _require_object(obj, f"'{key}'")
        _no_unknown(obj, ("name",) + keys, f"'{key}'")
        missing = [k for k in ("name",) + keys if k not in obj]
        if missing:
            raise RobotError(f"'{key}' is missing '{missing[0]}'")
        return _name(obj["name"], f"{key}.name")

    def link(self, obj: Any, key: str) -> Link:
        name = self._named(obj, key, _LINK_KEYS)
        return Link(name, *(self.number(obj[k], f"{key}.{k}") for k in _LINK_KEYS))

    def joint(self, obj: Any, key: str) -> Joint:
        name = self._named(obj, key, _JOINT_KEYS)
        return Joint(name, *(self.number(obj[k], f"{key}.{k}", optional=k in ("lower", "upper")) for k in _JOINT_KEYS))

    def foot(self, obj: Any) -> Foot:
        _require_object(obj, "'foot'")
        kind = obj.get("type")
        self._source(obj, "foot", "foot.type", "type")
        if kind == "point":
            _no_unknown(obj, ("type", "source"), "'foot'")
            return Foot("point", 0.0)
        if kind == "arc":
            _no_unknown(obj, ("type", "source", "radius"), "'foot'")
            if "radius" not in obj:
                raise RobotError("'foot' of type arc is missing 'radius'")
            return Foot("arc", self.number(obj["radius"], "foot.radius"))
        raise RobotError(f'\'foot.type\' must be "point" or "arc", got {kind!r}')


def _as_floats(obj: Any, keys: tuple[str, ...], optional: tuple[str, ...] = ()) -> None:
    """Store the numeric fields of a frozen dataclass as floats (RobotError naming a non-number)."""
    for key in keys:
        value = getattr(obj, key)
        if value is None and key in optional:
            continue
        object.__setattr__(
            obj, key, real_number(value, f"'{getattr(obj, 'name', type(obj).__name__)}.{key}'", RobotError)
        )


def _require_object(obj: Any, what: str) -> None:
    if not isinstance(obj, Mapping):
        raise RobotError(f"{what} must be a JSON object, got {type(obj).__name__}")


def _no_unknown(obj: Mapping[str, Any], allowed: tuple[str, ...], what: str) -> None:
    unknown = sorted(set(obj) - set(allowed))
    if unknown:
        raise RobotError(f"{what}: unknown key '{unknown[0]}' (expected {', '.join(allowed)})")


def _name(value: Any, key: str) -> str:
    if not isinstance(value, str) or not value.isidentifier():
        raise RobotError(f"'{key}' must be a name of letters, digits and underscores, got {value!r}")
    return value


def _check_robot(robot: RobotDescription) -> None:
    """Physical validity of a description (raises RobotError naming the field)."""
    if not robot.leg or len(robot.joints) != len(robot.leg):
        raise RobotError(f"a leg of {len(robot.leg)} links needs as many joints, got {len(robot.joints)}")
    names = [robot.torso.name] + [ln.name for ln in robot.leg]
    if len(set(names)) != len(names) or len({j.name for j in robot.joints}) != len(robot.joints):
        raise RobotError("link names and joint names must be unique")
    _positive(robot.gravity, "gravity")
    for key, link in [("torso", robot.torso)] + [(f"leg[{i}]", ln) for i, ln in enumerate(robot.leg)]:
        _positive(link.mass, f"{key}.mass")
        _positive(link.length, f"{key}.length")
        if link.inertia < 0:
            raise RobotError(f"'{key}.inertia' must be >= 0, got {link.inertia!r}")
        if key != "torso" and not 0.0 <= link.com <= link.length:
            raise RobotError(f"'{key}.com' must be in [0, length] = [0, {link.length}], got {link.com!r}")
    for i, joint in enumerate(robot.joints):
        _positive(joint.gear, f"joints[{i}].gear")
        if joint.rotor_inertia < 0:
            raise RobotError(f"'joints[{i}].rotor_inertia' must be >= 0, got {joint.rotor_inertia!r}")
        if joint.lower is not None and joint.upper is not None and not joint.lower < joint.upper:
            raise RobotError(f"'joints[{i}]': lower limit {joint.lower} must be below upper limit {joint.upper}")
    if robot.foot.kind not in ("point", "arc"):
        raise RobotError(f'\'foot.type\' must be "point" or "arc", got {robot.foot.kind!r}')
    if robot.foot.kind == "arc" and not 0.0 < robot.foot.radius < robot.leg[-1].length:
        raise RobotError(
            f"'foot.radius' must be in (0, {robot.leg[-1].length}) (the last link's length), got {robot.foot.radius!r}"
        )
    if robot.foot.kind == "point" and robot.foot.radius != 0.0:
        raise RobotError("a point foot has no radius")


def _positive(value: float, key: str) -> None:
    if not (isinstance(value, float) and math.isfinite(value) and value > 0.0):
        raise RobotError(f"'{key}' must be a positive finite number, got {value!r}")


def three_link_description(params: WalkerParams | None = None) -> RobotDescription:
    """The seed's three-link walker as a description, derived from :class:`WalkerParams`: legs of one link with the
    point mass m at r/2 (zero inertia); the hip and torso point masses (m_torso at l above the hip) one rigid torso of
    mass m_hip + m_torso, centre of mass l m_torso / (m_hip + m_torso) above the hip and inertia
    m_hip m_torso l^2 / (m_hip + m_torso) about it; the hips ideal torque sources (gear 1, no rotor), unlimited."""
    p = params if params is not None else WalkerParams()
    m_t = p.m_hip + p.m_torso
    src = "walker_mj.params.WalkerParams"
    sources = {
        "gravity": f"{src}.g",
        "torso.mass": f"{src}: m_hip + m_torso (hip and torso point masses, one rigid body)",
        "torso.length": f"{src}.l (drawn only)",
        "torso.com": f"{src}: l m_torso / (m_hip + m_torso) above the hip",
        "torso.inertia": f"{src}: m_hip m_torso l^2 / (m_hip + m_torso), the point masses about their centre",
        "leg[0].mass": f"{src}.m",
        "leg[0].length": f"{src}.r",
        "leg[0].com": f"{src}: r/2 (the seed)",
        "leg[0].inertia": "point mass (the seed): zero",
        "joints[0].gear": "ideal torque source (the seed): 1",
        "joints[0].rotor_inertia": "none in the seed: 0",
        "joints[0].lower": "unlimited (the seed)",
        "joints[0].upper": "unlimited (the seed)",
        "foot.type": f"{src}.foot_radius: 0 is the seed's point foot, > 0 an arc",
    }
    foot = Foot("point", 0.0)
    if p.foot_radius:
        foot = Foot("arc", p.foot_radius)
        sources["foot.radius"] = f"{src}.foot_radius"
    return RobotDescription(
        name="three_link",
        description="The seed report's planar three-link biped (point masses).",
        torso=Link("torso", m_t, p.l, p.l * p.m_torso / m_t, p.m_hip * p.m_torso * p.l**2 / m_t),
        leg=(Link("leg", p.m, p.r, p.r / 2, 0.0),),
        joints=(Joint("hip", 1.0, 0.0, None, None),),
        foot=foot,
        gravity=p.g,
        sources=sources,
    )


THREE_LINK = "three-link"
"""The seed's three-link walker's command-line name: the default robot of every command and of the API."""

BUILTIN = {THREE_LINK: "three_link.json", "three-link-described": "three_link.json", "rabbit": "rabbit.json"}
"""Robots shipped with the package (``walker_mj/data/robots``) by their command-line names."""


def robots_dir() -> Path:
    """The folder of the shipped description files."""
    return Path(__file__).resolve().parents[1] / "data" / "robots"


PLUGIN_GROUP = "walker_mj.robots"
"""The entry-point group of installed robots: each names a :class:`RobotDescription`, a description file,
or a callable returning either (:mod:`walker_mj.plugins`)."""


def plugin_robots() -> dict[str, Any]:
    """The installed robots by name (what their entry points name, loaded once per process)."""
    return plugins.load(PLUGIN_GROUP, tuple(BUILTIN))


def robot_names() -> tuple[str, ...]:
    """The robots known by name: the shipped ones, then the installed plugins'."""
    return (*BUILTIN, *plugin_robots())


def _plugin_robot(name: str) -> RobotDescription:
    """The installed robot ``name`` (its entry point's object, called if callable, read if a file)."""
    obj = plugin_robots()[name]
    try:
        obj = obj() if callable(obj) else obj
    except Exception as exc:  # the plugin's own code: its failure is this robot's one-line error
        raise RobotError(f"robot plugin '{name}': {type(exc).__name__}: {exc}") from None
    if isinstance(obj, RobotDescription):
        return obj
    if isinstance(obj, (str, Path)):
        return RobotDescription.from_json(obj)
    raise RobotError(f"robot plugin '{name}' gave {type(obj).__name__}, not a RobotDescription or a file")


def load_robot(name_or_path: str | Path) -> RobotDescription:
    """A shipped robot by name (``three-link``, ``rabbit``), an installed one, or a description file.

    Raises:
        RobotError: unknown name, unreadable file or invalid description.
    """
    if isinstance(name_or_path, str) and name_or_path in BUILTIN:
        return RobotDescription.from_json(robots_dir() / BUILTIN[name_or_path])
    if not isinstance(name_or_path, (str, Path)):
        raise RobotError(f"robot must be a name ({', '.join(BUILTIN)}) or a file path, got {name_or_path!r}")
    path = Path(name_or_path)
    if isinstance(name_or_path, str) and not path.exists() and name_or_path in plugin_robots():
        return _plugin_robot(name_or_path)
    if not path.suffix == ".json" and not path.exists():
        raise RobotError(f"unknown robot '{name_or_path}' (expected {', '.join(robot_names())} or a .json file)")
    return RobotDescription.from_json(path)
