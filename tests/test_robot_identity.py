"""The robot given is the robot walked (issue 29, item 1) and gait files name their robot by name and hash
(issue 32, item 4).

A gait carries its design robot's sha256 (every physical value of the description); a description changed in
any physical value, under the same name, is refused in one line before any work in every engine and in
``evaluate``, or, asked for (``--other-robot``), walked on its own physics with the orbit recomputed, where the
ideal engine and MuJoCo then agree.  A description the engines cannot walk (legs of 1000 links, gravity
1e300) is refused in one line, never a traceback.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

import pytest

import walker_mj
from walker_mj.cli.main import main
from walker_mj.exceptions import GaitError, RobotError
from walker_mj.gait.planar_gaitfile import GAIT_DIR, modelled, without_rotors
from walker_mj.gait.robot_gait import RobotGait
from walker_mj.gait.library import resolve_gait
from walker_mj.robot import load_robot
from walker_mj.robot import identity
from walker_mj.robot.identity import physics, robot_sha256

ROOT = Path(__file__).resolve().parents[1]
RABBIT = load_robot("rabbit")
SHIPPED = {"period": 0.5982893326328781}
"""The shipped gait files' design periods [s] (their ``metrics.period``), which a changed robot must not reproduce."""


def _link(which: str, **change):
    if which == "torso":
        return dataclasses.replace(RABBIT, torso=dataclasses.replace(RABBIT.torso, **change))
    k = {"femur": 0, "tibia": 1}[which]
    leg = list(RABBIT.leg)
    leg[k] = dataclasses.replace(leg[k], **change)
    return dataclasses.replace(RABBIT, leg=tuple(leg))


def _lengths(length: float):
    return dataclasses.replace(RABBIT, leg=tuple(dataclasses.replace(ln, length=length) for ln in RABBIT.leg))


CHANGED = {
    "torso 24 kg": _link("torso", mass=24.0),
    "torso inertia x3": _link("torso", inertia=3 * RABBIT.torso.inertia),
    "legs 0.45 m": _lengths(0.45),
    "gravity 9.7": dataclasses.replace(RABBIT, gravity=9.7),
}
"""RABBIT changed in one physical value each, still called 'rabbit' (the issue's hostile descriptions)."""


def _legs(n: int):
    """RABBIT with legs of ``n`` links (copies of the tibia and knee below the first)."""
    leg = (RABBIT.leg[0],) + tuple(dataclasses.replace(RABBIT.leg[1], name=f"link{k}") for k in range(1, n))
    joints = (RABBIT.joints[0],) + tuple(dataclasses.replace(RABBIT.joints[1], name=f"joint{k}") for k in range(1, n))
    sources = dict(RABBIT.sources)
    for k in range(2, n):
        for key, text in RABBIT.sources.items():
            for part in ("leg", "joints"):
                if key.startswith(f"{part}[1]."):
                    sources[key.replace(f"{part}[1].", f"{part}[{k}].")] = text
    return dataclasses.replace(RABBIT, leg=leg, joints=joints, sources=sources)


UNWALKABLE = {
    "legs of 1000 links": (_legs(1000), "legs of 1000 links"),
    "gravity 1e300": (dataclasses.replace(RABBIT, gravity=1e300), "gravity"),
}
OTHER_LEGS = {"legs of 1 link": _legs(1), "legs of 3 links": _legs(3), "unequal links": _link("tibia", length=0.45)}
"""Descriptions the engines walk since issue 30 (the hip-line phase; one link: the seed's walker's family), but not
with RABBIT's gait."""


def run_cli(argv, capsys):
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def one_error_line(rc, err, *words):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, f"exit code {rc}: {err}"
    assert "Traceback" not in err
    assert len(lines) == 1 and lines[0].startswith("walker-mj: error: "), lines
    for w in words:
        assert w in lines[0], (w, lines[0])


# ------------------------------------------------------------------ the hash


