"""Gait design for any robot of the family from the command line (``walker-mj optimize --robot``): the hip-line
phase (exact for unequal links), a robot with a 0.45 m femur and a 0.38 m tibia designed, walked in the ideal
engine on its designed orbit and in MuJoCo within 1 % period, and RABBIT's shipped optimum reproduced."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import walker_mj
from walker_mj.cli.main import main as cli_main
from walker_mj.gait import planar_phase
from walker_mj.gait.planar_gaitfile import GAIT_DIR
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.gait.planar_optimize import GaitProblem, evaluate
from walker_mj.gait.robot_gait import RobotGait
from walker_mj.control import flat_law

RABBIT_JSON = Path(walker_mj.__file__).parent / "data" / "robots" / "rabbit.json"


def _robot_file(folder: Path, name: str, femur: float, tibia: float) -> Path:
    """RABBIT's description with other link lengths (each com kept inside its link), written to ``folder``."""
    doc = json.loads(RABBIT_JSON.read_text())
    doc["name"] = name
    for link, length in zip(doc["leg"], (femur, tibia)):
        link["length"] = {"value": length, "source": "tests/test_planar_design.py: a made-up leg"}
        link["com"]["value"] = min(link["com"]["value"], length)
    path = folder / f"{name}.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.fixture(scope="module")
def long_femur(tmp_path_factory):
    """(robot file, gait file): the 0.45 m femur, 0.38 m tibia robot and its gait designed by the CLI."""
    folder = tmp_path_factory.mktemp("long_femur")
    robot = _robot_file(folder, "long_femur", 0.45, 0.38)
    gait = folder / "gait.json"
    assert cli_main(["optimize", "--robot", str(robot), "--out", str(gait)]) == 0
    return robot, gait


def test_hip_line_phase_is_the_hip_angle_and_its_derivatives_are_exact():
    """theta(q) = q0 + g is the foot-to-hip line's angle (to rounding) for legs of two unequal and of three links;
    its gradient and its first and second derivatives along a curve match central differences."""
    rng = np.random.default_rng(7)
    for lengths in ((0.38, 0.45), (0.3, 0.25, 0.35)):
        k = len(lengths)
        for _ in range(5):
            q_rel, d, dd = (rng.uniform(-0.8, 0.8, k - 1) for _ in range(3))
            psi = np.r_[0.0, np.cumsum(q_rel)]
            hip = np.sum(np.array(lengths)[:, None] * np.stack([-np.sin(psi), np.cos(psi)], axis=1), axis=0)
            assert abs(planar_phase.angle(lengths, q_rel) - np.arctan2(-hip[0], hip[1])) < 1e-14
            h = 1e-5
            curve = [planar_phase.angle(lengths, q_rel + t * d + 0.5 * t * t * dd) for t in (-h, 0.0, h)]
            g1, g2 = planar_phase.along(lengths, q_rel, d, dd)
            assert abs(g1 - (curve[2] - curve[0]) / (2 * h)) < 1e-9
            assert abs(g1 - planar_phase.gradient(lengths, q_rel) @ d) < 1e-14
            assert abs(g2 - (curve[2] - 2 * curve[1] + curve[0]) / h**2) < 1e-5
    # two equal links: the hip line bisects the knee, g = q1 / 2
    assert abs(planar_phase.angle((0.4, 0.4), np.array([0.6])) - 0.3) < 1e-15


