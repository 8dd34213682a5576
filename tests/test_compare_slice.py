"""``compare --contact-study`` / ``--study-json`` on the one report (walker_mj.compare.registry_report): the settings
slice is written alone and read back instead of walked again, for any robot (here the seed's walker)."""

from __future__ import annotations

import dataclasses
import json

import pytest

import walker_mj.compare.registry_report as rr
from walker_mj.api import load_gait
from walker_mj.exceptions import WalkerError
from walker_mj.sim.mujoco_settings import default_settings, preset


@pytest.fixture(scope="module")
def sliced(tmp_path_factory):
    out = tmp_path_factory.mktemp("slice") / "a"
    gait = load_gait("default", "three-link")
    doc = rr.build_registry_report(gait, out, rr.RegistryCompare(steps=3, tail=1, slice_steps=3))
    return gait, out, doc


def test_the_slice_changes_one_setting_at_a_time_and_is_written_alone(sliced):
    """Each slice row is the matched settings with exactly one field set to MuJoCo's default (every field they differ
    in, once); MuJoCo's defaults walk as an unjudged row; contact_study.json holds the slice and nothing walked else;
    the report names the settings."""
    _, out, doc = sliced
    base, defaults = default_settings(), preset(rr.DEFAULTS)
    differ = {
        f.name
        for f in dataclasses.fields(base)
        if f.name != "name" and getattr(base, f.name) != getattr(defaults, f.name)
    }
    assert {r["case"].split(" = ")[0] for r in doc["slice"]} == differ and len(doc["slice"]) == len(differ)
    assert [(r["case"], r["judged"]) for r in doc["rows"]] == [
        ("ideal", True),
        ("mujoco (matched)", True),
        ("mujoco (MuJoCo defaults)", False),
    ]
    saved = json.loads((out / rr.STUDY_FILE).read_text())
    assert saved["slice"] == json.loads(json.dumps(doc["slice"])) and saved["slice_steps"] == 3
    assert "runs" not in json.loads((out / "metrics.json").read_text())
    head = (out / "report.md").read_text().splitlines()[4]  # the settings every MuJoCo row walked, named
    assert head.startswith("MuJoCo settings `matched`") and f"solref {list(base.solref)}" in head


def test_a_finished_slice_is_read_back_not_walked(sliced, tmp_path, monkeypatch):
    """--study-json: the report carries the file's slice and walks only the engines asked for (two walks)."""
    gait, out, _ = sliced
    study = rr.load_study(out / rr.STUDY_FILE)
    walked = []
    walk = rr.walk
    monkeypatch.setattr(rr, "walk", lambda subject, case, *a: walked.append(case.label) or walk(subject, case, *a))
    doc = rr.build_registry_report(gait, tmp_path / "b", rr.RegistryCompare(steps=3, tail=1), study=study)
    assert walked == ["ideal", "mujoco (matched)"] and doc["slice"] == study["slice"]
    assert "## Settings slice" in (tmp_path / "b" / "report.md").read_text()


def test_a_file_that_is_not_a_slice_is_refused_naming_it(tmp_path):
    bad = tmp_path / "points.json"
    bad.write_text(json.dumps({"points": [], "n_steps": 100}))  # the removed closed-form contact study's shape
    with pytest.raises(WalkerError, match="points.json"):
        rr.load_study(bad)


@pytest.mark.slow
def test_demo_writes_the_one_report_and_mujocos_records(tmp_path, capsys):
    """``demo --no-video``: the ideal walk's files, the comparison (the one report, 20 steps per engine) and
    mujoco_metrics.json, the report's own MuJoCo walk; exit 0 when both walks are ok."""
    from walker_mj.cli.cmd_compare import report_outputs
    from walker_mj.cli.main import main

    assert main(["demo", "--steps", "2", "--no-video", "--quiet", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in (tmp_path / "compare").iterdir()) == sorted(report_outputs())
    runs = json.loads((tmp_path / "compare" / "runs.json").read_text())["runs"]
    assert json.loads((tmp_path / "mujoco_metrics.json").read_text()) == runs["mujoco (matched)"]
    assert runs["mujoco (matched)"]["status"] == "ok" and len(runs["mujoco (matched)"]["steps"]) == 20


def test_the_report_carries_mujocos_sections_for_the_generic_gait(sliced):
    """The one report's MuJoCo sections (walker_mj.compare.report_sections) on the seed's walker as a description:
    the isolated impact and MuJoCo's Poincare map among the targets, the ground force, and a score on exactly the
    slice rows that walked ``ok``."""
    _, out, doc = sliced
    text = (out / "report.md").read_text()
    for title in ("## The isolated impact", "## MuJoCo's Poincare map", "## The stance foot's ground force"):
        assert title in text
    measures = {h["measure"] for h in doc["headline"]}
    assert {
        "free accelerations against MuJoCo's, max rel. error",
        "MuJoCo's Poincare map, largest eigenvalue modulus",
    } <= measures
    assert len(doc["mujoco_poincare"]["eigenvalues"]) == 5 and doc["ground_force"]["rel_rms_settled"] < 0.01
    assert all((r["score"] is None) == (r["status"] != "ok") for r in doc["slice"])
    assert all(r["impact"]["dq_plus_error"] >= 0.0 for r in doc["slice"])  # each point's isolated impact, scored