def test_hash_is_the_physics_not_the_names_or_sources():
    """Renamed links, joints and robot, other sources and prose, a JSON round trip: the same sha256."""
    renamed = dataclasses.replace(
        RABBIT,
        name="hare",
        description="another text",
        torso=dataclasses.replace(RABBIT.torso, name="body"),
        joints=tuple(dataclasses.replace(j, name=f"j{i}") for i, j in enumerate(RABBIT.joints)),
        sources={k: "elsewhere" for k in RABBIT.sources},
    )
    assert robot_sha256(renamed) == robot_sha256(RABBIT)
    again = walker_mj.RobotDescription.from_dict(json.loads(RABBIT.to_json()))
    assert robot_sha256(again) == robot_sha256(RABBIT)
    assert len(robot_sha256(RABBIT)) == 64 and int(robot_sha256(RABBIT), 16) >= 0


def _every_change():
    """One description per physical value of RABBIT, that value changed by 1e-12 relative (or a limit dropped)."""
    out = {}
    for key in ("gravity",):
        out[key] = dataclasses.replace(RABBIT, gravity=RABBIT.gravity * (1 + 1e-12))
    for field in ("mass", "length", "com", "inertia"):
        out[f"torso.{field}"] = _link("torso", **{field: getattr(RABBIT.torso, field) * (1 + 1e-12)})
        for which in ("femur", "tibia"):
            k = {"femur": 0, "tibia": 1}[which]
            out[f"{which}.{field}"] = _link(which, **{field: getattr(RABBIT.leg[k], field) * (1 + 1e-12)})
    for i, j in enumerate(RABBIT.joints):
        for field in ("gear", "rotor_inertia", "lower", "upper"):
            value = getattr(j, field)
            new = None if value is None else (value * (1 + 1e-12) if value else 1e-12)
            joints = list(RABBIT.joints)
            joints[i] = dataclasses.replace(j, **{field: new if new != value else -1.0})
            out[f"joints[{i}].{field}"] = dataclasses.replace(RABBIT, joints=tuple(joints))
    return out


def test_every_physical_value_changes_the_hash():
    """Each physical value (gravity, every link's mass, length, com, inertia, every joint's gear, rotor and limits)
    changed by 1e-12 relative gives another sha256; an arc foot too."""
    base = robot_sha256(RABBIT)
    changes = _every_change()
    assert len(changes) == 1 + 4 * 3 + 4 * len(RABBIT.joints)
    hashes = {k: robot_sha256(d) for k, d in changes.items()}
    assert all(h != base for h in hashes.values()), [k for k, h in hashes.items() if h == base]
    assert len(set(hashes.values())) == len(hashes)
    arc = dataclasses.replace(RABBIT, foot=walker_mj.robot.Foot("arc", 0.02))
    assert robot_sha256(arc) != base
    knee = RABBIT.joints[1]
    assert knee.upper == 0.0
    negative_zero = dataclasses.replace(RABBIT, joints=(RABBIT.joints[0], dataclasses.replace(knee, upper=-0.0)))
    assert json.dumps(physics(negative_zero)) == json.dumps(physics(RABBIT))  # -0.0 is 0.0
    assert robot_sha256(negative_zero) == base


def test_shipped_gaits_record_their_design_robots_hash():
    """Both shipped gait files name 'rabbit' and the sha256 of RABBIT as modelled (the no-rotor one without its
    rotors); the no-rotor gait's design robot is therefore not the shipped RABBIT."""
    for name, rotors in (("rabbit_frost", True), ("rabbit_frost_no_rotor", False)):
        doc = json.loads((GAIT_DIR / f"{name}.json").read_text())
        assert doc["robot"] == "rabbit" and doc["rotor_inertia_modelled"] is rotors
        assert doc["robot_sha256"] == robot_sha256(modelled(RABBIT, rotors))
    assert robot_sha256(without_rotors(RABBIT)) != robot_sha256(RABBIT)


