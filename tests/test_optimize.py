"""Gait-design constraints, the optimiser, the shipped gaits and the optimize/evaluate command line."""

import dataclasses
import json

import numpy as np
import pytest

import walker_mj
from walker_mj.cli.main import main
from walker_mj.exceptions import GaitError
from walker_mj.gait.constraints import DesignSettings, clearance_profile, inequality_parts, violations
from walker_mj.gait.gaitfile import Gait, default_gait, seed_gait
from walker_mj.gait.library import LIBRARY_SPEEDS, ROBUST_SETTINGS, load_library, nearest_gait
from walker_mj.gait.optimize import GaitProblem, evaluate_gait, optimize_gait
from walker_mj.gait.zero_dynamics import evaluate
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.model.actuation import peak
from walker_mj.params import WalkerParams

WEIGHT = WalkerParams().m_total * WalkerParams().g


def test_clearance_profile_shape():
    """The profile is 0 up to mid-stance and at s=1, peaks at s=3/4 with the given height, with quadratic onset."""
    s = np.linspace(0, 1, 401)
    c = clearance_profile(s, 0.05)
    assert np.all(c[s <= 0.5] == 0.0) and c[-1] == pytest.approx(0.0, abs=1e-15)
    assert np.max(c) == pytest.approx(0.05, rel=1e-12) and s[np.argmax(c)] == pytest.approx(0.75)
    eps = 1e-3
    assert clearance_profile(np.array(0.5 + eps), 0.05) == pytest.approx(0.05 * 16 * (2 * eps) ** 2, rel=1e-2)


def test_constraints_flag_the_seed_gait_below_ground():
    """The seed's gait is flagged for its swing foot under the ground before mid-stance, and only for that."""
    g = seed_gait()
    zd = evaluate(ThreeLinkModel(g.params), g.vc)
    bad = violations(zd, DesignSettings(degree=4), WEIGHT)
    assert bad == ["height_before_mid"]
    assert np.min(inequality_parts(zd, DesignSettings(degree=4), WEIGHT)["height_before_mid"]) * 0.01 == pytest.approx(
        np.min(zd.foot[:, 1]), rel=1e-12
    )


def test_constraints_detect_friction_torque_and_speed():
    """Tightening mu, the torque bound or the speed below the gait's figures is reported as those violations."""
    g = default_gait()
    zd = evaluate(ThreeLinkModel(g.params), g.vc)
    base = DesignSettings(degree=g.vc.degree)
    assert violations(zd, base, WEIGHT) == []
    fr = float(np.max(np.abs(zd.grf[:, 0]) / zd.grf[:, 1]))
    assert "friction_plus" in violations(
        zd, dataclasses.replace(base, mu=0.9 * fr), WEIGHT
    ) or "friction_minus" in violations(zd, dataclasses.replace(base, mu=0.9 * fr), WEIGHT)
    assert violations(zd, dataclasses.replace(base, mu=1.01 * fr), WEIGHT) == []
    for basis in ("motor", "seed"):
        top = peak(zd.u, basis)
        st = dataclasses.replace(base, torque_basis=basis)
        assert violations(zd, dataclasses.replace(st, torque_limit=0.99 * top), WEIGHT) == ["torque"]
        assert violations(zd, dataclasses.replace(st, torque_limit=1.01 * top), WEIGHT) == []
    assert violations(zd, dataclasses.replace(base, speed=zd.speed * 1.01), WEIGHT) == ["speed"]
    assert violations(zd, dataclasses.replace(base, clearance=0.2), WEIGHT) == ["clearance_after_mid"]


def test_friction_constraint_matches_its_definition():
    """friction_plus/minus >= 0 on the grid exactly where |Fx/Fy| <= mu (Fy > 0)."""
    g = default_gait()
    zd = evaluate(ThreeLinkModel(g.params), g.vc)
    st = DesignSettings(degree=g.vc.degree, mu=0.3)
    parts = inequality_parts(zd, st, WEIGHT)
    ok = np.minimum(parts["friction_plus"], parts["friction_minus"]) >= 0
    np.testing.assert_array_equal(ok, np.abs(zd.grf[:, 0] / zd.grf[:, 1]) <= 0.3)


def test_settings_validation():
    """Bad design settings raise GaitError naming the problem."""
    with pytest.raises(GaitError, match="degree"):
        DesignSettings(degree=3)
    with pytest.raises(GaitError, match="friction"):
        DesignSettings(mu=-1)
    with pytest.raises(GaitError, match="torque_limit"):
        DesignSettings(torque_limit=-5)
    with pytest.raises(GaitError, match="unknown design setting"):
        DesignSettings.from_dict({"colour": 1})
    with pytest.raises(GaitError, match="torque_basis"):
        DesignSettings(torque_basis="joint")


def test_settings_without_a_basis_read_as_seed_and_new_ones_default_to_motor():
    """A design record from before the basis existed was in the seed basis; new settings use the motors."""
    assert DesignSettings.from_dict({"degree": 8}).torque_basis == "seed"
    assert DesignSettings().torque_basis == "motor"
    assert DesignSettings.from_dict(DesignSettings().to_dict()) == DesignSettings()


