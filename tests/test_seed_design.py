"""The seed's walker through the generic gait stack (`evaluate`, `optimize` without --robot), against the closed-form
oracle (ThreeLinkModel and the figures the former closed-form design wrote into the shipped files) and the public
fmincon anchors."""

import dataclasses
import json

import numpy as np
import pytest

from oracle.closed_form import from_seed_f, lam, q_of_s, seed_gait
from walker_mj.gait.virtual_constraints import SEED_F_PUBLISHED
from walker_mj.model.planar import PlanarModel
from walker_mj.robot.description import three_link_description

from walker_mj.api import load_gait

from walker_mj.cli.main import main
from walker_mj.gait.gaitfile import Gait, default_gait
from walker_mj.gait.library import nearest_gait
from walker_mj.gait.planar_design_check import design_check
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.gait.planar_invariance import invariance_defect
from walker_mj.gait.planar_metrics import orbit_metrics
from walker_mj.gait.gaitfile import seed_hzd
from walker_mj.gait.library import SEED_PROBLEM, as_three_link_gait, design_seed_walker, problem_of, seed_f_gait
from oracle.three_link import ThreeLinkModel


def closed_form_defect(gait: Gait) -> dict:
    """The oracle: the seed's impact-invariance defect on the closed-form ThreeLinkModel (Westervelt et al. 2007,
    eq. 6.57): impact the surface's tangent at q1-, compare q+ and dq+/dq1+ with b and db/dq1 at s(q1+), and alpha_0,
    alpha_1 with the invariant alpha_0 = q+_b, alpha_1 = alpha_0 + (q1- - q1+) / M dq+_b / dq+_1."""
    vc = gait.vc
    q_plus, dq_plus, _ = ThreeLinkModel(gait.params).impact(q_of_s(vc, 1.0), lam(vc, np.array(1.0)))
    b, db, _ = vc.eval_q1(q_plus[0])
    slope = dq_plus[1:] / dq_plus[0]
    a1 = q_plus[1:] + vc.dtheta / vc.degree * slope
    return {
        "position_rad": np.abs(q_plus[1:] - b),
        "slope": np.abs(slope - db),
        "phase_plus": float(vc.phase(q_plus[0])),
        "alpha0_rad": vc.alpha[:, 0] - q_plus[1:],
        "alpha1_rad": vc.alpha[:, 1] - a1,
    }


def _broken(gait: Gait, d0: float, d1: float) -> Gait:
    alpha = np.array(gait.vc.alpha)
    alpha[0, 0] += d0
    alpha[1, 1] += d1
    return dataclasses.replace(gait, vc=dataclasses.replace(gait.vc, alpha=alpha))


@pytest.mark.parametrize("d0,d1", [(0.0, 0.0), (1e-3, 0.0), (0.0, -2e-3), (0.02, 0.01)])
def test_generic_invariance_defect_equals_the_closed_form_oracle(d0, d1):
    """The generic impact-invariance defect of the default gait's constraints (moved off invariance by d0 on
    alpha_0 of q2, d1 on alpha_1 of q3) equals the closed form's, component by component, to 1e-10."""
    g = _broken(default_gait(), d0, d1)
    ours, oracle = (
        invariance_defect(seed_hzd(g)).to_dict(),
        closed_form_defect(g),
    )
    for key in ("position_rad", "slope", "alpha0_rad", "alpha1_rad"):
        np.testing.assert_allclose(ours[key], oracle[key], rtol=0, atol=1e-10)
    assert ours["phase_plus"] == pytest.approx(oracle["phase_plus"], abs=1e-10)
    assert (ours["worst"] > 1e-6) == (d0 != 0 or d1 != 0)


def test_seed_vector_packs_into_the_generic_gait_as_the_closed_form_does():
    """The seed's eq. 36 vector as a generic gait: alpha (impact invariance on the generic model) and the pre-impact
    rates equal the closed form's from_seed_f to 1e-12."""
    g, stated = seed_f_gait(SEED_F_PUBLISHED)
    vc, stated_cf = from_seed_f(ThreeLinkModel(g.params), SEED_F_PUBLISHED)
    np.testing.assert_allclose(g.vc.alpha, vc.alpha, rtol=0, atol=1e-12)
    assert (g.vc.q1_plus, stated) == pytest.approx((vc.q1_plus, stated_cf), abs=1e-12)
    np.testing.assert_allclose(g.dq_minus, lam(vc, np.array(1.0)) * stated_cf, rtol=1e-12, atol=1e-12)