# ------------------------------------------------------------------ refused before work


@pytest.mark.parametrize("case", sorted(CHANGED))
@pytest.mark.parametrize("engine", ["ideal", "mujoco", "drake"])
def test_changed_robot_is_refused_in_every_engine(case, engine):
    """A RABBIT changed in one physical value, still called 'rabbit', is refused before any work: the shipped gait
    was designed for another robot (the message names both hashes)."""
    desc = CHANGED[case]
    with pytest.raises(GaitError, match=r"designed for robot 'rabbit' \(sha256 70469277da64\), not for this "):
        walker_mj.simulate("default", robot=desc, engine=engine, steps=2)


@pytest.mark.parametrize("case", sorted(UNWALKABLE))
@pytest.mark.parametrize("engine", ["ideal", "mujoco", "drake"])
def test_unwalkable_robot_is_refused_in_every_engine(case, engine):
    """Legs of 1000 links, gravity 1e300: refused in one RobotError naming what does not fit,
    with or without the opt-in to other physics (the old code: a traceback in model/planar.py's phi, or ok)."""
    desc, words = UNWALKABLE[case]
    for allow in (False, True):
        with pytest.raises(RobotError, match="the engines walk|above the"):
            gait = walker_mj.api.load_gait("default", desc, allow_other_robot=allow)
            walker_mj.simulate(gait, engine=engine, steps=2)
    with pytest.raises(RobotError) as info:
        walker_mj.simulate("default", robot=desc, engine=engine, steps=2)
    assert words in str(info.value)


@pytest.mark.parametrize("case", sorted(OTHER_LEGS))
def test_other_legs_walk_their_own_gait_not_rabbits(case):
    """Legs of 3 links or of unequal links are walkable (issue 30) but not with RABBIT's gait: refused as another
    robot; with the opt-in, legs of 1 or 3 links are refused in one GaitError (the design's legs have 2 links)."""
    desc = OTHER_LEGS[case]
    with pytest.raises(GaitError, match="designed for robot 'rabbit'"):
        walker_mj.api.load_gait("default", desc)
    if case != "unequal links":
        with pytest.raises(GaitError, match=f"its design has legs of 2 links, the robot legs of {desc.n_links}"):
            walker_mj.api.load_gait("default", desc, allow_other_robot=True)


@pytest.fixture(scope="module")
def descriptions(tmp_path_factory):
    """The hostile descriptions as files named rabbit (24 kg torso, legs of 3 links, gravity 1e300)."""
    folder = tmp_path_factory.mktemp("robots")
    files = {}
    for key, desc in (
        ("torso24", CHANGED["torso 24 kg"]),
        ("legs3", OTHER_LEGS["legs of 3 links"]),
        ("legs1", OTHER_LEGS["legs of 1 link"]),
        ("g1e300", UNWALKABLE["gravity 1e300"][0]),
    ):
        files[key] = desc.save(folder / f"{key}.json")
    return files


@pytest.mark.parametrize("engine", ["ideal", "mujoco", "drake"])
@pytest.mark.parametrize("key,words", [("torso24", "sha256 2987fa5cedb5"), ("legs3", "designed for robot 'rabbit'"),
                                       ("legs1", "designed for robot 'rabbit'"), ("g1e300", "gravity 1e+300")])  # fmt: skip
def test_cli_refuses_in_one_line(descriptions, key, words, engine, capsys):
    """``simulate --robot FILE`` of each hostile description: one error line, exit 2, nothing on stdout."""
    rc, out, err = run_cli(["simulate", "--robot", descriptions[key], "--engine", engine, "--steps", "2"], capsys)
    one_error_line(rc, err, words)
    assert out == ""


