"""Arc feet: the rolling-foot model (rho = WalkerParams.foot_radius > 0) against physics."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson, solve_ivp

import walker_mj

from oracle.three_link import RELABEL, ThreeLinkModel
from oracle.closed_form import lam, q_of_s
from walker_mj.params import WalkerParams

from conftest import random_params, zero_dynamics_ode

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
from types import SimpleNamespace  # noqa: E402

from walker_mj.gait.gaitfile import Gait, default_gait  # noqa: E402
from walker_mj.gait.planar_hzd import PlanarZeroDynamics, impact_invariant  # noqa: E402
from walker_mj.gait.gaitfile import seed_hzd  # noqa: E402
from walker_mj.gait.library import seed_model  # noqa: E402
from walker_mj.gait.virtual_constraints import VirtualConstraints  # noqa: E402


@pytest.fixture(scope="module", params=[0.02, 0.05])
def arc_orbit(request):
    """The default gait's pre-impact pose and free coefficients made impact invariant for an arc foot on the generic
    model, its zero dynamics (401 nodes) and their orbit; ``model`` the closed-form ThreeLinkModel (the oracle)."""
    g = default_gait()
    params = g.params.replace(foot_radius=request.param)
    point = seed_hzd(g)
    q_minus = point.surface(np.array(point.theta_minus))[0]
    hzd = impact_invariant(seed_model(params), q_minus, point.alpha[:, 2:-1], np.eye(3)[0])
    zd = PlanarZeroDynamics.build(hzd, 401)
    vc = VirtualConstraints(np.array(hzd.alpha), hzd.theta_plus, hzd.theta_minus)
    orbit = zd.orbit()
    gait = Gait(params=params, vc=vc, q_minus=zd.q[-1], dq_minus=orbit["dq"][-1])
    return SimpleNamespace(model=ThreeLinkModel(params), vc=vc, zd=zd, orbit=orbit, gait=gait)


def _dq1_plus(a, dq1_minus: float) -> float:
    """The closed form's impact of the surface's pre-impact state at dq1-: the stance rate after it."""
    return float(a.model.impact(q_of_s(a.vc, 1.0), lam(a.vc, np.array(1.0)) * dq1_minus)[1][0])


def test_arc_fixed_point_matches_ode_integration(arc_orbit):
    """From the orbit's post-impact rate (the closed form's impact) the ODE of the zero dynamics ends at the generic
    fixed point's dq1- after the orbit's period, along its dq1(t) (1e-6)."""
    a = arc_orbit
    dq1m = float(a.orbit["dq"][-1][0])
    t_end, dq1_end, sol = zero_dynamics_ode(a.model, a.vc, _dq1_plus(a, dq1m))
    assert dq1_end == pytest.approx(dq1m, rel=1e-6) and t_end == pytest.approx(a.orbit["period"], rel=1e-6)
    t = a.vc.dtheta * cumulative_simpson(1.0 / a.orbit["w"], x=a.zd.s, initial=0.0)
    np.testing.assert_allclose(sol.sol(t[::20])[1], a.orbit["dq"][::20, 0], rtol=1e-6)
    assert np.max(np.abs(a.zd.growth - 1.0)) > 1e-3  # the rolling term is really there


def test_arc_restricted_map_and_eigenvalue_match_ode(arc_orbit):
    """The generic restricted map zeta- -> E delta^2 zeta- - V(theta-) equals ODE + impact off the fixed point, and
    delta2 is its slope in zeta (1e-6)."""
    a = arc_orbit
    k1 = float(a.zd.kappa1[-1])
    zetas = []
    for f in (0.9, 1.1):
        dq1m = f * float(a.orbit["dq"][-1][0])
        _, ode = zero_dynamics_ode(a.model, a.vc, _dq1_plus(a, dq1m))[:2]
        zeta, zeta_next = 0.5 * (k1 * dq1m) ** 2, 0.5 * (k1 * ode) ** 2
        assert a.zd.delta2 * zeta - a.zd.V[-1] == pytest.approx(zeta_next, rel=1e-6)
        zetas.append((zeta, zeta_next))
    (z0, z0n), (z1, z1n) = zetas
    assert (z1n - z0n) / (z1 - z0) == pytest.approx(a.zd.delta2, rel=1e-6)


def test_arc_sigma_is_angular_momentum_about_contact_point(arc_orbit):
    """On the orbit sigma = kappa1 dq1 is the closed form's angular momentum about the moving contact point (1e-10)."""
    a = arc_orbit
    q, dq = a.zd.q, a.orbit["dq"]
    L = a.model.angular_momentum(q, dq, about=a.model.contact_point(q))
    np.testing.assert_allclose(L, a.zd.kappa1 * dq[:, 0], rtol=1e-10)


