"""Impact-invariance check of virtual constraints, and what `evaluate` reports for a gait without it."""

import json

import numpy as np
import pytest

from walker_mj.gait.gaitfile import Gait, default_gait
from walker_mj.gait.library import load_library
from walker_mj.gait.planar_invariance import INVARIANCE_TOL, invariance_defect
from walker_mj.gait.gaitfile import seed_hzd


def _broken(gait: Gait, d_alpha0: float = 0.042, d_alpha1: float = 0.28) -> Gait:
    """The gait with its torso alpha_0, alpha_1 moved off their invariant values (like the book's gait)."""
    d = gait.to_dict()
    a = np.array(d["alpha"])
    a[1, 0] += d_alpha0
    a[1, 1] += d_alpha1
    d["alpha"] = a.tolist()
    d.pop("design", None)
    return Gait.from_dict(d)


def test_shipped_gaits_are_invariant():
    """Every shipped gait maps its constraint surface into itself to 1e-9 (the optimiser builds it in)."""
    for g in [default_gait(), *load_library()]:
        assert invariance_defect(seed_hzd(g)).worst < 1e-9


def test_non_invariant_gait_is_flagged_with_its_offsets():
    """Moving the torso's alpha_0 and alpha_1 is measured as exactly those defects, above the tolerance."""
    g = _broken(default_gait())
    d = invariance_defect(seed_hzd(g))
    assert not d.holds()
    assert d.alpha0[1] == pytest.approx(0.042, abs=1e-9) and abs(d.alpha0[0]) < 1e-9
    assert d.alpha1[1] == pytest.approx(0.28, abs=1e-9) and abs(d.alpha1[0]) < 1e-9
    assert d.position[1] == pytest.approx(0.042, abs=1e-9)
    # a defect of 10x the tolerance is still caught, one of a hundredth is not (the slope defect is ~16x alpha_0's)
    assert not invariance_defect(seed_hzd(_broken(default_gait(), 10 * INVARIANCE_TOL, 0))).holds()
    assert invariance_defect(seed_hzd(_broken(default_gait(), 0.01 * INVARIANCE_TOL, 0))).holds()


@pytest.mark.slow
def test_evaluate_gives_the_full_order_orbit_of_a_non_invariant_gait(tmp_path, capsys):
    """`evaluate` on a non-invariant gait flags it, keeps the closed-form figures apart, and its orbit is a fixed point."""
    from walker_mj.cli.main import main

    path = tmp_path / "broken.json"
    path.write_text(json.dumps(_broken(default_gait()).to_dict()))
    assert main(["evaluate", str(path)]) == 3  # its full-order orbit exists but slips on the design's floor
    out = json.loads(capsys.readouterr().out)
    assert out["impact_invariant"] is False and "metrics" not in out
    assert out["closed_form_if_invariant"]["holds"] is False
    orbit = out["full_order_orbit"]
    assert orbit["exists"] and orbit["residual"] < 1e-8
    # one step from it at the design's mu 0.6: the broken constraints ask 4.9 of the floor (measured)
    assert orbit["walks_on_its_floor"] is False and "needs friction" in orbit["floor_message"], orbit
    # the orbit differs from what the closed form would claim
    cf = out["closed_form_if_invariant"]["metrics"]["step_period"]
    assert abs(orbit["step_period"] - cf) > 0.05 * cf
