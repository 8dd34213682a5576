"""The seed's walker's gait design on the generic stack (the seed's constraint set, its clearance profile and cost
bases), the shipped gaits against their constraints, and the optimize/evaluate command line."""

import dataclasses
import json

import numpy as np
import pytest

import walker_mj
from oracle.closed_form import seed_gait
from walker_mj.cli.main import main
from walker_mj.gait.gaitfile import Gait, default_gait
from walker_mj.gait.library import LIBRARY_SPEEDS, load_library, nearest_gait
from walker_mj.gait.planar_design_check import decision_vector, design_check
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.gait.planar_metrics import orbit_metrics
from walker_mj.gait.planar_optimize import GaitProblem, clearance_profile, evaluate
from walker_mj.gait.gaitfile import seed_hzd
from walker_mj.gait.library import SEED_PROBLEM, as_three_link_gait, design_seed_walker, problem_of
from walker_mj.model.actuation import to_motor
from walker_mj.params import WalkerParams


def test_clearance_profile_shape():
    """The profile is 0 up to mid-stance and at s=1, peaks at s=3/4 with the given height, with quadratic onset."""
    s = np.linspace(0, 1, 401)
    c = clearance_profile(s, 0.05)
    assert np.all(c[s <= 0.5] == 0.0) and c[-1] == pytest.approx(0.0, abs=1e-15)
    assert np.max(c) == pytest.approx(0.05, rel=1e-12) and s[np.argmax(c)] == pytest.approx(0.75)
    eps = 1e-3
    assert clearance_profile(np.array(0.5 + eps), 0.05) == pytest.approx(0.05 * 16 * (2 * eps) ** 2, rel=1e-2)


def _violations(gait: Gait, **changes) -> list[str]:
    """The seed's set's violations of a three-link gait under its own problem with ``changes``."""
    return design_check(seed_hzd(gait), dataclasses.replace(problem_of(gait), **changes))["violations"]


def test_constraints_flag_the_seed_gait_below_ground():
    """The seed's gait is flagged for its swing foot under the ground before mid-stance, and only for that, by the
    depth of its lowest point (1.29 cm, the README's figure)."""
    g = seed_gait()
    check = design_check(seed_hzd(g), problem_of(g))
    assert check["violations"] == ["height_before_mid"]
    foot = seed_hzd(g).model.swing_foot(PlanarZeroDynamics.build(seed_hzd(g), 101).q)[:, 1]
    assert check["worst"]["height_before_mid"] * 0.01 == pytest.approx(foot.min(), rel=1e-12)
    assert foot.min() == pytest.approx(-0.0129, abs=5e-5)


def test_constraints_detect_friction_torque_and_speed():
    """Tightening mu, the torque bound (each basis) or the speed below the default gait's figures is reported as
    those violations, and loosening them past its figures is not."""
    g = default_gait()
    m = orbit_metrics(PlanarZeroDynamics.build(seed_hzd(g), 101))
    assert _violations(g) == []
    fr = m["max_friction_ratio"]
    assert _violations(g, mu=0.9 * fr) == ["friction"] and _violations(g, mu=1.01 * fr) == []
    for basis in ("motor", "seed"):
        top = m[f"max_torque_{basis}"]
        assert _violations(g, torque_basis=basis, torque_max=0.99 * top) == ["torque"]
        assert _violations(g, torque_basis=basis, torque_max=1.01 * top) == []
    speed = design_check(seed_hzd(g), dataclasses.replace(problem_of(g), speed=1.01 * m["speed"]))["max_eq"]["speed"]
    assert speed == pytest.approx(0.01 * m["speed"] * m["step_period"], rel=1e-2)
    assert _violations(g, clearance=0.2) == ["clearance_after_mid"]


def test_friction_constraint_matches_its_definition():
    """The friction rows are >= 0 on the grid exactly where |Fx/Fy| <= mu (Fy > 0)."""
    hzd = seed_hzd(default_gait())
    problem = dataclasses.replace(SEED_PROBLEM, mu=0.3)
    zd = PlanarZeroDynamics.build(hzd, problem.n_grid)
    out = evaluate(hzd.model, problem, decision_vector(hzd, problem.n_grid))
    rows = np.array([v for n, v in zip(out["ineq_names"], out["ineq"]) if n == "friction"])
    force = zd.orbit()["force"]
    np.testing.assert_array_equal(rows >= 0, np.abs(force[:, 0] / force[:, 1]) <= 0.3)


