"""RABBIT's push sweep: a push through the loop's hook on a described robot's MuJoCo walk acts as a push does,
and scripts/rabbit_sweep.py's report section replaces itself instead of piling up."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

import walker_mj
from walker_mj import engines
from walker_mj.gait.robot_gait import robot_gait

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "rabbit_sweep.py"


@pytest.fixture(scope="module")
def sweep():
    spec = importlib.util.spec_from_file_location("rabbit_sweep", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def gait():
    return robot_gait(walker_mj.load_robot("rabbit"))


def test_forward_push_shortens_the_pushed_step_and_backward_lengthens_it(sweep, gait):
    """A 5 N s push on the torso at mid-step 1: forward shortens step 1's period, backward lengthens it (each by
    more than 1 %: measured -8 % and +13 % at step 2 of the sweep), pushed once at phase >= 0.5 of step 1."""
    body = sweep.torso_body(gait)
    rows = {p: sweep.push_walk(gait, body, p, 3, 1, 0.5) for p in (0.0, 5.0, -5.0)}
    free, fwd, back = (rows[p]["periods"][1] for p in (0.0, 5.0, -5.0))
    assert rows[0.0]["push_time"] is None and rows[0.0]["status"] == "ok"
    t_step1 = rows[0.0]["periods"][0]
    for p in (5.0, -5.0):
        assert t_step1 + 0.5 * free - 0.01 < rows[p]["push_time"] < t_step1 + free, p  # mid-step 1
    assert fwd < 0.99 * free and back > 1.01 * free


def test_a_described_robots_walk_still_refuses_the_other_study_keywords(gait):
    """The MuJoCo engine takes a hook for a described robot but still refuses a measurement model, naming it."""
    with pytest.raises(walker_mj.WalkerError, match="hook only"):
        engines.get("mujoco").run(gait, 1, gains=gait.default_gains, measure=lambda *s: s)


def test_report_section_replaces_itself(sweep, tmp_path):
    """Writing the sweep section twice leaves one section after the report's own text, the latest one."""
    report = tmp_path / "report.md"
    report.write_text("# RABBIT\n\nthe compare report\n")
    sweep.write_section(report, sweep.SECTION + "\n\nfirst\n")
    sweep.write_section(report, sweep.SECTION + "\n\nsecond\n")
    text = report.read_text()
    assert text.count(sweep.SECTION) == 1 and "second" in text and "first" not in text
    assert text.startswith("# RABBIT\n\nthe compare report\n\n" + sweep.SECTION)


@pytest.mark.parametrize(
    "rows,fwd,back",
    [
        (((5.0, "ok"), (10.0, "ok"), (20.0, "fell"), (-10.0, "ok")), 10.0, 10.0),
        (((10.0, "scuffed"), (5.0, "ok"), (-5.0, "ok"), (-10.0, "other_orbit")), 5.0, 5.0),
        (((5.0, "saturated"), (10.0, "ok"), (-5.0, "fell")), 0.0, 0.0),
    ],
)
def test_survived_is_the_largest_push_below_the_first_failure(sweep, rows, fwd, back):
    """The headline 'largest push survived' counts only pushes up to the first non-ok one in each direction (in
    order of magnitude; saturated is not survived)."""
    rows = [{"impulse": p, "status": s} for p, s in rows]
    assert sweep.survived(rows, 1.0) == fwd and sweep.survived(rows, -1.0) == back
