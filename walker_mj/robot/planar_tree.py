"""Import's common half: a URDF's or an MJCF's bodies, checked against the family, as a robot description.

A reader (:mod:`walker_mj.robot.urdf_import`, :mod:`walker_mj.robot.mjcf_import`) gives the file's
bodies at its zero configuration in world coordinates of the sagittal plane (x forward, z up; a lateral
y offset does not change planar motion and is dropped): each :class:`Body` with its mass, centre of
mass, inertia about y, the :class:`Hinge` to its parent and its geometry's points.  :func:`describe`
checks the family (a torso carrying two identical serial legs of hinges about y, every hinge actuated,
no closed chain) and converts the file's conventions to the description's:

* a link's axis runs from its proximal hinge to the next one (the last link: to its foot); its centre of
  mass must lie on that axis; the torso's axis runs from the hip to its centre of mass;
* a joint angle psi is counter-clockwise seen from -y, 0 with the leg hanging straight below the torso:
  ``psi = sign * theta + offset``, ``sign`` = -1 for a hinge about +y (FROST's), ``offset`` the angle the
  file's zero leaves between the link and its parent's axis (pi where the file's zero folds the leg up
  along the torso, as FROST's RABBIT does); limits are converted the same way;
* the foot is the leg's collision geometry farthest from the last hinge: a sphere (or a capsule's cap)
  of radius above :data:`POINT_FOOT_MAX` is an arc foot, a smaller one, a cylinder's end or (without
  collision geometry) a foot frame or the visual geometry's far end is a point foot.

A file outside the family is refused with one :class:`~walker_mj.exceptions.RobotError` line naming the
file and what does not fit.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from walker_mj.exceptions import RobotError
from walker_mj.robot.description import Foot, Joint, Link, RobotDescription

TOL = 1e-9
"""Geometric tolerance [m, rad, relative] of planarity, alignment and the legs' equality."""

UNLIMITED = 1e5
"""A joint limit at least this large [rad] is no limit (the writers' stand-ins: URDF 1e6, MJCF 1e10)."""

POINT_FOOT_MAX = 0.002
"""A foot sphere of at most this radius [m] is a point foot at its far point (the MJCF writer's point foot
is the settings' 1 mm sphere, :attr:`~walker_mj.sim.mujoco_settings.MujocoSettings.foot_radius`)."""


@dataclasses.dataclass
class Hinge:
    """A hinge of the file at its zero configuration: ``name``, ``element`` (where it is in the file, ``<joint
    name="...">``), ``anchor`` (x, z) [m], ``sign`` (+1 when the file's angle turns counter-clockwise seen from -y,
    axis (0, -1, 0); -1 for (0, 1, 0)), the file's limits ``lower``, ``upper`` [rad] (None: none), its actuator's
    ``gear`` and ``rotor_inertia`` [kg m^2] (None: not actuated) and the ``sources`` of these."""

    name: str
    element: str
    anchor: np.ndarray
    sign: float
    lower: float | None
    upper: float | None
    gear: float | None
    rotor_inertia: float | None
    sources: dict[str, str]


@dataclasses.dataclass
class Shape:
    """A piece of geometry as sphere-swept points: a sphere (one point), a capsule (its two end centres,
    with the radius), a cylinder (its end centres, radius 0 at its ends' centres)."""

    element: str
    points: list[np.ndarray]
    radius: float


@dataclasses.dataclass
class Body:
    """A rigid body of the file at its zero configuration (see the module docstring)."""

    name: str
    element: str
    mass: float
    com: np.ndarray
    inertia: float
    hinge: Hinge | None = None
    children: list["Body"] = dataclasses.field(default_factory=list)
    collision: list[Shape] = dataclasses.field(default_factory=list)
    visual: list[Shape] = dataclasses.field(default_factory=list)
    frames: list[Shape] = dataclasses.field(default_factory=list)


def refuse(path: str | Path, why: str) -> RobotError:
    """The one-line error of a file outside the family."""
    return RobotError(f"{Path(path).name}: does not fit the planar biped family: {why}")


def plane_point(p) -> np.ndarray:
    """(x, z) of a 3D point (the lateral y dropped)."""
    return np.array([float(p[0]), float(p[2])])


