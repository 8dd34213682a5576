"""scripts/mjwarp_map_compare.py: two maps point by point (statuses, every number's difference), on made-up maps."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def mod():
    spec = importlib.util.spec_from_file_location("mjwarp_map_compare", ROOT / "scripts" / "mjwarp_map_compare.py")
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


def _result(point: dict, axis: str, status: str, period: float, slre: float, air: float, engine=None) -> dict:
    r = {
        "gait": "default",
        "axis": axis,
        "value": 1,
        "point": point,
        "walk": {"status": status, "period": period, "step_length_rel_error": slre, "stance_off_time_mean": air}
        | {"dq1_minus": -1.3, "regular": True, "message": ""},
        "impact": {"dq_plus_error": 0.02, "duration": 8e-4},
    }
    if engine:
        r |= {"engine": engine, "impact_mjwarp": {"dq_plus_error": 0.015, "duration": 9e-4}}
    return r


def _maps():
    a, b = {"friction": 0.8}, {"friction": 2.0}
    run = {"n_steps": 12, "tail": 4, "quick": True}
    c = run | {
        "engine": "mujoco",
        "results": [_result(a, "f", "ok", 0.8, 0.0, 0.0), _result(b, "g", "ok", 0.8, 0.0, 0.0)],
    }
    c["results"].append(_result(b, "preset", "ok", 0.8, 0.0, 0.0))  # one point shared by two axes
    w_rows = [_result(a, "f", "ok", 0.808, 0.0, 0.0, "mjwarp"), _result(b, "g", "bouncing", 0.8, 0.01, 0.003, "mjwarp")]
    return c, run | {"engine": "mjwarp", "results": w_rows}


def test_statuses_and_differences_point_by_point(mod):
    c, w = _maps()
    d = mod.compare(mod.load_map_dict(c), mod.load_map_dict(w))
    assert d["rows"] == 3 and d["distinct_points"] == 2 and d["same_status"] == 1
    assert d["different_status"] == ["g 1: ok / bouncing", "preset 1: ok / bouncing"]
    first = d["rows_detail"][0]
    assert first["walk"]["period"]["rel"] == pytest.approx(0.01, abs=1e-12)
    assert first["speed_rel"] == pytest.approx(1 / 1.01 - 1, abs=1e-12)  # same step, 1 % longer period
    second = d["rows_detail"][1]
    assert second["speed_rel"] == pytest.approx(0.01, abs=1e-12)  # same period, 1 % longer step
    assert second["walk"]["stance_off_time_mean"]["diff"] == pytest.approx(0.003)
    assert first["impact"]["dq_plus_error"]["diff"] == pytest.approx(-0.005)
    assert d["largest"]["period_rel"] == pytest.approx(0.01)  # over the rows both walked to a completed status


def test_a_journal_is_a_partial_map_and_outputs_are_not_overwritten(mod, tmp_path, capsys):
    c, w = _maps()
    (tmp_path / "c.json").write_text(json.dumps(c))
    lines = [{"journal": 1, "label": "settings map (mjwarp)", "n_tasks": 2}, {"i": 0, "result": w["results"][0]}]
    (tmp_path / "points.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    args = [str(tmp_path / "c.json"), str(tmp_path / "points.jsonl"), "--out", str(tmp_path / "out")]
    assert mod.main(args) == 0
    md = (tmp_path / "out" / "map_compare.md").read_text()
    assert "PARTIAL: 1 of 2 MJWarp points done" in md and "1 equal, 0 different" in md
    capsys.readouterr()
    assert mod.main(args) == 2  # exists: --force to overwrite
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--force" in err[0]


def test_maps_of_other_steps_are_refused_in_one_line(mod, tmp_path, capsys):
    c, w = _maps()
    (tmp_path / "c.json").write_text(json.dumps(c))
    (tmp_path / "w.json").write_text(json.dumps(w | {"n_steps": 3}))
    assert mod.main([str(tmp_path / "c.json"), str(tmp_path / "w.json"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "n_steps" in err[0] and not (tmp_path / "o").exists()
