"""Drake as a second engine: the same robot and loop as MuJoCo (skipped when Drake is absent)."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from walker_mj.gait.gaitfile import default_gait


@pytest.fixture(scope="module")
def drake():
    """pydrake, or skip the test."""
    return pytest.importorskip("pydrake.all")


@pytest.fixture(scope="module")
def gait():
    """The package's default gait."""
    return default_gait()


def set_state(w, stance: int, q, dq, foot=(0.0, 0.0)) -> None:
    """The analytic state (stance leg, q, dq) on Drake walker ``w``, the stance frame's origin at rest at ``foot`` [m]
    (:func:`~walker_mj.model.floating.floating_qpos`)."""
    from walker_mj.model.floating import floating_qpos, floating_qvel

    model = w.layout.model
    w.set_qpos_qvel(floating_qpos(model, q, foot, stance), floating_qvel(model, q, dq, (0.0, 0.0), stance))


def test_mass_matrix_matches_extended_model(drake, gait):
    """Drake's CalcMassMatrix (the generated MJCF as Drake parses it) gives De = J^T M J to 1e-9, to 1e-12 with the
    MJCF's 1e-9 kg m^2 floor inertias in the model; the same for other lengths and masses (the MJCF carries them)."""
    import dataclasses

    from walker_mj.compare import dynamics
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.model.planar import PlanarModel

    robot = as_robot_gait(gait).plant
    other = dataclasses.replace(robot, leg=(dataclasses.replace(robot.leg[0], length=0.8, mass=3.0, com=0.3),))
    for r in (robot, other):
        states = dynamics.model_states(PlanarModel(r), 4, seed=3)
        assert dynamics.drake_residuals(r, states)["mass_matrix"] < 1e-9
        assert dynamics.drake_residuals(r, states, PlanarModel(dynamics.mjcf_inertias(r)))["mass_matrix"] < 1e-12


def test_standing_carries_weight_with_mapped_stiffness(drake, gait):
    """Standing still: the two feet carry m_tot g equally, and one foot sinks m_tot g / K (K as mapped, 1 %)."""
    from walker_mj.sim.drake_model import DrakeContact, DrakeWalker

    c = DrakeContact.from_mujoco(gait.params, gait.q_minus)
    w = DrakeWalker(gait.params, c)
    w.set_torques(0.0, 0.0)
    set_state(w, 0, [0.0, 0.0, math.pi], [0.0, 0.0, 0.0])
    for _ in range(int(0.3 / w.dt)):
        w.step()
    F = w.foot_forces()
    weight = gait.params.m_total * gait.params.g
    assert F[:, 1].sum() == pytest.approx(weight, rel=1e-4)
    assert F[0, 1] == pytest.approx(F[1, 1], rel=1e-4)
    assert np.abs(F[:, 0]).max() < 1e-6 * weight
    w.set_foot_collision(1, False)  # on one upright leg the stance foot sinks m_tot g / K
    for _ in range(int(0.3 / w.dt)):
        w.step()
    assert weight / -w.foot_bottom(0) == pytest.approx(c.stiffness, rel=0.01)


def test_disabled_foot_gets_no_force(drake, gait):
    """A foot whose floor contact is switched off carries nothing, even below the floor; on again, it carries."""
    from walker_mj.sim.drake_model import DrakeWalker

    w = DrakeWalker(gait.params)
    w.set_torques(0.0, 0.0)
    set_state(w, 0, [0.0, 0.0, math.pi], [0.0, 0.0, 0.0], foot=(0.0, -2e-4))
    w.set_foot_collision(1, False)
    assert w.foot_bottom(1) < 0.0 and w.foot_forces()[1, 1] == 0.0 and w.foot_forces()[0, 1] > 0.0
    w.set_foot_collision(1, True)
    assert w.foot_forces()[1, 1] > 0.0


def test_impact_converges_to_mujocos(drake, gait):
    """With the solref mapping, Drake's impact at a small time step is within 1.5 points of MuJoCo's dq+ error (its defaults: 8).

    Measured (default gait): MuJoCo 1.66 % (0.8 ms), Drake mapped 2.65 % (1.8 ms), Drake defaults 9.9 %.
    The mapping takes solref only; MuJoCo's impact reaches solimp's dmax within its 0.2 mm width."""
    from walker_mj.compare import drake_impact as di
    from walker_mj.compare.robot_impact import isolated_impact
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.sim.mujoco_settings import preset

    g = as_robot_gait(gait)
    c = di.contacts(g)
    dk, mj = di.drake_impact(g, di.refined(c["mapped"], 2e-5)), isolated_impact(g, preset("matched"))
    assert abs(dk["velocity_error"] - mj["dq_plus_error"]) < 1.5e-2
    default = di.drake_impact(g, di.refined(c["defaults"], 2e-5))
    assert abs(default["velocity_error"] - mj["dq_plus_error"]) > 5 * abs(dk["velocity_error"] - mj["dq_plus_error"])
    assert dk["duration"] < 3e-3 and dk["peak_penetration"] < 5e-4  # short and shallow


