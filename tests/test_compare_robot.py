"""``walker-mj compare --robot``: a described robot's registered engines against its designed orbit."""

from __future__ import annotations

import json

import pytest

from walker_mj.cli.main import main as cli_main
from walker_mj.sim.outcome import COMPLETED


def test_compare_rabbit_report(tmp_path, capsys):
    """RABBIT at the matched contact: the ideal engine on the designed orbit to 1e-8, MuJoCo within 1 % (period,
    step, dq1-), exit 0; the report names the settings, the engine versions and the CPU."""
    out = tmp_path / "cmp"
    assert cli_main(["compare", "--robot", "rabbit", "--steps", "12", "--out", str(out), "--quiet"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    ideal, mj = m["engines"]["ideal"], m["engines"]["mujoco"]
    assert ideal["status"] == mj["status"] == "ok" and ideal["steps"] == mj["steps"] == 12
    assert all(abs(v) < 1e-8 for v in ideal["vs_design"].values())
    assert all(abs(v) < 0.01 for v in mj["vs_design"].values()) and mj["largest_period_error"] < 0.01
    assert abs(mj["vs_ideal"]["period"] - mj["vs_design"]["period"]) < 1e-8
    report = (out / "report.md").read_text()
    assert "timestep 0.0002 s" in report and "Made with MuJoCo" in report and m["provenance"]["cpu"] in report
    assert (out / "figures" / "periods.png").stat().st_size > 1000
    assert "mujoco   ok" in capsys.readouterr().out


def test_compare_rabbit_at_mujoco_defaults_is_not_ok(tmp_path, capsys):
    """At MuJoCo's own defaults RABBIT's MuJoCo walk is not the designed one: its status says so, exit 3, and the
    one stderr line names it."""
    out = tmp_path / "cmp"
    argv = ["compare", "--robot", "rabbit", "--steps", "12", "--contact", "mujoco-default", "--out", str(out)]
    assert cli_main([*argv, "--quiet"]) == 3
    m = json.loads((out / "metrics.json").read_text())
    status = m["engines"]["mujoco"]["status"]
    assert status in COMPLETED and status != "ok"  # walked every step, not the designed walk (slipping: main)
    assert m["engines"]["mujoco"]["largest_period_error"] > 0.01
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"mujoco {status}" in err[0]


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--contact-study"], "--contact-study: not available with --robot"),
        (["--controller", "clf-qp"], "--controller clf-qp: not available with --robot"),
        (["--gait", "speed-0.80"], "gait"),
        (["--engines", "mujoco"], "--engines must list ideal"),
    ],
)
def test_compare_robot_bad_input_is_one_line(tmp_path, capsys, extra, needle):
    """Bad input: exit 2, one line naming it, no report written."""
    out = tmp_path / "cmp"
    assert cli_main(["compare", "--robot", "rabbit", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("walker-mj: error: ") and needle in err[0], err
    assert not out.exists()