def test_evaluate_refuses_a_changed_description(descriptions, capsys):
    """``evaluate --robot`` of the 24 kg torso no longer prints the shipped RABBIT's figures: refused in one line;
    with --other-robot it prints the figures of the robot given (not the shipped period)."""
    rc, out, err = run_cli(["evaluate", "--robot", descriptions["torso24"]], capsys)
    one_error_line(rc, err, "designed for robot 'rabbit'", "--other-robot")
    rc, out, err = run_cli(["evaluate", "--robot", descriptions["torso24"], "--other-robot"], capsys)
    assert rc in (0, 3), err  # 3: on the heavier torso its design constraints need not hold (the verdict names them)
    doc = json.loads(out)
    assert doc["robot_sha256"] == robot_sha256(CHANGED["torso 24 kg"]) != doc["design_sha256"]
    assert doc["reference_orbit"] == "recomputed for the robot walked"
    assert abs(doc["metrics"]["step_period"] / SHIPPED["period"] - 1) > 0.05


def test_no_rotor_gait_on_rabbit_is_refused(capsys):
    """``simulate --robot rabbit --gait rabbit_frost_no_rotor`` (a gait for RABBIT without its rotors) is refused;
    with --other-robot too: on RABBIT's physics its orbit needs the stance foot to pull on the ground (the old
    code: ideal ``ok`` at the no-rotor design's period, MuJoCo fell at t = 0)."""
    rc, out, err = run_cli(["simulate", "--robot", "rabbit", "--gait", "rabbit_frost_no_rotor"], capsys)
    one_error_line(rc, err, "rabbit_frost_no_rotor", "sha256 35358900f46d", "sha256 70469277da64")
    argv = ["simulate", "--robot", "rabbit", "--gait", "rabbit_frost_no_rotor", "--other-robot", "--engine", "mujoco"]
    rc, out, err = run_cli(argv, capsys)
    one_error_line(rc, err, "not walkable", "pull on the ground")
    assert out == ""


def test_unwalkable_orbit_on_the_given_physics_is_refused():
    """Orbits recomputed for other physics that no engine could walk are refused, naming why: the torso's centre of
    mass 1.5 m above the hip (the stance foot would pull on the ground), the shipped gait on RABBIT without rotors
    (the impact's impulse outside the ideal engine's friction cone, mu 0.6)."""
    with pytest.raises(GaitError, match="not walkable: the stance foot would pull on the ground"):
        resolve_gait(_link("torso", com=1.5), allow_other_robot=True)
    with pytest.raises(GaitError, match="not walkable: the impact's impulse .* leaves the friction cone of mu 0.6"):
        resolve_gait(without_rotors(RABBIT), allow_other_robot=True)


def test_other_robot_flag_needs_a_described_robot(capsys):
    rc, _, err = run_cli(["simulate", "--other-robot", "--steps", "1"], capsys)
    one_error_line(rc, err, "--other-robot")


def test_a_design_without_an_orbit_on_the_given_physics_says_so():
    """The torso's centre of mass 1.5 m below the hip: the design's zero dynamics have no fixed point there."""
    with pytest.raises(GaitError, match="no periodic orbit"):
        resolve_gait(_link("torso", com=-1.5), allow_other_robot=True)
    with pytest.raises(GaitError, match="no periodic orbit"):
        resolve_gait(_link("torso", com=-0.5), allow_other_robot=True)


# ------------------------------------------------------------------ walked on the given physics


