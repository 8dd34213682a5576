"""A planar biped's URDF as a robot description (``from_urdf``; ``walker-mj robot import FILE.urdf``).

Read: the links' masses, centres of mass and inertias (``iyy`` in the world frame at the zero
configuration), the joints' origins, axes and limits, each joint's gear ratio and rotor inertia from its
``<transmission>`` (``mechanicalReduction``; ``motorInertia``, FROST's element), and the feet from the
collision geometry (else a massless frame fixed at the leg's end, else the visual geometry's far end;
FROST's RABBIT has visual geometry only).  The base: the root link itself (URDF's floating base, as
FROST writes it) or a chain of massless links joined by prismatic joints along x and z and a hinge about
y (the project's URDF, :mod:`walker_mj.robot.urdf`).  A file without any ``<transmission>`` drives its
joints as ideal torque sources (gear 1, no rotor), said in each source.  URDF states no gravity: 9.81
m/s^2.  The conventions converted: :mod:`walker_mj.robot.planar_tree`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from walker_mj.exceptions import RobotError
from walker_mj.robot.description import RobotDescription
from walker_mj.robot.planar_tree import UNLIMITED, Body, Hinge, Shape, describe, hinge_sign, plane_point, refuse

GRAVITY = 9.81
"""Gravity [m/s^2] of an imported URDF (the format states none)."""

HINGES = ("revolute", "continuous")


def _vec(text: str | None, default=(0.0, 0.0, 0.0)) -> np.ndarray:
    return np.array([float(x) for x in text.split()]) if text else np.array(default, dtype=float)


def _rpy(rpy: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw as a rotation matrix (Rz Ry Rx)."""
    (cr, sr), (cp, sp), (cy, sy) = ((math.cos(a), math.sin(a)) for a in rpy)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _origin(el) -> tuple[np.ndarray, np.ndarray]:
    o = el.find("origin") if el is not None else None
    if o is None:
        return np.zeros(3), np.eye(3)
    return _vec(o.get("xyz")), _rpy(_vec(o.get("rpy")))


class _Reader:
    """The parsed file: links and joints by name, the world pose of each link at zero."""

    def __init__(self, path: Path) -> None:
        self.path = path
        try:
            root = ET.parse(path).getroot()
        except (ET.ParseError, OSError) as exc:
            raise refuse(path, f"cannot read the URDF: {exc}") from None
        if root.tag != "robot":
            raise refuse(path, f"the root element is <{root.tag}>, not <robot>")
        self.name = root.get("name", path.stem)
        self.links = {el.get("name"): el for el in root.findall("link")}
        self.joints = {el.get("name"): el for el in root.findall("joint")}
        self.transmissions = self._transmissions(root)
        self.parent_joint: dict[str, ET.Element] = {}
        for j in self.joints.values():
            child = j.find("child").get("link")
            if child in self.parent_joint:
                raise refuse(path, f"link '{child}' has two parent joints (a closed chain)")
            if j.find("mimic") is not None:
                raise refuse(path, f"joint '{j.get('name')}' mimics another (a coupled, closed-chain joint)")
            self.parent_joint[child] = j
        roots = [n for n in self.links if n not in self.parent_joint]
        if len(roots) != 1:
            raise refuse(path, f"{len(roots)} root links ({', '.join(roots)}): one robot expected")
        self.root = roots[0]
        self.pose: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def _transmissions(self, root) -> dict[str, tuple]:
        """joint name -> (gear, rotor inertia, element, has a reduction, has a rotor) from the <transmission>s."""
        out = {}
        for t in root.findall("transmission"):
            joint = t.find("joint")
            if joint is None:
                continue
            red, rotor = t.find(".//mechanicalReduction"), t.find(".//motorInertia")
            out[joint.get("name")] = (
                float(red.text) if red is not None else 1.0,
                float(rotor.text) if rotor is not None else 0.0,
                f'<transmission name="{t.get("name")}">',
                red is not None,
                rotor is not None,
            )
        return out

    def children(self, link: str) -> list[ET.Element]:
        return [j for j in self.joints.values() if j.find("parent").get("link") == link]

    def place(self, link: str, pose) -> None:
        """World poses of ``link`` and every link below it (joints at zero)."""
        self.pose[link] = pose
        for j in self.children(link):
            p, R = pose
            xyz, rot = _origin(j)
            self.place(j.find("child").get("link"), (p + R @ xyz, R @ rot))

    def mass(self, link: str) -> float:
        m = self.links[link].find("inertial/mass")
        return float(m.get("value")) if m is not None else 0.0