def test_zero_dynamics_figures_equal_the_closed_form_files():
    """The generic zero dynamics' step of each shipped three-link gait (401 nodes) gives the period, step, delta^2 and
    the motor and seed-basis cost and peak torque the closed form wrote into the file, to 1e-7 relative."""
    for g in (default_gait(), nearest_gait(0.4), nearest_gait(1.0)):
        m = orbit_metrics(PlanarZeroDynamics.build(seed_hzd(g), 401))
        for key in ("step_period", "step_length", "delta2", "cost_motor", "cost_seed", "max_friction_ratio",
                    "mechanical_cot", "touchdown_vx", "touchdown_vy", "liftoff_vy", "min_dq1"):  # fmt: skip
            assert m[key] == pytest.approx(g.metrics[key], rel=1e-7), (g.name, key)
        for key in ("max_torque_motor", "max_torque_seed"):
            assert m[key] == pytest.approx(g.metrics[key], rel=1e-6), (g.name, key)


def test_design_check_names_what_the_closed_form_check_names():
    """The generic design check finds on the design grid what the former closed-form design recorded in the shipped
    files (nothing), and on the check grid the 1.00 m/s gait's 40 N m bound exceeded between the nodes only, by the
    0.0248 N m docs/gait_design.md states (to 1e-3 N m); the default gait violates nothing."""
    for g in (default_gait(), nearest_gait(1.0)):
        ours = design_check(seed_hzd(g), problem_of(g))
        on_grid = [k for k in ours["violations"] if f"({k} between the design grid's nodes only)" not in ours["text"]]
        assert on_grid == g.extra["design"]["violations"] == [], g.name
    assert ours["violations"] == ["torque"]
    assert -40.0 * ours["worst"]["torque"] == pytest.approx(0.0248, abs=1e-3)


