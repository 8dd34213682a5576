"""A planar biped's MJCF as a robot description (``from_mjcf``; ``walker-mj robot import FILE.xml``).

MuJoCo compiles the file (its defaults, classes and includes resolved, as it simulates it); read at the
zero configuration: each body's mass, centre of mass and inertia about y, each hinge's anchor, axis and
``range``, its actuator's ``gear`` and its ``armature`` (the reflected rotor inertia: rotor inertia =
armature / gear^2), and the feet from the collision geometry (``contype`` or ``conaffinity`` set; else a
site at the leg's end, else the visual geometry's far end).  The base: slides along x and z and a hinge
about y on the root body (the project's and Menagerie's planar walkers); a free joint is a free-floating
3D robot, refused, as are equality constraints (a closed chain) and an unactuated leg joint.  Gravity is
the file's.  An inertia of exactly :data:`~walker_mj.robot.mjcf.ROT_INERTIA_FLOOR` is read as 0 (the
project's writer puts that floor where a description says 0).  The conventions converted:
:mod:`walker_mj.robot.planar_tree`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from walker_mj.robot.description import RobotDescription
from walker_mj.robot.mjcf import ROT_INERTIA_FLOOR
from walker_mj.robot.planar_tree import TOL, UNLIMITED, Body, Hinge, Shape, describe, hinge_sign, plane_point, refuse

FREE, BALL, SLIDE, HINGE = 0, 1, 2, 3
SPHERE, CAPSULE, CYLINDER = 2, 3, 5


class _Model:
    """The compiled model and its data at the zero configuration (``qpos0``)."""

    def __init__(self, path: Path) -> None:
        import mujoco  # deferred: `import walker_mj` does not load MuJoCo

        self.path, self.mj = path, mujoco
        try:
            self.m = mujoco.MjModel.from_xml_path(str(path))
        except (ValueError, OSError) as exc:
            raise refuse(path, f"MuJoCo cannot load it: {str(exc).splitlines()[0]}") from None
        self.d = mujoco.MjData(self.m)
        mujoco.mj_kinematics(self.m, self.d)
        self.kids = {
            b: [c for c in range(1, self.m.nbody) if self.m.body_parentid[c] == b] for b in range(self.m.nbody)
        }

    def centre(self, b: int) -> None:
        """Move body ``b`` to the origin along its base slides (lengths then come from exact local offsets)."""
        for j in self.joints(b):
            axis = self.d.xaxis[j]
            k = int(np.argmax(np.abs(axis)))
            if self.m.jnt_type[j] == SLIDE and abs(axis[k]) == 1.0:
                self.d.qpos[self.m.jnt_qposadr[j]] -= self.d.xpos[b][k] / axis[k]
        self.mj.mj_kinematics(self.m, self.d)

    def name(self, kind, i: int) -> str:
        return self.mj.mj_id2name(self.m, kind, i) or f"#{i}"

    def body_name(self, b: int) -> str:
        return self.name(self.mj.mjtObj.mjOBJ_BODY, b)

    def joints(self, b: int) -> list[int]:
        start, n = self.m.body_jntadr[b], self.m.body_jntnum[b]
        return list(range(start, start + n)) if n > 0 else []


def _inertia(mm: _Model, b: int) -> float:
    R = mm.d.ximat[b].reshape(3, 3)
    value = float((R @ np.diag(mm.m.body_inertia[b]) @ R.T)[1, 1])
    return 0.0 if math.isclose(value, ROT_INERTIA_FLOOR, rel_tol=1e-9) else value


def _shapes(mm: _Model, b: int) -> tuple[list[Shape], list[Shape], list[Shape]]:
    """(collision, visual, sites) of body ``b`` as sphere-swept points."""
    m, d = mm.m, mm.d
    coll, vis = [], []
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != b:
            continue
        what = f'geom "{mm.name(mm.mj.mjtObj.mjOBJ_GEOM, g)}" of body "{mm.body_name(b)}"'
        centre, axis, size = d.geom_xpos[g], d.geom_xmat[g].reshape(3, 3)[:, 2], m.geom_size[g]
        kind = int(m.geom_type[g])
        if kind == SPHERE:
            shape = Shape(f"{what} (sphere)", [plane_point(centre)], float(size[0]))
        elif kind in (CAPSULE, CYLINDER):
            ends = [plane_point(centre + s * size[1] * axis) for s in (-1, 1)]
            shape = Shape(
                f"{what} ({'capsule' if kind == CAPSULE else 'cylinder'})", ends, float(size[0]) * (kind == CAPSULE)
            )
        else:
            continue
        (coll if m.geom_contype[g] or m.geom_conaffinity[g] else vis).append(shape)
    sites = [
        Shape(f'site "{mm.name(mm.mj.mjtObj.mjOBJ_SITE, s)}"', [plane_point(d.site_xpos[s])], 0.0)
        for s in range(m.nsite)
        if m.site_bodyid[s] == b
    ]
    return coll, vis, sites


def _actuator(mm: _Model, j: int) -> tuple[float | None, str]:
    """(|gear|, element) of the actuator driving joint ``j`` (None: none)."""
    m = mm.m
    found = [a for a in range(m.nu) if m.actuator_trntype[a] == 0 and m.actuator_trnid[a, 0] == j]
    if not found:
        return None, ""
    a = found[0]
    return abs(float(m.actuator_gear[a, 0])), f'actuator "{mm.name(mm.mj.mjtObj.mjOBJ_ACTUATOR, a)}"'


def _hinge(mm: _Model, j: int) -> Hinge:
    m, d = mm.m, mm.d
    name = mm.name(mm.mj.mjtObj.mjOBJ_JOINT, j)
    element = f'joint "{name}"'
    sign = hinge_sign(mm.path, d.xaxis[j], element)
    lo = hi = None
    if m.jnt_limited[j]:
        lo, hi = (None if abs(v) >= UNLIMITED else float(v) for v in m.jnt_range[j])
    armature = float(m.dof_armature[m.jnt_dofadr[j]])
    gear, act = _actuator(mm, j)
    where = f"imported from {mm.path.name} (MJCF)"
    limits = f"{element} range {lo} .. {hi}" if (lo, hi) != (None, None) else f"{element}: no range"
    sources = {
        "gear": f"{where}, {act} gear",
        "rotor_inertia": f"{where}, {element} armature {armature:g} / ({act} gear)^2",
        "limits": limits,
    }
    rotor = None if gear is None else armature / gear**2
    return Hinge(name, element, plane_point(d.xanchor[j]), sign, lo, hi, gear, rotor, sources)


def _body(mm: _Model, b: int, hinge: Hinge | None) -> Body:
    name, mass, com = mm.body_name(b), float(mm.m.body_mass[b]), plane_point(mm.d.xipos[b])
    body = Body(name, f'body "{name}"', mass, com, _inertia(mm, b), hinge)
    body.collision, body.visual, body.frames = _shapes(mm, b)
    for c in mm.kids[b]:
        joints = mm.joints(c)
        if not joints:
            _weld(mm, body, c)
            continue
        if len(joints) != 1 or mm.m.jnt_type[joints[0]] != HINGE:
            raise refuse(mm.path, f'body "{mm.body_name(c)}" moves by other than one hinge (a leg has hinges only)')
        body.children.append(_body(mm, c, _hinge(mm, joints[0])))
    return body


def _weld(mm: _Model, body: Body, c: int) -> None:
    """A body without joints below ``body``: its geometry joins the body's; it must be massless."""
    if mm.m.body_mass[c] > 0:
        raise refuse(mm.path, f'body "{mm.body_name(c)}" is welded to "{body.name}" and has mass: merge them first')
    coll, vis, sites = _shapes(mm, c)
    body.collision, body.visual, body.frames = body.collision + coll, body.visual + vis, body.frames + sites
    for g in mm.kids[c]:
        if mm.joints(g):
            raise refuse(
                mm.path, f'body "{mm.body_name(g)}" hangs by a joint below the welded body "{mm.body_name(c)}"'
            )
        _weld(mm, body, g)


