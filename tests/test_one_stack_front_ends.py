"""Issue 30 in the comparison and the single-walk front ends: the seed's walker goes through the generic stack
(:func:`walker_mj.gait.robot_gait.as_robot_gait`, its description's generated MJCF) where RABBIT does -- ``compare``'s
registry report, ``view`` -- and agrees there with the closed form it replaces."""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pytest

import walker_mj
import walker_mj.api
from walker_mj.cli.main import main
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.robot_gait import RobotGait, as_robot_gait, orbit_reference
from walker_mj.robot.description import three_link_description


@pytest.fixture(scope="module")
def seed_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("seed_compare") / "c"
    rc = main(["compare", "--robot", "three-link-described", "--steps", "12", "--quiet", "--out", str(out)])
    return rc, out


def test_seed_walker_compare_on_the_generic_stack(seed_report):
    """``compare --robot three-link-described``: both walks ok (exit 0); the generic ideal walk's period is the
    closed form's designed period to 1e-6 relative, MuJoCo's (the generated MJCF, matched contact) the ideal walk's
    within 1 % over the last 10 steps, as the shipped MJCF's is (validate's walk_period: -0.24 %)."""
    rc, out = seed_report
    doc = json.loads((out / "runs.json").read_text())
    assert rc == 0 and [r["status"] for r in doc["rows"]] == ["ok", "ok"]
    closed = orbit_reference(default_gait()).period
    assert doc["designed_period"] == pytest.approx(closed, rel=1e-6)
    ideal, mj = doc["rows"]
    assert ideal["steady"]["period"] == pytest.approx(closed, rel=1e-6) and ideal["rel"]["period"] == 0.0
    assert abs(mj["rel"]["period"]) < 0.01 and abs(mj["rel"]["dq1_minus"]) < 0.02
    text = (out / "report.md").read_text()
    assert doc["identity"]["robot_sha256"] and "walker-mj compare --robot three-link-described" in text


def test_seed_walker_report_checks_its_model_against_mujoco_and_pinocchio(seed_report):
    """The report's model cross-check: the seed's description's analytic model equals MuJoCo (generated MJCF) and
    Pinocchio (generated URDF) to 1e-10 in mass matrix, bias forces, feet and centre of mass; its impact map leaves
    the new stance foot at rest (1e-10), keeps the angular momentum about it (1e-10) and loses energy."""
    _, out = seed_report
    check = json.loads((out / "runs.json").read_text())["model_check"]
    assert max(check["mujoco"].values()) < 1e-10, check["mujoco"]
    if check["pinocchio"] is not None:
        assert max(check["pinocchio"].values()) < 1e-10, check["pinocchio"]
    imp = check["impact"]
    assert imp["foot_velocity"] < 1e-10 and imp["angular_momentum"] < 1e-10 and imp["energy_gain"] < 0.0, imp
    assert "## The analytic model against the engines' own models" in (out / "report.md").read_text()


def test_seed_walker_poincare_map_is_the_closed_forms(seed_report):
    """The generic stack's full-order Poincare map of the seed's walker at the seed's gains has the closed form's
    dominant eigenvalue (validate's walk_eig_ideal, 0.70787 from gait.poincare's map of ThreeLinkModel) to 1e-4 and
    equals the generic zero dynamics' delta^2; the transverse eigenvalues stay under 1e-3."""
    _, out = seed_report
    pc = json.loads((out / "metrics.json").read_text())["poincare"]
    mods = [abs(complex(*e)) for e in pc["eigenvalues"]]
    assert mods[0] == pytest.approx(0.70787, abs=1e-4) and mods[0] == pytest.approx(pc["delta2"], rel=1e-4)
    assert len(mods) == 6 and max(mods[1:]) < 1e-3, mods


def test_seed_walker_impact_aware_outputs_lower_the_peak_as_the_closed_form(seed_report):
    """The report's impact-aware comparison on the generic stack: the correction lowers MuJoCo's peak motor torque,
    to the closed form's figures within 1 N m (validate's torque_impact_aware 42.4 and torque_plain 51.4 N m);
    both walks ok."""
    _, out = seed_report
    ia = json.loads((out / "metrics.json").read_text())["impact_aware"]
    plain, aware = ia["plain"], ia["impact_aware"]
    assert plain["status"] == aware["status"] == "ok" and aware["peak_motor_torque"] < plain["peak_motor_torque"]
    assert aware["peak_motor_torque"] == pytest.approx(42.4, abs=1.0)
    assert plain["peak_motor_torque"] == pytest.approx(51.4, abs=1.0)
    assert "## Impact-aware outputs against plain ones" in (out / "report.md").read_text()


def _mass(robot) -> float:
    """The description's total mass [kg]: the torso and two legs."""
    return robot.torso.mass + 2 * sum(link.mass for link in robot.leg)


def test_three_link_gaits_enter_the_generic_stack_arc_feet_included():
    """Every three-link gait enters the generic stack (:func:`as_robot_gait`) with its params' physics: total mass the
    params', and an arc foot of the params' radius whose designed orbit is the closed form's (period within 1e-4
    relative; measured 6.3e-5 at a 0.02 m radius)."""
    g = default_gait()
    generic = as_robot_gait(g)
    assert isinstance(generic, RobotGait) and generic.name == g.name
    p = g.params
    assert _mass(generic.plant) == pytest.approx(2 * p.m + p.m_hip + p.m_torso, rel=1e-12)
    arc = dataclasses.replace(g, params=p.replace(foot_radius=0.02))
    foot = as_robot_gait(arc).plant.foot
    assert foot.kind == "arc" and foot.radius == 0.02
    assert as_robot_gait(arc).reference().period == pytest.approx(orbit_reference(arc).period, rel=1e-4)