def test_cost_in_each_basis_is_its_own_quadrature():
    """torque_cost in the seed basis equals the zero dynamics' cost; the motor cost converges (401 vs 1601 points, 1e-6)."""
    from walker_mj.gait.optimize import torque_cost
    from walker_mj.gait.zero_dynamics import phase_grid
    from walker_mj.model.actuation import to_motor

    g = default_gait()
    grid = phase_grid(g.vc.degree, 401)
    zd = evaluate(ThreeLinkModel(g.params), g.vc, grid)
    assert torque_cost(zd, "seed", grid.simpson) == pytest.approx(zd.cost, rel=1e-12)
    fine = evaluate(ThreeLinkModel(g.params), g.vc, phase_grid(g.vc.degree, 1601))
    assert torque_cost(zd, "motor") == pytest.approx(torque_cost(fine, "motor"), rel=1e-6)
    # tau.tau = 2 u2^2 + 2 u2 u3 + u3^2 > u.u wherever u2 (u2 + u3) > 0: the bases really differ here
    assert abs(torque_cost(zd, "motor") - zd.cost) > 0.05 * zd.cost
    assert np.all(
        np.isclose(np.sum(to_motor(zd.u) ** 2, 1), 2 * zd.u[:, 0] ** 2 + 2 * zd.u[:, 0] * zd.u[:, 1] + zd.u[:, 1] ** 2)
    )


@pytest.fixture(scope="module")
def optimised():
    return optimize_gait(WalkerParams(), dataclasses.replace(ROBUST_SETTINGS, speed=0.7))


def test_optimiser_from_f0_meets_every_constraint(optimised):
    """From the seed's f0 the optimiser converges to a gait meeting every constraint at the requested speed."""
    assert optimised.success, optimised.message
    g = optimised.gait
    zd, m = evaluate_gait(g, ROBUST_SETTINGS)
    assert zd.exists and 0 < zd.delta2 < 0.9
    assert m["speed"] == pytest.approx(0.7, rel=1e-6)
    assert m["max_torque"] <= 40.0 * (1 + 1e-6)
    assert m["max_friction_ratio"] <= 0.45 * (1 + 1e-6) and m["impulse_friction_ratio"] <= 0.45
    assert m["min_clearance"] >= -1e-9
    assert abs(m["touchdown_vx"]) <= 0.5 + 1e-6 and -0.8 - 1e-6 <= m["touchdown_vy"] < 0
    assert m["liftoff_vy"] > 0


def test_optimised_gait_is_a_local_minimum(optimised):
    """Feasible random perturbations of the optimum do not lower the cost (beyond 1e-6 relative)."""
    prob = GaitProblem(WalkerParams(), dataclasses.replace(ROBUST_SETTINGS, speed=0.7))
    f0, g0, e0 = prob.vector(optimised.x)
    rng = np.random.default_rng(1)
    for _ in range(40):
        x = optimised.x + rng.normal(0, 1e-3, optimised.x.size)
        f, g, e = prob.vector(x)
        if np.min(g) >= 0 and np.max(np.abs(e)) < 1e-9:
            assert f >= f0 * (1 - 1e-6)


def test_gait_file_round_trip(optimised, tmp_path):
    """Saving and loading a designed gait keeps coefficients, fixed point and metrics exactly."""
    p = optimised.gait.save(tmp_path / "g.json")
    g2 = Gait.load(p)
    np.testing.assert_array_equal(g2.vc.alpha, optimised.gait.vc.alpha)
    np.testing.assert_array_equal(g2.dq_minus, optimised.gait.dq_minus)
    assert g2.metrics == pytest.approx(optimised.gait.metrics)


def test_shipped_library_meets_its_constraints():
    """Every shipped library gait (0.4..1.0 m/s) re-evaluates to its speed and meets every design constraint."""
    gaits = load_library()
    speeds = [g.metrics["speed"] for g in gaits]
    np.testing.assert_allclose(speeds, LIBRARY_SPEEDS, rtol=1e-6)
    for g in gaits:
        st = DesignSettings.from_dict(g.extra["design"]["settings"])
        zd, m = evaluate_gait(g, st)
        assert violations(zd, st, WEIGHT) == [], g.name
        assert m["cost"] == pytest.approx(g.metrics["cost"], rel=1e-9)
        assert m["dq1_minus"] == pytest.approx(g.dq_minus[0], rel=1e-9)
        assert zd.dq1_minus == pytest.approx(g.dq_minus[0], rel=1e-4)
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
    g = Gait.load(out)
    assert g.metrics["speed"] == pytest.approx(0.5, rel=1e-6)
    assert g.metrics["max_torque"] <= 40 * (1 + 1e-6)


def test_design_constraints_are_checked_between_the_grid_nodes():
    """The 1.00 m/s library gait meets its 40 N m bound at the 101 design nodes, but peaks above it between them:
    the check on the 1001-point grid says so, by as much as the ideal engine's walk (dense solution) exceeds it;
    the default gait passes both grids (issue 29, item 6b)."""
    from walker_mj.gait.optimize import design_check

    g = nearest_gait(1.0)
    st = DesignSettings.from_dict(g.extra["design"]["settings"])
    zd, _ = evaluate_gait(g, st)
    assert violations(zd, st, WEIGHT) == [] and st.torque_limit == 40.0  # the design grid alone: no violation
    check = design_check(g, st)
    assert check["violations"] == ["torque"] and (check["grid"], check["check_grid"]) == (101, 1001)
    walk = walker_mj.simulate(g, engine="ideal", steps=2)
    over = walk.column("peak_motor_torque").max() - 40.0
    assert over > 0.02 and -check["worst"]["torque"] * 40.0 == pytest.approx(over, abs=1e-4)
    assert f"torque by {over:.3g} N m" in check["text"] and "1001-point check grid" in check["text"], check["text"]
    assert (
        design_check(default_gait(), DesignSettings.from_dict(default_gait().extra["design"]["settings"]))["violations"]
        == []
    )


def test_cli_evaluate_says_where_the_constraints_were_checked(capsys):
    """`evaluate speed-1.00` lists the torque violation found on the check grid, and names both grids."""
    assert main(["evaluate", "speed-1.00"]) in (0, 3)
    out = json.loads(capsys.readouterr().out)
    assert out["violations"] == ["torque"] and out["constraint_check"]["check_grid"] == 1001
