"""The ideal engine's swing foot and the floor: a foot under the floor when its guard arms is a ground strike
(the generic engine on the seed's walker, the depth checked on the closed-form model's geometry)."""

import json
import re

import numpy as np
import pytest
from scipy.optimize import brentq

from walker_mj import engines
from walker_mj.gait.gaitfile import Gait
from walker_mj.gait.library import nearest_gait
from walker_mj.gait.robot_gait import as_robot_gait
from oracle.three_link import ThreeLinkModel
from oracle.closed_form import q_of_s
from walker_mj.walk.records import ARM_DISTANCE
from walker_mj.sim.robot_engines import FLOOR_TOLERANCE


def sunk_gait(early: float, late: float, speed: float = 0.6) -> Gait:
    """The library gait of ``speed`` [m/s] with its swing output's interior Bezier coefficients moved (alpha_0,
    alpha_1, alpha_M-1, alpha_M kept, so it stays impact invariant): +early on alpha_2 swings the foot down behind
    the stance foot, -late on alpha_3..6 holds it back so that it passes the stance foot late, low, under the floor."""
    d = nearest_gait(speed).to_dict()
    a = np.array(d["alpha"])
    a[0, 2] += early
    a[0, 3:7] -= late
    d["alpha"] = a.tolist()
    d.pop("design", None)
    return Gait.from_dict(d)


def reported_depth(message: str) -> float:
    """The depth [m] a ground-strike message names."""
    return 1e-3 * float(re.search(r"swing foot ([0-9.]+) mm below the floor", message).group(1))


def depth_at_arming(gait: Gait) -> float:
    """How far under the floor [m] the swing foot is where it comes ARM_DISTANCE ahead of the stance foot on the
    gait's constraint surface (the ideal walk from the orbit's post-impact state stays on it)."""
    model, vc = ThreeLinkModel(gait.params), gait.vc
    ahead = lambda s: model.swing_foot(q_of_s(vc, np.array(s)))[0] - ARM_DISTANCE  # noqa: E731
    s = brentq(ahead, 0.3, 1.0, xtol=1e-14)
    return -float(model.swing_foot(q_of_s(vc, np.array(s)))[1])


@pytest.mark.parametrize("early,late,speed", [pytest.param(0.0, 0.3, 0.6, marks=pytest.mark.slow), (1.5, 0.3, 0.6)])
def test_a_foot_under_the_floor_at_arming_ends_the_run_scuffed(early, late, speed):
    """Armed 1.3 mm or 0.13 mm under the floor: `scuffed` at the arming, no step completed, the message naming the
    depth the constraint surface has there (to 0.01 mm); the same gait's unsunk design walks."""
    g = sunk_gait(early, late, speed)
    rg = as_robot_gait(g)
    run = engines.get("ideal").run(rg, 2, gains=rg.default_gains, start=rg.post_impact_state())
    assert run.status == "scuffed" and run.n_steps == 0, (run.status, run.message)
    assert "when its guard armed" in run.message and "ground strike" in run.message
    depth = depth_at_arming(g)
    assert depth > FLOOR_TOLERANCE
    assert reported_depth(run.message) == pytest.approx(depth, abs=1e-5)
    plain = as_robot_gait(sunk_gait(0.0, 0.0, speed))
    assert engines.get("ideal").run(plain, 2, gains=plain.default_gains).status == "ok"


def test_evaluate_reports_the_ground_strike(tmp_path, capsys):
    """`evaluate --simulate 2 --poincare` of such a gait (on the generic stack): its zero dynamics have no periodic
    orbit (the swing foot's path under the floor keeps zeta from closing the step), so no orbit is claimed, no
    simulation is reported ok and the verdict is 3."""
    from walker_mj.cli.main import main

    path = tmp_path / "sunk.json"
    path.write_text(json.dumps(sunk_gait(0.0, 1.0).to_dict()))
    assert main(["evaluate", str(path), "--simulate", "2", "--poincare"]) == 3  # the verdict: not a walking gait
    out = json.loads(capsys.readouterr().out)
    assert out["periodic_orbit_exists"] is False and out["metrics"]["exists"] == 0.0
    assert out["full_order_simulation"]["status"] != "ok"
    assert out["full_order_poincare"]["exists"] is False