class StubViewer:
    """The passive viewer's surface ``view`` uses: closes after three syncs."""

    def __init__(self):
        self.syncs, self.model = 0, None

    def __call__(self, model, data):
        self.model = model
        return self

    def is_running(self):
        return self.syncs < 3

    def sync(self):
        self.syncs += 1

    def close(self):
        pass


def test_view_walks_the_seed_walker_on_its_generated_mjcf(monkeypatch, capsys):
    """``view`` of the default three-link gait opens the viewer on the generic MuJoCo engine's model: the generated
    MJCF of the seed's description, whose torso link lumps the seed's hip and torso point masses (mass m_hip + m_torso,
    inertia about its centre of mass m_hip m_torso l^2 / (m_hip + m_torso), the shipped MJCF's two bodies), the
    total mass the params'."""
    import mujoco.viewer

    stub = StubViewer()
    monkeypatch.setattr("walker_mj.util.display.require_display", lambda: None)
    monkeypatch.setattr(mujoco.viewer, "launch_passive", stub)
    assert main(["view", "--steps", "1"]) == 0
    assert "viewer closed" in capsys.readouterr().err and stub.syncs == 3
    p, m = default_gait().params, stub.model
    torso = m.body("torso")
    assert float(torso.mass[0]) == pytest.approx(p.m_hip + p.m_torso, rel=1e-12)
    lumped = p.m_hip * p.m_torso * p.l**2 / (p.m_hip + p.m_torso)
    assert float(torso.inertia[1]) == pytest.approx(lumped, rel=1e-9)
    assert float(np.sum(m.body_mass)) == pytest.approx(_mass(three_link_description()), rel=1e-9)


def test_settings_slice_without_mujoco_is_refused(tmp_path, capsys):
    """``--contact-study`` on the registry's report walks MuJoCo's settings slice: without mujoco in --engines it is
    one error line (exit 2), nothing written, not a report silently without its slice."""
    out = tmp_path / "c"
    argv = ["compare", "--robot", "rabbit", "--engines", "ideal,drake", "--contact-study", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker-mj: error: --contact-study") and not out.exists()


@pytest.mark.parametrize("robot", ["three-link-described", "rabbit"])
def test_an_ideal_run_drawn_on_the_generated_mjcf_keeps_its_stance_foot_on_the_floor(robot):
    """``render --engine ideal`` on the generic stack: the ideal run's (q, stance, foot x) mapped to the generated
    MJCF's qpos put the stance foot's site on the floor at the run's stance-foot x (1e-9 m) in every frame."""
    from walker_mj.render.timeline import frame_times, sample_indices
    from walker_mj.render.video import run_qpos
    from walker_mj.sim.mujoco_robot import RobotWalker
    from walker_mj.sim.mujoco_settings import default_settings

    g = walker_mj.api.load_gait("default", robot)
    run = walker_mj.simulate(g, engine="ideal", steps=2)
    times = frame_times(float(run.traj["t"][-1]), 30.0)
    qpos = run_qpos(run, times, g.model())
    m = RobotWalker(g.plant, default_settings()).model
    d = mujoco.MjData(m)
    idx = sample_indices(np.asarray(run.traj["t"]), times)
    stance, foot_x = np.asarray(run.traj["stance"])[idx], np.asarray(run.traj["foot_x"])[idx]
    assert len(set(stance.tolist())) == 2  # both legs take the stance
    for k in range(times.size):
        d.qpos[:] = qpos[k]
        mujoco.mj_kinematics(m, d)
        foot = d.site(f"foot_{int(stance[k])}_site").xpos
        assert abs(foot[2]) < 1e-9 and abs(foot[0] - foot_x[k]) < 1e-9, (k, foot, foot_x[k])


@pytest.mark.parametrize("robot", ["three-link-described", "rabbit"])
def test_drakes_mass_matrix_is_the_models(robot):
    """Drake's mass matrix of the generated MJCF (the registry report's Drake row) is the analytic model's to 1e-9
    (the seed's 1e-9 kg m^2 rotational inertias the MJCF needs: measured 5.5e-11; RABBIT's 2.2e-16)."""
    pytest.importorskip("pydrake")
    from walker_mj.compare import dynamics
    from walker_mj.model.planar import PlanarModel

    r = walker_mj.load_robot(robot)
    res = dynamics.drake_residuals(r, dynamics.model_states(PlanarModel(r), 6, seed=3))
    assert res["mass_matrix"] < 1e-9, res


def test_clf_qp_holds_its_motor_box_in_every_engine_of_the_comparison(tmp_path):
    """``compare --robot rabbit --controller clf-qp --torque-limit 24`` (validate's rabbit_clf_qp_box setting): the
    ideal and MuJoCo walks both walk every step at the box's edge, saturated (exit 3, not ok): the peak motor torque
    of every walk is 24 N m to 1e-12 relative, never above."""
    out = tmp_path / "c"
    argv = ["compare", "--robot", "rabbit", "--controller", "clf-qp", "--torque-limit", "24", "--steps", "12"]
    assert main([*argv, "--quiet", "--out", str(out)]) == 3
    doc = json.loads((out / "runs.json").read_text())
    assert [r["status"] for r in doc["rows"]] == ["saturated", "saturated"] and doc["spec"]["controller"] == "clf-qp"
    for run in doc["runs"].values():
        peak = max(s["peak_torque"] for s in run["steps"])
        assert len(run["steps"]) == 12 and 24.0 * (1 - 1e-12) <= peak <= 24.0 * (1 + 1e-12), peak
