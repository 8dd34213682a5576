"""Arc feet: the rolling-foot model (rho = WalkerParams.foot_radius > 0) against physics."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from walker_mj.model.three_link import RELABEL, ThreeLinkModel
from walker_mj.params import WalkerParams

from conftest import random_params

sp = pytest.importorskip("sympy")

RHOS = (0.02, 0.05, 0.2)


def _arc_params(rng, rho_frac):
    """Random parameters with a foot radius rho = rho_frac * r."""
    p = random_params(rng)
    return p.replace(foot_radius=rho_frac * p.r)


def _symbolic_rolling_model():
    """D, C (Christoffel symbols), G of the rolling-foot biped, derived from its geometry alone."""
    q1, q2, q3 = q = sp.symbols("q1 q2 q3")
    dq = sp.symbols("dq1 dq2 dq3")
    r, l, m, mh, mt, g, rho = sp.symbols("r l m m_h m_t g rho", positive=True)
    # rolling without slip: the contact point advances by rho per radian of the leg, the
    # stance arc's centre sits rho above it, the hip r - rho further along the leg
    centre = sp.Matrix([-rho * q1, rho])
    leg1 = sp.Matrix([-sp.sin(q1), sp.cos(q1)])  # contact -> hip direction, stance leg
    leg2 = sp.Matrix([-sp.sin(q1 + q2), sp.cos(q1 + q2)])  # swing leg, foot -> hip
    torso = sp.Matrix([sp.sin(q1 + q3), -sp.cos(q1 + q3)])  # hip -> torso mass (q3 = pi: up)
    hip = centre + (r - rho) * leg1
    pts = [(m, hip - r / 2 * leg1), (m, hip - r / 2 * leg2), (mh, hip), (mt, hip + l * torso)]
    qv, dqv = sp.Matrix(q), sp.Matrix(dq)
    K = V = 0
    for mass, pos in pts:
        vel = pos.jacobian(qv) * dqv
        K += sp.Rational(1, 2) * mass * (vel.T * vel)[0]
        V += mass * g * pos[1]
    D = sp.hessian(K, dq)
    C = sp.zeros(3, 3)
    for k in range(3):
        for j in range(3):
            C[k, j] = sum(
                sp.Rational(1, 2) * (sp.diff(D[k, j], q[i]) + sp.diff(D[k, i], q[j]) - sp.diff(D[i, j], q[k])) * dq[i]
                for i in range(3)
            )
    G = sp.Matrix([sp.diff(V, qi) for qi in q])
    args = (q, dq, (r, l, m, mh, mt, g, rho))
    return [sp.lambdify(args, X, "numpy") for X in (D, C, G, sp.diff(D, q1))]


def test_D_C_G_equal_symbolic_rolling_derivation(rng):
    """D, C, G and dD/dq1 equal an independent sympy Euler-Lagrange derivation of the rolling foot (1e-10)."""
    fD, fC, fG, fD1 = _symbolic_rolling_model()
    for frac in (0.02, 0.05, 0.3):
        params = _arc_params(rng, frac)
        model = ThreeLinkModel(params)
        p = (params.r, params.l, params.m, params.m_hip, params.m_torso, params.g, params.foot_radius)
        for _ in range(8):
            q = rng.uniform(-np.pi, np.pi, 3)
            dq = rng.normal(scale=3.0, size=3)
            for got, f in ((model.D(q), fD), (model.C(q, dq), fC), (model.G(q), fG), (model.dD_dq1(q), fD1)):
                want = np.array(f(q, dq, p), dtype=float).reshape(np.shape(got))
                np.testing.assert_allclose(got, want, atol=1e-10 * max(1.0, np.abs(want).max()))


def test_D_depends_on_q1_and_batches(rng):
    """With rho > 0, D varies with q1; batched calls equal per-state calls (1e-14)."""
    model = ThreeLinkModel(WalkerParams(foot_radius=0.05))
    q = rng.uniform(-1, 1, (6, 3))
    dq = rng.normal(size=(6, 3))
    q_shift = q.copy()
    q_shift[:, 0] += 0.3
    assert np.max(np.abs(model.D(q) - model.D(q_shift))) > 1e-3
    for name, f in (("D", lambda a, b: model.D(a)), ("H", model.H), ("C", model.C)):
        np.testing.assert_allclose(f(q, dq), np.stack([f(a, b) for a, b in zip(q, dq)]), atol=1e-14, err_msg=name)


def test_H_equals_C_dq_plus_G_and_skew(rng):
    """H = C dq + G, and dD/dt - 2C is skew-symmetric, with rolling feet (1e-12)."""
    model = ThreeLinkModel(WalkerParams(foot_radius=0.05))
    for _ in range(10):
        q = rng.uniform(-1, 1, 3)
        dq = rng.normal(scale=2.0, size=3)
        np.testing.assert_allclose(model.H(q, dq), model.C(q, dq) @ dq + model.G(q), atol=1e-12)
        h = 1e-6
        Ddot = (model.D(q + h * dq) - model.D(q - h * dq)) / (2 * h)
        S = Ddot - 2 * model.C(q, dq)
        np.testing.assert_allclose(S, -S.T, atol=1e-7)


def test_stance_contact_point_does_not_slip(rng):
    """The stance arc's material contact point has zero velocity: the foot rolls (1e-14)."""
    model = ThreeLinkModel(WalkerParams(foot_radius=0.05))
    rho = model.rho
    for _ in range(5):
        q = rng.uniform(-0.6, 0.6, 3)
        dq = rng.normal(size=3)
        # arc centre: rho above the contact point, straight below the hip along the stance leg
        centre = model.hip(q) - (model.params.r - rho) * np.array([-np.sin(q[0]), np.cos(q[0])])
        np.testing.assert_allclose(centre, model.contact_point(q) + [0.0, rho], atol=1e-14)
        v_centre = (
            model.point_velocity("hip", q, dq)
            - (model.params.r - rho) * np.array([-np.cos(q[0]), -np.sin(q[0])]) * dq[0]
        )
        v_material = v_centre + rho * dq[0] * np.array([1.0, 0.0])  # + omega x (contact - centre)
        np.testing.assert_allclose(v_material, 0.0, atol=1e-14)


