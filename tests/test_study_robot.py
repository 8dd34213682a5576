"""``walker-mj study --robot``: a described robot's MuJoCo settings map through the registered engine."""

from __future__ import annotations

import json

import pytest

from walker_mj.cli.main import main as cli_main
from walker_mj.gait.robot_gait import robot_gait
from walker_mj.robot import load_robot
from walker_mj.sim.outcome import COMPLETED
from walker_mj.study.robot_map import measure, points


def test_rabbit_map_points_matched_and_defaults():
    """At the matched contact RABBIT walks ``ok`` within 1 % of the designed period; at MuJoCo's defaults (a 20 ms
    contact time constant, softer) its steady period is more than 10 % longer and the status says it is not the
    designed walk."""
    gait = robot_gait(load_robot("rabbit"))
    matched = measure(gait, {}, 12, 4)
    assert matched["status"] == "ok" and abs(matched["vs_design"]["period"]) < 0.01
    assert matched["timeconst_effective"] == pytest.approx(5e-4)
    soft = measure(gait, {"preset": "mujoco-default"}, 12, 4)
    assert soft["status"] in COMPLETED and soft["status"] != "ok" and soft["vs_design"]["period"] > 0.10
    assert soft["timeconst_effective"] == pytest.approx(0.02)


def test_map_points_are_distinct_settings():
    """The quick map's points: every axis, the presets and the default-alone rows, no two with equal settings."""
    pts = points(True)
    axes = {p["axis"] for p in pts}
    assert {"timestep", "foot_radius", "preset", "default_alone"} <= axes and len(pts) >= 10
    assert len({json.dumps(p["point"], sort_keys=True) for p in pts}) == len(pts)


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--fine"], "--fine: not available with --robot"),
        (["--gaits", "default,default"], "more than one gait"),
        (["--replot"], "--replot: not available"),
    ],
)
def test_study_robot_bad_input_is_one_line(tmp_path, capsys, extra, needle):
    out = tmp_path / "st"
    assert cli_main(["study", "--robot", "rabbit", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker-mj: error: ") and needle in err[0], err
    assert not out.exists()


@pytest.mark.slow
def test_study_quick_robot_from_the_cli(tmp_path):
    """``study --quick --robot rabbit`` writes the map; the matched point is ok, MuJoCo's defaults are not."""
    out = tmp_path / "st"
    assert cli_main(["study", "--quick", "--robot", "rabbit", "--out", str(out), "--quiet"]) == 0
    mp = json.loads((out / "robot_map.json").read_text())
    by = {(r["axis"], str(r["value"])): r for r in mp["results"]}
    assert by[("timeconst_dr6", "0.0005")]["status"] == "ok"
    assert by[("preset", "mujoco-default")]["status"] not in ("ok",)
    assert (out / "figures" / "robot_map.png").stat().st_size > 1000 and "Made with" in (out / "report.md").read_text()
