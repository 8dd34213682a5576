"""The seed's walker's zero dynamics on the generic stack (:class:`~walker_mj.gait.planar_hzd.PlanarZeroDynamics`)
against an ODE of the closed-form ThreeLinkModel (the oracle), its momentum and forces, and the full-order walk."""

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

import walker_mj
from conftest import zero_dynamics_ode
from walker_mj import engines
from walker_mj.gait.gaitfile import Gait, default_gait
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.gait.planar_metrics import orbit_metrics
from walker_mj.gait.gaitfile import seed_hzd
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.gait.virtual_constraints import SEED_F_PUBLISHED
from oracle.three_link import ThreeLinkModel
from oracle.closed_form import lam, seed_gait

REL = 5e-3  # the cross-check tolerance (0.5 %)
TIGHT = {"rtol": 1e-10, "atol": 1e-10}


@pytest.fixture(scope="module")
def gait() -> Gait:
    return default_gait()


@pytest.fixture(scope="module")
def zd(gait):
    return PlanarZeroDynamics.build(seed_hzd(gait), 401)


@pytest.fixture(scope="module")
def orbit(zd):
    o = zd.orbit()
    return {**o, "t": zd.hzd.dtheta * cumulative_simpson(1.0 / o["w"], x=zd.s, initial=0.0)}


@pytest.fixture(scope="module")
def full_run(gait):
    return walker_mj.simulate(gait, engine="ideal", steps=3, settings=TIGHT)


def test_default_gait_is_shipped_and_designed():
    """The default gait is the optimised one (not the seed) and has a periodic orbit between 0.5 and 0.8 m/s."""
    g = default_gait()
    assert g.name == "default"
    assert 0.5 <= g.metrics["speed"] <= 0.8


def test_fixed_point_matches_ode_integration(gait, zd, orbit):
    """Integrating the zero dynamics (the closed-form model's unactuated row) from the orbit's post-impact rate
    returns its dq1- at q1- after its period, along its dq1(t) (1e-6); sigma+ = delta sigma- (1e-10)."""
    model = ThreeLinkModel(gait.params)
    dq = orbit["dq"]
    t_end, dq1_end, sol = zero_dynamics_ode(model, gait.vc, float(dq[0, 0]))
    assert dq1_end == pytest.approx(dq[-1, 0], rel=1e-6) and t_end == pytest.approx(orbit["period"], rel=1e-6)
    np.testing.assert_allclose(sol.sol(orbit["t"][::10])[1], dq[::10, 0], rtol=1e-6)
    assert zd.kappa1[0] * dq[0, 0] == pytest.approx(zd.delta * zd.kappa1[-1] * dq[-1, 0], rel=1e-10)


def test_angular_momentum_is_sigma(gait, zd, orbit):
    """sigma = kappa1 dq1 is the closed form's angular momentum about the stance foot (1e-10) on the whole orbit,
    and zeta = sigma^2 / 2 (1e-8)."""
    L = ThreeLinkModel(gait.params).angular_momentum(zd.q, orbit["dq"])
    np.testing.assert_allclose(L, zd.kappa1 * orbit["dq"][:, 0], rtol=1e-10)
    np.testing.assert_allclose(0.5 * L**2, zd.zeta(), rtol=1e-8)


def test_grf_and_accelerations_consistent_with_forward_dynamics(gait, zd, orbit):
    """The orbit's ddq is the closed form's forward dynamics under the orbit's torques, and its ground force the
    closed form's stance force (1e-8 relative)."""
    model = ThreeLinkModel(gait.params)
    ddq = model.accel(zd.q, orbit["dq"], orbit["u"])
    np.testing.assert_allclose(ddq, orbit["ddq"], atol=1e-8 * np.max(np.abs(orbit["ddq"])))
    F = model.stance_force(zd.q, orbit["dq"], ddq)
    np.testing.assert_allclose(F, orbit["force"], atol=1e-8 * np.max(np.abs(F)))
    assert 0.3 * model.m_total * model.params.g < np.mean(F[:, 1]) < 2.0 * model.m_total * model.params.g


def test_full_order_simulation_agrees(gait, zd, full_run):
    """The full-order closed-loop walk from the fixed point repeats the zero dynamics' orbit (0.5 %)."""
    m = orbit_metrics(zd)
    dq_minus = zd.orbit()["dq"][-1]
    assert full_run.status == "ok" and full_run.n_steps == 3
    for st in full_run.steps:
        assert st.period == pytest.approx(m["step_period"], rel=REL)
        assert st.step_length == pytest.approx(m["step_length"], rel=REL)
        assert st.dq1_minus == pytest.approx(m["dq1_minus"], rel=REL)
        np.testing.assert_allclose(st.dq_minus, dq_minus, rtol=REL, atol=1e-6)


