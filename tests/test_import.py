"""Import: URDF and MJCF files of the planar biped family become robot descriptions with the same mechanics.

The models are compared where the physics lives: the mass matrix D(q), the bias H(q, dq) and the impact
map Delta(q-) of the pinned model (walker_mj.model.planar.PlanarModel) at random states, to 1e-12.
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np
import pytest

import walker_mj
from walker_mj.cli.main import main as cli_main
from walker_mj.exceptions import GaitError, RobotError
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import Foot, RobotDescription, from_mjcf, from_urdf, import_robot, load_robot
from walker_mj.robot.mjcf import robot_xml, scene_xml
from walker_mj.robot.identity import robot_sha256
from walker_mj.robot.urdf import robot_urdf
from walker_mj.sim.mujoco_settings import MujocoSettings

DATA = Path(__file__).resolve().parent / "data" / "import"
FROST = DATA / "frost_five_link_walker.urdf"
MENAGERIE = DATA / "menagerie_planar_rabbit.xml"
TOL = 1e-12


def assert_same_model(a: RobotDescription, b: RobotDescription, n: int = 12, seed: int = 0) -> None:
    """D, H and the impact map of the two descriptions agree to 1e-12 (relative to their size) at n states."""
    ma, mb = PlanarModel(a), PlanarModel(b)
    assert ma.n == mb.n
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q, dq = rng.uniform(-1.5, 1.5, ma.n), rng.uniform(-3.0, 3.0, ma.n)
        for fa, fb in ((ma.D(q), mb.D(q)), (ma.H(q, dq), mb.H(q, dq)), (ma.impact_matrix(q), mb.impact_matrix(q))):
            assert np.max(np.abs(fa - fb)) <= TOL * max(1.0, np.max(np.abs(fa)))


def arc_rabbit() -> RobotDescription:
    """RABBIT on arc feet of 5 cm (the round trip of a foot radius)."""
    rabbit = load_robot("rabbit")
    return dataclasses.replace(rabbit, foot=Foot("arc", 0.05), sources={**rabbit.sources, "foot.radius": "test"})


@pytest.mark.parametrize("name", ["rabbit", "three-link", "arc"])
@pytest.mark.parametrize("fmt", ["mjcf", "urdf"])
def test_generated_files_import_back_to_the_same_robot(name, fmt, tmp_path):
    """The project's own MJCF and URDF of a description import back to its model and to its values: the
    same description (the MJCF keeps only the reflected rotor inertia gear^2 x rotor: its motors have gear 1)."""
    robot = arc_rabbit() if name == "arc" else load_robot(name)
    path = tmp_path / f"r.{'xml' if fmt == 'mjcf' else 'urdf'}"
    path.write_text(robot_xml(robot, MujocoSettings.from_mjcf()) if fmt == "mjcf" else robot_urdf(robot))
    back = (from_mjcf if fmt == "mjcf" else from_urdf)(path, robot.name)
    assert_same_model(robot, back)
    for got, want in zip(back.joints, robot.joints):
        assert got.armature == pytest.approx(want.armature, rel=TOL)
        assert (got.lower, got.upper) == (want.lower, want.upper)
    if fmt == "mjcf":
        assert [j.gear for j in back.joints] == [1.0] * robot.n_links
        back = dataclasses.replace(back, joints=robot.joints)
    assert dataclasses.replace(back, description=robot.description) == robot


def test_the_shipped_rabbit_files_import_to_the_shipped_rabbit():
    """models/rabbit/rabbit.xml, its scene and rabbit.urdf (what the package ships) are RABBIT's model."""
    rabbit = load_robot("rabbit")
    models = Path(walker_mj.__file__).resolve().parents[1] / "models" / "rabbit"
    for file in ("rabbit.xml", "scene.xml", "rabbit.urdf"):
        assert_same_model(rabbit, import_robot(models / file, "rabbit"))
    urdf = from_urdf(models / "rabbit.urdf")
    assert [(j.gear, j.rotor_inertia) for j in urdf.joints] == [(j.gear, j.rotor_inertia) for j in rabbit.joints]


