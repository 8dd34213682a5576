"""The compliant-contact reference engine: its law against MuJoCo's documentation and MuJoCo's own rows,
its physics (zero-depth force, dissipation, the stiff limit) and its walks against MuJoCo's."""

from __future__ import annotations

import json
import math

import mujoco
import numpy as np
import pytest

import walker_mj
from walker_mj.cli.main import main
from walker_mj.compare.compliant_attribution import ensemble, split
from walker_mj.sim import compliant_law
from walker_mj.sim.compliant_law import ContactLaw, impedance
from walker_mj.sim.compliant_plant import from_walker
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_settings import resolve


def point_mass_contact(law: ContactLaw, m: float, dist: float, vn: float, vt: float, a_u):
    """Frame accelerations (normal, tangent) of a free point mass m on the floor under ``law``."""
    Jn, Jt = np.array([0.0, 1.0]), np.array([1.0, 0.0])
    Minv = np.eye(2) / m
    a_u = np.asarray(a_u, dtype=float)
    f, J = compliant_law.solve(law, [(Jn, Jt, dist, vn, vt, 1.0 / m)], Minv, a_u)
    a = a_u + Minv @ (J.T @ f.reshape(-1))
    return a[1], a[0], f[0]


def test_impedance_is_modelings_sigmoid():
    si = (0.9, 0.95, 0.001, 0.5, 2.0)
    assert impedance(0.0, si) == pytest.approx(0.9)
    assert impedance(-0.0005, si) == pytest.approx(0.925)  # the midpoint: half way
    assert impedance(-0.002, si) == pytest.approx(0.95)  # past the width: dmax
    assert impedance(-0.00025, si) == pytest.approx(0.9 + 0.05 * 0.25**2 / 0.5)


def test_zero_depth_takes_only_the_dmin_share_of_the_load():
    """At zero depth and rest the reference acceleration is 0 (no spring force): with the exact diagonal the
    normal acceleration is (1 - d0) of the unconstrained one (computation/index.rst, soParameters)."""
    law = ContactLaw(solref=(0.005, 1.0), solimp=(0.9, 0.95, 0.001, 0.5, 2.0), friction=1.0, cone="elliptic")
    an, at, f = point_mass_contact(law, 2.0, -1e-15, 0.0, 0.0, (0.0, -9.81))
    assert an == pytest.approx((1 - 0.9) * -9.81, rel=1e-9)
    assert f[0] == pytest.approx(2.0 * 0.9 * 9.81, rel=1e-9)
    assert at == pytest.approx(0.0, abs=1e-12)


def test_penetrating_contact_interpolates_reference_and_free_acceleration():
    law = ContactLaw(solref=(0.004, 0.7), solimp=(0.8, 0.95, 0.002, 0.5, 2.0), friction=1.0, cone="elliptic")
    dist, vn = -0.001, -0.3
    d = impedance(dist, law.solimp)
    k, b = compliant_law.reference_gains(law.solref, 0.95, d)
    an, _, _ = point_mass_contact(law, 3.0, dist, vn, 0.0, (0.0, -9.81))
    assert an == pytest.approx(d * (-b * vn - k * dist) + (1 - d) * -9.81, rel=1e-9)


def test_isolated_impact_dissipates_what_the_damping_law_predicts():
    """A frictionless drop, no gravity, constant impedance d = dmax, direct solref (-K, -B): b = B / d,
    k = K d / d^2 (modeling.rst, eq:solref_direct), so in contact the normal motion is the oscillator
    r'' = d aref = -B r' - K r; the unilateral force lets go where it would pull, at the
    oscillator's zero acceleration (its fastest rebound): v(t*) = v0 e^(-s t*) (cos w t* - s/w sin w t*) with
    tan(w t*) = 2 s w / (s^2 - w^2), s = B / 2, w the damped frequency (critical damping: e^-2)."""
    K, B, d = 4.0e4, 40.0, 0.9
    law = ContactLaw(solref=(-K, -B), solimp=(d, d, 0.001, 0.5, 2.0), friction=1.0, cone="elliptic")
    m, v0, h = 1.5, -0.7, 1e-5
    z, v = 0.0, v0
    while True:

        def acc(z_, v_):
            return point_mass_contact(law, m, z_, v_, 0.0, (0.0, 0.0))[0] if z_ < 0 else 0.0

        k1z, k1v = v, acc(z, v)
        k2z, k2v = v + 0.5 * h * k1v, acc(z + 0.5 * h * k1z, v + 0.5 * h * k1v)
        k3z, k3v = v + 0.5 * h * k2v, acc(z + 0.5 * h * k2z, v + 0.5 * h * k2v)
        k4z, k4v = v + h * k3v, acc(z + h * k3z, v + h * k3v)
        z, v = z + h / 6 * (k1z + 2 * k2z + 2 * k3z + k4z), v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if z >= 0.0 and v > 0.0:
            break
    s_, w_ = B / 2, math.sqrt(K - (B / 2) ** 2)
    t_ = (math.pi + math.atan(2 * s_ * w_ / (s_**2 - w_**2))) / w_
    e = -math.exp(-s_ * t_) * (math.cos(w_ * t_) - s_ / w_ * math.sin(w_ * t_))
    lost = 0.5 * m * (v0**2 - v**2)
    assert lost == pytest.approx(0.5 * m * v0**2 * (1 - e**2), rel=2e-3)