def _inertial(r: _Reader, link: str) -> tuple[float, np.ndarray, float]:
    """(mass, com (x, z), inertia about y through the com) of a link in the world frame."""
    p, R = r.pose[link]
    el = r.links[link].find("inertial")
    if el is None:
        return 0.0, plane_point(p), 0.0
    xyz, rot = _origin(el)
    i = el.find("inertia")
    keys = (("ixx", "ixy", "ixz"), ("ixy", "iyy", "iyz"), ("ixz", "iyz", "izz"))  # the symmetric tensor's rows
    tensor = np.array([[float(i.get(k, 0.0)) if i is not None else 0.0 for k in row] for row in keys])
    Rw = R @ rot
    return r.mass(link), plane_point(p + R @ xyz), float((Rw @ tensor @ Rw.T)[1, 1])


def _shapes(r: _Reader, link: str, tag: str) -> list[Shape]:
    """The link's <collision> or <visual> geometry as sphere-swept points (boxes and meshes: none)."""
    p, R = r.pose[link]
    out = []
    for k, el in enumerate(r.links[link].findall(tag)):
        xyz, rot = _origin(el)
        centre, axis = p + R @ xyz, R @ rot @ np.array([0.0, 0.0, 1.0])
        what = f"<{tag}> {k} of link '{link}'"
        g = el.find("geometry")
        sphere, cyl, cap = (g.find(s) if g is not None else None for s in ("sphere", "cylinder", "capsule"))
        if sphere is not None:
            out.append(Shape(f"{what} (sphere)", [plane_point(centre)], float(sphere.get("radius"))))
        for c, name in ((cyl, "cylinder"), (cap, "capsule")):
            if c is not None:
                half = 0.5 * float(c.get("length"))
                ends = [plane_point(centre + s * half * axis) for s in (-1, 1)]
                out.append(Shape(f"{what} ({name})", ends, float(c.get("radius")) if name == "capsule" else 0.0))
    return out


def _hinge(r: _Reader, j: ET.Element) -> Hinge:
    name = j.get("name")
    element = f'<joint name="{name}">'
    child = j.find("child").get("link")
    p, R = r.pose[child]
    sign = hinge_sign(
        r.path, R @ _vec(j.find("axis").get("xyz") if j.find("axis") is not None else None, (1, 0, 0)), element
    )
    lim = j.find("limit")
    lo = hi = None
    if j.get("type") == "revolute" and lim is not None:
        lo, hi = (float(lim.get(k)) if lim.get(k) is not None else None for k in ("lower", "upper"))
        lo, hi = (None if v is None or abs(v) >= UNLIMITED else v for v in (lo, hi))
    limits = f"{element} limit {lo} .. {hi}" if (lo, hi) != (None, None) else f"{element}: {j.get('type')}, no limits"
    where = f"imported from {r.path.name} (URDF)"
    if name in r.transmissions:
        gear, rotor, t, has_red, has_rotor = r.transmissions[name]
        gsrc = f"{where}, {t} mechanicalReduction" if has_red else f"{where}, {t} has no mechanicalReduction: 1"
        rsrc = f"{where}, {t} motorInertia" if has_rotor else f"{where}, {t} has no motorInertia: 0"
    elif r.transmissions:
        gear = rotor = None
        gsrc = rsrc = ""
    else:
        gear, rotor = 1.0, 0.0
        gsrc = f"{where}: no <transmission> in the file, an ideal torque source: gear 1"
        rsrc = f"{where}: no <transmission> in the file: no rotor, 0"
    sources = {"gear": gsrc, "rotor_inertia": rsrc, "limits": limits}
    return Hinge(name, element, plane_point(p), sign, lo, hi, gear, rotor, sources)


