"""The report toolkit (percentages, Markdown tables) and reports that state what their run measured."""

from __future__ import annotations

import json
import math
from pathlib import Path


from walker_mj.util.report import MISSING, gains_text, md_table, pct

REPORTS = Path(__file__).resolve().parents[1] / "reports"


def test_pct_formats_fractions_and_marks_missing_values():
    """pct prints fractions as percentages and a dash for None, NaN, inf, bools and text."""
    assert pct(0.012345) == "1.23 %" and pct(-0.01, 1, sign=True) == "-1.0 %" and pct(0.02, 0, True) == "+2 %"
    assert all(pct(v) == MISSING for v in (None, math.nan, math.inf, True, "0.1"))


def test_md_table_escapes_a_bar_inside_a_cell():
    """A '|' inside a cell is escaped, so every row keeps the header's number of columns."""
    text = md_table([["a", "b"], ["|x|", "1"], ["2", "y"]])
    assert text.splitlines()[1] == "|---|---|"
    assert all(line.replace("\\|", "").count("|") == 3 for line in text.splitlines())
    assert "\\|x\\|" in text


def test_gains_text_states_the_recorded_gains_or_their_absence():
    """The gains printed are the run's own; a run that did not record them says so."""
    assert gains_text({"kp": 100.0, "kd": 20.0}) == "kp 100, kd 20"
    assert gains_text({"kp": 1.5, "kd": 2}, " = ") == "kp = 1.5, kd = 2"
    assert gains_text(None) == gains_text({"kp": 1.0}) == "gains not recorded in this run"


def test_the_map_report_prints_the_gains_that_ran():
    """The settings map's report names the gains its JSON recorded, not fixed ones."""
    from walker_mj.study.map_report import render_markdown
    from walker_mj.study.settings_map import summarize

    mp = summarize(json.loads((REPORTS / "settings_map" / "settings_map.json").read_text()))
    mp["gains"] = {"kp": 1234.0, "kd": 56.0}
    text = render_markdown(mp, [], REPORTS / "settings_map")
    assert "kp 1234, kd 56" in text and "3200" not in text.split("\n")[2]