def hinge_sign(path, axis, what: str) -> float:
    """+1 for an axis along (0, -1, 0), -1 along (0, 1, 0); else the file is refused."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    if abs(abs(axis[1]) - 1.0) > TOL:
        raise refuse(path, f"{what} turns about ({axis[0]:.3g}, {axis[1]:.3g}, {axis[2]:.3g}), not the y axis")
    return -float(np.sign(axis[1]))


def _angle(u: np.ndarray) -> float:
    """Counter-clockwise angle of (x, z) seen from -y."""
    return math.atan2(u[1], u[0])


def _wrap(a: float) -> float:
    a = math.remainder(a, 2 * math.pi)
    return 0.0 if abs(a) < TOL else a


def _far(shapes: list[Shape], origin: np.ndarray, use_radius: bool) -> tuple[Shape, np.ndarray] | None:
    """The shape and point farthest from ``origin`` (None without shapes)."""
    best = None
    for s in shapes:
        for p in s.points:
            d = float(np.linalg.norm(p - origin)) + (s.radius if use_radius else 0.0)
            if best is None or d > best[0]:
                best = (d, s, p)
    return None if best is None else (best[1], best[2])


@dataclasses.dataclass
class _Link:
    """One leg link in the description's terms, with where its values came from."""

    name: str
    mass: float
    length: float
    com: float
    inertia: float
    axis: np.ndarray
    foot: Foot | None
    sources: dict[str, str]


def _foot(path, body: Body, P: np.ndarray, where: str) -> tuple[np.ndarray, Foot, dict[str, str]]:
    """(foot point or arc centre, foot, sources) of a leg's last body."""
    src = f"imported from {where}"
    hit = _far(body.collision, P, True)
    if hit is not None:
        shape, c = hit
        if shape.radius > POINT_FOOT_MAX:
            sources = {
                "foot.type": f"{src}, {shape.element}: a round foot of radius {shape.radius:g} m (an arc)",
                "foot.radius": f"{src}, {shape.radius:g} m, the radius of {shape.element}",
            }
            return c, Foot("arc", shape.radius), sources
        u = (c - P) / np.linalg.norm(c - P)
        kind = "a sphere of <= 2 mm" if shape.radius else "its far end"
        return c + shape.radius * u, Foot(), {"foot.type": f"{src}, {shape.element} ({kind}): a point foot"}
    for shapes, what in ((body.frames, "a frame at the leg's end"), (body.visual, "the visual geometry's far end")):
        hit = _far(shapes, P, False)
        if hit is not None:
            return hit[1], Foot(), {"foot.type": f"{src}, {hit[0].element} ({what}; no collision geometry)"}
    raise refuse(path, f"{body.element} ends the leg but has no geometry or frame to place a foot at")


def _leg(path, first: Body, where: str) -> list[tuple[Body, _Link, Foot | None]]:
    """The serial chain from ``first`` (each body hinged to the one before) as links."""
    chain = [first]
    while chain[-1].children:
        if len(chain[-1].children) > 1:
            raise refuse(
                path, f"{chain[-1].element} carries {len(chain[-1].children)} hinged bodies (a leg is a chain)"
            )
        chain.append(chain[-1].children[0])
    links = []
    for k, body in enumerate(chain):
        P = body.hinge.anchor
        foot, fsrc = None, {}
        if k + 1 < len(chain):
            D = chain[k + 1].hinge.anchor
            end = f"to {chain[k + 1].hinge.element}"
        else:
            D, foot, fsrc = _foot(path, body, P, where)
            end = "to the foot" + (" (its arc's centre + radius)" if foot.kind == "arc" else "")
            if foot.kind == "arc":
                D = D + foot.radius * (D - P) / np.linalg.norm(D - P)
        length = float(np.linalg.norm(D - P))
        if length < TOL:
            raise refuse(path, f"{body.element} has no length (its hinge and its end coincide)")
        u = (D - P) / length
        r = body.com - P
        off = abs(float(r[0] * u[1] - r[1] * u[0]))
        if off > TOL * max(1.0, length):
            raise refuse(path, f"the centre of mass of {body.element} is {off:.3g} m off its axis (hinge {end})")
        src = f"imported from {where}, {body.element}"
        sources = {
            "mass": f"{src}: its mass",
            "length": f"{src}: {body.hinge.element} {end}",
            "com": f"{src}: its centre of mass along the axis from {body.hinge.element}",
            "inertia": f"{src}: its inertia about y (the plane's normal) through the centre of mass",
            **fsrc,
        }
        links.append((body, _Link(body.name, body.mass, length, float(r @ u), body.inertia, u, foot, sources), foot))
    return links