def _root(mm: _Model) -> int:
    """The torso: the one moving body on the world, with the plane's base joints."""
    m = mm.m
    if m.neq:
        raise refuse(mm.path, f"{m.neq} equality constraint(s): a closed chain (the family's legs are open chains)")
    roots = [b for b in mm.kids[0] if mm.joints(b) or m.body_subtreemass[b] > 0]
    if len(roots) != 1:
        raise refuse(mm.path, f"{len(roots)} moving bodies on the world: one robot expected")
    b = roots[0]
    kinds = [int(m.jnt_type[j]) for j in mm.joints(b)]
    if FREE in kinds:
        raise refuse(
            mm.path, f'body "{mm.body_name(b)}" has a free joint: a free-floating 3D robot (the family is planar)'
        )
    if not kinds:
        raise refuse(mm.path, f'body "{mm.body_name(b)}" is welded to the world: no walker')
    for j in mm.joints(b):
        axis = mm.d.xaxis[j]
        if m.jnt_type[j] == SLIDE and abs(axis[1]) > TOL:
            raise refuse(mm.path, f'joint "{mm.name(mm.mj.mjtObj.mjOBJ_JOINT, j)}" slides out of the x-z plane')
        if m.jnt_type[j] == HINGE:
            hinge_sign(mm.path, axis, f'the base joint "{mm.name(mm.mj.mjtObj.mjOBJ_JOINT, j)}"')
        if m.jnt_type[j] == BALL:
            raise refuse(mm.path, f'body "{mm.body_name(b)}" has a ball joint: a 3D base (the family is planar)')
    if kinds.count(SLIDE) > 2 or kinds.count(HINGE) > 1:
        raise refuse(mm.path, f'body "{mm.body_name(b)}" has more base joints than the plane\'s 3 freedoms')
    return b


def _model_name(path: Path) -> str | None:
    """The ``<mujoco model="...">`` attribute (MuJoCo loaded the file: it parses)."""
    return ET.parse(path).getroot().get("model")


def from_mjcf(path: str | Path, name: str | None = None) -> RobotDescription:
    """The description of the planar biped in the MJCF file ``path`` (named ``name``, default the model's).

    Raises:
        RobotError: one line naming the file and what does not fit the family.
    """
    path = Path(path)
    mm = _Model(path)
    g = mm.m.opt.gravity
    if abs(g[0]) > TOL or abs(g[1]) > TOL or not g[2] < 0:
        raise refuse(path, f"gravity ({g[0]:g}, {g[1]:g}, {g[2]:g}) is not straight down -z")
    root = _root(mm)
    mm.centre(root)
    torso = _body(mm, root, None)
    label = name or _model_name(path) or path.stem
    return describe(path, torso, label, float(-g[2]), f"imported from {path.name} (MJCF), <option gravity>", "MJCF")