def test_long_femur_gait_meets_its_constraints(long_femur):
    """The designed gait, measured on the 401-point orbit: speed, clearance at s = 1/2, motor torques within the
    bound, stance force and impulse inside the friction cone, knees within their limits, step time in range,
    the swing foot above the ground, exact periodicity and impact invariance (outputs zero after the impact)."""
    robot_path, gait_path = long_femur
    g = RobotGait(gait_path)
    m, hzd, o, p = g.hzd.model, g.hzd, g.orbit, GaitProblem()
    assert g.robot.leg[0].length == 0.45 and g.robot.leg[1].length == 0.38 and hzd.leg == (0.38, 0.45)
    period, step = o["period"], float(m.step_advance(g.q_minus))
    assert abs(step / period - p.speed) < 1e-4 * p.speed
    assert p.step_time[0] <= period <= p.step_time[1]
    assert np.abs(o["tau"]).max() <= p.torque_max
    F = o["force"]
    assert np.all(F[:, 1] > 0) and np.all(np.abs(F[:, 0]) <= p.mu * F[:, 1])
    _, impulse = m.impact_extended(g.q_minus, g.dq_minus)
    assert impulse[1] > 0 and abs(impulse[0]) <= p.mu * impulse[1]
    knees = m.motor_angles(o["q"])[:, 1::2]
    assert knees.min() >= -2.0 and knees.max() <= 0.0
    foot = m.swing_foot(o["q"])[:, 1]
    assert foot[1:-1].min() > 0 and abs(foot[-1]) < 1e-9
    clearance = m.swing_foot(hzd.surface_at_phase(np.array([0.5]))[0])[0, 1]
    assert clearance >= p.clearance - 1e-6
    q, dq = g.post_impact_state()
    y, dy = hzd.outputs(q, dq)
    assert np.abs(y).max() < 1e-10 and np.abs(dy).max() < 1e-8
    assert abs(hzd.phase(q)) < 1e-12 and 0.0 < g.zero_dynamics.delta2 < 1.0
    # the design grid's own constraints, re-evaluated from the file's decision vector
    out = evaluate(m, p, np.array(g.doc["x"]))
    assert np.abs(out["eq"]).max() < 1e-8 and out["ineq"].min() > -1e-8


def test_long_femur_compiled_law_equals_the_numpy_law(long_femur):
    """The compiled HZD law with the nonlinear phase equals the numpy reference to 1e-12 at states off the orbit."""
    if not flat_law.available():
        pytest.skip("numba is not installed")
    g = RobotGait(long_femur[1])
    fast = flat_law.CompiledHZD(g.hzd)
    rng = np.random.default_rng(2)
    for _ in range(10):
        q, dq = g.q_minus + rng.normal(0, 0.1, 5), g.dq_minus + rng.normal(0, 0.5, 5)
        u, ddq = g.hzd.closed_loop(q, dq, 400.0, 40.0)
        uc, ddqc = fast.closed_loop(q, dq, 400.0, 40.0)
        assert np.abs(uc - u).max() <= 1e-12 * np.abs(u).max()
        assert np.abs(ddqc - ddq).max() <= 1e-12 * np.abs(ddq).max()


def test_long_femur_walks_on_its_designed_orbit(long_femur):
    """The ideal engine walks the design on its orbit (periods to 1e-8); MuJoCo at the matched contact walks it
    ``ok`` with every period within 1 % of the design's."""
    robot_path, gait_path = long_femur
    g = RobotGait(gait_path)
    ref = g.reference()
    ideal = walker_mj.simulate(str(gait_path), robot=str(robot_path), engine="ideal", steps=4)
    assert ideal.status == "ok", ideal.message
    np.testing.assert_allclose(ideal.column("period"), ref.period, rtol=1e-8)
    mj = walker_mj.simulate(str(gait_path), robot=str(robot_path), engine="mujoco", steps=12)
    assert mj.status == "ok", mj.message
    assert np.abs(np.array(mj.column("period")) / ref.period - 1.0).max() < 0.01


