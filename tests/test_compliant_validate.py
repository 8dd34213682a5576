"""The compliant theory's validation claims (walker_mj.validate, issue 31): the fast one passes on the installed
engines against its committed value and its target; the soft-contact one (slow) too."""

from __future__ import annotations

import pytest

from walker_mj.validate import suite
from walker_mj.validate.claims import BY_NAME, COMPLIANT_CLAIMS
from walker_mj.sim import compliant_plant

NO_KERNEL = compliant_plant.kernel() is None
pytestmark = [pytest.mark.slow] if NO_KERNEL else []
"""Without numba the theory walks on its numpy path (about 0.5 s per step): these walks are then slow checks."""


def _results(measure: str) -> dict:
    doc = suite.run_suite(suite.select([measure]))
    return {r["name"]: r for r in doc["claims"]}


def test_fast_claims_include_the_discretised_theory():
    fast = {c.name for c in suite.select()}
    assert "compliant_matched_period" in fast and "compliant_soft_period" not in fast
    assert {c.name for c in COMPLIANT_CLAIMS} <= set(BY_NAME)


def test_discretised_theory_predicts_mujocos_matched_period():
    rows = _results("compliant_discrete_matched")
    row = rows["compliant_matched_period"]
    assert row["result"] == "pass", row
    assert abs(row["measured"]) <= 0.25  # the claim's target (the walks' wander), checked here too


@pytest.mark.slow
def test_continuous_theory_predicts_mujocos_soft_period():
    rows = _results("compliant_soft")
    assert rows["compliant_soft_period"]["result"] == "pass", rows["compliant_soft_period"]
    assert abs(rows["compliant_soft_period"]["measured"]) <= 0.5
    assert rows["compliant_soft_rigid"]["measured"] > 10.0  # the rigid theory misses by an order more


def test_discretised_theory_predicts_mujocos_defaults_as_an_ensemble():
    """At MuJoCo's defaults the walk slips irregularly (one 10-step mean of the committed report was 2.3 % off);
    five perturbed members of 120 steps on each side agree in their mean period within issue 31's 0.5 %, with a
    standard error small enough to tell (under 0.25 points), while the rigid orbit is several per cent off."""
    rows = _results("compliant_defaults_ensemble")
    period, se, rigid = (rows[f"compliant_defaults_{k}"] for k in ("period", "se", "rigid"))
    assert period["result"] == "pass", period
    assert abs(period["measured"]) <= 0.5 and se["measured"] <= 0.25
    assert abs(rigid["measured"]) > 3.0  # the residual the theory explains is an order larger than its miss
