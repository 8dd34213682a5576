"""The CLF-QP controller on the seed's walker (the generic :class:`PlanarCLFQPController` on three_link.json): its
motor box, the closed-form model's stance force at its torques, feedback linearisation where nothing binds, the
engines."""

from __future__ import annotations

import math

import numpy as np
import pytest

from walker_mj.control import controller_for
import walker_mj
from walker_mj.gait.library import three_link_file
from walker_mj.control.planar import PlanarHZDController
from walker_mj.control.planar_clf_qp import PlanarCLFQPController
from walker_mj.control.planar_clf_qp import DEFAULT_EPS, care_double_integrator
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.exceptions import WalkerError
from walker_mj.model.actuation import to_motor
from oracle.three_link import ThreeLinkModel

pytest.importorskip("quadprog")

LIMIT = 58.2  # 1.5x the default gait's design peak motor torque [N m]


@pytest.fixture(scope="module")
def gait():
    return three_link_file(None, "default")


@pytest.fixture(scope="module")
def rg(gait):
    return as_robot_gait(gait)


@pytest.mark.parametrize("limit", [None, 200.0, 1000.0, 1e300])
def test_ideal_engine_walks_the_clf_qp_at_any_box(gait, limit):
    """The ideal engine (its default method) walks the CLF-QP 'ok' with no limit and with boxes that never bind
    (200, 1000, 1e300 N m; the design peak is 38.8): no tick saturated, and every period and dq1- is feedback
    linearisation's to 1e-6 (before issue 29: 'diverged' at t = 0 without a limit and at 200 and 1000 N m)."""
    run = walker_mj.simulate(gait, "ideal", steps=4, controller="clf-qp", torque_limit=limit)
    ref = walker_mj.simulate(gait, "ideal", steps=4)
    assert run.status == "ok" and len(run.steps) == 4, run.message
    assert not run.info["saturation"]["ticks"]
    assert np.allclose(run.column("period"), ref.column("period"), rtol=1e-6)
    assert np.allclose(run.column("dq1_minus"), ref.column("dq1_minus"), rtol=1e-6)


def _states(gait, n, seed=3):
    rng = np.random.default_rng(seed)
    q, dq = gait.post_impact_state()
    for _ in range(n):
        yield q + rng.normal(size=3) * 0.03, dq + rng.normal(size=3) * 0.3


@pytest.mark.slow  # the default suite stays under 5 minutes; run with -m slow
def test_torques_stay_in_the_motor_box(rg):
    """At 200 perturbed states under a 20 N m limit both motor torques stay within it (1e-9), and the box binds."""
    c = controller_for(rg, rg.default_gains, kind="clf-qp", torque_limit=20.0)
    for q, dq in _states(rg, 200):
        tau = rg.hzd.motor_torque(c.torque(q, dq))
        assert np.all(np.abs(tau) <= 20.0 * (1 + 1e-9))
    assert c.n_saturated > 20 and c.qp.ticks == 200


def test_contact_constraints_hold_in_the_closed_form_model(gait, rg):
    """With a normal-force floor of 300 N and a cone of 0.2 the closed-form model's stance force (the independent
    ThreeLinkModel.stance_force at the generic controller's torque) meets both to 1e-6 N, and the floor binds at
    some states."""
    m = ThreeLinkModel(gait.params)
    c = PlanarCLFQPController(
        rg.hzd, rg.default_gains.kp, rg.default_gains.kd, torque_limit=200.0, friction=0.2, min_normal_force=300.0
    )
    bound = 0
    for q, dq in _states(rg, 150, seed=5):
        infeasible, contact = c.qp.infeasible_ticks, c.qp.contact_ticks
        u = c.torque(q, dq)
        if c.qp.infeasible_ticks > infeasible:
            continue
        fx, fy = m.stance_force(q, dq, m.accel(q, dq, u))
        assert fy >= 300.0 - 1e-6 and abs(fx) <= 0.2 * fy + 1e-6
        if c.qp.contact_ticks > contact and fy < 300.0 + 1e-6:
            bound += 1
    assert bound >= 5


def test_equals_feedback_linearisation_where_nothing_binds(rg):
    """Without constraints and with the CLF condition met, the CLF-QP's torque is feedback linearisation's (1e-9)."""
    kp, kd = rg.default_gains.kp, rg.default_gains.kd
    c = PlanarCLFQPController(rg.hzd, kp, kd, friction=None, min_normal_force=None)
    fl = PlanarHZDController(rg.hzd, kp, kd)
    n = 0
    for q, dq in _states(rg, 100, seed=11):
        relaxed = c.qp.relaxed_ticks
        u = c.torque(q, dq)
        if c.qp.relaxed_ticks == relaxed:
            n += 1
            assert np.allclose(u, fl.torque(q, dq), rtol=1e-9, atol=1e-9)
    assert n >= 90  # the default eps: FL's acceleration meets the CLF condition, nothing to relax