def test_frosts_rabbit_is_the_shipped_rabbit(tmp_path):
    """FROST's five_link_walker.urdf (hinges about +y, legs folded up at its zero, gear and rotor in
    <transmission>) imports to the shipped rabbit.json's model, with the conventions stated and every
    value's source naming the file; the written description reads back."""
    frost = from_urdf(FROST, "rabbit")
    rabbit = load_robot("rabbit")
    assert_same_model(rabbit, frost, n=40)
    assert [(j.gear, j.rotor_inertia) for j in frost.joints] == [(50.0, 0.000332)] * 2
    assert (frost.joints[1].lower, frost.joints[1].upper) == (None, None)  # FROST's knees are continuous
    assert "q1_right: psi = -theta + 3.14159265358979" in frost.description
    assert "q2_right: psi = -theta" in frost.description
    data = frost.to_dict()
    values = [data["gravity"], *data["torso"].values(), *(v for link in data["leg"] for v in link.values())]
    values += [v for j in data["joints"] for v in j.values()]
    numbers = [v for v in values if isinstance(v, dict)]
    assert len(numbers) == 1 + 4 + 8 + 8 and all("five_link_walker.urdf" in v["source"] for v in numbers)
    assert "transmission" in data["joints"][0]["gear"]["source"]
    assert_same_model(rabbit, RobotDescription.from_json(frost.save(tmp_path / "rabbit.json")))


@pytest.mark.parametrize("source", ["frost", "menagerie"])
def test_an_imported_rabbit_walks_the_shipped_gait_to_the_same_records(source):
    """FROST's URDF and a Menagerie-style MJCF of RABBIT, imported, walk the shipped RABBIT gait in MuJoCo
    to the shipped robot's records bit for bit (3 steps, the designed walk: status ok).

    FROST's URDF does not hold two of the shipped description's physical values: the knee bounds (FROST keeps
    them in example/rabbit/utils/setBounds.m) and the torso's length (drawn 0.63 m, the literature's 0.625 m).
    The imported robot is therefore another robot by its sha256 until those two are supplied; with them it is
    the shipped robot exactly (its hash), and walks the shipped gait."""
    robot = from_urdf(FROST, "rabbit") if source == "frost" else from_mjcf(MENAGERIE, "rabbit")
    shipped = load_robot("rabbit")
    if source == "frost":
        assert robot_sha256(robot) != robot_sha256(shipped)
        with pytest.raises(GaitError, match="designed for robot 'rabbit'"):
            walker_mj.simulate("default", engine="ideal", steps=1, robot=robot)
        knee = dataclasses.replace(robot.joints[1], lower=shipped.joints[1].lower, upper=shipped.joints[1].upper)
        robot = dataclasses.replace(
            robot,
            torso=dataclasses.replace(robot.torso, length=shipped.torso.length),
            joints=(robot.joints[0], knee),
        )
    assert robot_sha256(robot) == robot_sha256(shipped)
    runs = [walker_mj.simulate("default", engine="mujoco", steps=3, robot=r) for r in (robot, "rabbit")]
    assert runs[0].status == runs[1].status == "ok"
    assert runs[0].n_steps == 3 and runs[0].steps == runs[1].steps


FREE_3D = """<mujoco model="biped3d">
  <worldbody>
    <body name="pelvis" pos="0 0 1">
      <freejoint/>
      <geom type="box" size="0.1 0.15 0.05" mass="10"/>
      <body name="left_leg" pos="0 0.1 0">
        <joint name="left_hip_roll" axis="1 0 0"/>
        <joint name="left_hip_pitch" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.8" size="0.04" mass="4"/>
      </body>
      <body name="right_leg" pos="0 -0.1 0">
        <joint name="right_hip_roll" axis="1 0 0"/>
        <joint name="right_hip_pitch" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.8" size="0.04" mass="4"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="left_hip_roll"/><motor joint="left_hip_pitch"/>
    <motor joint="right_hip_roll"/><motor joint="right_hip_pitch"/>
  </actuator>
</mujoco>
"""


