"""MuJoCo settings: read from the MJCF, presets from MuJoCo itself, the refsafe clamp, any timestep."""

from __future__ import annotations

import dataclasses
import json
import shutil

import mujoco
import pytest

from walker_mj.exceptions import SimulationError
from walker_mj.gait.gaitfile import default_gait
from walker_mj.robot.description import THREE_LINK, load_robot
from walker_mj.robot.mjcf import ROBOT_XML, SCENE_XML, model_path
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_settings import PRESETS, MujocoSettings, preset
from walker_mj.sim.mujoco_sim import simulate_mujoco


def _walker(settings=None, robot=None) -> RobotWalker:
    """The seed's walker's generated MJCF (or ``robot``'s) under ``settings`` (default: the shipped MJCF's)."""
    return RobotWalker(robot if robot is not None else load_robot(THREE_LINK), settings)


def test_mujoco_default_equals_a_fresh_mujoco_model():
    """Preset mujoco-default compiles to exactly the options and geom contact values of a fresh MuJoCo model."""
    fresh = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><geom name="g" type="sphere" size="0.1"/></worldbody></mujoco>'
    )
    w = _walker(preset("mujoco-default"))
    m = w.model
    for name in ("timestep", "integrator", "cone", "impratio", "noslip_iterations"):
        assert getattr(m.opt, name) == getattr(fresh.opt, name), name
    for g in w.foot_geom:
        assert list(m.geom_solref[g]) == list(fresh.geom_solref[0])
        assert list(m.geom_solimp[g]) == list(fresh.geom_solimp[0])
        assert m.geom_friction[g, 0] == fresh.geom_friction[0, 0]
    # and the floor (defaults in the scene) agrees, so MuJoCo's mixing cannot change them
    assert list(m.geom_solref[w.floor_geom]) == list(fresh.geom_solref[0])


def test_matched_is_the_mjcf_and_nothing_is_overridden():
    """With no settings the compiled model holds the MJCF's own option and foot values (the matched preset)."""
    spec = mujoco.MjSpec.from_file(str(model_path()))
    foot = spec.geom("foot_0")
    w = _walker()
    assert w.settings == preset("matched") == MujocoSettings.from_mjcf()
    assert w.model.opt.timestep == spec.option.timestep
    assert list(w.model.geom_solref[w.foot_geom[0]]) == list(foot.solref)
    assert w.foot_radius == foot.size[0] and w.model.geom_size[w.foot_geom[0], 0] == foot.size[0]
    assert w.effective["warnings"] == []


def test_edited_mjcf_values_are_read_not_replaced(tmp_path, monkeypatch):
    """A foot radius and timestep edited in the MJCF are what the walker uses (and the control period adapts)."""
    for name in (ROBOT_XML, SCENE_XML):
        shutil.copy(model_path(scene=name == SCENE_XML), tmp_path / name)
    xml = (tmp_path / ROBOT_XML).read_text()
    xml = xml.replace('size="0.001" contype="1"', 'size="0.004" contype="1"').replace(
        'timestep="0.0002"', 'timestep="0.002"'
    )
    (tmp_path / ROBOT_XML).write_text(xml)
    monkeypatch.setenv("WALKER_MJ_MODELS", str(tmp_path))
    w = _walker()
    assert w.foot_radius == 0.004 and w.model.geom_size[w.foot_geom[0], 0] == 0.004
    assert w.model.opt.timestep == 0.002 and w.substeps == 1 and w.control_dt == 0.002
    # the sphere still reaches exactly r below the hip: its centre moved with the radius
    assert abs(w.model.geom_pos[w.foot_geom[0], 2] + (w.r - 0.004)) < 1e-15


def test_clamped_time_constant_is_reported_with_a_warning():
    """At a 1 ms timestep a 0.5 ms solref is raised by MuJoCo's refsafe to 2 ms, and effective() says so."""
    w = _walker(preset("matched").replace(timestep=1e-3))
    c = w.effective["contact"]
    assert c["timeconst_requested"] == 0.0005 and c["timeconst"] == 0.002
    assert any("safety clamp" in s for s in w.effective["warnings"])
    ok = _walker(preset("matched").replace(timestep=1e-3, solref=(0.003, 6.0)))
    assert ok.effective["contact"]["timeconst"] == 0.003 and ok.effective["warnings"] == []


def test_clamp_is_real_in_mujoco():
    """The clamp effective() reports is MuJoCo's: a 0.5 ms and a 2 ms solref give bit-identical steps at 1 ms."""
    import numpy as np

    out = []
    for tc in (0.0005, 0.002):
        w = _walker(preset("matched").replace(timestep=1e-3, solref=(tc, 6.0)))
        w.data.qpos[:] = [0.0, -0.002, 0.0, 0.0, 0.0]
        mujoco.mj_step(w.model, w.data, 20)
        out.append(w.data.qpos.copy())
    assert np.array_equal(out[0], out[1])


