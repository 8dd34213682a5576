"""Drake on the seed's walker's description (its generated MJCF) against the closed-form oracle and MuJoCo (skipped
when Drake is absent)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from walker_mj.params import WalkerParams
from walker_mj.robot.description import three_link_description


@pytest.fixture(scope="module")
def drake():
    """pydrake, or skip the test."""
    return pytest.importorskip("pydrake.all")


def test_mass_matrix_matches_the_closed_form_and_mujoco(drake, rng):
    """Drake's CalcMassMatrix of the three-link description's MJCF (default and scaled parameters: the numbers at
    full precision) is MuJoCo's (1e-12) and, in the extended coordinates, the closed form's De (1e-8: the legs'
    1e-9 kg m^2 floor inertia)."""
    import mujoco
    from conftest import random_params

    from oracle.three_link import ThreeLinkModel
    from walker_mj.model.floating import floating_jacobian, floating_qpos, floating_qvel
    from walker_mj.sim.drake_model import DrakeWalker
    from walker_mj.sim.mujoco_robot import RobotWalker

    for p in (WalkerParams(), random_params(rng), random_params(rng)):
        robot, oracle = three_link_description(p), ThreeLinkModel(p)
        dw, mw = DrakeWalker(robot=robot), RobotWalker(robot)
        model, M = mw.layout.model, np.zeros((5, 5))
        for stance in (0, 1):
            q = np.array([rng.uniform(-0.5, 0.5), rng.uniform(-1, 1), math.pi + rng.uniform(-0.5, 0.5)])
            qpos, qvel = (
                floating_qpos(model, q, (0.3, 0.0), stance),
                floating_qvel(model, q, np.ones(3), (0, 0), stance),
            )
            dw.set_qpos_qvel(qpos, qvel)
            mw.data.qpos[:], mw.data.qvel[:] = qpos, qvel
            mujoco.mj_forward(mw.model, mw.data)
            mujoco.mj_fullM(mw.model, mw.data, M)
            Md = dw.mass_matrix()
            assert np.abs(Md - M).max() < 1e-12 * np.abs(M).max()
            J = floating_jacobian(model, q, stance)
            assert np.abs(J.T @ Md @ J - oracle.De(q)).max() < 1e-8 * np.abs(oracle.De(q)).max()