def test_impact_impulse_points_like_the_ideal(drake, gait):
    """Drake's impact impulse (both settings) is within 20 % of F2, the same signs, dq+ within 15 %."""
    from walker_mj.compare import drake_impact as di
    from walker_mj.gait.robot_gait import as_robot_gait

    g = as_robot_gait(gait)
    for c in di.contacts(g).values():
        r = di.drake_impact(g, c)
        assert np.all(np.sign(r["impulse"]) == np.sign(r["impulse_ideal"]))
        assert r["impulse_error"] < 0.2 and r["velocity_error"] < 0.15


def test_compare_drake_section_converges_with_the_step(drake, gait):
    """compare's Drake section (drake_impact.measure/section): the mapped contact refined to 0.02 ms carries the
    same K and tau, and its dq+ against the passive reference falls below half the 0.2 ms one's and under 0.5 %
    (measured 0.81 % -> 0.12 %); Drake's defaults are a longer impact; one table row per contact, a failed
    transient's row says why."""
    from walker_mj.compare import drake_impact as di
    from walker_mj.gait.robot_gait import as_robot_gait

    m = di.measure(as_robot_gait(gait))
    coarse, fine, defaults = m.values()
    assert fine["contact"]["stiffness"] == coarse["contact"]["stiffness"] and fine["contact"]["time_step"] == 2e-5
    assert fine["velocity_error_passive_ref"] < min(0.5 * coarse["velocity_error_passive_ref"], 5e-3)
    assert defaults["duration"] > 2 * coarse["duration"] and defaults["contact"]["stiffness"] is None
    table = [line for line in di.section(m) if line.startswith("| ")]
    assert len(table) == 4 and "Drake default" in table[-1]
    failed = {"x": {"contact": coarse["contact"], "error": "did not end"}}
    assert "did not end" in di.section(failed)[-1]


def test_walk_defaults_keeps_the_designed_orbit(drake, gait):
    """Drake (its defaults) walks the seed's walker on its description's generated MJCF 8 steps under the generic HZD
    law: status ok, period within 1 %, step length 0.5 % of the committed gait's, on_impact at the start and once
    per step."""
    from walker_mj.control.planar import PlanarHZDController
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.sim.drake_model import DrakeContact, DrakeWalker
    from walker_mj.sim.drake_sim import run_drake

    g = as_robot_gait(gait)

    class Counting(PlanarHZDController):
        def on_impact(self, q_plus, dq_plus):
            self.calls = getattr(self, "calls", []) + [(np.array(q_plus), np.array(dq_plus))]
            super().on_impact(q_plus, dq_plus)

    ctrl = Counting(g.hzd, g.default_gains.kp, g.default_gains.kd)
    walker = DrakeWalker(contact=DrakeContact.defaults(robot=g.plant), robot=g.plant)
    run = run_drake(walker, ctrl, *g.post_impact_state(), 8)
    assert run.status == "ok" and run.n_steps == 8 and run.engine == "drake"
    assert len(ctrl.calls) == 1 + 8
    # the state handed over is the new stance leg's: q1+ near the designed q1+
    q1_plus = g.post_impact_state()[0][0]
    assert abs(q1_plus - gait.vc.q1_plus) < 1e-9  # the description's coordinates are the seed's
    assert all(abs(q[0] - q1_plus) < 0.02 for q, _ in ctrl.calls)
    period, length = run.column("period")[-4:].mean(), run.column("step_length")[-4:].mean()
    assert period == pytest.approx(gait.metrics["step_period"], rel=0.01)
    assert length == pytest.approx(gait.metrics["step_length"], rel=0.005)
    assert all(s.impulse is not None and s.impulse[1] > 0 for s in run.steps)


@pytest.mark.slow
def test_simulate_drake_walks_30_steps(drake, gait):
    """simulate --engine drake's entry (mapped contact, the generic stack) walks the default gait 30 steps within
    0.5 % of its committed period."""
    import walker_mj

    run = walker_mj.simulate("default", engine="drake", steps=30)
    assert run.status == "ok" and run.n_steps == 30
    assert run.column("period")[-10:].mean() == pytest.approx(gait.metrics["step_period"], rel=0.005)


def test_cli_without_drake_is_one_error_line(monkeypatch, capsys, tmp_path):
    """simulate --engine drake without Drake installed: one 'walker-mj: error:' line naming the extra, exit 2."""
    from walker_mj.cli.main import main

    for name in [m for m in sys.modules if m == "pydrake" or m.startswith("pydrake.")] + ["pydrake", "pydrake.all"]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.delitem(sys.modules, "walker_mj.sim.drake_sim", raising=False)
    code = main(["simulate", "--engine", "drake", "--steps", "1", "--no-plots"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert err[-1].startswith("walker-mj: error:") and "walker_mj[drake]" in err[-1]


def test_compare_rejects_unknown_engine(capsys):
    """compare --engines with an unknown name: one error line, exit 2, nothing run."""
    from walker_mj.cli.main import main

    assert main(["compare", "--engines", "ideal,bullet", "--out", "unused_dir_never_written"]) == 2
    assert capsys.readouterr().err.strip().startswith("walker-mj: error: --engines")