@pytest.mark.parametrize("timestep", [5e-5, 3e-4, 7e-4, 2e-3])
def test_any_timestep_walks_with_the_control_period_rounded(timestep):
    """Timesteps that do not divide 1 ms still walk; the control period used is a whole number of steps."""
    st = preset("matched").replace(timestep=timestep, solref=(max(0.0005, 2.5 * timestep), 6.0))
    run = simulate_mujoco(default_gait(), 2, settings=st, record_traj=False)
    info = run.info["mujoco"]
    n = info["substeps"]
    assert n == max(1, round(1e-3 / timestep))
    assert abs(info["control_dt"] - n * timestep) < 1e-15
    assert (abs(n * timestep - 1e-3) > 1e-12) == any("control period" in s for s in info["warnings"])
    assert run.n_steps == 2 and run.status != "diverged", run.message


def test_presets_are_valid_and_distinct():
    """Every preset compiles and differs from the matched setting except matched itself."""
    base = preset("matched")
    for name in PRESETS:
        st = preset(name)
        _walker(st)
        assert (st == base) == (name == "matched"), name
    with pytest.raises(SimulationError, match="unknown contact preset"):
        preset("nope")


def test_settings_file_round_trip_and_errors(tmp_path):
    """A settings file written from to_dict() reads back equal; a partial file overrides only its fields."""
    st = preset("menagerie-quadruped").replace(friction=0.6)
    f = tmp_path / "s.json"
    f.write_text(json.dumps(st.to_dict()))
    assert MujocoSettings.from_json(f) == st
    f.write_text(json.dumps({"preset": "mujoco-default", "cone": "elliptic"}))
    got = MujocoSettings.from_json(f)
    assert got == preset("mujoco-default").replace(cone="elliptic")
    f.write_text(json.dumps({"solref": [0.02]}))
    with pytest.raises(SimulationError, match="s.json"):
        MujocoSettings.from_json(f)
    f.write_text(json.dumps({"frction": 1.0}))
    with pytest.raises(SimulationError, match="unknown setting 'frction'"):
        MujocoSettings.from_json(f)


@pytest.mark.parametrize(
    "argv",
    [
        ["--contact", "nope"],
        ["--solref", "0.02"],
        ["--solimp", "0.9 2 0.001 0.5 2"],
        ["--timestep", "-1"],
        ["--cone", "round"],
        ["--noslip", "1.5"],
        ["--settings", "/nonexistent/s.json"],
        ["--foot-radius", "0.5"],
    ],
)
def test_bad_settings_flags_are_one_error_line(argv, capsys):
    """Every bad MuJoCo settings flag gives exit code 2 and one error line, no traceback."""
    from walker_mj.cli.main import main

    try:
        rc = main(["simulate", "--engine", "mujoco", "--steps", "1", "--no-plots", *argv])
    except SystemExit as exc:  # argparse's usage errors
        rc = exc.code
    assert rc == 2
    text = capsys.readouterr().err
    errors = [line for line in text.splitlines() if "error" in line]
    assert len(errors) == 1 and "Traceback" not in text, text


@pytest.mark.parametrize("command", [["simulate"], ["compare"], ["render"], ["sweep", "push"]])
def test_every_mujoco_command_takes_the_settings_flags(command):
    """simulate, compare, render and sweep parse --contact, --settings and every single-value flag."""
    from walker_mj.cli.main import build_parser
    from walker_mj.cli.mujoco_args import settings_from_args

    args = build_parser().parse_args(
        command
        + [
            "--contact",
            "mujoco-default",
            "--timestep",
            "0.001",
            "--integrator",
            "rk4",
            "--cone",
            "elliptic",
            "--solref",
            "0.004 1",
            "--solimp",
            "0.9 0.95 0.001 0.5 2",
            "--friction",
            "0.8",
            "--noslip",
            "3",
            "--foot-radius",
            "0.002",
            "--control-dt",
            "0.002",
            "--impratio",
            "2",
        ]
    )
    st = settings_from_args(args)
    assert st == preset("mujoco-default").replace(
        timestep=0.001,
        integrator="rk4",
        cone="elliptic",
        solref=(0.004, 1.0),
        friction=0.8,
        noslip_iterations=3,
        foot_radius=0.002,
        control_dt=0.002,
        impratio=2.0,
    )