@pytest.fixture(scope="module")
def gait():
    """The seed's default gait on the generic stack (its description's generated MJCF, the generic model)."""
    return as_robot_gait(walker_mj.load_gait("default"))


def pressed_state(walker, gait, depth=1e-4):
    """The gait's post-impact state on leg 0, the foot sphere pressed ``depth`` into the floor."""
    q0, dq0 = gait.post_impact_state()
    walker.set_resting_state(q0, dq0)
    walker.set_foot_collision(0, True)
    walker.set_foot_collision(1, False)
    walker.data.qpos[1] -= depth
    return walker.data.qpos.copy(), walker.data.qvel.copy()


@pytest.mark.parametrize(
    "cone, impratio, noslip", [("pyramidal", 1.0, 5), ("elliptic", 3.0, 0), ("pyramidal", 2.0, 0), ("elliptic", 1.0, 5)]
)
def test_contact_acceleration_matches_mujocos_solver(gait, cone, impratio, noslip):
    """The whole constrained acceleration of the loaded stance foot against MuJoCo's converged solver: the
    regulariser (invweight0 at qpos0, the pyramid's factor, impratio), the reference and noslip."""
    st = resolve("matched", cone=cone, impratio=impratio, noslip_iterations=noslip, solref=(0.005, 1.0))
    w = RobotWalker(gait.plant, st)
    w.model.opt.tolerance, w.model.opt.iterations = 1e-14, 1000
    x, v = pressed_state(w, gait)
    w.data.ctrl[:] = (3.0, -2.0)
    mujoco.mj_forward(w.model, w.data)
    p = from_walker(w, discrete=True)
    p.on = [True, False]
    p.set_motors(3.0, -2.0)
    qacc, forces = p.accel(x, v)
    scale = np.abs(w.data.qacc).max()
    assert np.abs(qacc - w.data.qacc).max() < 1e-6 * scale
    assert forces[0, 1] == pytest.approx(w.data.sensordata[w.touch_adr[0]], rel=1e-6)


def test_mass_matrix_and_bias_are_mujocos(gait):
    w = RobotWalker(gait.plant)
    p = from_walker(w, discrete=True)
    rng = np.random.default_rng(3)
    for _ in range(3):
        x, v = rng.normal(size=5) * 0.4, rng.normal(size=5)
        w.data.qpos[:], w.data.qvel[:] = x, v
        mujoco.mj_forward(w.model, w.data)
        full = np.zeros((5, 5))
        mujoco.mj_fullM(w.model, w.data, full)
        M, bias = p.dyn.mass_bias(x, v)
        assert np.abs(M - full).max() < 1e-7  # the MJCF's 1e-9 kg m^2 point-mass inertias
        assert np.abs(bias - w.data.qfrc_bias).max() < 1e-9


def test_rabbit_mass_matrix_and_bias_are_mujocos():
    """The described robot's floating dynamics (rotor armature included) against its generated MJCF."""
    w = RobotWalker(walker_mj.load_robot("rabbit"), resolve("matched"))
    p = from_walker(w, discrete=True)
    nv = w.model.nv
    rng = np.random.default_rng(5)
    for _ in range(3):
        x, v = rng.normal(size=nv) * 0.3, rng.normal(size=nv)
        w.data.qpos[:], w.data.qvel[:] = x, v
        mujoco.mj_forward(w.model, w.data)
        full = np.zeros((nv, nv))
        mujoco.mj_fullM(w.model, w.data, full)
        M, bias = p.dyn.mass_bias(x, v)
        assert np.abs(M - full).max() < 1e-6 * np.abs(full).max()
        assert np.abs(bias - w.data.qfrc_bias).max() < 1e-6 * np.abs(w.data.qfrc_bias).max()
        for leg in (0, 1):
            cx, cz, _, _, _ = p.legs.sphere(x, leg)
            assert np.allclose((cx, cz), w.data.geom_xpos[w.foot_geom[leg]][[0, 2]], atol=1e-12)


