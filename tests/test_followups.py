"""Follow-ups of issues 29 and 32: an installed plugin engine wherever an engine is chosen, and
``walker_mj.simulate(..., allow_other_robot=True)`` in the front door.

The example plugin (examples/walker_mj_plugin) is made installed as tests/test_plugins.py does: a folder on
PYTHONPATH holding its module and a ``*.dist-info`` written from its pyproject.toml, found by importlib.metadata
as a ``pip install`` would be.  Its engine ``mujoco_python`` is MuJoCo stepped in the loop's Python ticks: the same
walk as the built-in MuJoCo engine, so its orbit must agree with the ideal model's as MuJoCo's does.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import walker_mj
from walker_mj.exceptions import ArgumentError, ArgumentTypeError, GaitError
from walker_mj.robot.identity import robot_sha256

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "examples" / "walker_mj_plugin"
MODULE = "walker_mj_example_plugin.py"
CLI = [sys.executable, "-m", "walker_mj.cli.main"]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The example plugin package installed into a folder of its own (module + dist-info)."""
    meta = tomllib.loads((PLUGIN / "pyproject.toml").read_text())["project"]
    site = tmp_path_factory.mktemp("site")
    (site / MODULE).write_text((PLUGIN / MODULE).read_text())
    info = site / f"{meta['name']}-{meta['version']}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {meta['name']}\nVersion: {meta['version']}\n")
    groups = meta["entry-points"].items()
    (info / "entry_points.txt").write_text(
        "\n".join(f"[{g}]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items()) for g, eps in groups)
    )
    return site


def cli(args: list[str], site: Path, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), str(ROOT)]), MUJOCO_GL="egl")
    return subprocess.run(CLI + args, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_compare_walks_a_plugin_engine_against_the_ideal_one(site, tmp_path):
    """``compare --engines ideal,mujoco_python``: both walks ``ok``, the plugin's steady period, step length and
    dq1- within 1 % of the ideal orbit's (MuJoCo's agreement, the loop's orbit rule), the ideal row's errors
    exactly zero, the report stamped with this run's versions."""
    r = cli(["compare", "--engines", "ideal,mujoco_python", "--steps", "12", "--quiet", "--out", "c"], site, tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "c" / "runs.json").read_text())
    rows = {row["engine"]: row for row in doc["rows"]}
    assert list(rows) == ["ideal", "mujoco_python"]
    assert [row["status"] for row in rows.values()] == ["ok", "ok"], rows
    assert all(v == 0.0 for v in rows["ideal"]["rel"].values())
    assert all(abs(v) < 0.01 for v in rows["mujoco_python"]["rel"].values()), rows["mujoco_python"]["rel"]
    assert doc["provenance"]["mujoco"] == importlib.metadata.version("mujoco") and doc["provenance"]["cpu"]
    assert doc["runs"]["mujoco_python"]["engine"] == "mujoco_python"
    report = (tmp_path / "c" / "report.md").read_text()
    assert "| mujoco_python | ok | 12 |" in report and "Made with MuJoCo" in report
    assert any(line.split()[:2] == ["mujoco_python", "ok"] for line in r.stdout.splitlines()), r.stdout


def test_compare_and_render_refuse_an_unknown_engine_offering_the_plugins(site, tmp_path):
    """An unknown engine is one error line naming the registered engines, the plugin's included, and MuJoCo settings
    for engines that take none are refused; nothing written."""
    for argv in (
        ["compare", "--engines", "ideal,nosuch", "--out", "c"],
        ["render", "--engine", "nosuch", "--out", "v.mp4"],
    ):
        r = cli(argv, site, tmp_path)
        assert r.returncode == 2, r.stderr
        assert r.stderr.startswith("walker-mj: error:") and len(r.stderr.splitlines()) == 1, r.stderr
        assert "'nosuch'" in r.stderr and "mujoco_python" in r.stderr, r.stderr
    r = cli(["compare", "--engines", "ideal,mujoco_python", "--timestep", "1e-4", "--out", "c"], site, tmp_path)
    assert r.returncode == 2 and "--timestep: MuJoCo settings, but a comparison of ideal, mujoco_python" in r.stderr
    assert not list(tmp_path.iterdir())


def test_render_draws_a_plugin_engine(site, tmp_path):
    """``render --engine mujoco_python`` writes the video of its walk: the built-in MuJoCo engine's walk (the same
    records) gives as many frames of the same size."""
    from oracle.video import probe_video

    sizes = {}
    for engine in ("mujoco_python", "mujoco"):
        argv = ["render", "--engine", engine, "--steps", "2", "--width", "32", "--height", "32", "--fps", "10"]
        r = cli([*argv, "--quiet", "--out", f"{engine}.mp4"], site, tmp_path)
        assert r.returncode == 0, r.stderr
        sizes[engine] = probe_video(tmp_path / f"{engine}.mp4")
    assert sizes["mujoco_python"] == sizes["mujoco"] and sizes["mujoco"][1:] == (32, 32), sizes
    assert sizes["mujoco"][0] >= 10  # two steps of the 0.85 s gait at 10 frames/s