def _body(r: _Reader, link: str, hinge: Hinge | None) -> Body:
    mass, com, inertia = _inertial(r, link)
    body = Body(link, f'<link name="{link}">', mass, com, inertia, hinge)
    body.collision, body.visual = _shapes(r, link, "collision"), _shapes(r, link, "visual")
    for j in r.children(link):
        child, kind = j.find("child").get("link"), j.get("type")
        if kind in HINGES:
            body.children.append(_body(r, child, _hinge(r, j)))
        elif kind == "fixed":
            _weld(r, body, child)
        else:
            raise refuse(r.path, f'<joint name="{j.get("name")}"> is {kind}: a leg has hinges only')
    return body


def _weld(r: _Reader, body: Body, link: str) -> None:
    """A link fixed to ``body``: its geometry and origin (a frame) join the body's; it must be massless."""
    if r.mass(link) > 0:
        raise refuse(r.path, f"link '{link}' is fixed to '{body.name}' and has mass: merge the two links first")
    body.collision += _shapes(r, link, "collision")
    body.visual += _shapes(r, link, "visual")
    body.frames.append(Shape(f'the frame of link "{link}"', [plane_point(r.pose[link][0])], 0.0))
    for j in r.children(link):
        if j.get("type") != "fixed":
            raise refuse(r.path, f'<joint name="{j.get("name")}"> hangs below the massless frame "{link}"')
        _weld(r, body, j.find("child").get("link"))


def _torso(r: _Reader) -> str:
    """The torso link: the root, or the first link with mass below a planar base chain."""
    link, kinds = r.root, []
    while r.mass(link) == 0.0:
        below = r.children(link)
        if len(below) != 1:
            raise refuse(r.path, f"the massless root chain branches at link '{link}': no torso")
        j = below[0]
        kind, axis = j.get("type"), _vec(j.find("axis").get("xyz") if j.find("axis") is not None else None, (1, 0, 0))
        axis = r.pose[j.find("child").get("link")][1] @ axis
        if kind == "floating":
            raise refuse(r.path, f'<joint name="{j.get("name")}"> is floating: a free 3D base (the family is planar)')
        if kind == "prismatic" and abs(abs(axis[0]) - 1) > 1e-9 and abs(abs(axis[2]) - 1) > 1e-9:
            raise refuse(r.path, f'<joint name="{j.get("name")}"> slides along {axis.round(3)}, out of the plane')
        if kind in HINGES:
            hinge_sign(r.path, axis, f'the base joint <joint name="{j.get("name")}">')
        kinds.append(kind)
        link = j.find("child").get("link")
    if kinds.count("prismatic") > 2 or sum(k in HINGES for k in kinds) > 1:
        raise refuse(r.path, f"the base chain ({', '.join(kinds)}) has more than the plane's 3 freedoms")
    return link


def from_urdf(path: str | Path, name: str | None = None) -> RobotDescription:
    """The description of the planar biped in the URDF file ``path`` (named ``name``, default the file's robot).

    Raises:
        RobotError: one line naming the file and what does not fit the family.
    """
    path = Path(path)
    try:
        r = _Reader(path)
        r.place(r.root, (np.zeros(3), np.eye(3)))
        top = _torso(r)
        r.place(top, (np.zeros(3), r.pose[top][1]))  # the torso at the origin: lengths from exact local offsets
        torso = _body(r, top, None)
    except RobotError:
        raise
    except (AttributeError, KeyError, TypeError, ValueError, RecursionError) as exc:  # a missing or bad element
        raise refuse(path, f"malformed URDF ({type(exc).__name__}: {exc})") from None
    return describe(
        path, torso, name or r.name, GRAVITY, f"{path.name} (URDF) states no gravity: {GRAVITY} m/s^2", "URDF"
    )