def stiff_impact_error(gait, tc: float) -> float:
    """Relative error of the compliant impact (to peak compression, zero torque, the old stance foot released;
    over-damped, damping ratio 6, timestep tc / 4) from the gait's pre-impact state against the rigid map."""
    st = resolve("matched", solref=(tc, 6.0), timestep=tc / 4, control_dt=5 * tc / 4)
    w = RobotWalker(gait.plant, st)
    p = from_walker(w, discrete=False)
    q, dq = np.asarray(gait.q_minus), np.asarray(gait.dq_minus)
    x, v = p.layout.resting_state(q, dq)
    p.start(q, dq)
    p.x = np.array(x, dtype=float)
    p.x[1] -= p.feet.bottom(1)  # the swing sphere just at the floor
    p.on = [False, True]
    p.set_motors(0.0, 0.0)
    while True:
        p.step(1)
        if p.feet.normal_velocity(1) >= 0.0 and p.forces[1, 1] > 0.0:
            break
    _, dq_soft = p.layout.state(p.x, p.v, 0)
    dqe_plus, _ = gait.model().impact_extended(q, dq)
    return float(np.abs(dq_soft - dqe_plus[:3]).max() / np.abs(dqe_plus[:3]).max())


def test_stiff_contact_approaches_the_rigid_impact_map(gait):
    """The compliant impact converges on the rigid map as the contact stiffens (measured: 22 %, 5.8 %, 2.0 %
    of the largest rate at 2, 0.5, 0.125 ms: the torque-free, gravity-loaded, finite-duration impact)."""
    soft, stiff = stiff_impact_error(gait, 5e-4), stiff_impact_error(gait, 1.25e-4)
    assert stiff < 0.5 * soft
    assert stiff < 0.03


@pytest.mark.parametrize("integrator, steps", [("implicitfast", 2), pytest.param("rk4", 1, marks=pytest.mark.slow)])
def test_discrete_mode_walks_as_mujoco(gait, integrator, steps):
    """At MuJoCo's timestep (its semi-implicit Euler, or RK4 under MuJoCo's rk4) the compliant theory's
    records are MuJoCo's (5 ms contact)."""
    st = resolve("matched", solref=(0.005, 1.0), integrator=integrator)
    mj = walker_mj.simulate("default", engine="mujoco", steps=steps, settings=st)
    th = walker_mj.simulate("default", engine="compliant_discrete", steps=steps, settings=st)
    assert (
        th.info["compliant"]["mode"]
        == "discrete (" + ("RK4" if integrator == "rk4" else "semi-implicit Euler") + " at the timestep)"
    )
    for a, b in zip(mj.steps, th.steps, strict=True):
        assert b.period == pytest.approx(a.period, rel=1e-3)
        assert b.dq1_minus == pytest.approx(a.dq1_minus, rel=1e-3)
        assert b.step_length == pytest.approx(a.step_length, rel=1e-3)
        assert b.impact_duration == pytest.approx(a.impact_duration, abs=2 * st.timestep)


@pytest.mark.slow
@pytest.mark.parametrize("robot, tol", [(None, 5e-3), ("rabbit", 1e-2)])
def test_continuous_theory_predicts_mujoco_at_soft_contact(robot, tol):
    """Continuous time at 10 ms: per-step period and dq1- within 0.5 % of MuJoCo's for the three-link walker
    and 1 % for RABBIT (5 steps; RABBIT's faster impacts leave 0.2 ms timestep's part of 0.6-1 %, which the
    discretised mode predicts: reports/compliant/report.md)."""
    st = resolve("matched", solref=(0.010, 1.0))
    rb = walker_mj.load_robot(robot) if robot else None
    mj = walker_mj.simulate("default", engine="mujoco", steps=5, settings=st, robot=rb)
    th = walker_mj.simulate("default", engine="compliant", steps=5, settings=st, robot=rb)
    for a, b in zip(mj.steps, th.steps, strict=True):
        assert b.period == pytest.approx(a.period, rel=tol)
        assert b.dq1_minus == pytest.approx(a.dq1_minus, rel=tol)


def test_refuses_a_slope_with_one_line(gait):
    with pytest.raises(walker_mj.WalkerError, match="level ground"):
        walker_mj.simulate("default", engine="compliant", steps=1, settings=resolve("matched", slope_deg=2.0))


def test_attribution_adds_up():
    """The residual is compliance + discretisation + unexplained, each relative to the rigid value."""
    a = split(0.8, 0.75, 0.76, 0.752)
    assert a["compliance"] + a["discretisation"] + a["unexplained"] == pytest.approx(a["residual"], rel=1e-12)
    assert a["residual"] == pytest.approx(-0.0625)
    assert a["explained"] == pytest.approx(1 - 0.0025 / 0.0625)
    assert math.isnan(split(0.8, 0.75, None, 0.752)["discretisation"])