def test_sweep_basin_walks_a_plugin_engine_as_the_engine_it_wraps(site, tmp_path):
    """``sweep basin --engines mujoco,mujoco_python``: the plugin (MuJoCo in Python ticks) settles on the same
    reference orbit and ends every perturbed start as the built-in MuJoCo engine does (status, steps, error: the
    same records); an engine list is refused with another kind, and an unknown engine names the plugin's."""
    argv = ["sweep", "basin", "--n", "2", "--steps", "4", "--jobs", "1", "--quiet"]
    r = cli([*argv, "--engines", "mujoco,mujoco_python", "--out", "b"], site, tmp_path)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "b" / "basin.json").read_text())
    assert doc["reference_orbit"]["mujoco_python"] == doc["reference_orbit"]["mujoco"]
    runs = {e: [x for x in doc["runs"] if x["inputs"]["engine"] == e] for e in ("mujoco", "mujoco_python")}
    key = lambda x: (x["inputs"]["d_rate"], x["inputs"]["d_torso"], x["status"], x["steps"], x["final_error"])  # noqa: E731
    assert len(runs["mujoco"]) == 4 and sorted(map(key, runs["mujoco"])) == sorted(map(key, runs["mujoco_python"]))
    assert {x["status"] for x in runs["mujoco"]} - {"ok"}  # the corners of the grid are not all walks
    r = cli([*argv, "--engines", "ideal,nosuch", "--out", "b2"], site, tmp_path)
    assert r.returncode == 2 and "'nosuch'" in r.stderr and "mujoco_python" in r.stderr, r.stderr
    r = cli(["sweep", "push", "--engines", "mujoco_python", "--out", "b3"], site, tmp_path)
    assert r.returncode == 2 and "only with 'sweep basin'" in r.stderr, r.stderr
    assert not (tmp_path / "b2").exists() and not (tmp_path / "b3").exists()


def test_study_reads_the_registry_and_refuses_what_the_map_cannot_walk(site, tmp_path):
    """``study --engine``: an unknown name is one line offering every registered engine, the plugin's included; a
    registered engine the settings map cannot walk (its points are MuJoCo's or MJWarp's) is one line pointing to
    compare; nothing is written."""
    r = cli(["study", "--quick", "--engine", "nosuch", "--out", "m"], site, tmp_path)
    assert r.returncode == 2 and "'nosuch'" in r.stderr and "mujoco_python" in r.stderr, r.stderr
    r = cli(["study", "--quick", "--engine", "mujoco_python", "--out", "m"], site, tmp_path)
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1, r.stderr
    assert "compare --engines ideal,mujoco_python" in r.stderr, r.stderr
    assert not (tmp_path / "m").exists()


def _heavy_rabbit():
    rabbit = walker_mj.load_robot("rabbit")
    return rabbit, dataclasses.replace(rabbit, torso=dataclasses.replace(rabbit.torso, mass=24.0))


def test_simulate_allow_other_robot_walks_the_design_on_the_physics_given():
    """``simulate(robot=heavy)`` refuses the shipped gait (designed for the shipped RABBIT); with
    ``allow_other_robot=True`` the ideal walk is on the heavy robot's physics (its sha256), on the orbit
    recomputed for them (period to 1e-8), not the shipped one's (0.5983 s: more than 10 % away)."""
    rabbit, heavy = _heavy_rabbit()
    with pytest.raises(GaitError, match="designed for robot 'rabbit'"):
        walker_mj.simulate("default", steps=1, robot=heavy)
    run = walker_mj.simulate("default", engine="ideal", steps=2, robot=heavy, allow_other_robot=True)
    assert run.status == "ok", run.message
    assert run.info["robot_sha256"] == robot_sha256(heavy) != robot_sha256(rabbit)
    assert run.info["reference_orbit"] == "recomputed for the robot walked"
    period = run.info["orbit"]["reference"]["period"]
    assert all(abs(s.period / period - 1.0) < 1e-8 for s in run.steps), [s.period for s in run.steps]
    assert abs(period / 0.5983 - 1.0) > 0.1


def test_simulate_allow_other_robot_is_checked():
    """The flag needs a robot to walk the design on and a bool (ArgumentError / ArgumentTypeError, before any walk)."""
    with pytest.raises(ArgumentError, match="allow_other_robot: only with a robot"):
        walker_mj.simulate("default", steps=1, allow_other_robot=True)
    with pytest.raises(ArgumentTypeError, match="True or False"):
        walker_mj.simulate("default", steps=1, robot="rabbit", allow_other_robot="yes")


def test_the_readme_is_short_and_its_results_table_has_rabbits_rows():
    """README.md is at most 250 lines; its generated table (tests/test_cli_surface.py keeps it equal to what
    scripts/readme_results.py builds) has a row for every walk of RABBIT's committed comparison."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    doc = json.loads((ROOT / "reports" / "rabbit" / "runs.json").read_text())
    table = text.split("<!-- results:start", 1)[1].split("<!-- results:end -->", 1)[0]
    for r in doc["rows"]:
        assert f"| {r['case']}" in table and f"| {r['status']} | {r['steps']} |" in table, r["case"]
