"""The MuJoCo sections of the one compare report, for any robot (walker_mj.compare.report_sections): free
accelerations and energy against MuJoCo, the isolated impact against the rigid map, MuJoCo's own Poincare map
against the ideal one, and the settings slice's score."""

from __future__ import annotations

import math

import numpy as np
import pytest

from walker_mj.api import load_gait
from walker_mj.compare import dynamics, free_dynamics, ground_force, mujoco_poincare, report_sections, robot_impact
from walker_mj.gait.robot_gait import as_robot_gait
from oracle.three_link import ThreeLinkModel
from walker_mj.sim.mujoco_settings import default_settings


@pytest.fixture(scope="module")
def seed():
    return as_robot_gait(load_gait("default", "three-link"))


@pytest.mark.parametrize("robot", ["three-link", "rabbit"])
def test_free_accelerations_and_energy_equal_mujocos(robot):
    """Contacts and limits off, random motor commands: MuJoCo's qacc is the model's extended dynamics under MuJoCo's
    own generalised motor force, and data.energy the model's energy plus m g z_st (the stance end at rest).  The
    seed's walker carries MuJoCo's 1e-9 kg m^2 rotational inertias: 1e-8, not rounding."""
    g = as_robot_gait(load_gait("default", robot))
    model = g.model()
    res = free_dynamics.free_residuals(g.plant, dynamics.model_states(model, 8), model)
    assert res["free_acceleration"] < 1e-8 and res["energy"] < 1e-8, res


def test_the_generic_energy_is_the_closed_form_oracles(seed):
    """The energy the free check holds MuJoCo to is ThreeLinkModel's (the independent oracle, the seed's parameters) at the same states."""
    model, oracle = seed.model(), ThreeLinkModel()
    for q, dq, _, _ in dynamics.model_states(model, 5):
        assert float(model.energy(q, dq)) == pytest.approx(float(oracle.energy(q, dq)), rel=1e-12, abs=1e-9)


def test_the_isolated_impact_meets_the_rigid_map(seed):
    """The seed's walker at the matched contact: dq+ within 5 %, the impulse within 10 % of the map's F2, and the
    rigid map conserves the angular momentum about the impact point (ratio 1)."""
    imp = robot_impact.isolated_impact(seed, default_settings())
    assert imp["dq_plus_error"] < 0.05 and imp["impulse_error"] < 0.10, imp
    assert imp["ratio_ideal"] == pytest.approx(1.0, abs=1e-12)
    assert 0.0 < imp["duration"] < 0.005
    # most of the gap is gravity acting during the finite impact: the rigid dq+ carried on passively is closer
    assert imp["dq_plus_error_passive_ref"] < min(0.01, imp["dq_plus_error"])


def test_mujocos_poincare_map_has_the_ideal_dominant_eigenvalue(seed):
    """MuJoCo's finite-difference map on the switching surface (2 n - 1 = 5 coordinates): its largest eigenvalue is
    the zero dynamics' delta^2 within 0.01 (both stable), the transverse ones small under feedback linearisation."""
    pc = mujoco_poincare.mujoco_poincare(seed, seed.default_gains, default_settings())
    moduli = [math.hypot(*e) for e in pc["eigenvalues"]]
    assert len(moduli) == 5
    assert abs(pc["dominant"] - seed.zero_dynamics.delta2) < 0.01, (pc["dominant"], seed.zero_dynamics.delta2)
    assert max(moduli[1:]) < 0.05 and pc["fixed_point_residual"] < 0.01


def test_the_section_basis_is_tangent_to_the_switching_surface(seed):
    model = seed.model()
    q = np.asarray(seed.q_minus, float)
    basis = mujoco_poincare.section_basis(model, q)
    row = model.point_jacobian("swing_foot", q)[1]
    assert basis.shape == (6, 5) and np.abs(row @ basis[:3]).max() < 1e-12
    assert np.linalg.matrix_rank(basis) == 5


def test_a_slice_row_scores_its_worst_error_against_its_target():
    ok = {"status": "ok", "max_period_error": 0.005, "dq1_error": -0.01}
    assert report_sections.score(ok) == pytest.approx(0.5)
    assert report_sections.score(ok | {"dq1_error": 0.04}) == pytest.approx(2.0)
    assert report_sections.score(ok | {"status": "slipping"}) is None
    assert report_sections.score(ok | {"impact": {"dq_plus_error": 0.1}}) == pytest.approx(2.0)
    lines = report_sections.best_line(
        report_sections.scored([ok | {"case": "a"}, ok | {"case": "b", "max_period_error": 0.002, "dq1_error": 0.0}])
    )
    assert "best: b (0.20)" in lines[-1]


@pytest.mark.parametrize("robot", ["three-link", "rabbit"])
def test_mujocos_stance_force_is_the_analytic_one_once_settled(robot):
    """One stance phase at the matched contact: after the unloaded start's ringing, MuJoCo's floor force is the
    analytic single-support force at the same state and input within 1 % RMS (of the normal force), the mean
    normal forces within 0.5 %, and the foot is unloaded on under 1 % of the ticks."""
    g = as_robot_gait(load_gait("default", robot))
    grf = ground_force.stance_force(g, g.default_gains, default_settings())
    assert grf["rel_rms_settled"] < 0.01, grf
    assert grf["mean_normal_mujoco"] == pytest.approx(grf["mean_normal_analytic"], rel=5e-3)
    assert grf["lost_contact_fraction"] < 0.01 and grf["duration"] == pytest.approx(g.reference().period, rel=0.02)


def test_mujocos_map_off_its_fixed_point_meets_no_target():
    """A map linearised where MuJoCo's walk is not (|P(z*) - z*| / |z*| above 1 %) gives no verdict on its orbit."""
    from walker_mj.compare.registry_report import headline

    def rows(residual):
        return headline({"mujoco_poincare": {"dominant": 0.6, "fixed_point_residual": residual}, "rows": []})

    assert rows(0.001)[0]["met"] and not rows(0.03)[0]["met"]
    assert "off its fixed point by 3.0 %" in rows(0.03)[0]["walk"]
