"""The ideal hybrid model's robot as a translucent second figure in the MuJoCo frame.

The ideal run's trajectory (seed coordinates ``q``, stance leg index ``stance`` and
stance-foot world x ``foot_x``) gives the world positions of the robot's points,
``ThreeLinkModel.point(name, q) + (foot_x, 0)``, in the plane of motion (world
x-z, y = 0, the plane the MuJoCo robot moves in).  Each frame those points are
drawn as extra capsules and spheres appended to the renderer's ``MjvScene``
(``mjv_initGeom`` + ``mjv_connector``), slightly thicker than the MuJoCo robot's
geoms and translucent, so the two engines can be compared by eye: where they agree
the MuJoCo robot is seen inside a pale halo.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walker_mj.exceptions import RenderError

GHOST_RGBA = (0.95, 0.95, 1.0, 0.35)
"""Colour of the ghost (pale, translucent)."""

LEG_RADIUS = 0.03
"""Ghost leg and torso capsule radius [m] (the MuJoCo robot's legs are 0.015 m)."""

HIP_RADIUS = 0.08
"""Ghost hip sphere radius [m] (MuJoCo robot: 0.06 m)."""

MASS_RADIUS = 0.065
"""Ghost torso-mass sphere radius [m] (MuJoCo robot: 0.05 m)."""


@dataclasses.dataclass
class GhostFigure:
    """Per-frame world points of the ideal robot.

    Attributes:
        feet: (N, 2, 3) world positions of foot 0 and foot 1 (physical legs) [m].
        hip: (N, 3) hip [m].
        torso: (N, 3) torso point mass [m].
        rgba: Colour.
    """

    feet: np.ndarray
    hip: np.ndarray
    torso: np.ndarray
    rgba: tuple = GHOST_RGBA

    @classmethod
    def from_run(cls, result, params, times: np.ndarray, y: float = 0.0) -> "GhostFigure":
        """Ghost poses of ``result`` (normally the ideal run) at the frame times.

        Args:
            result: :class:`~walker_mj.sim.records.RunResult` with ``t``, ``q``,
                ``stance`` and ``foot_x`` in its trajectory.
            params: Its :class:`~walker_mj.params.WalkerParams`.
            times: Frame times [s]; after the run ends its last pose is held.
            y: World y of the figure's plane [m].
        """
        from walker_mj.model.three_link import ThreeLinkModel
        from walker_mj.render.video import sample_indices

        traj = result.traj
        t = np.asarray(traj.get("t", ()), dtype=float)
        if t.size == 0:
            raise RenderError(f"the {result.engine} run has no trajectory for the ghost")
        idx = sample_indices(t, times)
        q = np.asarray(traj["q"], dtype=float)[idx]
        stance = np.asarray(traj["stance"]).astype(int)[idx]
        foot_x = np.asarray(traj["foot_x"], dtype=float)[idx]
        model = ThreeLinkModel(params)
        off = np.stack([foot_x, np.zeros_like(foot_x)], axis=1)

        def world(p2):
            p2 = p2 + off
            return np.stack([p2[:, 0], np.full(len(p2), y), p2[:, 1]], axis=1)

        stance_foot = world(np.zeros((len(idx), 2)))
        swing_foot = world(model.point("swing_foot", q))
        feet = np.empty((len(idx), 2, 3))
        rows = np.arange(len(idx))
        feet[rows, stance] = stance_foot
        feet[rows, 1 - stance] = swing_foot
        return cls(feet=feet, hip=world(model.point("hip", q)), torso=world(model.point("torso", q)))

    def __len__(self) -> int:
        return len(self.hip)

    def decorate(self, k: int, scene) -> None:
        """Append frame ``k``'s ghost geoms (3 capsules, 2 spheres) to ``scene``."""
        import mujoco

        k = min(int(k), len(self) - 1)
        if scene.ngeom + 5 > scene.maxgeom:
            return
        rgba = np.asarray(self.rgba, dtype=np.float32)
        eye = np.eye(3).ravel()
        hip = self.hip[k]

        def add(kind, size, pos):
            g = scene.geoms[scene.ngeom]
            mujoco.mjv_initGeom(g, kind, np.asarray(size, dtype=float), np.asarray(pos, dtype=float), eye, rgba)
            g.category = mujoco.mjtCatBit.mjCAT_DECOR
            scene.ngeom += 1
            return g

        capsule = mujoco.mjtGeom.mjGEOM_CAPSULE
        for a, b in ((self.feet[k, 0], hip), (self.feet[k, 1], hip), (hip, self.torso[k])):
            g = add(capsule, (LEG_RADIUS, 0.0, 0.0), hip)
            mujoco.mjv_connector(g, capsule, LEG_RADIUS, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
        add(mujoco.mjtGeom.mjGEOM_SPHERE, (HIP_RADIUS,) * 3, hip)
        add(mujoco.mjtGeom.mjGEOM_SPHERE, (MASS_RADIUS,) * 3, self.torso[k])