def test_guard_is_the_arcs_lowest_point(rng):
    """The swing foot point is the swing arc's lowest point; its height is (r - rho)(cos q1 - cos(q1 + q2))."""
    model = ThreeLinkModel(WalkerParams(foot_radius=0.05))
    rc = model.params.r - model.rho
    for _ in range(5):
        q = rng.uniform(-0.6, 0.6, 3)
        e2 = np.array([-np.sin(q[0] + q[1]), np.cos(q[0] + q[1])])
        centre = model.hip(q) - rc * e2
        np.testing.assert_allclose(model.swing_foot(q), centre - [0.0, model.rho], atol=1e-14)
        assert model.swing_foot(q)[1] == pytest.approx(rc * (np.cos(q[0]) - np.cos(q[0] + q[1])), abs=1e-14)


@pytest.mark.parametrize("rho", RHOS)
def test_energy_conserved_in_passive_rolling_swing(rho):
    """Unactuated rolling motion conserves K + V to 1e-9 relative over 1.5 s."""
    model = ThreeLinkModel(WalkerParams(foot_radius=rho))

    def rhs(t, x):
        return np.concatenate([x[3:], model.accel(x[:3], x[3:])])

    x0 = np.array([0.25, -0.5, np.pi - 0.2, -1.2, 2.0, 0.5])
    sol = solve_ivp(rhs, (0, 1.5), x0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    E = model.energy(sol.y[:3].T, sol.y[3:].T)
    assert np.ptp(sol.y[0]) > 0.2  # the stance foot really rolls
    assert np.max(np.abs(E - E[0])) / np.max(np.abs(E)) < 1e-9


@pytest.mark.parametrize("rho", RHOS)
def test_gravity_is_gradient_of_potential_with_rolling(rho, rng):
    """G = dV/dq by central differences (1e-7), the rolling offset included."""
    model = ThreeLinkModel(WalkerParams(foot_radius=rho))
    for _ in range(5):
        q = rng.uniform(-1, 1, 3)
        fd = np.array([(model.potential(q + h) - model.potential(q - h)) / 2e-6 for h in 1e-6 * np.eye(3)])
        np.testing.assert_allclose(model.G(q), fd, atol=1e-7 * max(1.0, np.abs(fd).max()))


def _pre_impact(rng, model):
    """A random pre-impact state: swing arc on the ground (q2 = -2 q1), foot moving down."""
    q1 = rng.uniform(-0.4, -0.15)
    q = np.array([q1, -2 * q1, np.pi + rng.uniform(-0.3, 0.3)])
    dq = np.array([rng.uniform(-2.0, -0.8), rng.uniform(0.5, 3.0), rng.uniform(-1, 1)])
    return q, dq


@pytest.mark.parametrize("rho", RHOS)
def test_impact_conserves_angular_momentum_about_contact_point(rho, rng):
    """The impact conserves angular momentum about the arc's contact point; it stops that material point (1e-10)."""
    model = ThreeLinkModel(WalkerParams(foot_radius=rho))
    for _ in range(5):
        q, dq = _pre_impact(rng, model)
        assert abs(model.swing_foot(q)[1]) < 1e-12
        c = model.swing_foot(q)
        L_minus = model.angular_momentum(q, dq, about=c)
        dqe, F = model.impact_extended(q, dq)
        L_plus = model.angular_momentum(q, dqe[:3], about=c, base_velocity=dqe[3:])
        assert L_plus == pytest.approx(L_minus, rel=1e-10, abs=1e-10)
        v_contact = model.swing_contact_jacobian(q) @ dqe[:3] + dqe[3:]
        np.testing.assert_allclose(v_contact, 0.0, atol=1e-10)

        # the impulse is the change of the total linear momentum
        def momentum(qd, vb):
            return sum(mi * (J @ qd + vb) for mi, J in zip(model._mass_vec, model._jacobians(q)))

        np.testing.assert_allclose(
            momentum(dqe[:3], dqe[3:]) - momentum(dq, np.zeros(2)), F, atol=1e-10 * max(1.0, np.abs(F).max())
        )


@pytest.mark.parametrize("rho", RHOS)
def test_relabelled_state_is_the_same_motion(rho, rng):
    """After relabelling, the new frame shifted by step_advance sees the same mass positions and velocities (1e-12)."""
    model = ThreeLinkModel(WalkerParams(foot_radius=rho))
    for _ in range(5):
        q, dq = _pre_impact(rng, model)
        dqe, _ = model.impact_extended(q, dq)
        q_p, dq_p, _ = model.impact(q, dq)
        shift = np.array([model.step_advance(q), 0.0])
        for old, new in (
            ("stance_mass", "swing_mass"),
            ("swing_mass", "stance_mass"),
            ("hip", "hip"),
            ("torso", "torso"),
        ):
            np.testing.assert_allclose(model.point(new, q_p) + shift, model.point(old, q), atol=1e-12)
            v_old = model.point_velocity(old, q, dqe[:3]) + dqe[3:]
            np.testing.assert_allclose(model.point_velocity(new, q_p, dq_p), v_old, atol=1e-10)
        # the new stance momentum sigma+ = D(q+)[0] dq+ is the angular momentum about the new contact point
        c = model.contact_point(q_p)
        assert model.D(q_p)[0] @ dq_p == pytest.approx(model.angular_momentum(q_p, dq_p, about=c), rel=1e-12)


def test_impact_loses_energy(rng):
    """The rolling-foot impact is dissipative: kinetic energy drops."""
    model = ThreeLinkModel(WalkerParams(foot_radius=0.05))
    for _ in range(5):
        q, dq = _pre_impact(rng, model)
        q_p, dq_p, _ = model.impact(q, dq)
        assert model.kinetic(q_p, dq_p) < model.kinetic(q, dq)


def test_rho_to_zero_reproduces_point_foot(rng):
    """rho = 1e-9 m differs from the point foot by O(rho) in D, H, G, the impact and the guard (5e-8)."""
    point, arc = ThreeLinkModel(WalkerParams()), ThreeLinkModel(WalkerParams(foot_radius=1e-9))
    for _ in range(5):
        q = rng.uniform(-0.5, 0.5, 3)
        dq = rng.normal(size=3)
        for name in ("D", "G"):
            np.testing.assert_allclose(getattr(arc, name)(q), getattr(point, name)(q), atol=5e-8)
        np.testing.assert_allclose(arc.H(q, dq), point.H(q, dq), atol=5e-8)
        np.testing.assert_allclose(arc.swing_foot(q), point.swing_foot(q), atol=5e-8)
        qm, dqm = _pre_impact(rng, point)
        np.testing.assert_allclose(arc.impact(qm, dqm)[1], point.impact(qm, dqm)[1], atol=5e-8)


def test_point_foot_takes_no_rolling_term(rng):
    """foot_radius = 0: contact Jacobian, step length and contact point are exactly the point foot's."""
    a = ThreeLinkModel(WalkerParams(foot_radius=0.0))
    assert a.rho == 0.0
    q = rng.uniform(-0.5, 0.5, (4, 3))
    assert np.array_equal(a.swing_contact_jacobian(q), a.point_jacobian("swing_foot", q))
    assert np.array_equal(a.step_advance(q), a.swing_foot(q)[..., 0])
    assert not np.any(a.dD_dq1(q))
    q_p = q @ RELABEL.T
    assert np.array_equal(a.contact_point(q_p), np.zeros((4, 2)))


# ---------------------------------------------------------------------- zero dynamics with arc feet
from walker_mj import engines  # noqa: E402
from walker_mj.gait.gaitfile import default_gait  # noqa: E402
from walker_mj.gait.optimize import GaitProblem, x_from_alpha  # noqa: E402
from walker_mj.gait.virtual_constraints import VirtualConstraints  # noqa: E402
from walker_mj.gait.zero_dynamics import evaluate, phase_grid, restricted_map, zero_dynamics_rhs  # noqa: E402
from walker_mj.gait.robot_gait import as_robot_gait  # noqa: E402


@pytest.fixture(scope="module", params=[0.02, 0.05])
def arc_orbit(request):
    """(model, vc, zd): the default gait's free coefficients made impact invariant for an arc foot."""
    g = default_gait()
    prob = GaitProblem(g.params.replace(foot_radius=request.param))
    zd = prob.zero_dynamics(x_from_alpha(g.vc.alpha, g.vc.q1_minus), dq1_floor=0.0)
    vc = VirtualConstraints(zd_alpha(prob, g), float(zd.q_plus[0]), float(zd.q_minus[0]))
    zd = evaluate(prob.model, vc, phase_grid(vc.degree, 401))
    assert zd.exists
    return prob.model, vc, zd


def zd_alpha(prob, g):
    from walker_mj.gait.optimize import alpha_from_x

    return alpha_from_x(prob.model, x_from_alpha(g.vc.alpha, g.vc.q1_minus), prob.settings.degree)[0]


def _integrate(model, vc, dq1_start):
    """Integrate the 2-D zero dynamics from q1+ to q1-: (t_end, dq1 at q1-, solution)."""

    def end(t, y):
        return y[0] - vc.q1_minus

    end.terminal = True
    sol = solve_ivp(
        lambda t, y: [y[1], zero_dynamics_rhs(model, vc, y[0], y[1])],
        (0, 5),
        [vc.q1_plus, dq1_start],
        method="DOP853",
        rtol=1e-11,
        atol=1e-11,
        events=end,
        dense_output=True,
    )
    return float(sol.t_events[0][0]), float(sol.y_events[0][0][1]), sol


def test_arc_fixed_point_matches_ode_integration(arc_orbit):
    """From the closed-form post-impact rate the ODE of the zero dynamics ends at dq1* after the closed-form period (1e-6)."""
    model, vc, zd = arc_orbit
    t_end, dq1_end, sol = _integrate(model, vc, zd.dq1_plus)
    assert dq1_end == pytest.approx(zd.dq1_minus, rel=1e-6)
    assert t_end == pytest.approx(zd.step_period, rel=1e-6)
    np.testing.assert_allclose(sol.sol(zd.t[::20])[1], zd.dq1[::20], rtol=1e-6)
    assert np.max(np.abs(zd.growth - 1.0)) > 1e-3  # the rolling term is really there


def test_arc_restricted_map_and_eigenvalue_match_ode(arc_orbit):
    """The closed-form restricted map equals ODE + impact off the fixed point, and delta2 is its slope in zeta (1e-6)."""
    model, vc, zd = arc_orbit
    ratio = zd.dq1_plus / zd.dq1_minus
    zetas = []
    for dq1m in (0.9 * zd.dq1_minus, 1.1 * zd.dq1_minus):
        _, ode = _integrate(model, vc, ratio * dq1m)[:2]
        assert restricted_map(model, vc, dq1m, phase_grid(vc.degree, 401)) == pytest.approx(ode, rel=1e-6)
        zetas.append((0.5 * (zd.I[-1] * dq1m) ** 2, 0.5 * (zd.I[-1] * ode) ** 2))
    (z0, z0n), (z1, z1n) = zetas
    assert (z1n - z0n) / (z1 - z0) == pytest.approx(zd.delta2, rel=1e-6)
    assert zd.delta2 == pytest.approx(zd.growth[-1] * zd.delta**2, rel=1e-14)


def test_arc_sigma_is_angular_momentum_about_contact_point(arc_orbit):
    """On the orbit sigma = I dq1 is the angular momentum about the moving contact point (1e-10)."""
    model, vc, zd = arc_orbit
    L = model.angular_momentum(zd.q, zd.dq, about=model.contact_point(zd.q))
    np.testing.assert_allclose(L, zd.I * zd.dq1, rtol=1e-10)


def test_arc_full_order_ideal_walk_follows_the_closed_form_orbit(arc_orbit):
    """The generic ideal engine (the arc-foot description, its HZD law on these constraints) from the closed-form
    orbit's post-impact state repeats its period, dq1- and step length (1e-6; measured 4e-10)."""
    model, vc, zd = arc_orbit
    g = dataclasses.replace(default_gait(), params=model.params, vc=vc, q_minus=zd.q_minus, dq_minus=zd.dq_minus)
    rg = as_robot_gait(g)
    assert rg.hzd.model.rho == model.rho
    start, tol = (zd.q_plus, zd.dq_plus), {"rtol": 1e-10, "atol": 1e-10}
    run = engines.get("ideal").run(rg, 1, gains=rg.default_gains, start=start, settings=tol)
    assert run.status == "ok" and run.n_steps == 1
    for st in run.steps:
        assert st.period == pytest.approx(zd.step_period, rel=1e-6)
        assert st.dq1_minus == pytest.approx(zd.dq1_minus, rel=1e-6)
        assert st.step_length == pytest.approx(zd.step_length, rel=1e-6)


def test_point_foot_zero_dynamics_reproduce_shipped_metrics():
    """foot_radius = 0 reproduces the shipped default gait's stored metrics (1e-12: its file's rounding of alpha)."""
    from walker_mj.gait.optimize import evaluate_gait

    g = default_gait()
    _, m = evaluate_gait(g)
    for k in ("step_period", "dq1_minus", "delta2", "cost", "step_length", "touchdown_vx", "liftoff_vy"):
        assert m[k] == pytest.approx(g.metrics[k], rel=1e-12, abs=1e-15), k


# ---------------------------------------------------------------------- MuJoCo with a foot sphere of radius rho
import mujoco  # noqa: E402

from walker_mj.compare import dynamics as dyn  # noqa: E402
from walker_mj.sim import mujoco_model as mm  # noqa: E402
from walker_mj.sim.mujoco_sim import simulate_mujoco  # noqa: E402


def _arc_jacobian(model, qpos, stance):
    """d qe / d qpos for qe = (q, x_O, z_O), the arc model's stance-frame origin O = hip - model.hip(q)."""
    J = mm.extended_jacobian(qpos, stance, model.params.r)
    q, _ = mm.seed_from_qpos(qpos, stance, model.params.r)
    J[3:] = 0.0
    J[3, 0] = J[4, 1] = 1.0
    J[3:] -= model.point_jacobian("hip", q) @ J[:3]
    return J, q


@pytest.mark.parametrize("rho", (0.02, 0.05))
def test_mujoco_mass_matrix_and_free_accelerations_match_arc_extended_model(rho):
    """MuJoCo (foot sphere rho) mass matrix = J^T De J and contact-free accelerations = De^-1 (Be u - He), arc coordinates (1e-6)."""
    params = WalkerParams(foot_radius=rho)
    model = ThreeLinkModel(params)
    w = mm.MujocoWalker(params, scene=True, foot_radius=rho)
    w.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    M = np.zeros((5, 5))
    for k, (q, dq, foot, fv, u) in enumerate(dyn.random_states(8, seed=3)):
        stance = k % 2
        w.data.ctrl[:] = mm.ctrl_from_u(u, stance)
        w.set_state(stance, q, dq, foot, fv)
        J, qs = _arc_jacobian(model, w.data.qpos, stance)
        np.testing.assert_allclose(qs, q, atol=1e-12)
        mujoco.mj_fullM(w.model, w.data, M)
        expected = J.T @ model.De(q) @ J + dyn.rot_inertia_matrix()
        assert np.max(np.abs(M - expected)) / np.max(np.abs(expected)) < 1e-12
        qacc = w.data.qacc
        ddq = J[:3] @ qacc
        dq_s = J[:3] @ w.data.qvel
        base_dd = qacc[:2] - model.point_acceleration("hip", q, dq_s, ddq)
        got = np.concatenate([ddq, base_dd])
        want = np.linalg.solve(model.De(q), np.concatenate([model.B @ u, np.zeros(2)]) - model.He(q, dq_s))
        assert np.max(np.abs(got - want)) / np.max(np.abs(want)) < 1e-6


def test_mujoco_rolling_sphere_walks_the_arc_orbit(arc_orbit):
    """MuJoCo with a foot sphere of radius rho walks the arc model's period within 0.5 % and dq1- within 0.3 % (steps 10-19)."""
    from walker_mj.gait.gaitfile import Gait

    model, vc, zd = arc_orbit
    gait = Gait(params=model.params, vc=vc, q_minus=zd.q_minus, dq_minus=zd.dq_minus)
    run = simulate_mujoco(gait, 20, record_traj=False)  # the sphere's radius comes from the gait's params
    assert run.status == "ok" and run.info["mujoco"]["foot_radius"] == model.rho
    period = np.mean([s.period for s in run.steps[10:]])
    dq1 = np.mean([s.dq1_minus for s in run.steps[10:]])
    assert abs(period / zd.step_period - 1.0) < 5e-3
    assert abs(dq1 / zd.dq1_minus - 1.0) < 3e-3


# ---------------------------------------------------------------------- the parameter, files and the command line
import json  # noqa: E402

from walker_mj.cli.main import main  # noqa: E402
from walker_mj.exceptions import ParamsError  # noqa: E402
from walker_mj.gait.gaitfile import Gait as _Gait  # noqa: E402


def test_foot_radius_parameter_round_trips_and_old_files_load(tmp_path):
    """foot_radius survives JSON; files without it load as point feet; the point foot writes no new key."""
    p = WalkerParams(foot_radius=0.02)
    assert WalkerParams.from_json(p.to_json()) == p
    old = {k: v for k, v in WalkerParams().to_dict().items()}
    assert "foot_radius" not in old
    assert WalkerParams.from_dict(old).foot_radius == 0.0
    g = default_gait()
    g2 = _Gait(params=p, vc=g.vc, q_minus=g.q_minus, dq_minus=g.dq_minus)
    path = tmp_path / "g.json"
    g2.save(path)
    assert json.loads(path.read_text())["params"]["foot_radius"] == 0.02
    assert _Gait.load(path).params.foot_radius == 0.02


@pytest.mark.parametrize("value", [-0.01, 1.0, float("nan"), "2", True])
def test_bad_foot_radius_is_one_clear_error(value):
    """A negative, >= r, non-finite or non-numeric foot radius raises ParamsError naming the field."""
    with pytest.raises(ParamsError, match="foot_radius"):
        WalkerParams(foot_radius=value)


@pytest.mark.parametrize(
    "arg,words", [("-0.01", ("--foot-radius",)), ("1.5", ("foot_radius",)), ("x", ("--foot-radius",))]
)
def test_optimize_rejects_bad_foot_radius_with_one_line(arg, words, capsys):
    """optimize --foot-radius with a bad value exits 2 with one error line, no traceback, before any work."""
    try:
        rc = main(["optimize", "--foot-radius", arg, "--quiet"])
    except SystemExit as exc:
        rc = exc.code
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2 and "Traceback" not in err
    assert len(lines) == 1 and "error" in lines[0] and all(w in lines[0] for w in words), lines