@pytest.mark.parametrize("case", ["torso 24 kg", "torso inertia x3", "legs 0.45 m"])
def test_other_robot_ideal_and_mujoco_agree(case):
    """Walked on the changed physics (--other-robot), the ideal engine and MuJoCo (matched contact) end in the same
    status, both ``ok`` on the recomputed orbit, with mean periods of the last steps within 1 %; neither reproduces
    the shipped period where the physics moved it (24 kg torso: -16 %)."""
    gait = walker_mj.api.load_gait("default", CHANGED[case], allow_other_robot=True)
    # the ideal engine on MuJoCo's floor (friction 2, the matched preset): the x3 torso inertia's orbit needs 0.652,
    # more than the design's 0.6, the ideal engine's default floor
    ideal = walker_mj.simulate(gait, engine="ideal", steps=12, settings={"mu": 2.0})
    mj = walker_mj.simulate(gait, engine="mujoco", steps=12)
    assert ideal.status == mj.status == "ok", (ideal.message, mj.message)
    p_ideal, p_mj = (sum(s.period for s in r.steps[-5:]) / 5 for r in (ideal, mj))
    assert abs(p_mj / p_ideal - 1) < 0.01
    assert abs(p_ideal / gait.reference().period - 1) < 1e-6
    if case == "torso 24 kg":
        assert abs(p_ideal / SHIPPED["period"] - 1) > 0.1


@pytest.mark.slow
def test_other_robot_ideal_and_drake_agree():
    """The 24 kg torso in Drake (--other-robot): ``ok`` like the ideal engine, the mean period within 1 %."""
    pytest.importorskip("pydrake")
    gait = walker_mj.api.load_gait("default", CHANGED["torso 24 kg"], allow_other_robot=True)
    ideal = walker_mj.simulate(gait, engine="ideal", steps=12)
    drake = walker_mj.simulate(gait, engine="drake", steps=12)
    assert ideal.status == drake.status == "ok", drake.message
    p_ideal, p_drake = (sum(s.period for s in r.steps[-5:]) / 5 for r in (ideal, drake))
    assert abs(p_drake / p_ideal - 1) < 0.01


def test_same_physics_under_another_name_is_the_same_robot():
    """RABBIT renamed 'hare' walks the shipped gait unrefused (the same sha256), the designed orbit."""
    hare = dataclasses.replace(RABBIT, name="hare")
    gait = walker_mj.api.load_gait(str(GAIT_DIR / "rabbit_frost.json"), hare)
    assert gait.identity()["reference_orbit"] == "designed" and gait.plant.name == "hare"


# ------------------------------------------------------------------ finding a gait's robot


def test_old_gait_file_without_hash_is_taken_as_the_shipped_robots(tmp_path):
    """A gait file written before the hash existed: the named shipped robot is its design robot, and a warning
    says so."""
    doc = json.loads((GAIT_DIR / "rabbit_frost.json").read_text())
    del doc["robot_sha256"]
    path = tmp_path / "old.json"
    path.write_text(json.dumps(doc))
    with pytest.warns(UserWarning, match="records no robot_sha256: taken to be designed for the shipped robot"):
        gait = RobotGait(path)
    assert gait.design_sha256 == robot_sha256(RABBIT) and "assumed" in gait.robot_origin


def _copied_gait(folder: Path, robot_entry: str, desc_file: str) -> Path:
    """RABBIT's description saved as ``desc_file`` in ``folder`` under the name 'hare', and the shipped gait copied
    next to it naming its robot ``robot_entry`` (a name or a relative path)."""
    hare = dataclasses.replace(RABBIT, name="hare")
    (folder / desc_file).parent.mkdir(parents=True, exist_ok=True)
    hare.save(folder / desc_file)
    doc = json.loads((GAIT_DIR / "rabbit_frost.json").read_text())
    doc["robot"] = robot_entry
    path = folder / "hare_gait.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize("entry,file", [("hare", "hare_v2.json"), ("robots/hare.json", "robots/hare.json")])
def test_copied_gait_walks_from_any_directory(tmp_path, entry, file):
    """A gait file copied with its robot's description to another folder walks from another working directory
    (a subprocess): the robot found by name and sha256 next to the gait, or by a path relative to the gait file."""
    folder = tmp_path / "copied"
    folder.mkdir()
    _copied_gait(folder, entry, file)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, "-m", "walker_mj.cli.main", "simulate", "--gait", "../copied/hare_gait.json", "--steps", "2"],
        cwd=elsewhere,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "status: ok" in proc.stdout


