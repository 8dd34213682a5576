"""Closed-form hybrid zero dynamics against ODE integration and the full-order closed-loop simulation."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from walker_mj.control.hzd import HZDController
from walker_mj.gait.gaitfile import Gait, default_gait, seed_gait
from walker_mj.gait.virtual_constraints import SEED_F_PUBLISHED
from walker_mj.gait.zero_dynamics import evaluate, phase_grid, restricted_map, zero_dynamics_rhs
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.sim.ideal import simulate_ideal

REL = 5e-3  # the cross-check tolerance (0.5 %)


@pytest.fixture(scope="module")
def gait() -> Gait:
    return default_gait()


@pytest.fixture(scope="module")
def zd(gait):
    return evaluate(ThreeLinkModel(gait.params), gait.vc)


@pytest.fixture(scope="module")
def full_run(gait, zd):
    model = ThreeLinkModel(gait.params)
    ctrl = HZDController(model, gait.vc)
    return simulate_ideal(model, ctrl, zd.q_plus, zd.dq_plus, 3, rtol=1e-10, atol=1e-10)


def _integrate_zd(model, vc, q1_start, dq1_start):
    """Integrate the zero dynamics (q1, dq1) until q1 reaches q1-; returns (t_end, dq1_end)."""

    def rhs(t, y):
        return [y[1], zero_dynamics_rhs(model, vc, y[0], y[1])]

    def end(t, y):
        return y[0] - vc.q1_minus

    end.terminal = True
    sol = solve_ivp(rhs, (0, 5), [q1_start, dq1_start], method="DOP853", rtol=1e-11, atol=1e-11, events=end)
    assert sol.t_events[0].size == 1
    return float(sol.t_events[0][0]), float(sol.y_events[0][0][1]), sol


def test_default_gait_is_shipped_and_designed():
    """The default gait is the optimised one (not the seed) and has a periodic orbit between 0.5 and 0.8 m/s."""
    g = default_gait()
    assert g.name == "default"
    assert 0.5 <= g.metrics["speed"] <= 0.8


def test_fixed_point_matches_ode_integration(gait, zd):
    """Integrating the zero dynamics from the post-impact state returns dq1* at q1- and the closed-form period (1e-6)."""
    model = ThreeLinkModel(gait.params)
    t_end, dq1_end, _ = _integrate_zd(model, gait.vc, zd.q_plus[0], zd.dq1_plus)
    assert dq1_end == pytest.approx(zd.dq1_minus, rel=1e-6)
    assert t_end == pytest.approx(zd.step_period, rel=1e-6)
    assert zd.dq1_plus == pytest.approx(zd.delta * zd.I[-1] / zd.I[0] * zd.dq1_minus, rel=1e-10)


def test_zeta_profile_matches_ode_integration(gait, zd):
    """Along the step the closed-form dq1(q1) equals the ODE solution's dq1 at the same q1 (1e-6)."""
    model = ThreeLinkModel(gait.params)
    _, _, sol = _integrate_zd(model, gait.vc, zd.q_plus[0], zd.dq1_plus)
    t = zd.t[::10]
    y = sol.sol(t) if sol.sol is not None else None
    if y is None:
        sol2 = solve_ivp(
            lambda tt, yy: [yy[1], zero_dynamics_rhs(model, gait.vc, yy[0], yy[1])],
            (0, t[-1]),
            [zd.q_plus[0], zd.dq1_plus],
            t_eval=t,
            rtol=1e-11,
            atol=1e-11,
            method="DOP853",
        )
        y = sol2.y
    np.testing.assert_allclose(y[0], zd.q[::10, 0], atol=1e-6)
    np.testing.assert_allclose(y[1], zd.dq1[::10], rtol=1e-6)


def test_angular_momentum_is_sigma(gait, zd):
    """sigma = D[0,:] lam dq1 is the angular momentum about the stance foot (1e-10) on the whole orbit."""
    model = ThreeLinkModel(gait.params)
    L = model.angular_momentum(zd.q, zd.dq)
    np.testing.assert_allclose(np.abs(L), zd.I * np.abs(zd.dq1), rtol=1e-10)
    np.testing.assert_allclose(0.5 * L**2, zd.zeta, rtol=1e-8)


def test_torques_match_the_controller_on_the_manifold(gait, zd):
    """Closed-form torques equal the feedback-linearising controller's torques on the orbit (1e-8 relative)."""
    model = ThreeLinkModel(gait.params)
    ctrl = HZDController(model, gait.vc)
    u_ctrl = np.array([ctrl(q, dq) for q, dq in zip(zd.q[::5], zd.dq[::5])])
    np.testing.assert_allclose(u_ctrl, zd.u[::5], atol=1e-8 * np.max(np.abs(zd.u)))


def test_grf_and_accelerations_consistent_with_forward_dynamics(gait, zd):
    """ddq on the orbit equals the forward dynamics under the closed-form torques; GRF follows (1e-8)."""
    model = ThreeLinkModel(gait.params)
    ddq = model.accel(zd.q, zd.dq, zd.u)
    np.testing.assert_allclose(ddq, zd.ddq, atol=1e-8 * np.max(np.abs(zd.ddq)))
    F = model.stance_force(zd.q, zd.dq, ddq)
    np.testing.assert_allclose(F, zd.grf, atol=1e-6)
    # vertical force at rest-like configurations is of the order of the weight
    assert 0.3 * model.m_total * model.params.g < np.mean(zd.grf[:, 1]) < 2.0 * model.m_total * model.params.g


