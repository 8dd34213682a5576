"""The ideal hybrid model's robot as a thin translucent second figure in the MuJoCo frame.

The ideal run's trajectory (the analytic coordinates ``q``, stance leg index ``stance`` and stance-foot world x
``foot_x``) gives the world positions of the robot's points, ``model.point(name, q) + (foot_x, 0)``, in the plane of
motion (world x-z, y = 0, the plane the MuJoCo robot moves in), of the robot's
:class:`~walker_mj.model.planar.PlanarModel` (each leg's foot, joints, hip; the torso's centre of mass).  Each frame
those points are drawn as extra capsules (each leg's links, hip to torso) and spheres (hip, torso) appended to the
renderer's ``MjvScene`` (``mjv_initGeom`` + ``mjv_connector``).

The ghost is secondary: thinner than the MuJoCo robot's geoms, pale and translucent.  Drawn in the robot's own plane it
would vanish inside the (thicker, opaque) robot wherever the two agree, so each point is moved along its ray from the
camera to a plane :data:`FRONT` in front of the robot: it projects to the same pixel as the ideal robot's point, and is
drawn over the MuJoCo robot."""

from __future__ import annotations

import dataclasses

import numpy as np

from walker_mj.exceptions import RenderError
from walker_mj.render.timeline import sample_indices

GHOST_RGBA = (0.75, 0.95, 1.0, 0.45)
"""Colour of the ghost (pale cyan, translucent); :data:`KEY_RGB` is how it reads on the backdrop."""

LEG_RADIUS = 0.007
"""Ghost leg and torso capsule radius [m] (the MuJoCo robot's legs are 0.02 m, its torso 0.03 m: robot.mjcf)."""

HIP_RADIUS = 0.015
"""Ghost hip sphere radius [m] (half the MuJoCo robot's torso capsule, which ends at the hip)."""

MASS_RADIUS = 0.0125
"""Ghost torso centre-of-mass sphere radius [m]."""

FRONT = -0.1
"""World y of the plane the ghost is drawn in [m]: its hip sphere lies wholly in front of the
robot's largest geom (the 0.03 m torso capsule) as seen by the side camera at y = -4 m."""


KEY_RGB = (168, 200, 208)
"""The ghost's colour as rendered over the backdrop (measured on a 640x480 frame), for the colour key [0-255]."""


@dataclasses.dataclass
class GhostFigure:
    """Per-frame world points of the ideal robot.

    Attributes:
        legs: (N, 2, K, 3) world positions along leg 0 and leg 1 (physical legs), foot first, the
            joints up the leg, the hip last (K = links per leg + 1) [m].
        hip: (N, 3) hip [m].
        torso: (N, 3) the torso's centre of mass [m].
    """

    legs: np.ndarray
    hip: np.ndarray
    torso: np.ndarray

    @classmethod
    def from_run(cls, result, times: np.ndarray, model) -> "GhostFigure":
        """Ghost poses, in the robot's plane y = 0, of ``result`` (normally the ideal run: a
        :class:`~walker_mj.walk.records.RunResult` with ``t``, ``q``, ``stance`` and ``foot_x`` in its trajectory) at
        the frame times [s] (after the run ends its last pose is held), of the points of ``model``, the robot's
        :class:`~walker_mj.model.planar.PlanarModel`."""
        traj = result.traj
        t = np.asarray(traj.get("t", ()), dtype=float)
        if t.size == 0:
            raise RenderError(f"the {result.engine} run has no trajectory for the ghost")
        idx = sample_indices(t, times)
        q = np.asarray(traj["q"], dtype=float)[idx]
        stance = np.asarray(traj["stance"]).astype(int)[idx]
        foot_x = np.asarray(traj["foot_x"], dtype=float)[idx]
        off = np.stack([foot_x, np.zeros_like(foot_x)], axis=1)

        def world(p2):
            p2 = p2 + off
            return np.stack([p2[:, 0], np.zeros(len(p2)), p2[:, 1]], axis=1)

        hip = world(model.point("hip", q))
        below_hip = [link.name for link in model.robot.leg[1:]][::-1]  # the joints atop the lower links, foot first
        joints = {side: [world(model.point(f"{side}_{n}_joint", q)) for n in below_hip] for side in ("stance", "swing")}
        stance_leg = [world(np.zeros((len(idx), 2))), *joints["stance"], hip]
        swing_leg = [world(model.point("swing_foot", q)), *joints["swing"], hip]
        legs = np.empty((len(idx), 2, len(stance_leg), 3))
        rows = np.arange(len(idx))
        legs[rows, stance] = np.stack(stance_leg, axis=1)
        legs[rows, 1 - stance] = np.stack(swing_leg, axis=1)
        return cls(legs=legs, hip=hip, torso=world(model.point(f"{model.robot.torso.name}_com", q)))

    def __len__(self) -> int:
        return len(self.hip)

    def decorate(self, k: int, scene) -> None:
        """Append frame ``k``'s ghost geoms (a capsule per leg link and one for the torso, 2 spheres) to ``scene``
        (after ``update``)."""
        import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

        k = min(int(k), len(self) - 1)
        links = [(leg, j) for leg in (0, 1) for j in range(self.legs.shape[2] - 1)]
        if scene.ngeom + len(links) + 3 > scene.maxgeom:
            return
        rgba = np.asarray(GHOST_RGBA, dtype=np.float32)
        eye = np.eye(3).ravel()
        cam = np.asarray(scene.camera[0].pos, dtype=float)
        front = lambda p: toward_camera(p, cam)  # noqa: E731
        hip, torso = front(self.hip[k]), front(self.torso[k])

        def add(kind, size, pos):
            g = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(g, kind, np.asarray(size, dtype=float), np.asarray(pos, dtype=float), eye, rgba)
            g.category = mujoco.mjtCatBit.mjCAT_DECOR
            scene.ngeom += 1
            return g

        capsule = mujoco.mjtGeom.mjGEOM_CAPSULE
        pairs = [(front(self.legs[k, leg, j]), front(self.legs[k, leg, j + 1])) for leg, j in links]
        for a, b in pairs + [(hip, torso)]:
            g = add(capsule, (LEG_RADIUS, 0.0, 0.0), hip)
            mujoco.mjv_connector(g, capsule, LEG_RADIUS, a, b)
        add(mujoco.mjtGeom.mjGEOM_SPHERE, (HIP_RADIUS,) * 3, hip)
        add(mujoco.mjtGeom.mjGEOM_SPHERE, (MASS_RADIUS,) * 3, torso)


def toward_camera(point: np.ndarray, camera: np.ndarray, y: float = FRONT) -> np.ndarray:
    """The point on the ray from ``camera`` through ``point`` whose world y is ``y`` [m].

    It projects to the same pixel as ``point`` (for a camera not in that plane).
    """
    p, c = np.asarray(point, dtype=float), np.asarray(camera, dtype=float)
    lam = (y - c[1]) / (p[1] - c[1])
    return c + lam * (p - c)
