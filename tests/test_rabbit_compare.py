"""``walker-mj compare --robot rabbit`` (issue 30, item 4): the engines of a described robot against its ideal walk,
from the command; MuJoCo at the matched contact walks the ideal model's period within 1 %, and what the
comparison cannot take is refused in one line before any work."""

from __future__ import annotations

import json

import numpy as np
import pytest

from walker_mj.cli.main import main


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("rabbit_compare") / "c"
    rc = main(["compare", "--robot", "rabbit", "--steps", "12", "--quiet", "--out", str(out)])
    return rc, out


def test_mujoco_matched_walks_the_ideal_period_within_one_percent(report):
    """Both walks ok (exit 0); the mean period of MuJoCo's last 10 steps is the ideal walk's within 1 % and the
    ideal walk's is the zero dynamics' designed period within 1e-6."""
    rc, out = report
    doc = json.loads((out / "runs.json").read_text())
    assert rc == 0 and [r["status"] for r in doc["rows"]] == ["ok", "ok"]
    per = {k: np.array([s["period"] for s in r["steps"]]) for k, r in doc["runs"].items()}
    ideal, mj = per["ideal"][-10:].mean(), per["mujoco (matched)"][-10:].mean()
    assert abs(mj / ideal - 1) < 0.01
    assert abs(ideal / doc["designed_period"] - 1) < 1e-6
    assert doc["identity"]["robot"] == "rabbit" and len(doc["identity"]["robot_sha256"]) == 64


def test_the_ideal_poincare_map_is_the_zero_dynamics(report):
    """Under feedback linearisation the full-order map's largest eigenvalue is the zero dynamics' delta^2 (1e-4
    relative) and the 2 n - 1 = 9 transverse ones are small (under 1e-2); the report's target (stable: below 1) met."""
    _, out = report
    m = json.loads((out / "metrics.json").read_text())
    pc = m["poincare"]
    mods = [abs(complex(*e)) for e in pc["eigenvalues"]]
    assert len(mods) == 10 and mods[0] == pytest.approx(pc["delta2"], rel=1e-4) and max(mods[1:]) < 1e-2, mods
    row = next(h for h in m["headline"] if h["walk"] == "ideal")
    assert row["met"] and row["measured"] == mods[0] < 1.0


def test_the_report_names_its_command_versions_and_cpu(report):
    _, out = report
    text = (out / "report.md").read_text()
    assert "walker-mj compare --robot rabbit" in text and "Made with MuJoCo" in text and "Load average" in text
    assert (out / "periods.png").stat().st_size > 0


@pytest.mark.parametrize(
    "extra,word", [(["--study-json", "x.json"], "x.json"), (["--engines", "ideal,drake", "--contact-study"], "mujoco")]
)
def test_refused_in_one_line_before_any_work(extra, word, tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["compare", "--robot", "rabbit", "--steps", "12", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker-mj: error:") and word in err[0]
    assert not out.exists()