@pytest.mark.slow  # about 10 s: every step of the Jacobian integrates the corrected law (test_evaluate_rabbit_... is fast)
def test_evaluate_default_poincare_spectral_radius_is_delta2(capsys):
    """`evaluate default --poincare --simulate 2`: the full-order map's fixed point under the seed's gains (3200/320,
    correction at s = 0.2) is the zero dynamics' orbit (period to 1e-8 relative) and its spectral radius is the zero
    dynamics' delta^2 to 1e-4 (the transverse eigenvalues vanish at high gain; Westervelt et al. 2007, ch. 6); the
    generic ideal engine walks it ok at the period."""
    assert main(["evaluate", "default", "--poincare", "--simulate", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    orbit, m = out["full_order_poincare"], out["metrics"]
    assert orbit["exists"] and orbit["residual"] < 1e-9
    assert orbit["step_period"] == pytest.approx(m["step_period"], rel=1e-8)
    assert orbit["spectral_radius"] == pytest.approx(m["delta2"], abs=1e-4)
    sim = out["full_order_simulation"]
    assert sim["status"] == "ok" and sim["step_period"] == pytest.approx(m["step_period"], rel=1e-6)


def test_the_shipped_seed_file_is_the_published_gait():
    """``seed.json`` is the seed report's eq. 36 as published: its Bezier coefficients, phase ends and pre-impact
    state are those :func:`from_seed_f` gives from the published 8-vector on three_link.json's model, exactly."""
    vc, dq1 = from_seed_f(PlanarModel(three_link_description()), SEED_F_PUBLISHED)
    g = seed_gait()
    assert np.array_equal(g.vc.alpha, vc.alpha) and (g.vc.q1_plus, g.vc.q1_minus) == (vc.q1_plus, vc.q1_minus)
    assert np.array_equal(g.q_minus, q_of_s(vc, 1.0)) and np.array_equal(g.dq_minus, lam(vc, np.array(1.0)) * dq1)


def test_optimize_without_robot_writes_a_walkable_gait(tmp_path, capsys):
    """`optimize` without --robot (the seed's walker, its default problem: the seed's constraint set) writes a
    robot-generic gait file of three_link.json at 0.6 m/s within 40 N m (the 401-point zero dynamics' orbit, 1e-6),
    reaching the former closed-form optimum (cost in the motor basis 291.2149 on the 401-point grid, 1e-6), that
    `evaluate` finds periodic and the generic ideal engine walks ok at its orbit's period (1e-6 relative)."""
    out = tmp_path / "g.json"
    assert main(["optimize", "--quiet", "--out", str(out)]) == 0
    g = load_gait(out)
    assert g.plant.name == "three_link" and g.doc["problem"]["constraints"] == "seed"
    assert g.metrics["speed"] == pytest.approx(0.6, rel=1e-6) and g.metrics["max_torque"] <= 40 * (1 + 1e-6)
    assert g.metrics["cost_per_step"] / g.metrics["step_length"] == pytest.approx(291.2149232, rel=1e-6)
    assert invariance_defect(g.hzd).holds()
    capsys.readouterr()
    assert main(["evaluate", str(out)]) == 0
    assert json.loads(capsys.readouterr().out)["periodic_orbit_exists"] is True
    assert (
        main(
            ["simulate", "--gait", str(out), "--steps", "2", "--no-plots", "--quiet", "--out", str(tmp_path / "r.json")]
        )
        == 0
    )
    run = json.loads((tmp_path / "r.json").read_text())
    assert run["status"] == "ok" and run["steps"][-1]["period"] == pytest.approx(g.reference().period, rel=1e-6)


def test_seed_basis_design_reproduces_the_closed_form_default_gait():
    """The generic design under the default gait's own problem (its closed-form settings: the 40 N m bound and the
    cost on the seed's (u2, u3)) reaches the closed form's optimum: seed-basis cost to 1e-7, period to 1e-5
    relative, every coefficient within 1e-3 rad (the optimum is flat along a few directions)."""
    g = default_gait()
    problem = problem_of(g)
    assert problem.torque_basis == "seed" and problem.torque_max == 40.0
    r = design_seed_walker(problem=problem)
    new = as_three_link_gait(r["model"], problem, r["x"], g.params, "again", {})
    assert r["ok"] and new.metrics["cost_seed"] == pytest.approx(g.metrics["cost_seed"], rel=1e-7)
    assert new.metrics["step_period"] == pytest.approx(g.metrics["step_period"], rel=1e-5)
    assert np.abs(new.vc.alpha - g.vc.alpha).max() < 1e-3


ANCHORS = [
    pytest.param(1.0, 37.0, 0.02, 423.3, id="B: 1.0 m/s, |tau| <= 37 N m, 2 cm", marks=pytest.mark.slow),
    pytest.param(0.5, 40.0, 0.05, 296.0, id="A: 0.5 m/s, |tau| <= 40 N m, 5 cm", marks=pytest.mark.slow),
]


@pytest.mark.parametrize("speed,torque,clearance,anchor", ANCHORS)
def test_generic_design_beats_the_public_anchors(speed, torque, clearance, anchor):
    """The generic design of the seed's walker (degree 8, mu 0.6, the seed's constraint set with the clearance named)
    beats the public fmincon anchors' motor-basis cost (296.0 at >= 0.5 m/s within 40 N m, here at 0.5 m/s; 423.3 at
    1.0 m/s within 37 N m) within their motor torque bound, at their speed."""
    problem = dataclasses.replace(
        SEED_PROBLEM, speed=speed, torque_max=torque, clearance=clearance, mu=0.6, touchdown_vx_max=None,
        touchdown_vy_max=None,
    )  # fmt: skip
    r = design_seed_walker(problem=problem)
    m = r["fine"]["metrics"]
    assert r["ok"] and m["cost_per_distance"] < anchor
    assert m["speed"] == pytest.approx(speed, rel=1e-6) and m["peak_torque"] <= torque * (1 + 1e-4)


def test_evaluate_rabbit_full_order_map_is_its_zero_dynamics(capsys):
    """`evaluate --robot rabbit --poincare --simulate 2`, the same code for a described robot: the full-order fixed
    point under RABBIT's gains (400/40) is its zero dynamics' orbit (period to 1e-8) with spectral radius delta^2
    (to 1e-6), and its ideal walk is ok."""
    assert main(["evaluate", "--robot", "rabbit", "--poincare", "--simulate", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    orbit, m = out["full_order_poincare"], out["metrics"]
    assert orbit["exists"] and orbit["step_period"] == pytest.approx(m["step_period"], rel=1e-8)
    assert orbit["spectral_radius"] == pytest.approx(m["delta2"], abs=1e-6)
    assert out["full_order_simulation"]["status"] == "ok" and out["design_metrics"]["period"] > 0