def _common_name(a: str, b: str, fallback: str) -> str:
    """The name two legs' counterparts share ('right_thigh', 'left_thigh' -> 'thigh'; 'hip_0', 'hip_1' -> 'hip')."""
    ta, tb = a.split("_"), b.split("_")
    if len(ta) == len(tb):
        kept = [x for x, y in zip(ta, tb) if x == y]
        name = "_".join(kept)
        if name.isidentifier():
            return name
    return a if a.isidentifier() and a != b else fallback


def _same(x: float | None, y: float | None) -> bool:
    if x is None or y is None:
        return x is y
    return abs(x - y) <= TOL * max(1.0, abs(x), abs(y))


def _psi_limits(h: Hinge, offset: float) -> tuple[float | None, float | None]:
    ends = [None if v is None else h.sign * v + offset for v in (h.lower, h.upper)]
    return (ends[0], ends[1]) if h.sign > 0 else (ends[1], ends[0])


def describe(path, torso: Body, name: str, gravity: float, gravity_source: str, kind: str) -> RobotDescription:
    """The description of the family's robot whose torso body is ``torso`` (see the module docstring), named
    ``name`` made a robot name of letters, digits and underscores."""
    path = Path(path)
    name = "".join(c if c.isalnum() or c == "_" else "_" for c in name) or "robot"
    name = name if name.isidentifier() else f"robot_{name}"
    where = f"{path.name} ({kind})"
    if len(torso.children) != 2:
        raise refuse(path, f"the torso {torso.element} carries {len(torso.children)} hinged chains, not two legs")
    legs = [_leg(path, c, where) for c in torso.children]
    if len(legs[0]) != len(legs[1]):
        raise refuse(path, f"the legs have {len(legs[0])} and {len(legs[1])} links (the family's are identical)")
    hip = legs[0][0][0].hinge.anchor
    if np.linalg.norm(legs[1][0][0].hinge.anchor - hip) > TOL:
        raise refuse(path, "the two legs hinge at different points (the family has one hip point)")
    torso_link, torso_src = _torso(path, torso, hip, where)
    rows = []
    for k, ((b0, l0, _), (b1, l1, _)) in enumerate(zip(*legs)):
        for f in ("mass", "length", "com", "inertia"):
            if not _same(getattr(l0, f), getattr(l1, f)):
                raise refuse(
                    path, f"the legs differ: {b0.element} {f} {getattr(l0, f):g}, {b1.element} {getattr(l1, f):g}"
                )
        rows.append((k, b0, b1, l0, l1))
    joints, conv, sources = [], [], {}
    for k, b0, b1, l0, l1 in rows:
        offsets = (_offset(legs, 0, k, torso_link[5]), _offset(legs, 1, k, torso_link[5]))
        joint, text, jsrc = _joint(path, k, b0.hinge, b1.hinge, offsets, where)
        joints.append(joint)
        conv.append(text)
        sources.update(jsrc)
        sources.update({f"leg[{k}].{f}": s for f, s in l0.sources.items() if f in ("mass", "length", "com", "inertia")})
    foot = legs[0][-1][2]
    sources.update({key: s for key, s in legs[0][-1][1].sources.items() if key.startswith("foot.")})
    sources.update(torso_src)
    sources["gravity"] = gravity_source
    leg_links = tuple(
        Link(_common_name(l0.name, l1.name, f"link{k}"), l0.mass, l0.length, l0.com, l0.inertia)
        for k, _, _, l0, l1 in rows
    )
    try:
        return RobotDescription(
            name=name,
            description=f"Imported from {path.name} ({kind}) by walker_mj.robot (walker-mj robot import). "
            "Conventions converted to the description's (psi counter-clockwise seen from -y, 0 = the leg "
            "straight below the torso): " + "; ".join(conv) + ".",
            torso=Link(*torso_link[:5]),
            leg=leg_links,
            joints=tuple(joints),
            foot=foot,
            gravity=gravity,
            sources=sources,
        )
    except RobotError as exc:
        raise refuse(path, str(exc)) from None


