"""``walker-mj validate --robot rabbit`` (issue 30, item 4): RABBIT's claims, run through the engine registry on its
shipped gait and compared with the committed values of the installed engine versions; a robot without claims, or
a description that is not the shipped robot's physics, is one error line."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

import walker_mj
from walker_mj.cli.main import main
from walker_mj.exceptions import WalkerError
from walker_mj.provenance import stamp
from walker_mj.validate import suite
from walker_mj.validate.references import References, committed
from walker_mj.validate.claims import CLAIMS_OF
from walker_mj.validate.measures import MEASURES


def test_rabbit_claims_are_complete_and_committed():
    """Each RABBIT claim names a known measure, a tolerance with its reason, a source and an engine, and the
    committed outputs hold a value for it."""
    refs = References(stamp(), outputs=list(committed()))
    for c in CLAIMS_OF["rabbit"]:
        assert c.measure in MEASURES and c.why.strip() and c.source.strip(), c.name
        assert c.engine in ("mujoco", "drake", "none"), c.name
        assert refs.lookup(c.name, c.engine)[0] is not None, c.name


def test_select_by_robot():
    fast, full = suite.select(robot="rabbit"), suite.select(full=True, robot="rabbit")
    assert {c.engine for c in fast} <= {"mujoco", "none"} and {c.engine for c in full} >= {"drake"}
    assert [c.name for c in suite.select(["rabbit_clf_qp"], robot="rabbit")] == [
        "rabbit_clf_qp_box",
        "rabbit_clf_qp_saturated",
    ]
    assert not set(c.name for c in full) & set(c.name for c in suite.select(full=True))
    with pytest.raises(WalkerError, match="no validation claims"):
        suite.select(robot="bunny")


def test_cli_clf_qp_claims_pass(tmp_path):
    """The CLF-QP's box holds in MuJoCo (largest applied torque <= 24 N m + 1e-9) and the walk says saturated:
    both claims pass against the committed values (exit 0)."""
    out = tmp_path / "v.json"
    assert main(["validate", "--robot", "rabbit", "--claims", "rabbit_clf_qp", "--quiet", "--out", str(out)]) == 0
    rows = {r["name"]: r for r in json.loads(out.read_text())["claims"]}
    assert rows["rabbit_clf_qp_box"]["measured"] <= 24.0 + 1e-9 and rows["rabbit_clf_qp_saturated"]["measured"] == 1
    assert all(r["result"] == "pass" for r in rows.values())


def test_cli_refuses_in_one_line(tmp_path, capsys):
    changed = tmp_path / "rabbit.json"
    robot = walker_mj.load_robot("rabbit")
    changed.write_text(dataclasses.replace(robot, gravity=9.7).to_json())
    for argv in (["--robot", "bunny"], ["--robot", "rabbit", "--other-robot"], ["--robot", str(changed)]):
        assert main(["validate", *argv, "--out", str(tmp_path / "v.json")]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("walker-mj: error:"), (argv, err)
    assert not (tmp_path / "v.json").exists()


def test_the_seeds_walker_as_a_description_runs_the_three_link_claims(tmp_path):
    """``--robot three-link-described`` or ``three_link.json`` (the seed's physics, by sha256) selects the three-link
    walker's claims; the same file with another gravity has none (one error line, naming the robots that do)."""
    import argparse

    from walker_mj.cli.cmd_validate import validated_robot

    path = Path(walker_mj.__file__).parent / "data" / "robots" / "three_link.json"
    for spec in ("three-link-described", str(path)):
        assert validated_robot(argparse.Namespace(robot=spec)) == "three-link", spec
    moon = tmp_path / "three_link.json"
    moon.write_text(dataclasses.replace(walker_mj.load_robot(str(path)), gravity=1.62).to_json())
    with pytest.raises(WalkerError, match="no validation claims"):
        suite.robot_claims(validated_robot(argparse.Namespace(robot=str(moon))))