def test_full_order_simulation_agrees(gait, zd, full_run):
    """The full-order closed-loop simulation from the fixed point repeats the closed-form orbit (0.5 %)."""
    assert full_run.status == "ok" and full_run.n_steps == 3
    for st in full_run.steps:
        assert st.period == pytest.approx(zd.step_period, rel=REL)
        assert st.step_length == pytest.approx(zd.step_length, rel=REL)
        assert st.step_length / st.period == pytest.approx(zd.speed, rel=REL)
        assert st.dq1_minus == pytest.approx(zd.dq1_minus, rel=REL)
        np.testing.assert_allclose(st.impulse, zd.impulse, rtol=REL)
        np.testing.assert_allclose(st.dq_minus, zd.dq_minus, rtol=REL, atol=1e-6)


def test_full_order_torques_and_grf_agree(gait, zd, full_run):
    """Sampled torques and stance forces of the full-order run equal the closed-form ones at the same q1 (0.5 % of peak)."""
    model = ThreeLinkModel(gait.params)
    zd = evaluate(model, gait.vc, phase_grid(gait.vc.degree, 2001))  # fine grid: interpolation error << 0.5 %
    tr = full_run.traj
    first = tr["stance"] == tr["stance"][0]
    q, dq, u = tr["q"][first], tr["dq"][first], tr["u"][first]
    s = gait.vc.phase(q[:, 0])
    keep = (s > 0.01) & (s < 0.99)
    u_cf = np.column_stack([np.interp(s[keep], zd.s, zd.u[:, i]) for i in range(2)])
    assert np.max(np.abs(u[keep] - u_cf)) < REL * zd.max_torque
    F = model.stance_force(q[keep], dq[keep], model.accel(q[keep], dq[keep], u[keep]))
    F_cf = np.column_stack([np.interp(s[keep], zd.s, zd.grf[:, i]) for i in range(2)])
    assert np.max(np.abs(F - F_cf)) < REL * np.max(np.abs(zd.grf))


def test_delta2_is_the_zero_dynamics_contraction(gait, zd):
    """Starting on the manifold off the fixed point, one full-order step shrinks the zeta- error by delta^2 (0.5 %)."""
    model = ThreeLinkModel(gait.params)
    ctrl = HZDController(model, gait.vc)
    dq1 = zd.dq1_minus * 1.02
    q_p, dq_p, _ = model.impact(zd.q_minus, zd.lam[-1] * dq1)
    run = simulate_ideal(model, ctrl, q_p, dq_p, 1, rtol=1e-10, atol=1e-10)
    I_m = zd.I[-1]
    e0 = 0.5 * (I_m * dq1) ** 2 - zd.zeta_minus
    e1 = 0.5 * (I_m * run.steps[0].dq1_minus) ** 2 - zd.zeta_minus
    assert e1 / e0 == pytest.approx(zd.delta2, rel=REL)
    # the closed-form restricted map predicts the same step
    assert restricted_map(model, gait.vc, dq1) == pytest.approx(run.steps[0].dq1_minus, rel=1e-6)


def test_grid_refinement_converges(gait):
    """Closed-form figures: 401 vs 1601 grid points agree to 1e-6; the 101-point design grid is within 1e-3."""
    model = ThreeLinkModel(gait.params)
    a = evaluate(model, gait.vc, phase_grid(gait.vc.degree, 101))
    b = evaluate(model, gait.vc, phase_grid(gait.vc.degree, 401))
    c = evaluate(model, gait.vc, phase_grid(gait.vc.degree, 1601))
    for k in ("dq1_minus", "step_period", "cost", "delta2", "max_torque"):
        assert getattr(b, k) == pytest.approx(getattr(c, k), rel=1e-6)
        assert getattr(a, k) == pytest.approx(getattr(c, k), rel=1e-3)


def test_seed_gait_is_not_periodic_as_published():
    """The seed's eq. 36 is not a fixed point: its dq1- = -2.2689 differs from the orbit's (~-1.48) by > 30 %."""
    g = seed_gait()
    zd = evaluate(ThreeLinkModel(g.params), g.vc)
    assert zd.exists
    assert SEED_F_PUBLISHED[1] == pytest.approx(-2.2689)
    assert abs(zd.dq1_minus - SEED_F_PUBLISHED[1]) > 0.3 * abs(zd.dq1_minus)
    assert -1.55 < zd.dq1_minus < -1.40


def test_seed_gait_converges_to_the_closed_form_orbit_and_digs_in():
    """From the seed's stated state the full-order run converges to the closed-form fixed point (0.5 %); its swing
    foot goes more than 1 cm below the ground before mid-stance."""
    g = seed_gait()
    model = ThreeLinkModel(g.params)
    zd = evaluate(model, g.vc)
    q0, dq0 = g.post_impact_state()
    run = simulate_ideal(model, HZDController(model, g.vc), q0, dq0, 15, rtol=1e-9, atol=1e-9)
    assert run.status == "ok"
    last = run.steps[-1]
    assert last.dq1_minus == pytest.approx(zd.dq1_minus, rel=REL)
    assert last.step_length == pytest.approx(zd.step_length, rel=REL)
    assert last.period == pytest.approx(zd.step_period, rel=REL)
    assert np.min(zd.foot[:, 1]) < -0.01
    assert np.all(zd.foot[zd.s > 0.5, 1] > -1e-12)
