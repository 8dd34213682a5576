"""walker-mj recommend (walker_mj.study.recommend): the compliant theory's prediction of MuJoCo's settings, checked
by MuJoCo walks, on the default gait with a tiny search."""

from __future__ import annotations

import json

import pytest

import walker_mj
from walker_mj.cli.main import main
from walker_mj.exceptions import ArgumentError
from walker_mj.study.recommend import Search, recommend
from walker_mj.sim import compliant_plant

NO_KERNEL = compliant_plant.kernel() is None
pytestmark = [pytest.mark.slow] if NO_KERNEL else []
"""Without numba the theory walks on its numpy path (about 0.5 s per step): these walks are then slow checks."""

TINY = Search(
    tolerance=0.5, timesteps=(5e-4, 2.5e-4), timeconsts=(5e-4, 1e-3), dampratios=(6.0,), noslip=(5,), steps=12
)


@pytest.fixture(scope="module")
def result():
    return recommend(walker_mj.load_gait("default"), TINY)


def test_candidates_are_cheapest_first_and_respect_refsafe():
    c = TINY.candidates()
    assert [r["timestep"] for r in c] == sorted((r["timestep"] for r in c), reverse=True)
    assert all(r["solref"][0] >= 2 * r["timestep"] for r in c)
    assert len(c) == 3  # 0.5 ms drops the 0.5 ms time constant (below twice the timestep)


def test_recommendation_is_verified_in_mujoco_and_predicted_by_the_theory(result):
    rec = result["recommended"]
    assert rec is not None and rec["mujoco_status"] == "ok" and rec["predicted_status"] == "ok"
    assert all(abs(v) <= TINY.tolerance for v in rec["mujoco"].values())
    walked = [r for r in result["rows"] if "mujoco" in r]
    assert 1 <= len(walked) <= TINY.verify and all(r["predicted_within"] for r in walked)
    for r in walked:  # the theory predicts MuJoCo's steady period at these stiff contacts within the tolerance
        # (6-step means wander: a rounding-level change of the theory's kernel moved one by 0.2-0.5 points)
        assert r["predicted"]["period"] == pytest.approx(r["mujoco"]["period"], abs=TINY.tolerance)
    cheaper = [r for r in walked if r["cost"] < rec["cost"]]
    assert all(not r["mujoco_within"] for r in cheaper)  # nothing cheaper was verified


def test_search_refuses_bad_input_in_one_line():
    with pytest.raises(ArgumentError, match="does not divide"):
        Search(tolerance=1.0, timesteps=(3e-4,)).check()
    with pytest.raises(ArgumentError, match="tolerance"):
        Search(tolerance=0.0).check()


def test_cli_prints_and_writes(tmp_path, capsys):
    out = tmp_path / "rec.json"
    args = ["recommend", "--quiet", "--timesteps", "0.25", "--timeconsts", "0.5", "--dampratios", "6"]
    args += ["--noslip", "5", "--steps", "12", "--verify", "1", "--out", str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "recommended (cheapest verified): timestep 0.25 ms, solref 0.5 ms / 6, noslip 5" in text
    doc = json.loads(out.read_text())
    assert doc["recommended"]["settings"]["timestep"] == 0.00025 and doc["provenance"]["mujoco"]
    assert main(args) == 2  # the file exists: refused without --force
    assert "exists" in capsys.readouterr().err


@pytest.mark.slow  # about 70 s: RABBIT's compliant theory and one MuJoCo walk
def test_recommend_takes_a_described_robot(tmp_path, capsys):
    """``recommend --robot rabbit``: the compliant theory's prediction for RABBIT's gait at one stiff candidate is
    verified by its MuJoCo walk (its steady period within the tolerance of the rigid orbit, the theory within it of
    MuJoCo's period)."""
    args = ["recommend", "--robot", "rabbit", "--quiet", "--timesteps", "0.25", "--timeconsts", "0.5"]
    args += ["--dampratios", "6", "--noslip", "5", "--steps", "8", "--verify", "1", "--out", str(tmp_path / "r.json")]
    assert main(args) == 0
    capsys.readouterr()
    rec = json.loads((tmp_path / "r.json").read_text())["recommended"]
    assert rec["mujoco_status"] == "ok" and all(abs(v) <= 0.5 for v in rec["mujoco"].values())
    assert rec["predicted"]["period"] == pytest.approx(rec["mujoco"]["period"], abs=0.5)
