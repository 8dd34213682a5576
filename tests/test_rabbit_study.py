"""``walker-mj study --robot rabbit`` (issue 30, item 4): a described robot's settings map, each point walked by the
registered MuJoCo engine and measured against the designed orbit; a walk off that orbit is never ``ok``."""

from __future__ import annotations

import json

import pytest

import walker_mj
from walker_mj.cli.main import main
from walker_mj.gait.robot_gait import robot_gait
from walker_mj.study.map_report import GENERIC_FILES as FILES
from walker_mj.study.measure import generic_point as robot_point


@pytest.fixture(scope="module")
def gait():
    return robot_gait(walker_mj.load_robot("rabbit"))


@pytest.mark.parametrize(
    "preset,on_orbit", [("matched", True), ("mujoco-default", False)], ids=["matched", "mujoco-default"]
)
def test_a_point_is_ok_only_on_the_designed_orbit(gait, preset, on_orbit):
    """12 steps, last 4: at the matched contact the period is the designed one within 1 % and the walk is ok; at
    MuJoCo's defaults it settles more than 1 % off (measured +42 %) and the status says other_orbit, not ok."""
    r = robot_point(gait, {"preset": preset}, 12, 4, "preset", preset)
    w = r["walk"]
    assert w["walked"] and w["steps"] == 12
    assert (abs(w["period_rel_error"]) < 0.01) == on_orbit
    assert (w["status"] == "ok") == on_orbit, w["message"]


@pytest.mark.parametrize(
    "extra,word", [(["--gaits", "default,rabbit_frost"], "one gait"), (["--engine", "mjwarp"], "MuJoCo")]
)
def test_refused_in_one_line(extra, word, tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["study", "--robot", "rabbit", "--quick", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker-mj: error:") and word in err[0]
    assert not out.exists()


@pytest.mark.slow
def test_cli_quick_map_of_rabbit(tmp_path):
    """``study --robot rabbit --quick``: every point measured, the matched point on the designed orbit (ok)."""
    out = tmp_path / "m"
    assert main(["study", "--robot", "rabbit", "--quick", "--jobs", "1", "--quiet", "--out", str(out)]) == 0
    assert all((out / f).is_file() for f in FILES)
    doc = json.loads((out / "settings_map.json").read_text())
    matched = next(r for r in doc["results"] if r["axis"] == "preset" and r["value"] == "matched")
    assert matched["walk"]["status"] == "ok" and doc["identity"]["robot"] == "rabbit"
    assert not [r for r in doc["results"] if "error" in r]


def test_the_generic_map_resumes_its_journal(tmp_path):
    """RABBIT's quick map (3 steps) with a journal holding every point but the last: those points are read back
    as journaled (marked results no walk returns), only the last one is walked (a real status), and the document
    says how many were resumed."""
    from walker_mj.runner.journal import Journal
    from walker_mj.study.settings_map import build_tasks, run_generic_map

    spec = {"robot": "rabbit", "gait": "default", "other_robot": False}
    todo = build_tasks([spec], True, 3, 2)
    journal = Journal(tmp_path / "points.jsonl", todo, "settings map", False)
    for i, task in enumerate(todo[:-1]):
        journal.record(i, {"axis": task["axis"], "value": task["value"], "point": task["point"], "marker": i})
    doc = run_generic_map(spec, True, False, 3, 2, 1, False, journal=tmp_path / "points.jsonl", resume=True)
    assert doc["n_resumed"] == len(todo) - 1 and doc["n_points"] == len(todo)
    assert [r.get("marker") for r in doc["results"][:-1]] == list(range(len(todo) - 1))
    last = doc["results"][-1]
    assert "marker" not in last and last["walk"]["steps"] == 3, last