def test_gait_whose_robot_is_nowhere_is_refused(tmp_path):
    """A gait naming a robot that is neither shipped, installed nor next to it: one GaitError naming the folder."""
    path = _copied_gait(tmp_path, "hare", "hare.json")
    (tmp_path / "hare.json").unlink()
    with pytest.raises(GaitError, match="designed for robot 'hare'.*next to the gait file"):
        RobotGait(path)
    changed = dataclasses.replace(CHANGED["torso 24 kg"], name="hare")
    changed.save(tmp_path / "hare.json")  # a 'hare' of other physics is not the gait's robot
    with pytest.raises(GaitError, match="designed for robot 'hare'"):
        RobotGait(path)


def test_installed_robot_sources_are_searched(tmp_path, monkeypatch):
    """A robot source registered by an extension (:func:`walker_mj.robot.identity.add_robot_source`) is searched
    for a gait's robot, after the shipped ones."""
    path = _copied_gait(tmp_path / "gaits", "hare", "unused.json")
    (tmp_path / "gaits" / "unused.json").unlink()
    plugin = tmp_path / "plugin"
    plugin.mkdir()
    shutil.copy(GAIT_DIR.parents[1] / "robots" / "rabbit.json", plugin / "x.json")
    dataclasses.replace(RABBIT, name="hare").save(plugin / "hare.json")
    monkeypatch.setattr(identity, "_SOURCES", [])
    identity.add_robot_source(lambda: [plugin / "x.json", plugin / "hare.json"])
    gait = RobotGait(path)
    assert gait.robot_file == plugin / "hare.json" and gait.robot_origin.startswith("installed")
    assert [w for w, _ in identity.robot_sources()] == ["shipped", "shipped", "installed", "installed"]


def test_design_code_records_the_robots_identity(tmp_path):
    """``save_planar_gait`` writes the design robot's name and the sha256 of its modelled physics (rotors dropped
    where not modelled); the written file loads on that robot and refuses the other."""
    from walker_mj.gait.planar_gaitfile import gait_problem, save_planar_gait

    doc = json.loads((GAIT_DIR / "rabbit_frost_no_rotor.json").read_text())
    hare = dataclasses.replace(RABBIT, name="hare")
    path = tmp_path / "g.json"
    save_planar_gait(path, hare, False, gait_problem(doc), doc["x"], doc["metrics"])
    written = json.loads(path.read_text())
    assert written["robot"] == "hare" and written["robot_sha256"] == robot_sha256(without_rotors(RABBIT))
    assert resolve_gait(without_rotors(hare), path).identity()["reference_orbit"] == "designed"
    with pytest.raises(GaitError, match="designed for robot 'hare'"):
        resolve_gait(hare, path)


def test_no_rotor_gait_on_its_own_robot_walks_its_orbit():
    """``rabbit_frost_no_rotor`` on its design robot (RABBIT without rotors), redesigned in issue 30 with the torso
    bound (the file before had its torso hanging below the hip, and every engine ended it ``fell`` at t = 0): the
    ideal engine walks its orbit (periods to 1e-8) and MuJoCo at the matched contact ``ok`` within 1 %."""
    gait = walker_mj.api.load_gait("rabbit_frost_no_rotor", without_rotors(RABBIT))
    assert gait.identity()["reference_orbit"] == "designed"
    period = gait.reference().period
    torso = gait.hzd.model.phi(gait.orbit["q"])[:, gait.hzd.model.tree.torso] - np.pi
    assert np.abs(torso).max() < 0.2  # upright within 0.2 rad along the step
    ideal = walker_mj.simulate(gait, engine="ideal", steps=3)
    mj = walker_mj.simulate(gait, engine="mujoco", steps=3)
    assert ideal.status == mj.status == "ok", (ideal.message, mj.message)
    assert np.abs(ideal.column("period") / period - 1).max() < 1e-8
    assert np.abs(mj.column("period") / period - 1).max() < 0.01
