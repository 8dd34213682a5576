"""MuJoCo against the analytic model without contact, the seed's walker on the generic stack (its description's
generated MJCF against PlanarModel): mass matrix, accelerations, energy, a free swing."""

import dataclasses
import math

import pytest

from walker_mj.compare import dynamics as cd
from walker_mj.compare import free_dynamics as fd
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot

SEED = load_robot("three-link")
START = ((0.2, -0.4, math.pi + 0.1), (-1.5, 2.0, 1.0))


def _other(robot):
    """The seed's walker with other lengths and masses (the MJCF writer carries the numbers)."""
    leg = dataclasses.replace(robot.leg[0], length=0.8, mass=3.0, com=0.3)
    return dataclasses.replace(robot, leg=(leg,), torso=dataclasses.replace(robot.torso, mass=26.0, inertia=1.1))


@pytest.mark.parametrize("robot", [SEED, _other(SEED)], ids=["seed", "other"])
def test_mass_matrix_matches_extended_inertia(robot):
    """J^T M J of MuJoCo's mass matrix equals De to 1e-6 (target), and to 1e-12 once the MJCF's 1e-9 kg m^2 floor
    inertias are in the model."""
    model = PlanarModel(robot)
    states = cd.model_states(model, 10)
    assert cd.mujoco_residuals(robot, states, model)["mass_matrix"] <= 1e-6
    floors = PlanarModel(cd.mjcf_inertias(robot))
    assert cd.mujoco_residuals(robot, states, floors)["mass_matrix"] <= 1e-12


def test_free_accelerations_and_energy_match_extended_model():
    """Contact-free accelerations under random motor commands agree with the extended model to 1e-6 (target); with
    the stance end at rest data.energy equals the model's energy + m_tot g z_st to 1e-9 (the floor inertias' kinetic
    energy, ~1e-9 J against ~600 J, is the only difference)."""
    model = PlanarModel(SEED)
    r = fd.free_residuals(SEED, cd.model_states(model, 10), model)
    assert r["free_acceleration"] <= 1e-6
    assert r["energy"] <= 1e-9


def test_rk4_free_swing_conserves_energy_and_follows_analytic_trajectory():
    """A passive free swing with RK4 at 0.1 ms conserves energy to 1e-9 and stays within 1e-7 of the analytic path."""
    r = fd.free_swing(SEED, *START, duration=0.2)
    assert r["energy_drift_rel"] <= 1e-9
    assert r["state_error"] <= 1e-7


def test_implicitfast_energy_drift_is_first_order_in_timestep():
    """implicitfast (no damping: semi-implicit Euler) drifts in energy roughly in proportion to the timestep."""
    coarse = fd.free_swing(SEED, *START, duration=0.2, timestep=4e-4, integrator="implicitfast")
    fine = fd.free_swing(SEED, *START, duration=0.2, timestep=2e-4, integrator="implicitfast")
    assert 0.3 * coarse["energy_drift_rel"] < fine["energy_drift_rel"] < 0.7 * coarse["energy_drift_rel"]
