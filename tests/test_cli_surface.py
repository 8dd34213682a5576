"""The command line's surface: generated synopsis, --out/--quiet everywhere, outputs under out/, exports, names."""

from __future__ import annotations

import argparse
import csv
import importlib.util
import json
import re
from pathlib import Path

import numpy as np
import pytest

from walker_mj.cli.main import build_parser, main as cli_main

ROOT = Path(__file__).resolve().parents[1]
LONG = ("simulate", "demo", "render", "optimize", "evaluate", "sweep", "compare")
"""Commands that can run for more than a second (view is interactive and runs until closed)."""


def _synopsis_module():
    spec = importlib.util.spec_from_file_location("cli_synopsis", ROOT / "scripts" / "cli_synopsis.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _block(text: str, mod) -> str | None:
    if mod.START not in text:
        return None
    return text[text.index(mod.START) : text.index(mod.END) + len(mod.END)] + "\n"


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _options(name: str) -> set[str]:
    return {s for a in _subparsers()[name]._actions for s in a.option_strings}


def test_docs_synopsis_is_generated_from_the_parsers():
    """docs/cli.md's command block equals scripts/cli_synopsis.py's output (no flag missing or stale)."""
    mod = _synopsis_module()
    assert _block((ROOT / "docs" / "cli.md").read_text(), mod) == mod.synopsis()


def test_readme_names_every_command():
    """README.md's task table names every command of the parser (the full synopsis lives in docs/cli.md)."""
    text = (ROOT / "README.md").read_text()
    missing = [name for name in _subparsers() if f"walker-mj {name}" not in text]
    assert not missing, missing


def test_readme_results_table_is_generated_from_the_reports():
    """README.md's results table equals what scripts/readme_results.py builds from the committed reports."""
    spec = importlib.util.spec_from_file_location("readme_results", ROOT / "scripts" / "readme_results.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    text = (ROOT / "README.md").read_text()
    assert mod.replaced(text, mod.table()) == text


def test_readme_is_a_manual():
    """README.md stays a manual: at most 250 lines, no commit hashes."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    assert not re.search(r"\bcommit [0-9a-f]{7}\b", text)


def test_synopsis_lists_every_option():
    """Every option string of every command appears in the synopsis (first spelling of each option)."""
    text = _synopsis_module().synopsis()
    for name, parser in _subparsers().items():
        assert f"walker-mj {name}" in text
        for action in parser._actions:
            if action.option_strings and action.dest != "help":
                assert action.option_strings[0] in text, (name, action.option_strings)


@pytest.mark.parametrize("name", LONG)
def test_long_commands_take_quiet_and_out(name):
    """Every long-running command accepts --quiet and --out."""
    assert {"--quiet", "--out"} <= _options(name)


@pytest.mark.parametrize(
    "name,expected",
    [("render", "out/render/walk.mp4"), ("compare", "out/compare"), ("demo", "out/demo"), ("sweep", "out/sweeps")],
)
def test_default_outputs_are_under_out(name, expected):
    """Default output paths lie under out/ (ignored by git), never in tracked folders."""
    out = next(a for a in _subparsers()[name]._actions if "--out" in a.option_strings)
    assert out.default == expected


def test_help_texts_state_the_real_limits():
    """compare --help states the enforced minimum of 12 steps; demo --help names the real video path."""
    helps = {n: " ".join(a.help or "" for a in p._actions) for n, p in _subparsers().items()}
    assert "at least 12" in helps["compare"] and ">= 20" not in helps["compare"]
    assert "<out>/videos/demo.mp4" in helps["demo"]
    assert "~10 s" not in helps["evaluate"]


def test_simulate_json_is_an_alias_of_out(tmp_path, capsys):
    """simulate --json and --out write the same records file."""
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert cli_main(["simulate", "--steps", "1", "--no-plots", "--quiet", "--out", str(a)]) == 0
    assert cli_main(["simulate", "--steps", "1", "--no-plots", "--quiet", "--json", str(b)]) == 0
    assert json.loads(a.read_text()) == json.loads(b.read_text())
    assert capsys.readouterr().err == ""  # --quiet: nothing on stderr


def test_simulate_exports_the_trajectory(tmp_path):
    """--traj .csv and .npz hold the same samples; the first is the gait's post-impact state (1e-9 rad)."""
    import walker_mj

    paths = [tmp_path / "t.csv", tmp_path / "t.npz"]
    for p in paths:
        assert (
            cli_main(["simulate", "--engine", "mujoco", "--steps", "1", "--no-plots", "--quiet", "--traj", str(p)]) == 0
        )
    with open(paths[0]) as fh:
        rows = list(csv.reader(fh))
    header, table = rows[0], np.array(rows[1:], dtype=float)
    npz = np.load(paths[1])
    assert header[:11] == ["t", "q1", "q2", "q3", "dq1", "dq2", "dq3", "u2", "u3", "stance", "foot_x"]
    for i, name in enumerate(header):
        assert np.allclose(table[:, i], npz[name], rtol=1e-9, atol=1e-12), name
    q0, dq0 = walker_mj.load_gait("default").post_impact_state()
    assert np.allclose(table[0, 1:7], np.concatenate([q0, dq0]), atol=1e-9)
    assert np.all(np.diff(table[:, 0]) > 0)


def test_simulate_refuses_unknown_trajectory_format(tmp_path, capsys):
    """A --traj name that is neither .npz nor .csv is one error line, exit 2, before any work."""
    assert cli_main(["simulate", "--steps", "1", "--no-plots", "--traj", str(tmp_path / "t.txt")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("walker-mj: error:") and ".npz or .csv" in err and err.count("\n") == 1


def _fake_design(monkeypatch):
    """``optimize``'s design replaced by its result at the default gait's decision vector (no SLSQP run)."""
    import dataclasses

    import walker_mj.cli.cmd_optimize as cmd
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.gait.planar_design_check import decision_vector
    from walker_mj.gait.planar_optimize import CHECK_GRID, evaluate
    from walker_mj.gait.gaitfile import seed_hzd
    from walker_mj.gait.library import SEED_PROBLEM

    hzd = seed_hzd(default_gait())  # the design's result, faked: the default gait's decision vector
    x = decision_vector(hzd, SEED_PROBLEM.n_grid)
    fine = evaluate(hzd.model, dataclasses.replace(SEED_PROBLEM, n_grid=CHECK_GRID), x)
    fake = {"x": x, "ok": True, "iterations": 0, "wall_s": 0.0, "start": {}, "fine": fine, "fine_min_ineq": 0.0,
            "timing": {"evaluate_s": 0.0, "jacobian_s": 0.0}}  # fmt: skip
    monkeypatch.setattr(cmd, "design", lambda *a, **k: fake)


def test_optimize_names_the_gait(tmp_path, monkeypatch, capsys):
    """optimize --name writes that name; without it the --out file's stem (never an empty name)."""
    _fake_design(monkeypatch)
    for extra, expected in ((["--name", "brisk"], "brisk"), ([], "mine")):
        out = tmp_path / "mine.json"
        assert cli_main(["optimize", "--quiet", "--force", "--out", str(out), *extra]) == 0
        assert json.loads(out.read_text())["name"] == expected


def test_optimize_writes_a_parameter_walkers_robot_beside_its_gait(tmp_path, monkeypatch, capsys):
    """optimize --foot-radius: the walker of those parameters (no shipped robot) is written beside the gait
    (<stem>_robot.json, refused when it exists, exit 2), and the gait loads on it: the same sha256 of its physics."""
    import walker_mj
    from walker_mj.robot.identity import robot_sha256

    _fake_design(monkeypatch)
    out, beside = tmp_path / "arc.json", tmp_path / "arc_robot.json"
    beside.write_text("keep")
    assert cli_main(["optimize", "--quiet", "--foot-radius", "0.02", "--out", str(out)]) == 2
    assert beside.read_text() == "keep" and not out.exists()
    assert cli_main(["optimize", "--quiet", "--force", "--foot-radius", "0.02", "--out", str(out)]) == 0
    g = walker_mj.load_gait(out)
    assert g.plant.foot.radius == pytest.approx(0.02)
    assert robot_sha256(g.plant) == robot_sha256(walker_mj.load_robot(str(beside)))


def test_metric_names_say_what_they_are():
    """The gait metrics carry no 'cost_of_transport' alias of the N^2 m s cost; mechanical_cot is dimensionless."""
    from walker_mj.gait.library import three_link_file
    from walker_mj.gait.planar_hzd import PlanarZeroDynamics
    from walker_mj.gait.planar_metrics import orbit_metrics
    from walker_mj.gait.gaitfile import seed_hzd

    m = orbit_metrics(PlanarZeroDynamics.build(seed_hzd(three_link_file(None, "default")), 401))
    assert "cost_of_transport" not in m
    assert 0.0 < m["mechanical_cot"] < 1.0 and m["cost"] > 10.0