def test_ensemble_difference_and_its_standard_error():
    """Scaling every member by 1 + e moves the difference by exactly e; one member on each side has no spread; and
    over many synthetic ensembles drawn from one distribution the difference lies within 2 standard errors about
    95 % of the time (a normal difference of two independent means)."""
    a = [0.80, 0.81, 0.79, 0.805]
    e = ensemble(a, [x * 1.003 for x in a])
    assert e["diff"] == pytest.approx(0.003, abs=1e-12)
    assert e["se"] == pytest.approx(math.sqrt(2) * 1.0015 * np.std(a, ddof=1) / 2 / np.mean(a), rel=1e-3)
    assert ensemble([0.8], [0.8])["se"] == 0.0
    rng = np.random.default_rng(7)
    inside = [
        abs((r := ensemble(rng.normal(1, 0.01, 7), rng.normal(1, 0.01, 7)))["diff"]) < 2 * r["se"] for _ in range(4000)
    ]
    assert 0.90 < np.mean(inside) < 0.96  # Student's t with 12 dof: P(|t| < 2) ~ 0.93
    with pytest.raises(ValueError, match="at least one member"):
        ensemble([], [1.0])


def test_refuses_a_walk_too_long_for_the_machine_with_one_line():
    with pytest.raises(walker_mj.WalkerError, match="compliant engine .* dynamics evaluations"):
        walker_mj.simulate("default", engine="compliant", steps=900)


def test_a_walk_is_the_same_whatever_ran_before_it():
    """The contact solver's warm start is the walk's own: a walk repeats to the bit after another one."""
    st = resolve("mujoco-default")
    first = walker_mj.simulate("default", engine="compliant_discrete", steps=2, settings=st)
    walker_mj.simulate("speed-0.90", engine="compliant_discrete", steps=1, settings=st)
    again = walker_mj.simulate("default", engine="compliant_discrete", steps=2, settings=st)
    assert [s.to_dict() for s in first.steps] == [s.to_dict() for s in again.steps]


@pytest.mark.slow
@pytest.mark.parametrize("gait_name", ["default", "speed-0.50", "speed-0.90"])
def test_steady_period_at_a_20_ms_contact(gait_name):
    """The sweep's headline (reports/compliant): at solref (20 ms, 1), where the rigid orbit is 3-20 % off,
    the mean period of the last 10 of 20 steps is MuJoCo's within 0.25 % (discretised) and 0.5 % (continuous)."""
    st = resolve("matched", solref=(0.020, 1.0))
    mean = {
        e: float(
            np.mean([s.period for s in walker_mj.simulate(gait_name, engine=e, steps=20, settings=st).steps[-10:]])
        )
        for e in ("mujoco", "compliant_discrete", "compliant")
    }
    assert mean["compliant_discrete"] == pytest.approx(mean["mujoco"], rel=2.5e-3)
    assert mean["compliant"] == pytest.approx(mean["mujoco"], rel=5e-3)


@pytest.mark.slow
def test_compare_shows_rigid_compliant_and_mujoco_side_by_side(tmp_path, capsys):
    """``compare --engines ideal,mujoco,compliant`` at MuJoCo's defaults (2 ms: a quick walk): the split adds up
    to MuJoCo's residual, the report names the settings and versions, and a second run refuses to overwrite."""
    argv = ["compare", "--engines", "ideal,mujoco,compliant", "--steps", "12", "--contact", "mujoco-default"]
    code = main([*argv, "--out", str(tmp_path), "--quiet"])
    assert code in (0, 3)  # 3: walked every step, not on the designed orbit (MuJoCo's defaults walk another)
    m = json.loads((tmp_path / "compliant.json").read_text())
    s = m["split"]["period"]
    assert s["compliance"] + s["discretisation"] + s["unexplained"] == pytest.approx(s["residual"], rel=1e-9)
    assert m["settings"]["timestep"] == 0.002 and m["provenance"]["mujoco"]
    md = (tmp_path / "compliant.md").read_text()
    assert "MuJoCo settings" in md
    # MuJoCo's defaults slip irregularly (per-step periods 2-4 % apart): the report says a tail mean is one draw
    assert m["period_spread"]["mujoco"] > 0.005 and "ensembles of long walks" in md
    assert main([*argv, "--out", str(tmp_path), "--quiet"]) != 0
    assert "exists" in capsys.readouterr().err


def test_compare_compliant_refuses_the_contact_study_with_one_line(tmp_path, capsys):
    argv = ["compare", "--engines", "ideal,mujoco,compliant", "--steps", "12", "--contact-study"]
    assert main([*argv, "--out", str(tmp_path)]) != 0
    assert "gait, steps and MuJoCo settings only" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