def _friction_cone_script():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "scripts" / "friction_cone.py"
    spec = importlib.util.spec_from_file_location("friction_cone", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_foot_contact_holds_coulomb_friction_with_the_elliptic_cone():
    """A loaded block on the shipped foot contact holds 0.95 mu with the elliptic cone (mu = 1) and slides at 1.1 mu."""
    fc = _friction_cone_script()
    st = MujocoSettings.from_mjcf()
    assert fc.holds(st, "elliptic", 1.0, 0.95)
    assert not fc.holds(st, "elliptic", 1.0, 1.1)


def test_pyramidal_cone_caps_the_held_force_ratio_near_one():
    """With the pyramidal cone the block at friction 2 slides at a force ratio of 1.2 (the elliptic cone holds it)."""
    fc = _friction_cone_script()
    st = MujocoSettings.from_mjcf()
    assert not fc.holds(st, "pyramidal", 2.0, 1.2)
    assert fc.holds(st, "elliptic", 2.0, 1.2)


# ---------------------------------------------------------------------- the one field list and the one resolver
def test_every_setting_reaches_the_flags_the_json_and_the_study_from_one_field_list():
    """Each MujocoSettings field is a flag (or the common --torque-limit), a JSON key and a map override."""
    from walker_mj.cli.mujoco_args import FLAGS
    from walker_mj.study.backend import OVERRIDE_KEYS
    from walker_mj.sim.mujoco_settings import FIELDS, SETTING_FIELDS

    names = {f.name for f in dataclasses.fields(MujocoSettings)} - {"name"}
    assert set(FIELDS) == names
    flagged = {f for f, *_ in FLAGS}
    assert flagged == {f.name for f in SETTING_FIELDS if f.metadata["flag"]} == names - {"torque_limit", "slope_deg"}
    assert set(OVERRIDE_KEYS) == names - {"torque_limit"}
    st = MujocoSettings.from_mjcf().replace(friction=0.7, torque_limit=33.0, slope_deg=-2.0)
    assert MujocoSettings.from_dict(json.loads(json.dumps(st.to_dict()))) == st


def test_resolver_orders_preset_file_fields_arc_foot_and_limit(tmp_path):
    """resolve: the file overrides the preset, fields the file, an arc foot sets the sphere, the limit comes last."""
    from walker_mj.params import WalkerParams
    from walker_mj.sim.mujoco_settings import resolve

    f = tmp_path / "s.json"
    f.write_text(json.dumps({"friction": 0.9, "timestep": 5e-4}))
    st = resolve("mujoco-default", file=f, params=WalkerParams(foot_radius=0.05), torque_limit=30, timestep=1e-3)
    assert st == preset("mujoco-default").replace(friction=0.9, timestep=1e-3, foot_radius=0.05, torque_limit=30.0)
    assert resolve(None) == resolve("matched") == resolve({}) == MujocoSettings.from_mjcf()
    assert resolve({"preset": "menagerie-op3", "friction": 1.5}) == preset("menagerie-op3").replace(friction=1.5)
    assert resolve(params=WalkerParams(foot_radius=0.05), foot_radius=0.003).foot_radius == 0.003
    with pytest.raises(SimulationError, match="settings must be"):
        resolve(3.0)


def test_slope_setting_tilts_gravity_in_the_one_loader():
    """slope_deg a (positive uphill) compiles to gravity g (-sin a, 0, -cos a) with the description's |g|."""
    import math

    import numpy as np

    from walker_mj.params import WalkerParams
    from walker_mj.robot.description import three_link_description

    robot = three_link_description(WalkerParams(g=9.5))
    for a in (-4.0, 0.0, 2.5):
        g = np.array(_walker(MujocoSettings.from_mjcf().replace(slope_deg=a), robot).model.opt.gravity)
        r = math.radians(a)
        assert np.allclose(g, 9.5 * np.array([-math.sin(r), 0.0, -math.cos(r)]), rtol=0, atol=1e-12)
    assert "slope_deg" not in MujocoSettings.from_mjcf().to_dict()  # older files and reports keep their keys
    with pytest.raises(SimulationError, match="slope_deg"):
        MujocoSettings.from_mjcf().replace(slope_deg=45.0)


def test_torque_limit_setting_limits_the_motor_command_and_torque():
    """A torque limit L compiles to ctrlrange [-L, L] on every motor (none: unlimited), and a command past it
    drives the joint with L (gear 1)."""
    m = _walker(MujocoSettings.from_mjcf().replace(torque_limit=25.0)).model
    assert m.actuator_ctrllimited.tolist() == [1, 1] and m.actuator_ctrlrange.tolist() == [[-25.0, 25.0]] * 2
    d = mujoco.MjData(m)
    d.ctrl[:] = [40.0, -60.0]
    mujoco.mj_forward(m, d)
    assert d.actuator_force.tolist() == [25.0, -25.0]
    free = _walker().model
    assert free.actuator_forcelimited.tolist() == [0, 0] and free.actuator_ctrllimited.tolist() == [0, 0]


def test_drakes_foot_sphere_comes_from_the_same_resolver():
    """Drake's contact reads the foot sphere through the one resolver: an arc foot's radius, else the MJCF's."""
    from walker_mj.params import WalkerParams
    from walker_mj.sim.drake_model import mujoco_contact

    assert mujoco_contact(WalkerParams(foot_radius=0.02))["foot_radius"] == 0.02
    assert mujoco_contact(WalkerParams())["foot_radius"] == MujocoSettings.from_mjcf().foot_radius
    st = MujocoSettings.from_mjcf().replace(friction=0.7)
    assert (
        mujoco_contact(WalkerParams(foot_radius=0.03), st)
        == mujoco_contact(WalkerParams(foot_radius=0.03), st.replace(foot_radius=0.03))
        and mujoco_contact(None, st)["friction"] == 0.7
    )