def test_default_eps_makes_fl_meet_the_res_clf_condition():
    """At the default eps and the seed's gains, FL's output dynamics meet Vdot + (gamma/eps) V <= 0 everywhere: the
    Lyapunov matrix A_cl^T P_eps + P_eps A_cl + (gamma/eps) P_eps is negative definite (largest eigenvalue < -1)."""
    from walker_mj.gait.gains import DEFAULT_GAINS

    p11, p12, p22, gamma = care_double_integrator()
    S = np.diag([1.0 / DEFAULT_EPS, 1.0])
    Pe = S @ np.array([[p11, p12], [p12, p22]]) @ S
    A = np.array([[0.0, 1.0], [-DEFAULT_GAINS.kp, -DEFAULT_GAINS.kd]])
    assert np.linalg.eigvalsh(A.T @ Pe + Pe @ A + gamma / DEFAULT_EPS * Pe).max() < -1.0
    # and the CARE solution is the double integrator's: P = [[sqrt 3, 1], [1, sqrt 3]], gamma = 1 / (1 + sqrt 3)
    assert np.allclose([p11, p12, p22, gamma], [3**0.5, 1.0, 3**0.5, 1 / (1 + 3**0.5)], rtol=1e-9)


def test_bad_arguments_are_named(rg):
    """Bad options raise an error naming the argument; an unknown controller kind names the choices."""
    for kw, name in (
        (dict(eps=-1.0), "eps"),
        (dict(penalty=0.0), "penalty"),
        (dict(friction=math.nan), "friction"),
        (dict(min_normal_force=-1.0), "min_normal_force"),
        (dict(reference="lqr"), "reference"),
        (dict(torque_limit=0.0), "torque_limit"),
    ):
        with pytest.raises(ValueError, match=name):
            controller_for(rg, rg.default_gains, kind="clf-qp", **kw)
    with pytest.raises(WalkerError, match="'fl'.*'clf-qp'"):
        controller_for(rg, kind="mpc")


def test_ideal_walk_is_feedback_linearisations_orbit(gait):
    """Ideal engine (reference path), 3 steps: CLF-QP under 1.5x the design peak walks FL's orbit (period and dq1-
    within 1e-6 relative) and never asks the motors for more than the limit (its box may bind on the post-impact
    spike: 'saturated', the one meaning of every engine)."""
    rg = as_robot_gait(gait)  # the seed's walker on the generic stack: its CLF-QP with the contact rows
    c = controller_for(rg, rg.default_gains, kind="clf-qp", torque_limit=LIMIT)
    run = walker_mj.simulate(rg, "ideal", steps=3, controller=c, settings={"sample_dt": 1e-3})
    ref = walker_mj.simulate(rg, "ideal", steps=3)
    assert run.status in ("ok", "saturated") and len(run.steps) == 3, run.message
    assert np.allclose(run.column("period"), ref.column("period"), rtol=1e-6)
    assert np.allclose(run.column("dq1_minus"), ref.column("dq1_minus"), rtol=1e-6)
    assert np.abs(to_motor(run.traj["u"])).max() <= LIMIT * (1 + 1e-9)


def test_mujoco_walk_is_feedback_linearisations_orbit(gait):
    """MuJoCo, matched contact, 20 steps under 1.5x the design peak: the CLF-QP walks ok, its tail period within
    0.1 % of FL's, applied motor torques within the limit."""
    rg = as_robot_gait(gait)
    c = controller_for(rg, rg.default_gains, kind="clf-qp", torque_limit=LIMIT)
    run = walker_mj.simulate(rg, "mujoco", steps=20, controller=c, torque_limit=LIMIT)
    ref = walker_mj.simulate(rg, "mujoco", steps=20, torque_limit=LIMIT)
    assert run.status == "ok", run.message
    assert abs(run.info["orbit"]["period"] / ref.info["orbit"]["period"] - 1) < 1e-3
    assert np.abs(to_motor(run.traj["u"])).max() <= LIMIT * (1 + 1e-9)