def test_full_order_torques_and_grf_agree(gait, full_run):
    """Sampled torques and stance forces of the full-order walk equal the zero dynamics' at the same q1 (0.5 % of
    peak), the forces from the closed form's forward dynamics under the sampled torques."""
    model = ThreeLinkModel(gait.params)
    fine = PlanarZeroDynamics.build(seed_hzd(gait), 2001)  # fine grid: interpolation error << 0.5 %
    o = fine.orbit()
    tr = full_run.traj
    first = tr["stance"] == tr["stance"][0]
    q, dq, u = tr["q"][first], tr["dq"][first], tr["u"][first]
    s = gait.vc.phase(q[:, 0])
    keep = (s > 0.01) & (s < 0.99)
    u_zd = np.column_stack([np.interp(s[keep], fine.s, o["u"][:, i]) for i in range(2)])
    assert np.max(np.abs(u[keep] - u_zd)) < REL * np.max(np.abs(o["u"]))
    F = model.stance_force(q[keep], dq[keep], model.accel(q[keep], dq[keep], u[keep]))
    F_zd = np.column_stack([np.interp(s[keep], fine.s, o["force"][:, i]) for i in range(2)])
    assert np.max(np.abs(F - F_zd)) < REL * np.max(np.abs(o["force"]))


def test_delta2_is_the_zero_dynamics_contraction(gait, zd, orbit):
    """Starting on the manifold off the fixed point (the closed form's impact), one full-order step shrinks the zeta-
    error by delta^2 (0.5 %), and the restricted map zeta- -> delta^2 zeta- - V(theta-) predicts the step (1e-6)."""
    model = ThreeLinkModel(gait.params)
    dq1 = 1.02 * orbit["dq"][-1, 0]
    start = model.impact(zd.q[-1], lam(gait.vc, np.array(1.0)) * dq1)[:2]
    rg = as_robot_gait(gait)
    run = engines.get("ideal").run(rg, 1, gains=rg.default_gains, start=start, settings=TIGHT)
    k1, zeta_star = zd.kappa1[-1], zd.zeta_star
    e0 = 0.5 * (k1 * dq1) ** 2 - zeta_star
    e1 = 0.5 * (k1 * run.steps[0].dq1_minus) ** 2 - zeta_star
    assert e1 / e0 == pytest.approx(zd.delta2, rel=REL)
    predicted = -np.sqrt(2.0 * (zd.delta2 * 0.5 * (k1 * dq1) ** 2 - zd.V[-1])) / abs(k1)
    assert predicted == pytest.approx(zero_dynamics_ode(model, gait.vc, float(start[1][0]))[1], rel=1e-6)


def test_grid_refinement_converges(gait):
    """The zero dynamics' figures: 401 vs 1601 grid points agree to 1e-6; the 101-point design grid is within 1e-3."""
    a, b, c = (orbit_metrics(PlanarZeroDynamics.build(seed_hzd(gait), n)) for n in (101, 401, 1601))
    for k in ("dq1_minus", "step_period", "cost_seed", "delta2", "max_torque_seed"):
        assert b[k] == pytest.approx(c[k], rel=1e-6)
        assert a[k] == pytest.approx(c[k], rel=1e-3)


def test_seed_gait_is_not_periodic_as_published():
    """The seed's eq. 36 is not a fixed point: its dq1- = -2.2689 differs from the orbit's (-1.4798) by > 30 %."""
    m = orbit_metrics(PlanarZeroDynamics.build(seed_hzd(seed_gait()), 401))
    assert SEED_F_PUBLISHED[1] == pytest.approx(-2.2689)
    assert abs(m["dq1_minus"] - SEED_F_PUBLISHED[1]) > 0.3 * abs(m["dq1_minus"])
    assert m["dq1_minus"] == pytest.approx(-1.4798, abs=1e-4)


def test_seed_gait_converges_to_the_zero_dynamics_orbit_and_digs_in():
    """From the seed's stated state the full-order walk converges to the zero dynamics' fixed point (0.5 %); its
    swing foot goes more than 1 cm below the ground before mid-stance, never after.  It walks every step, still
    converging (``other_orbit``: the last 10 steps' periods spread by 0.8 %, over the orbit rule's 0.5 %)."""
    g = seed_gait()
    zd = PlanarZeroDynamics.build(seed_hzd(g), 401)
    m = orbit_metrics(zd)
    run = walker_mj.simulate(g, engine="ideal", steps=15, settings={"rtol": 1e-9, "atol": 1e-9})
    assert run.status in ("ok", "other_orbit") and run.n_steps == 15
    last = run.steps[-1]
    assert last.dq1_minus == pytest.approx(m["dq1_minus"], rel=REL)
    assert last.step_length == pytest.approx(m["step_length"], rel=REL)
    assert last.period == pytest.approx(m["step_period"], rel=REL)
    foot = zd.hzd.model.swing_foot(zd.q)[:, 1]
    assert foot.min() < -0.01 and np.all(foot[zd.s > 0.5] > -1e-12)
