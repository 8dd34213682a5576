"""A three-link gait file read as a described robot's gait: the seed's walker through the generic stack.

The seed's virtual constraints ``(q2, q3) = b(s)``, ``s = (q1 - q1+) / (q1- - q1+)``, are the generic HZD's on
``three_link.json`` exactly: for legs of one link the generic coordinates are the seed's (q1 absolute, q2 and q3
relative to the stance leg, :mod:`walker_mj.model.planar`) and the phase is ``theta = q[0]``
(:mod:`walker_mj.gait.planar_phase`).  :func:`seed_gait_doc` packs a three-link :class:`~walker_mj.gait.gaitfile.Gait`
into the generic gait file's decision vector (q-, alpha_2 .. alpha_{M-1}, zeta-); alpha_0, alpha_1 follow again from
impact invariance on the generic model, and zeta- is the fixed point of the generic zero dynamics.  It is how the
closed form serves as the generic stack's oracle (tests/test_one_stack.py).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walker_mj.gait.planar_hzd import PlanarHZD, PlanarZeroDynamics
from walker_mj.gait.planar_optimize import GaitProblem, pack
from walker_mj.model.planar import PlanarModel
from walker_mj.robot.description import RobotDescription, three_link_description
from walker_mj.robot.identity import robot_sha256

ZERO_DYNAMICS_GRID = 401
"""Phase-grid points of the zero dynamics whose fixed point gives the file's zeta-."""


def seed_hzd(gait, robot: RobotDescription | None = None) -> PlanarHZD:
    """The three-link gait's virtual constraints as a generic HZD on ``robot`` (default: its params' description)."""
    model = PlanarModel(robot or three_link_description(gait.params))
    if model.robot.n_links != 1:
        raise ValueError(f"robot '{model.robot.name}': a three-link gait needs legs of one link")
    c = np.eye(model.n)[0]
    return PlanarHZD(model, np.array(gait.vc.alpha, dtype=float), gait.vc.q1_plus, gait.vc.q1_minus, c)


def seed_gait_doc(gait, robot: RobotDescription | None = None, mu: float | None = None) -> dict:
    """The generic gait file's document of a three-link gait, designed for ``robot`` (its sha256 recorded;
    default: the description of the gait's params); ``mu``: the impact's friction cone (default: the design's)."""
    hzd = seed_hzd(gait, robot)
    zm = PlanarZeroDynamics.build(hzd, ZERO_DYNAMICS_GRID).zeta_star
    design = gait.extra.get("design") or {}
    stated = design.get("problem") or design.get("settings") or {}  # a generic design's problem, a closed form's
    problem = GaitProblem(degree=gait.vc.degree, mu=float(mu or stated.get("mu", GaitProblem.mu)))
    return {
        "robot": hzd.model.robot.name,
        "robot_sha256": robot_sha256(hzd.model.robot),
        "rotor_inertia_modelled": True,
        "problem": dataclasses.asdict(problem),
        "x": [float(v) for v in pack(hzd, zm)],
        "metrics": {},
        "source": f"three-link gait '{gait.name}' (walker_mj.gait.planar_seed.seed_gait_doc)",
    }
