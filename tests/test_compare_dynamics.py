"""MuJoCo against the analytic model without contact: mass matrix, accelerations, energy."""

from walker_mj.compare import dynamics as cd
from walker_mj.params import WalkerParams


def test_mass_matrix_matches_extended_inertia():
    """MuJoCo's mass matrix equals J^T De J to 1e-6 (target), and to 1e-12 once the 1e-9 kg m^2 inertias are added."""
    r = cd.mass_matrix_error(n=10)
    assert r["max_rel_error"] <= 1e-6
    assert r["max_rel_error_with_rot_inertia"] <= 1e-12


def test_mass_matrix_matches_for_other_parameters():
    """The mass-matrix agreement holds for a non-default parameter set (loader writes the numbers)."""
    p = WalkerParams(r=0.8, l=0.7, m=3.0, m_hip=20.0, m_torso=6.0, g=9.5)
    assert cd.mass_matrix_error(p, n=6)["max_rel_error"] <= 1e-6


def test_free_accelerations_match_extended_model():
    """Contact-free accelerations under random torques agree with De^-1 (Be u - He) to 1e-6 relative (target)."""
    r = cd.free_acceleration_error(n=10)
    assert r["max_rel_error"] <= 1e-6
    assert r["pinned_rel_error"] <= 1e-6


def test_mujoco_energy_equals_analytic_energy_of_same_state():
    """data.energy (mjENBL_ENERGY) equals K + V of the analytic model at the mapped state to 1e-9 relative.

    The only expected difference is the 1e-9 kg m^2 rotational inertias' kinetic energy
    (~1e-9 J against ~600 J), so 1e-9 relative leaves a margin of ~400x.
    """
    r = cd.free_swing(duration=0.2).metrics()
    assert r["energy_map_max_rel_error"] <= 1e-9


def test_mujoco_energy_equals_three_link_energy_with_foot_at_rest():
    """With the stance foot at rest, data.energy equals ThreeLinkModel.energy(q, dq) + m_tot g z_st to 1e-9 relative."""
    r = cd.energy_error(n=10)
    assert r["max_rel_error"] <= 1e-9


def test_rk4_free_swing_conserves_energy_and_follows_analytic_trajectory():
    """A passive free swing with RK4 at 0.1 ms conserves energy to 1e-9 and stays within 1e-7 of the analytic path."""
    r = cd.free_swing(duration=0.2).metrics()
    assert r["mujoco_energy_drift_rel"] <= 1e-9
    assert r["state_error"] <= 1e-7
    assert r["rate_error"] <= 1e-6


def test_implicitfast_energy_drift_is_first_order_in_timestep():
    """implicitfast (no damping: semi-implicit Euler) drifts in energy roughly in proportion to the timestep."""
    coarse = cd.free_swing(duration=0.2, timestep=4e-4, integrator="implicitfast").metrics()
    fine = cd.free_swing(duration=0.2, timestep=2e-4, integrator="implicitfast").metrics()
    assert fine["mujoco_energy_drift"] < 0.7 * coarse["mujoco_energy_drift"]
    assert fine["mujoco_energy_drift"] > 0.3 * coarse["mujoco_energy_drift"]