def test_problem_validation():
    """Bad design problems raise ValueError naming the field."""
    for bad, word in (({"degree": 2}, "degree"), ({"n_grid": 100}, "n_grid"), ({"torque_basis": "joint"}, "torque_basis"),
                      ({"constraints": "mine"}, "constraints"), ({"step_time": (1.0, 0.5)}, "step_time")):  # fmt: skip
        with pytest.raises(ValueError, match=word):
            dataclasses.replace(GaitProblem(), **bad)


def test_cost_in_each_basis_is_its_own_quadrature():
    """The motor-basis cost converges (401 vs 1601 points, 1e-6) and differs from the seed basis' where
    tau.tau = 2 u2^2 + 2 u2 u3 + u3^2 (the two hip motors, tau_stance = -(u2 + u3), tau_swing = u2)."""
    hzd = seed_hzd(default_gait())
    zd, fine = PlanarZeroDynamics.build(hzd, 401), PlanarZeroDynamics.build(hzd, 1601)
    m, m_fine = orbit_metrics(zd), orbit_metrics(fine)
    assert m["cost_motor"] == pytest.approx(m_fine["cost_motor"], rel=1e-6)
    assert abs(m["cost_motor"] - m["cost_seed"]) > 0.05 * m["cost_seed"]
    u, tau = zd.orbit()["u"], zd.orbit()["tau"]
    np.testing.assert_allclose(np.abs(tau), np.abs(to_motor(u)), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(np.sum(tau**2, 1), 2 * u[:, 0] ** 2 + 2 * u[:, 0] * u[:, 1] + u[:, 1] ** 2, rtol=1e-10)


@pytest.fixture(scope="module")
def optimised():
    problem = dataclasses.replace(SEED_PROBLEM, speed=0.7)
    r = design_seed_walker(problem=problem)
    return r, as_three_link_gait(r["model"], problem, r["x"], WalkerParams(), "v0.7", {})


def test_optimiser_meets_every_constraint(optimised):
    """The generic design under the shipped gaits' settings at 0.7 m/s converges to a gait meeting every constraint
    at the requested speed (the file's figures, 401-node zero dynamics)."""
    r, g = optimised
    assert r["ok"], r["result"].message
    m = g.metrics
    assert 0 < m["delta2"] < 0.9 and m["speed"] == pytest.approx(0.7, rel=1e-6)
    assert m["max_torque"] <= 40.0 * (1 + 1e-6)
    assert m["max_friction_ratio"] <= 0.45 * (1 + 1e-6) and m["impulse_friction_ratio"] <= 0.45
    assert m["min_clearance"] >= -1e-9
    assert abs(m["touchdown_vx"]) <= 0.5 + 1e-6 and -0.8 - 1e-6 <= m["touchdown_vy"] < 0
    assert m["liftoff_vy"] > 0


def test_gait_file_round_trip(optimised, tmp_path):
    """Saving and loading a designed gait keeps coefficients, fixed point and metrics exactly."""
    _, g = optimised
    g2 = Gait.load(g.save(tmp_path / "g.json"))
    np.testing.assert_array_equal(g2.vc.alpha, g.vc.alpha)
    np.testing.assert_array_equal(g2.dq_minus, g.dq_minus)
    assert g2.metrics == g.metrics


def test_shipped_library_meets_its_constraints():
    """Every shipped library gait (0.4..1.0 m/s) re-evaluates on the generic zero dynamics to its speed, cost and
    fixed point, and meets every design constraint on its design grid (the check grid: test below)."""
    gaits = load_library()
    np.testing.assert_allclose([g.metrics["speed"] for g in gaits], LIBRARY_SPEEDS, rtol=1e-6)
    for g in gaits:
        check = design_check(seed_hzd(g), problem_of(g))
        between = check["violations"] == ["torque"] and "(torque between the design grid's nodes only)" in check["text"]
        assert check["violations"] == [] or between, (g.name, check["text"])
        m = orbit_metrics(PlanarZeroDynamics.build(seed_hzd(g), 401), g.metrics["torque_basis"])
        assert m["cost"] == pytest.approx(g.metrics["cost"], rel=1e-7), g.name
        assert m["dq1_minus"] == pytest.approx(g.dq_minus[0], rel=1e-7), g.name
    assert nearest_gait(0.63).metrics["speed"] == pytest.approx(0.6, rel=1e-6)
    assert nearest_gait(5.0).metrics["speed"] == pytest.approx(1.0, rel=1e-6)


def test_default_gait_is_robust():
    """The default gait: |u| <= 40 N m, friction ratio <= 0.45, bounded touchdown speed, 0.5-0.8 m/s."""
    g = default_gait()
    m = g.metrics
    assert 0.5 <= m["speed"] <= 0.8 and m["max_torque"] <= 40 * (1 + 1e-6)
    assert m["max_friction_ratio"] <= 0.45 * (1 + 1e-6) and abs(m["touchdown_vx"]) <= 0.5 + 1e-6
    assert m["peak_swing_height"] >= 0.05


def test_cli_evaluate_seed_vector(capsys):
    """`evaluate --seed-f` prints JSON saying the published seed vector is not periodic as stated."""
    f = ["-0.2996", "-2.2689", "0.5571", "1.2217", "0.5992", "2.9883", "2.8947", "2.9671"]
    assert main(["evaluate", "--seed-f", *f]) == 3  # the seed violates its height_before_mid constraint
    out = json.loads(capsys.readouterr().out)
    assert out["periodic_as_stated"] is False
    assert out["stated_dq1_minus"] == pytest.approx(-2.2689)
    assert -1.55 < out["fixed_point_dq1_minus"] < -1.4
    for k in (
        "step_length",
        "step_period",
        "speed",
        "cost",
        "delta2",
        "max_torque",
        "min_clearance",
        "max_friction_ratio",
    ):
        assert np.isfinite(out["metrics"][k])


def test_cli_evaluate_default_is_periodic(capsys):
    """`evaluate default` reports the stored fixed point as the closed-form one and no violations."""
    assert main(["evaluate", "default"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["periodic_as_stated"] is True and out["violations"] == []


def test_cli_bad_inputs_exit_2(tmp_path, capsys):
    """Bad inputs give one error line and exit code 2 (no traceback)."""
    assert main(["evaluate"]) == 2
    assert main(["evaluate", str(tmp_path / "missing.json")]) == 2
    bad = tmp_path / "bad.json"
    bad.write_text('{"params": {}}')
    assert main(["evaluate", str(bad)]) == 2
    assert main(["optimize", "--degree", "2", "--out", str(tmp_path / "g.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert all(line.startswith("walker-mj: error:") for line in err[-1:])
    assert "Traceback" not in "\n".join(err)


def test_cli_optimize_refuses_to_overwrite(tmp_path, capsys):
    """`optimize --out` refuses an existing file without --force and writes a loadable gait with it."""
    out = tmp_path / "g.json"
    out.write_text("keep")
    assert main(["optimize", "--quiet", "--out", str(out)]) == 2
    assert out.read_text() == "keep"
    assert (
        main(
            [
                "optimize",
                "--quiet",
                "--speed",
                "0.5",
                "--torque-limit",
                "40",
                "--out",
                str(out),
                "--force",
            ]
        )
        == 0
    )
    g = walker_mj.load_gait(out)
    assert g.metrics["speed"] == pytest.approx(0.5, rel=1e-6)
    assert g.metrics["max_torque"] <= 40 * (1 + 1e-6)


def test_design_constraints_are_checked_between_the_grid_nodes():
    """The 1.00 m/s library gait meets its 40 N m bound at the 101 design nodes, but peaks above it between them:
    the check on the 1001-point grid says so, by as much as the ideal engine's walk (dense solution) exceeds it;
    the default gait passes both grids (issue 29, item 6b)."""
    g = nearest_gait(1.0)
    problem = problem_of(g)
    check = design_check(seed_hzd(g), problem)
    assert problem.torque_max == 40.0 and check["violations"] == ["torque"]
    assert "between the design grid's nodes only" in check["text"] and (check["grid"], check["check_grid"]) == (
        101,
        1001,
    )
    walk = walker_mj.simulate(g, engine="ideal", steps=2)
    over = walk.column("peak_motor_torque").max() - 40.0
    assert over > 0.02 and -check["worst"]["torque"] * 40.0 == pytest.approx(over, abs=1e-4)
    assert design_check(seed_hzd(default_gait()), problem_of(default_gait()))["violations"] == []


def test_cli_evaluate_says_where_the_constraints_were_checked(capsys):
    """`evaluate speed-1.00` lists the torque violation found on the check grid, and names both grids."""
    assert main(["evaluate", "speed-1.00"]) in (0, 3)
    out = json.loads(capsys.readouterr().out)
    assert out["violations"] == ["torque"] and out["constraint_check"]["check_grid"] == 1001