def test_walker_env_walks_under_the_clf_qp(gait):
    """WalkerEnv driven by the CLF-QP's law (motor basis actions) walks 3 steps without a fall."""
    env = walker_mj.WalkerEnv(gait, reset_noise=0.0)
    rg = as_robot_gait(gait)
    c = controller_for(rg, rg.default_gains, kind="clf-qp", torque_limit=LIMIT)
    law = c.scalar()
    obs, info = env.reset(seed=0)
    c.on_impact(obs[:3], obs[3:6])
    for _ in range(5000):
        u2, u3 = law(*(float(v) for v in obs[:6]))
        obs, _, terminated, truncated, info = env.step(np.array([-(u2 + u3), u2]))
        if info["touchdown"]:
            c.on_impact(obs[:3], obs[3:6])
        if terminated or truncated or info["steps"] >= 3:
            break
    assert info["steps"] >= 3 and info["status"] == "ok", info


@pytest.mark.slow
def test_drake_walks_the_clf_qp_by_name(gait):
    """Drake (where installed), 4 steps: simulate(controller="clf-qp") walks ok with motor torques within the limit
    and step periods within 0.5 % of FL's in Drake."""
    pytest.importorskip("pydrake")
    run = walker_mj.simulate(gait, "drake", steps=4, controller="clf-qp", torque_limit=LIMIT)
    ref = walker_mj.simulate(gait, "drake", steps=4)
    assert run.status in ("ok", "other_orbit") and len(run.steps) == 4, run.message
    assert np.allclose(run.column("period"), ref.column("period"), rtol=5e-3)
    assert np.abs(to_motor(run.traj["u"])).max() <= LIMIT * (1 + 1e-9)


def test_simulate_names_a_bad_controller(gait):
    """simulate() with an unknown controller name or a wrong type raises an error naming it."""
    with pytest.raises(WalkerError, match="unknown controller 'pid'"):
        walker_mj.simulate(gait, "ideal", steps=1, controller="pid")
    with pytest.raises(TypeError, match="controller"):
        walker_mj.simulate(gait, "ideal", steps=1, controller=3)


def test_cli_simulate_and_sweep_take_the_controller(tmp_path, capsys):
    """`simulate --controller clf-qp` walks (exit 0, or 3 when its box binds; the JSON names the controller); an unknown name exits 2 with one
    error line naming the choices; a sweep spec's controller reaches its cases."""
    import json

    from walker_mj.cli.main import main as cli_main
    from walker_mj.robust.sweeps import SweepSpec, make_cases

    out = tmp_path / "r.json"
    assert cli_main(
        [
            "simulate",
            "--controller",
            "clf-qp",
            "--torque-limit",
            "58.2",
            "--steps",
            "2",
            "--no-plots",
            "--quiet",
            "--out",
            str(out),
        ]
    ) in (0, 3)  # 3: walked every step, motors at the limit (saturated)
    assert "controller" in out.read_text() and "clf-qp" in out.read_text()
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        cli_main(["simulate", "--controller", "pid", "--steps", "1", "--no-plots"])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and "'fl', 'clf-qp'" in err[-1]
    assert all(c["controller"] == "clf-qp" for c in make_cases("push", SweepSpec(n=2, controller="clf-qp")))
    assert cli_main(["sweep", "basin", "--controller", "clf-qp", "--out", str(tmp_path / "b"), "--quiet"]) == 2
    assert "feedback linearisation only" in capsys.readouterr().err
    json.loads(out.read_text())


def test_compare_closed_loop_walks_take_the_controller(gait):
    """compare's walks (the registry's) run the named controller: the ideal walk under clf-qp at 1.5x the design peak
    has FL's step periods (1e-6 relative) and the MuJoCo walk's motor torques stay within the limit."""
    run = walker_mj.simulate(gait, "ideal", 2, torque_limit=LIMIT, controller="clf-qp")
    ref = walker_mj.simulate(gait, "ideal", 2, torque_limit=LIMIT)
    assert np.allclose(run.column("period"), ref.column("period"), rtol=1e-6)
    mj = walker_mj.simulate(gait, "mujoco", 2, torque_limit=LIMIT, controller="clf-qp")
    assert mj.status == "ok" and np.abs(to_motor(mj.traj["u"])).max() <= LIMIT * (1 + 1e-9)


def test_mujoco_walks_the_clf_qp_without_a_limit(gait):
    """Without a torque limit (the stand-in box) MuJoCo's CLF-QP walk is the designed one at feedback
    linearisation's torques (before issue 29: other_orbit, the motors at 312 N m where the cone apex's slivers threw
    the optimum to the box)."""
    run = walker_mj.simulate(gait, "mujoco", steps=12, controller="clf-qp")
    fl = walker_mj.simulate(gait, "mujoco", steps=12)
    assert run.status == "ok", run.message
    assert run.column("peak_motor_torque").max() < 1.1 * fl.column("peak_motor_torque").max()
