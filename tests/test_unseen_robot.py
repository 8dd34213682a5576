"""A robot of the family never seen before, given only as a description file, from the command line alone: legs of
three unequal links (0.38 m thigh, 0.32 m shank, 0.12 m tarsus) designed by ``optimize --robot``, then
``evaluate``, ``simulate`` in the ideal engine, MuJoCo (and Drake where installed), ``compare``, ``study --quick``,
``sweep push`` and ``render``: each must run, and every walk at the matched contact be the designed one."""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import walker_mj
from walker_mj.cli.main import main as cli_main

pytestmark = pytest.mark.slow
RABBIT_JSON = Path(walker_mj.__file__).parent / "data" / "robots" / "rabbit.json"


def _three_link_legs(path: Path) -> Path:
    doc = json.loads(RABBIT_JSON.read_text())
    doc["name"] = "threeseg"
    src = "tests/test_unseen_robot.py: a made-up leg"
    femur, tibia = doc["leg"]
    for link, length, com in ((femur, 0.38, 0.11), (tibia, 0.32, 0.15)):
        link["length"], link["com"] = {"value": length, "source": src}, {"value": com, "source": src}
    tarsus = copy.deepcopy(tibia)
    tarsus["name"] = "tarsus"
    for key, value in (("length", 0.12), ("com", 0.05), ("mass", 0.8), ("inertia", 0.01)):
        tarsus[key] = {"value": value, "source": src}
    doc["leg"].append(tarsus)
    ankle = copy.deepcopy(doc["joints"][1])
    ankle["name"] = "ankle"
    ankle["lower"], ankle["upper"] = {"value": 0.0, "source": src}, {"value": 2.0, "source": src}
    doc["joints"].append(ankle)
    path.write_text(json.dumps(doc))
    return path


@pytest.fixture(scope="module")
def unseen(tmp_path_factory):
    folder = tmp_path_factory.mktemp("unseen")
    robot = _three_link_legs(folder / "threeseg.json")
    gait = folder / "gait.json"
    assert cli_main(["optimize", "--robot", str(robot), "--out", str(gait)]) == 0
    return folder, str(robot), str(gait)


def test_walks_in_every_engine(unseen):
    """ideal: on the designed orbit to 1e-8; MuJoCo at the matched contact (and Drake): ok within 1 % period."""
    folder, robot, gait = unseen
    period = walker_mj.api.load_gait(gait, robot).reference().period
    for engine in ("ideal", "mujoco", "drake"):
        if engine == "drake" and not _has_drake():
            continue
        out = folder / f"{engine}.json"
        rc = cli_main(
            [
                "simulate",
                "--robot",
                robot,
                "--gait",
                gait,
                "--engine",
                engine,
                "--steps",
                "12",
                "--out",
                str(out),
                "--no-plots",
                "--quiet",
            ]
        )
        doc = json.loads(out.read_text())
        periods = np.array([s["period"] for s in doc["steps"]])
        assert rc == 0 and doc["status"] == "ok", (engine, doc["message"])
        assert np.abs(periods / period - 1).max() < (1e-8 if engine == "ideal" else 0.01), engine


def _has_drake() -> bool:
    try:
        import pydrake  # noqa: F401
    except ImportError:
        return False
    return True


def test_evaluate_compare_study_sweep(unseen):
    """The commands that take a robot run on it (their reports written); compare says ok for the matched contact."""
    folder, robot, gait = unseen
    assert cli_main(["evaluate", gait, "--robot", robot, "--out", str(folder / "eval.json"), "--quiet"]) == 0
    cmp_argv = ["compare", "--robot", robot, "--gait", gait, "--steps", "12", "--out", str(folder / "cmp"), "--quiet"]
    assert cli_main(cmp_argv) in (0, 3)  # 3: a slice walk off the designed orbit (named in the report)
    runs = json.loads((folder / "cmp" / "runs.json").read_text())
    assert "ok" in json.dumps(runs) and (folder / "cmp" / "report.md").is_file()
    argv = ["study", "--quick", "--robot", robot, "--gaits", gait, "--out", str(folder / "st"), "--quiet"]
    assert cli_main(argv) == 0 and (folder / "st" / "settings_map.json").is_file()
    argv = ["sweep", "push", "--robot", robot, "--gait", gait, "--n", "2", "--steps", "4", "--out", str(folder / "sw")]
    assert cli_main([*argv, "--quiet", "--jobs", "1"]) == 0
    assert (folder / "sw" / "sweep_push.json").is_file()


def test_render(unseen):
    """render in a fresh process (the rendering backend is chosen before MuJoCo loads); skipped without OpenGL."""
    folder, robot, gait = unseen
    out = folder / "walk.mp4"
    cmd = [sys.executable, "-m", "walker_mj.cli.main", "render", "--robot", robot, "--gait", gait, "--steps", "1"]
    proc = subprocess.run([*cmd, "--out", str(out), "--quiet"], capture_output=True, text=True, env=dict(os.environ))
    if proc.returncode != 0 and "OpenGL" in proc.stderr + proc.stdout:
        pytest.skip(f"no OpenGL backend: {proc.stderr.strip()[-200:]}")
    assert proc.returncode == 0, proc.stderr[-500:]
    assert out.stat().st_size > 10_000