@pytest.mark.slow
def test_rabbit_design_from_the_cli_reproduces_the_shipped_gait(tmp_path):
    """``optimize --robot rabbit`` (FROST's problem) reaches the committed gait's optimum: cost per step to 1e-6
    relative on the 201-point check grid (the optimum is flat: the decision vectors agree to about 1e-3)."""
    out = tmp_path / "rabbit.json"
    assert cli_main(["optimize", "--robot", "rabbit", "--out", str(out)]) == 0
    new, shipped = (json.loads(p.read_text()) for p in (out, GAIT_DIR / "rabbit_frost.json"))
    assert new["robot"] == "rabbit" and new["rotor_inertia_modelled"]
    cost, ref = new["metrics"]["cost_per_step"], shipped["metrics"]["cost_per_step"]
    assert abs(cost - ref) < 1e-6 * ref
    assert np.abs(np.array(new["x"]) - shipped["x"]).max() < 1e-2


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["optimize", "--clearance-phase", "0.3"], "--clearance-phase: only with --constraints frost"),
        (["optimize", "--robot", "rabbit", "--robust"], "--robust: not available with --robot"),
        (["optimize", "--robot", "rabbit", "--clearance-phase", "1.5"], "clearance_phase must be in (0, 1)"),
        (["optimize", "--robot", "rabbit", "--step-time", "0.8", "0.3"], "step_time must be"),
        (["optimize", "--robot", "three-link.json"], "robot"),
    ],
)
def test_optimize_robot_bad_input_is_one_line(argv, needle, capsys, tmp_path, monkeypatch):
    """Bad input to ``optimize --robot``: exit 2 and one line naming the problem, nothing written."""
    monkeypatch.chdir(tmp_path)
    assert cli_main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker-mj: error: ") and needle in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_long_femur_compiled_ticks_equal_the_python_loop(long_femur, monkeypatch):
    """The compiled MuJoCo ticks on the nonlinear phase give the Python loop's records bit for bit."""
    from walker_mj.sim import mujoco_ticks

    if mujoco_ticks._module() is None:
        pytest.skip("numba is not installed")
    robot_path, gait_path = long_femur
    runs, ticks = [], []
    for off in (True, False):
        if off:
            monkeypatch.setenv("WALKER_MJ_NO_JIT", "1")
        else:
            monkeypatch.delenv("WALKER_MJ_NO_JIT", raising=False)
        before = mujoco_ticks.COUNTS["ticks"]
        runs.append(walker_mj.simulate(str(gait_path), robot=str(robot_path), engine="mujoco", steps=2))
        ticks.append(mujoco_ticks.COUNTS["ticks"] - before)
    py, fast = runs
    assert py.status == fast.status == "ok" and ticks[0] == 0 and ticks[1] > 0.8 * fast.info["ticks"]
    assert [s.__dict__ for s in py.steps] == [s.__dict__ for s in fast.steps]
    for key in py.traj:
        np.testing.assert_array_equal(py.traj[key], fast.traj[key], err_msg=key)


def test_touchdown_velocity_bounds_are_the_swing_foot_velocity():
    """The seed's touchdown bounds: two rows more, ``vx_max - |vx|`` and ``vy_max + vy`` of the swing foot's velocity
    at q- on the design's orbit (RABBIT's committed gait); without them the rows are absent."""
    g = RobotGait(GAIT_DIR / "rabbit_frost.json")
    m, x = g.hzd.model, np.array(g.doc["x"])
    base = evaluate(m, GaitProblem(), x)["ineq"]
    out = evaluate(m, GaitProblem(touchdown_vx_max=1.0, touchdown_vy_max=2.0), x)["ineq"]
    assert out.size == base.size + 2 and np.array_equal(out[:-2], base)
    hzd, zeta_minus = g.hzd, g.doc["x"][-1]
    orb = PlanarZeroDynamics.build(hzd, GaitProblem().n_grid).orbit(zeta_minus)
    q_minus, dq_minus = hzd.surface_at_phase(np.array([1.0]))[0][0], orb["dq"][-1]
    v = m.point_velocity("swing_foot", q_minus, dq_minus)
    assert abs(out[-2] - (1.0 - abs(v[0]))) < 1e-12 and abs(out[-1] - (2.0 + v[1])) < 1e-12
    assert v[1] < 0  # descending at touchdown


def test_legs_the_engines_cannot_walk_are_refused_before_the_design(tmp_path, capsys):
    """Legs of 4 links: one line (the engines walk legs of 1 to 3 links), exit 2, before any SLSQP iteration."""
    doc = json.loads(RABBIT_JSON.read_text())
    doc["name"] = "fourseg"
    for k in (2, 3):
        link, joint = dict(doc["leg"][1]), dict(doc["joints"][1])
        link["name"], joint["name"] = f"link{k}", f"joint{k}"
        doc["leg"].append(link)
        doc["joints"].append(joint)
    path = tmp_path / "fourseg.json"
    path.write_text(json.dumps(doc))
    assert cli_main(["optimize", "--robot", str(path), "--out", str(tmp_path / "g.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "legs of 1 to 3 links" in err[0] and "not legs of 4 links" in err[0], err
    assert not (tmp_path / "g.json").exists()
