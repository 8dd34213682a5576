"""Robot descriptions: the shipped files, their sources, the round trip and bad input."""

from __future__ import annotations

import copy
import json

import pytest

from walker_mj.exceptions import RobotError
from walker_mj.params import WalkerParams
from walker_mj.robot import BUILTIN, RobotDescription, load_robot, three_link_description


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_every_shipped_value_names_its_source(name):
    """Each number (and the foot type) of a shipped description carries a non-empty source."""
    robot = load_robot(name)
    keys = ["gravity", "foot.type"] + [f"torso.{k}" for k in ("mass", "length", "com", "inertia")]
    keys += [f"leg[{i}].{k}" for i in range(robot.n_links) for k in ("mass", "length", "com", "inertia")]
    keys += [f"joints[{i}].{k}" for i in range(robot.n_links) for k in ("gear", "rotor_inertia", "lower", "upper")]
    assert all(robot.sources.get(k, "").strip() for k in keys), [k for k in keys if not robot.sources.get(k)]


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_round_trip(name, tmp_path):
    """save then from_json gives back the same description and the same sources."""
    robot = load_robot(name)
    path = tmp_path / "r.json"
    robot.save(path)
    again = RobotDescription.from_json(path)
    assert again == robot and dict(again.sources) == dict(robot.sources)


def test_three_link_file_is_the_walker_params_walker():
    """The shipped three-link file is the description derived from WalkerParams, with its total mass."""
    robot = load_robot("three-link")
    assert robot == three_link_description(WalkerParams())
    assert robot.mass == pytest.approx(WalkerParams().m_total, rel=1e-15)
    assert robot.leg_length == WalkerParams().r


def test_a_three_link_parameter_file_is_its_description(tmp_path, capsys):
    """A WalkerParams JSON file read as a robot is the three-link description of those parameters (arc foot
    included, the same physics sha256); a bad parameter is one RobotError naming the file and the field, also on the
    command line."""
    from walker_mj.cli.main import main
    from walker_mj.robot.identity import robot_sha256

    p = WalkerParams(m=6.5, l=0.45, foot_radius=0.02)
    path = tmp_path / "params.json"
    path.write_text(json.dumps(p.to_dict()))
    robot = load_robot(path)
    assert robot == three_link_description(p) and robot_sha256(robot) == robot_sha256(three_link_description(p))
    assert robot.foot.kind == "arc" and robot.foot.radius == 0.02
    path.write_text(json.dumps(p.to_dict() | {"m_hip": -1.0}))
    with pytest.raises(RobotError, match=r"params\.json.*m_hip"):
        load_robot(path)
    assert main(["simulate", "--robot", str(path), "--steps", "1", "--no-plots"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker-mj: error:") and "m_hip" in err[0]


def test_rabbit_values():
    """RABBIT: 32 kg in all, 0.8 m legs, reflected rotor inertia 50^2 * 3.32e-4 = 0.83 kg m^2, straight-knee limit."""
    robot = load_robot("rabbit")
    assert robot.mass == pytest.approx(12 + 2 * (6.8 + 3.2), rel=1e-15)
    assert robot.leg_length == pytest.approx(0.8, rel=1e-15)
    assert [j.armature for j in robot.joints] == pytest.approx([0.83, 0.83], rel=1e-12)
    assert robot.joints[1].upper == 0.0 and robot.joints[1].lower < 0.0


def _rabbit_dict():
    return copy.deepcopy(load_robot("rabbit").to_dict())


def _set(d, path, value):
    *head, last = path
    for key in head:
        d = d[key]
    if value is KeyError:
        del d[last]
    else:
        d[last] = value


@pytest.mark.parametrize(
    "path, value, message",
    [
        (("torso", "mass", "source"), "", "torso.mass.*source"),
        (("torso", "mass", "source"), KeyError, "torso.mass.*source"),
        (("leg", 0, "mass", "value"), -1.0, "leg\\[0\\].mass"),
        (("leg", 1, "com", "value"), 0.5, "leg\\[1\\].com"),
        (("leg", 1, "inertia", "value"), "heavy", "leg\\[1\\].inertia"),
        (("joints", 1, "lower", "value"), 0.5, "joints\\[1\\]"),
        (("joints", 0, "gear", "value"), 0.0, "joints\\[0\\].gear"),
        (("units", "length"), "mm", "units"),
        (("torso", "colour"), "red", "unknown key 'colour'"),
        (("foot", "type"), "wheel", "foot.type"),
        (("foot", "radius"), {"value": 0.1, "source": "x"}, "unknown key 'radius'"),
        (("joints",), [], "joints"),
        (("gravity",), KeyError, "missing 'gravity'"),
    ],
)
def test_bad_description_is_one_clear_error(path, value, message):
    """A malformed description raises one RobotError (a ValueError) naming the field."""
    data = _rabbit_dict()
    _set(data, path, value)
    with pytest.raises(RobotError, match=message):
        RobotDescription.from_dict(data)


def test_arc_foot_radius_checked():
    """An arc foot needs a radius below the last link's length."""
    data = _rabbit_dict()
    data["foot"] = {"type": "arc", "source": "test", "radius": {"value": 0.5, "source": "test"}}
    with pytest.raises(RobotError, match="foot.radius"):
        RobotDescription.from_dict(data)
    data["foot"]["radius"]["value"] = 0.05
    assert RobotDescription.from_dict(data).foot.radius == 0.05


def test_load_robot_bad_names_and_files(tmp_path):
    """Unknown names, missing files and invalid JSON are one RobotError naming what was asked for."""
    with pytest.raises(RobotError, match="unknown robot 'spot'"):
        load_robot("spot")
    with pytest.raises(RobotError, match="missing.json"):
        load_robot(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(RobotError, match="not valid JSON"):
        load_robot(bad)
    bad.write_text(json.dumps({**_rabbit_dict(), "leg": []}))
    with pytest.raises(RobotError, match="bad.json.*'leg'"):
        load_robot(str(bad))
    with pytest.raises(RobotError, match="robot must be"):
        load_robot(3)


def test_python_api_takes_integers_and_names_bad_fields():
    """Built in Python, integers are accepted as floats; a string mass is a RobotError naming link and field."""
    from walker_mj.robot import Foot, Joint, Link

    robot = RobotDescription(
        name="ints",
        torso=Link("torso", 12, 1, 0, 1),
        leg=(Link("leg", 5, 1, 0.5, 0),),
        joints=(Joint("hip", 1, 0, None, None),),
        foot=Foot(),
        gravity=10,
    )
    assert robot.mass == 22.0 and isinstance(robot.torso.mass, float)
    with pytest.raises(RobotError, match="'leg.mass'"):
        Link("leg", "5", 1, 0.5, 0)