def _edited(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


def refusals(tmp_path) -> dict[str, tuple[Path, str]]:
    """Files outside the family and the words their one-line refusal must hold."""
    menagerie, frost = MENAGERIE.read_text(), FROST.read_text()
    closed = _edited(
        menagerie,
        "  <actuator>",
        '  <equality>\n    <connect body1="left_shin" body2="right_shin" anchor="0 0 -0.4"/>\n  </equality>\n  <actuator>',
    )
    files = {
        "free_3d.xml": (FREE_3D, "free joint: a free-floating 3D robot"),
        "closed.xml": (closed, "closed chain"),
        "knee.xml": (
            _edited(menagerie, '<motor name="left_knee" joint="left_knee" class="rabbit"/>', ""),
            "not actuated",
        ),
        "knee.urdf": (
            re.sub(r'<transmission name="q2_left_trans".*?</transmission>', "", frost, flags=re.S),
            "not actuated",
        ),
        "legs.urdf": (_edited(frost, '<mass value="3.2"/>', '<mass value="3.3"/>'), "the legs differ"),
        "nochild.urdf": (_edited(frost, '<child link="right_shin"/>', ""), "malformed URDF"),
        "mass.urdf": (_edited(frost, '<mass value="12"/>', '<mass value="heavy"/>'), "malformed URDF"),
        "text.xml": ("not xml at all", "not XML"),
    }
    for name, (text, _) in files.items():
        (tmp_path / name).write_text(text)
    return {name: (tmp_path / name, words) for name, (_, words) in files.items()}


def test_files_outside_the_family_are_refused_in_one_line(tmp_path, capsys):
    """A free-floating 3D robot, a closed chain, an unactuated knee, unequal legs: one line naming the file
    and what does not fit, from the API (RobotError) and from the command line (exit 2, no file written)."""
    for name, (path, words) in refusals(tmp_path).items():
        with pytest.raises(RobotError) as err:
            import_robot(path)
        assert words in str(err.value) and name in str(err.value) and "\n" not in str(err.value)
        out = tmp_path / f"{name}.json"
        assert cli_main(["robot", "import", str(path), "--out", str(out)]) == 2
        lines = capsys.readouterr().err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("walker-mj: error:") and words in lines[0]
        assert not out.exists()


def test_cli_imports_writes_and_never_overwrites(tmp_path, capsys):
    """``walker-mj robot import`` writes a description that loads back as the same model, named after
    --out; it refuses to overwrite without --force and names a file that is neither format."""
    out = tmp_path / "hare.json"
    assert cli_main(["robot", "import", str(MENAGERIE), "--out", str(out)]) == 0
    assert "robot 'hare'" in capsys.readouterr().out
    hare = load_robot(str(out))
    assert hare.name == "hare" and json.loads(out.read_text())["name"] == "hare"
    assert_same_model(load_robot("rabbit"), hare)
    before = out.read_text()
    assert cli_main(["robot", "import", str(FROST), "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err and out.read_text() == before
    other = tmp_path / "x.xml"
    other.write_text("<sdf/>")
    assert cli_main(["robot", "import", str(other), "--out", str(tmp_path / "x.json")]) == 2
    assert "neither URDF" in capsys.readouterr().err


def test_scene_of_an_import_loads_in_mujoco(tmp_path):
    """The imported FROST robot's generated scene compiles (MuJoCo builds what the description says)."""
    import mujoco

    frost = from_urdf(FROST, "rabbit")
    (tmp_path / "rabbit.xml").write_text(robot_xml(frost, MujocoSettings.from_mjcf()))
    (tmp_path / "scene.xml").write_text(scene_xml(frost))
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "scene.xml"))
    assert m.nu == 4 and np.allclose(m.dof_armature[3:], 50.0**2 * 0.000332, rtol=1e-12)
