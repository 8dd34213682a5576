"""Arc feet on the robot-generic stack: the described three-link walker with 0.1 m arcs against the closed form
(``ThreeLinkModel`` with ``foot_radius = 0.1``, the oracle), the hip-line phase from the arc's centre, rolling
physics, and a gait designed from the command line walked by the ideal engine, MuJoCo and Drake."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import walker_mj
from conftest import chain_robot
from walker_mj.cli.main import main as cli_main
from walker_mj.gait import planar_phase
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.gait.planar_metrics import orbit_metrics
from walker_mj.gait.gaitfile import seed_hzd
from walker_mj.gait.robot_gait import check_walkable
from walker_mj.gait.library import resolve_gait, three_link_file
from walker_mj.model.planar import PlanarModel
from oracle.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.robot import load_robot
from walker_mj.robot.description import three_link_description

RHO = 0.1
THREE_LINK_JSON = Path(walker_mj.__file__).parent / "data" / "robots" / "three_link.json"
ARC_GAIT_20MM = "reports/arc_feet/gaits/rho_20mm.json"
DESIGN = ["--constraints", "seed", "--speed", "0.6", "--torque-limit", "40", "--mu", "0.45", "--clearance", "0.05"]
DESIGN += ["--degree", "8", "--touchdown-vx-max", "0.5", "--touchdown-vy-max", "0.8", "--step-time", "0.3", "1.5"]
"""The seed's constraint set at the default gait's settings (tests/test_one_stack.py's SEED_SET, 41-node grid)."""


def _close(a, b, tol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    return np.abs(a - b).max() <= tol * max(1.0, np.abs(b).max())


@pytest.fixture(scope="module")
def arc_file(tmp_path_factory):
    """three_link.json with an arc foot of radius 0.1 m, written as a user would."""
    doc = json.loads(THREE_LINK_JSON.read_text())
    doc["name"] = "three_link_arc"
    doc["foot"] = {"type": "arc", "source": "test", "radius": {"value": RHO, "source": "test: 0.1 m arc"}}
    path = tmp_path_factory.mktemp("arc") / "three_link_arc.json"
    path.write_text(json.dumps(doc, indent=2))
    return path


@pytest.fixture(scope="module")
def pair(arc_file):
    """(closed form with foot_radius 0.1, the generic model of the arc-footed description file)."""
    return ThreeLinkModel(WalkerParams(foot_radius=RHO)), PlanarModel(load_robot(str(arc_file)))


def _states(rng, count=40):
    q = rng.uniform(-1.0, 1.0, (count, 3)) + np.r_[0.0, 0.0, np.pi]
    return q, rng.uniform(-3.0, 3.0, (count, 3))


def test_described_arc_model_equals_the_closed_form(pair, rng):
    """Mass matrix, dD/dq0, bias, gravity, swing foot height and Jacobians, the contact point, the step advance and
    the impact map (q+, dq+, impulse, Delta) equal ThreeLinkModel(foot_radius=0.1) to 1e-12 at random states."""
    old, new = pair
    assert new.rho == RHO
    q, dq = _states(rng)
    for name in ("D", "dD_dq1", "G", "De", "E2", "swing_foot", "swing_contact_jacobian", "step_advance"):
        assert _close(getattr(new, name)(q), getattr(old, name)(q)), name
    assert _close(new.H(q, dq), old.H(q, dq)) and _close(new.He(q, dq), old.He(q, dq))
    assert _close(new.swing_foot(q)[..., 1], old.swing_foot(q)[..., 1])
    assert _close(new.point_jacobian("swing_foot", q), old.point_jacobian("swing_foot", q))
    assert _close(new.contact_point(q), old.contact_point(q)) and _close(new.hip(q), old.hip(q))
    for a, b in zip(new.impact(q, dq), old.impact(q, dq), strict=True):
        assert _close(a, b)
    assert _close(new.impact_matrix(q), old.impact_matrix(q))


ARC_ROBOTS = {"one link": lambda f: load_robot(str(f)), "two links": lambda f: chain_robot(2, 0.08)}
ARC_ROBOTS["three links"] = lambda f: chain_robot(3, 0.05)


@pytest.mark.parametrize("kind", sorted(ARC_ROBOTS))
def test_phase_is_the_line_from_the_arc_centre_to_the_hip(kind, arc_file, rng):
    """theta(q) = q0 + g(q[1:N]) on the pivot lengths is the absolute angle of the line from the stance arc's centre
    (rho above the contact point) to the hip, to 1e-14, for legs of 1, 2 and 3 links; its gradient equals central
    differences (1e-8), and q0 = theta - g inverts it (the surface is exact)."""
    model = PlanarModel(ARC_ROBOTS[kind](arc_file))
    check_walkable(model.robot)
    L, N = planar_phase.pivot_lengths(model), model.robot.n_links
    q = rng.uniform(-0.6, 0.6, (30, model.n))
    centre = model.contact_point(q) + np.array([0.0, model.rho])
    d = model.hip(q) - centre
    line = np.arctan2(-d[:, 0], d[:, 1])
    g = planar_phase.angle(L, q[:, 1:N]) if N > 1 else 0.0
    assert np.abs(q[:, 0] + g - line).max() < 1e-14
    assert np.abs(np.hypot(d[:, 0], d[:, 1]) - np.hypot(*_xy(L, q[:, 1:N]))).max() < 1e-13
    if N > 1:
        h, grad = 1e-6, planar_phase.gradient(L, q[:, 1:N])
        for j in range(N - 1):
            e = np.eye(N - 1)[j] * h
            fd = (planar_phase.angle(L, q[:, 1:N] + e) - planar_phase.angle(L, q[:, 1:N] - e)) / (2 * h)
            assert np.abs(grad[:, j] - fd).max() < 1e-8


def _xy(L, q_rel):
    """(X, Y) of the hip in the shin's frame from the pivot lengths (independent of planar_phase's sums)."""
    psi = np.concatenate([np.zeros(q_rel.shape[:-1] + (1,)), np.cumsum(q_rel, axis=-1)], axis=-1)
    return (np.asarray(L) * np.sin(psi)).sum(-1), (np.asarray(L) * np.cos(psi)).sum(-1)


@pytest.mark.parametrize("kind", ["one link", "three links"])
def test_passive_rolling_conserves_energy_without_slip(kind, arc_file):
    """An unactuated stance phase (u = 0, the arc rolling) conserves K + V to 1e-9 of the kinetic scale over 0.4 s;
    the arc's centre stays rho above the floor and the contact's material point has zero velocity (the centre's
    velocity minus rho times the shin's rate, from the hip and the shin's angle alone)."""
    model = PlanarModel(ARC_ROBOTS[kind](arc_file))
    n, rho, shin = model.n, model.rho, model.robot.leg[-1]
    q0 = np.r_[0.15, np.zeros(n - 2), np.pi] + np.linspace(-0.1, 0.1, n) * (np.arange(n) > 0)
    dq0 = np.linspace(-1.0, 0.8, n)
    sol = solve_ivp(
        lambda _t, x: np.r_[x[n:], model.accel(x[:n], x[n:])], (0.0, 0.4), np.r_[q0, dq0], rtol=1e-12, atol=1e-12
    )
    assert sol.status == 0
    x = sol.y.T
    q, dq = x[:, :n], x[:, n:]
    energy = model.energy(q, dq)
    assert np.abs(energy - energy[0]).max() < 1e-9 * max(1.0, float(model.kinetic(q0, dq0)))
    knee = model.point(f"stance_{shin.name}_joint", q)  # top of the shin (the hip for one link)
    knee_vel = np.einsum("tij,tj->ti", model.point_jacobian(f"stance_{shin.name}_joint", q), dq)
    phi, dphi = q[:, 0], dq[:, 0]
    e = np.stack([-np.sin(phi), np.cos(phi)], axis=-1)
    de = np.stack([-np.cos(phi), -np.sin(phi)], axis=-1)
    centre = knee - (shin.length - rho) * e
    v_centre = knee_vel - (shin.length - rho) * de * dphi[:, None]
    assert np.abs(centre[:, 1] - rho).max() < 1e-13
    assert np.abs(v_centre[:, 0] + rho * dphi).max() < 1e-12 and np.abs(v_centre[:, 1]).max() < 1e-12


def test_zero_dynamics_equal_the_closed_forms_on_a_gait_designed_for_arcs():
    """The closed form's 20 mm arc-foot gait read by the generic HZD: the zero dynamics' eigenvalue E(theta-)
    delta^2, fixed point, period, step and costs equal the figures the former closed-form zero dynamics wrote into
    the committed file to 1e-9 on one 401-point grid (the rolling's growth E is there)."""
    g = three_link_file(None, ARC_GAIT_20MM)
    assert g.params.foot_radius == pytest.approx(0.02)
    zd = PlanarZeroDynamics.build(seed_hzd(g), 401)
    assert zd.growth is not None and abs(zd.growth[-1] - 1.0) > 1e-7  # the rolling terms are there
    m = orbit_metrics(zd)
    for key in ("delta2", "step_period", "dq1_minus", "step_length", "cost_motor", "cost_seed"):
        assert m[key] == pytest.approx(g.metrics[key], rel=1e-9, abs=0), key
    assert float(zd.orbit()["dq"][-1][0]) == pytest.approx(g.dq_minus[0], rel=1e-9)


@pytest.fixture(scope="module")
def designed(arc_file, tmp_path_factory):
    """``walker-mj optimize --robot FILE --constraints seed`` on the arc-footed description, as a RobotGait."""
    out = tmp_path_factory.mktemp("gait") / "arc_gait.json"
    assert cli_main(["optimize", "--robot", str(arc_file), *DESIGN, "--out", str(out)]) == 0
    return resolve_gait(load_robot(str(arc_file)), out)


def test_designed_arc_gait_walks_its_orbit_in_the_ideal_engine(designed):
    """The designed gait's orbit has its growth (arc terms), the ideal engine walks it ``ok`` with the period of its
    zero dynamics' orbit to 1e-6 and the speed the design asked (1e-4)."""
    ref = designed.reference()
    assert designed.metrics["speed"] == pytest.approx(0.6, rel=1e-4)
    run = walker_mj.simulate(designed, engine="ideal", steps=3)
    assert run.status == "ok", run.message
    for step in run.steps:
        assert step.period == pytest.approx(ref.period, rel=1e-6)


def test_full_order_poincare_eigenvalue_is_the_growth_times_delta_squared(designed):
    """The full-order Poincare map of the ideal engine (central differences, kp 400, kd 40) has its largest eigenvalue
    at the zero dynamics' E(theta-) delta^2 (1e-7), which the rolling moves away from delta^2 alone (> 1e-4); the
    transverse ones are small (< 1e-5)."""
    from walker_mj.sim.planar_poincare import poincare_jacobian

    zd = designed.zero_dynamics
    assert abs(zd.delta2 - zd.delta**2) > 1e-4
    ev = np.linalg.eigvals(poincare_jacobian(designed.hzd, np.concatenate(designed.post_impact_state())))
    ev = ev[np.argsort(-np.abs(ev))]
    assert abs(ev[0] - zd.delta2) < 1e-7 and np.abs(ev[1:]).max() < 1e-5


def test_clf_qp_walks_the_designed_arc_gait(designed):
    """The CLF-QP (on the numpy law's outputs: the compiled map has no rolling terms) walks the designed gait ``ok`` in
    the ideal engine, on its orbit's period to 1e-6."""
    run = walker_mj.simulate(designed, engine="ideal", steps=2, controller="clf-qp")
    assert run.status == "ok", run.message
    for step in run.steps:
        assert step.period == pytest.approx(designed.reference().period, rel=1e-6)


def test_designed_arc_gait_walks_in_mujoco_at_matched_contact(designed):
    """MuJoCo (the generated MJCF's 0.1 m foot spheres) at the matched contact walks the designed gait ``ok``, every
    step's period within 1 % of the orbit's."""
    from walker_mj.sim.mujoco_robot import RobotWalker

    w = RobotWalker(designed.plant)
    assert w.foot_radius == RHO and np.all(w.model.geom_size[list(w.foot_geom), 0] == RHO)
    ref = designed.reference()
    run = walker_mj.simulate(designed, engine="mujoco", steps=8, settings="matched")
    assert run.status == "ok", run.message
    assert np.abs(run.column("period") / ref.period - 1.0).max() < 0.01


@pytest.mark.slow
def test_designed_arc_gait_walks_in_drake(designed):
    """Drake (the same MJCF, SAP mapped from MuJoCo's contact) walks the designed gait ``ok``, every step's period
    within 1 % of the orbit's."""
    pytest.importorskip("pydrake")
    ref = designed.reference()
    run = walker_mj.simulate(designed, engine="drake", steps=8)
    assert run.status == "ok", run.message
    assert np.abs(run.column("period") / ref.period - 1.0).max() < 0.01


def test_point_foot_description_keeps_its_phase_and_no_growth():
    """Point feet: no growth evaluated (E = 1 exactly, delta2 = delta^2 bit for bit), the pivot lengths are the
    link lengths and one link's phase is q[0]."""
    model = PlanarModel(three_link_description(WalkerParams()))
    assert planar_phase.pivot_lengths(model) == (1.0,) and planar_phase.leg_lengths(model) is None
    zd = PlanarZeroDynamics.build(seed_hzd(three_link_file(None, "default")), 101)
    assert zd.growth is None and zd.delta2 == zd.delta**2


@pytest.mark.parametrize("kind", ["one link", "three links"])
def test_engine_start_rests_the_arc_on_the_floor_rolling(kind, arc_file):
    """MuJoCo's start from an analytic state (PlanarLayout.resting_state): the stance foot sphere (radius rho) touches
    the floor at x = 0 (its centre rho high), the contact's material point is at rest (MuJoCo's own Jacobian of that
    point), and the layout reads back (q, dq) to 1e-12."""
    import mujoco

    from walker_mj.sim.mujoco_robot import RobotWalker

    robot = ARC_ROBOTS[kind](arc_file)
    w = RobotWalker(robot)
    n = w.layout.n
    q = np.r_[0.3, np.zeros(n - 2), np.pi] + np.linspace(-0.1, 0.1, n) * (np.arange(n) > 0)
    dq = np.linspace(-1.2, 0.7, n)
    w.set_resting_state(q, dq)
    g = w.foot_geom[0]
    centre = w.data.geom_xpos[g]
    assert abs(centre[2] - robot.foot.radius) < 1e-12 and abs(centre[0]) < 1e-12
    jacp = np.zeros((3, w.model.nv))
    mujoco.mj_jac(w.model, w.data, jacp, None, np.array([0.0, 0.0, 0.0]), int(w.model.geom_bodyid[g]))
    assert np.abs(jacp @ w.data.qvel).max() < 1e-12
    q_back, dq_back = w.seed_state(0)
    assert _close(q_back, q) and _close(dq_back, dq)


def test_closed_form_arc_gait_walks_the_generic_stack_with_its_period():
    """The closed form's 20 mm arc-foot gait enters the generic stack by its one seam (``as_robot_gait``: packed on
    its params' arc-footed description, alpha_0 and alpha_1 from the generic impact invariance): the generic ideal
    engine's step period and dq1- equal the closed-form ideal engine's to 1e-9 relative."""
    from walker_mj.gait.robot_gait import as_robot_gait

    g = three_link_file(None, ARC_GAIT_20MM)
    generic = walker_mj.simulate(as_robot_gait(g), engine="ideal", steps=1)
    closed = walker_mj.simulate(g, engine="ideal", steps=1)
    assert generic.status == closed.status == "ok"
    a, b = generic.steps[0], closed.steps[0]
    assert a.period == pytest.approx(b.period, rel=1e-9, abs=0)
    assert a.dq1_minus == pytest.approx(b.dq1_minus, rel=1e-9, abs=0)


@pytest.mark.parametrize("kind", ["one link", "two links"])
def test_design_jacobians_with_arc_feet_match_central_differences(kind, arc_file):
    """The design's exact complex-step Jacobians go through the rolling terms (D(q0), dD/dq0, the growth E): cost,
    equalities and inequalities agree with central differences (step 1e-6) to 1e-5 (1 + |fd|) at the symmetric start
    of an arc-footed robot (the seed's set for one link, FROST's for two)."""
    from walker_mj.gait.planar_optimize import GaitProblem, evaluate as design_eval, initial_guess, jacobians

    model = PlanarModel(ARC_ROBOTS[kind](arc_file))
    problem = GaitProblem(constraints="seed" if kind == "one link" else "frost", speed=0.6, degree=6)
    x = initial_guess(model, problem)
    x = x + 0.01 * np.random.default_rng(5).standard_normal(x.size) * np.r_[np.ones(x.size - 1), 0.0]
    J = jacobians(model, problem, x)
    for key in ("cost", "eq", "ineq"):
        cols = []
        for e in np.eye(x.size) * 1e-6:
            hi, lo = design_eval(model, problem, x + e)[key], design_eval(model, problem, x - e)[key]
            cols.append((np.asarray(hi) - np.asarray(lo)) / 2e-6)
        fd = np.column_stack(cols)
        d = J["d_" + key].reshape(fd.shape)
        assert np.all(np.abs(d - fd) <= 1e-5 * (1.0 + np.abs(fd))), key
