"""``walker-mj study --robot rabbit`` (issue 30, item 4): a described robot's settings map, the same map and measures
as the seed's walker's (:func:`walker_mj.study.measure.measure_point`): each point walked by the registered MuJoCo
engine and measured against the designed orbit (a walk off that orbit is never ``ok``), and its isolated impact
against the model's impact map."""

from __future__ import annotations

import json

import pytest

from walker_mj.cli.main import main
from walker_mj.study.map_report import OUTPUTS as FILES
from walker_mj.study.measure import measure_point

RABBIT = {"robot": "rabbit", "other_robot": False}


@pytest.mark.parametrize(
    "preset,on_orbit", [("matched", True), ("mujoco-default", False)], ids=["matched", "mujoco-default"]
)
def test_a_point_is_ok_only_on_the_designed_orbit(preset, on_orbit):
    """12 steps, last 4: at the matched contact the period is the designed one within 1 % and the walk is ok; at
    MuJoCo's defaults it settles more than 1 % off (measured +42 %) and the status is not ok.  The isolated impact:
    the rigid map keeps the angular momentum about the contact point (ratio 1 to 1e-9), the matched contact's dq+ is
    the map's within 2 % (measured 0.7 %) and MuJoCo's defaults' (20 ms contact) is worse; the loaded stance foot sinks
    into the soft floor (measured 0.097 mm matched, 0.50 mm at MuJoCo's defaults)."""
    r = measure_point("default", {"preset": preset}, 12, 4, "preset", preset, **RABBIT)
    w, im = r["walk"], r["impact"]
    assert w["walked"] and w["steps"] == 12
    assert (abs(w["period_rel_error"]) < 0.01) == on_orbit
    assert (w["status"] == "ok") == on_orbit, w["message"]
    assert abs(im["ratio_ideal"] - 1.0) < 1e-9
    assert (im["dq_plus_error"] < 0.02) == on_orbit, im
    assert 0.0 < w["stance_sink"] < 0.01, w["stance_sink"]  # the loaded foot is in the soft floor, by under 1 cm


@pytest.mark.parametrize(
    "extra,word", [(["--gaits", "default,no_such_gait"], "no_such_gait"), (["--gaits", "speed-0.60"], "speed-0.60")]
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


def test_the_map_of_a_described_robot_resumes_its_journal(tmp_path):
    """RABBIT's quick map (3 steps) with a journal holding every point but the last: those points are read back
    as journaled (marked results no walk returns), only the last one is walked (a real status), and the document
    says how many were resumed."""
    from walker_mj.runner.journal import Journal
    from walker_mj.study.settings_map import build_tasks, dedupe, run_map

    todo, _ = dedupe(build_tasks(["default"], True, 3, 2, robot=RABBIT))
    journal = Journal(tmp_path / "points.jsonl", todo, "settings map", False)
    for i, task in enumerate(todo[:-1]):
        journal.record(i, {"gait": "default", "axis": task["axis"], "value": task["value"], "marker": i})
    doc = run_map(
        ["default"], True, 3, 2, jobs=1, progress=False, journal=tmp_path / "points.jsonl", resume=True, robot=RABBIT
    )
    assert doc["n_resumed"] == len(todo) - 1 and doc["n_measured"] == len(todo)
    measured = [r for r in doc["results"] if not r["shared"]]
    assert [r.get("marker") for r in measured[:-1]] == list(range(len(todo) - 1))
    last = measured[-1]
    assert "marker" not in last and last["walk"]["steps"] == 3 and doc["identity"]["robot"] == "rabbit", last


def test_rabbits_isolated_impact_keeps_the_physics_of_the_rigid_map():
    """RABBIT's isolated impact in MuJoCo (its generated MJCF, 1 mm foot spheres): L- from MuJoCo's subtree momenta
    about the floor point below the impacting sphere equals the analytic model's angular momentum of the pre-impact
    state about the swing foot to 1e-3; the dq+ error grows with the contact's time constant (dampratio 6: 0.5,
    2, 20 ms; measured 0.7, 2.9, 20 %); MuJoCo's loss of that momentum over the impact is what gravity's moment
    removes, within 30 % (measured 28 % more at matched, 14 % more at 20 ms)."""
    from walker_mj.study import backend
    from walker_mj.study.measure import map_gait
    from walker_mj.compare.robot_impact import isolated_impact

    g = map_gait("default", **RABBIT)
    model = g.model()
    L = float(model.angular_momentum(g.q_minus, g.dq_minus, about=model.swing_foot(g.q_minus)))
    ims = [isolated_impact(g, backend.settings({"solref": [tc, 6.0]})) for tc in (5e-4, 2e-3, 2e-2)]
    assert abs(ims[0]["L_minus"] / L - 1.0) < 1e-3, (ims[0]["L_minus"], L)
    errors = [im["dq_plus_error"] for im in ims]
    assert errors[0] < errors[1] < errors[2], errors
    for im in (ims[0], ims[2]):
        loss, gravity = 1.0 - im["ratio_mujoco"], 1.0 - im["ratio_gravity"]
        assert abs(loss - gravity) < 0.3 * gravity, (loss, gravity)