def _torso(path, torso: Body, hip: np.ndarray, where: str):
    """(name, mass, length, com, inertia, axis) of the torso and the sources of its values."""
    src = f"imported from {where}, {torso.element}"
    r = torso.com - hip
    geometry = torso.visual + torso.collision
    if np.linalg.norm(r) > TOL:
        u, com, axis_from = r / np.linalg.norm(r), float(np.linalg.norm(r)), "the hip to its centre of mass"
    else:
        hit = _far(geometry, hip, False)
        if hit is None or np.linalg.norm(hit[1] - hip) < TOL:
            raise refuse(path, f"the torso {torso.element} has its centre of mass at the hip and no geometry: no axis")
        u, com, axis_from = (hit[1] - hip) / np.linalg.norm(hit[1] - hip), 0.0, f"the hip to {hit[0].element}"
    ends = [float((p - hip) @ u) for s in geometry for p in s.points]
    far = bool(ends) and max(ends) > 0
    length = max(ends) if far else 2.0 * com
    drawn = "its geometry's far end along the axis (drawn only)" if far else "twice the com (drawn only; no geometry)"
    sources = {
        "torso.mass": f"{src}: its mass",
        "torso.com": f"{src}: its centre of mass from the hip, along the torso's axis ({axis_from})",
        "torso.inertia": f"{src}: its inertia about y through the centre of mass",
        "torso.length": f"{src}: {drawn}",
    }
    return (torso.name if torso.name.isidentifier() else "torso", torso.mass, length, com, torso.inertia, u), sources


def _offset(legs, j: int, k: int, torso_axis: np.ndarray) -> float:
    """The angle the file's zero leaves between leg j's link k and its parent's axis, from straight."""
    ref = -torso_axis if k == 0 else legs[j][k - 1][1].axis
    return _wrap(_angle(legs[j][k][1].axis) - _angle(ref))


def _joint(path, k: int, h0: Hinge, h1: Hinge, offsets: tuple[float, float], where: str):
    """The description's joint k (from leg 0's hinge; leg 1's must be the same), its convention and sources."""
    for h in (h0, h1):
        if h.gear is None:
            raise refuse(path, f"{h.element} is not actuated (the family drives every leg joint)")
    lim0, lim1 = _psi_limits(h0, offsets[0]), _psi_limits(h1, offsets[1])
    for what, a, b in (("gear", h0.gear, h1.gear), ("rotor inertia", h0.rotor_inertia, h1.rotor_inertia)):
        if not _same(a, b):
            raise refuse(path, f"the legs differ: {h0.element} {what} {a:g}, {h1.element} {b:g}")
    if not (_same(lim0[0], lim1[0]) and _same(lim0[1], lim1[1])):
        raise refuse(path, f"the legs differ: {h0.element} and {h1.element} have different limits")
    text = "; ".join(_convention(h, off) for h, off in zip((h0, h1), offsets))
    lsrc = f"imported from {where}, {h0.sources['limits']}; converted: {text}"
    sources = {
        f"joints[{k}].gear": h0.sources["gear"],
        f"joints[{k}].rotor_inertia": h0.sources["rotor_inertia"],
        f"joints[{k}].lower": lsrc,
        f"joints[{k}].upper": lsrc,
    }
    return Joint(_common_name(h0.name, h1.name, f"joint{k}"), h0.gear, h0.rotor_inertia, *lim0), text, sources


def _convention(h: Hinge, offset: float) -> str:
    """``name: psi = [-]theta [+- offset]`` (theta: the file's angle)."""
    sign = "" if h.sign > 0 else "-"
    return f"{h.name}: psi = {sign}theta" + (f" {'+' if offset > 0 else '-'} {abs(offset):.15g}" if offset else "")
