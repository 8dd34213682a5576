"""Every result names the software and machine that made it (walker_mj.provenance)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy
import pytest
import scipy

from walker_mj.provenance import made_with, stamp

ROOT = Path(__file__).resolve().parents[1]


def test_stamp_names_the_loaded_versions():
    """The stamp's MuJoCo, numpy, scipy and Python versions are the ones this process runs, and it names a CPU."""
    st = stamp()
    assert st["mujoco"] == mujoco.__version__
    assert st["numpy"] == numpy.__version__ and st["scipy"] == scipy.__version__
    assert st["python"] == ".".join(map(str, sys.version_info[:3]))
    assert st["cpu"] and st["platform"]
    st["mujoco"] = "edited"
    assert stamp()["mujoco"] == mujoco.__version__, "a caller's edit must not leak into the next stamp"


def test_made_with_sentence():
    """The reports' line names MuJoCo, Python and the CPU; packages that are absent are left out; bad input is a TypeError."""
    st = {
        "mujoco": "4.0.1",
        "drake": None,
        "numpy": "2.0",
        "scipy": "1.1",
        "numba": None,
        "python": "3.11.7",
        "platform": "Linux-x",
        "cpu": "Some CPU",
    }
    line = made_with(st)
    assert line == "Made with MuJoCo 4.0.1, numpy 2.0, scipy 1.1, Python 3.11.7; Linux-x, Some CPU."
    with pytest.raises(TypeError, match="st"):
        made_with("4.0.1")


def test_simulate_run_file_is_stamped(tmp_path):
    """A run JSON written by 'walker-mj simulate --out' carries the stamp of the process that ran it."""
    out = tmp_path / "run.json"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "walker_mj.cli.main",
            "simulate",
            "--steps",
            "2",
            "--no-plots",
            "--quiet",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(out.read_text())["provenance"] == stamp()


def test_every_committed_report_names_its_versions():
    """Each committed report.md has a 'Made with' line naming MuJoCo, and each committed metrics/run/map JSON a
    provenance stamp with a MuJoCo version (or the reason it was not recorded)."""
    reports = sorted((ROOT / "reports").glob("*/report.md"))
    assert reports
    for md in reports:
        assert "Made with MuJoCo " in md.read_text(), f"{md} does not name its versions"
    files = list((ROOT / "reports").glob("*/*.json"))
    assert files
    for p in files:
        st = json.loads(p.read_text()).get("provenance")
        assert isinstance(st, dict), f"{p} has no provenance stamp"
        assert st.get("mujoco") or "not recorded" in st.get("recorded", ""), f"{p}: no MuJoCo version and no reason"