def test_arc_full_order_ideal_walk_follows_the_orbit(arc_orbit):
    """The ideal engine (arc plant, HZD controller) from the orbit's post-impact state repeats its period, dq1- and
    step length (1e-6)."""
    a = arc_orbit
    run = walker_mj.simulate(a.gait, engine="ideal", steps=1, settings={"rtol": 1e-10, "atol": 1e-10})
    assert run.status == "ok" and run.n_steps == 1
    st = run.steps[0]
    assert st.period == pytest.approx(a.orbit["period"], rel=1e-6)
    assert st.dq1_minus == pytest.approx(a.orbit["dq"][-1][0], rel=1e-6)
    assert st.step_length == pytest.approx(a.zd.hzd.model.step_advance(a.zd.q[-1]), rel=1e-6)


# ---------------------------------------------------------------------- MuJoCo with a foot sphere of radius rho

from walker_mj.compare import dynamics as dyn  # noqa: E402
from walker_mj.sim.mujoco_sim import simulate_mujoco  # noqa: E402


@pytest.mark.parametrize("rho", (0.02, 0.05))
def test_mujoco_mass_matrix_and_free_accelerations_match_arc_extended_model(rho):
    """MuJoCo (the generated MJCF of the seed's walker on arc feet of radius rho) against the arc-foot extended model:
    J^T M J = De to 1e-12 with the MJCF's floor inertias in the model, contact-free accelerations to 1e-6."""

    from walker_mj.compare import free_dynamics
    from walker_mj.model.planar import PlanarModel
    from walker_mj.robot import load_robot
    from walker_mj.robot.description import Foot

    robot = dataclasses.replace(load_robot("three-link"), foot=Foot("arc", rho))
    model = PlanarModel(robot)
    states = dyn.model_states(model, 8, seed=3)
    assert dyn.mujoco_residuals(robot, states, PlanarModel(dyn.mjcf_inertias(robot)))["mass_matrix"] < 1e-12
    assert free_dynamics.free_residuals(robot, states, model)["free_acceleration"] < 1e-6


def test_mujoco_rolling_sphere_walks_the_arc_orbit(arc_orbit):
    """MuJoCo with a foot sphere of radius rho walks the arc model's period within 0.5 % and dq1- within 0.3 % (steps 10-19)."""
    a = arc_orbit
    run = simulate_mujoco(a.gait, 20, record_traj=False)  # the sphere's radius comes from the gait's params
    assert run.status == "ok" and run.info["mujoco"]["foot_radius"] == a.model.rho
    period = np.mean([s.period for s in run.steps[10:]])
    dq1 = np.mean([s.dq1_minus for s in run.steps[10:]])
    assert abs(period / a.orbit["period"] - 1.0) < 5e-3
    assert abs(dq1 / a.orbit["dq"][-1][0] - 1.0) < 3e-3


# ---------------------------------------------------------------------- the parameter, files and the command line
import json  # noqa: E402

from walker_mj.cli.main import main  # noqa: E402
from walker_mj.exceptions import ParamsError  # noqa: E402
from walker_mj.gait.gaitfile import Gait as _Gait  # noqa: E402


def test_foot_radius_parameter_round_trips_and_old_files_load(tmp_path):
    """foot_radius survives JSON; files without it load as point feet; the point foot writes no new key."""
    p = WalkerParams(foot_radius=0.02)
    assert WalkerParams.from_json(json.dumps(p.to_dict())) == p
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
