"""The ideal engine's swing foot and the floor: a foot under the floor when its guard arms is a ground strike."""

import json
import re

import numpy as np
import pytest

from walker_mj.control.hzd import HZDController
from walker_mj.exceptions import SimulationError
from walker_mj.gait.gaitfile import Gait, default_gait, seed_gait
from walker_mj.gait.library import nearest_gait
from walker_mj.gait.poincare import FullOrderMap, state_to_z
from walker_mj.model.scalar_form import ARMS_AT_FLOOR, ARMS_CLEAR, ARMS_UNDER_FLOOR, arming_verdict
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.sim.ideal import simulate_ideal
from walker_mj.sim.records import ARM_DISTANCE
from walker_mj.sim.scalar_plant import FLOOR_TOLERANCE

METHODS = ("compiled", "dop853", "solve_ivp")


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


def walk(gait: Gait, method: str, n: int = 1):
    model = ThreeLinkModel(gait.params)
    q0, dq0 = gait.post_impact_state()
    return model, simulate_ideal(model, HZDController(model, gait.vc), q0, dq0, n, method=method)


def reported_depth(message: str) -> float:
    """The depth [m] a ground-strike message names."""
    return 1e-3 * float(re.search(r"swing foot ([0-9.]+) mm below the floor", message).group(1))


# (early, late, speed): the swing foot arms 1.3 mm, 11 mm and 17.6 mm under the floor; the last two dip 1.9 and
# 2.0 cm behind the stance foot first, then arm 0.13 and 12.4 mm under it
SLOW = pytest.mark.slow
STRIKES = [
    pytest.param(0.0, 0.3, 0.6, marks=SLOW),
    (0.0, 1.0, 0.6),
    pytest.param(0.0, 2.0, 0.9, marks=SLOW),
    (1.5, 0.3, 0.6),
    pytest.param(1.9, 1.2, 0.6, marks=SLOW),
]


@pytest.mark.parametrize("early,late,speed", STRIKES)
def test_a_foot_under_the_floor_at_arming_ends_the_run_scuffed_on_every_path(early, late, speed):
    """Armed 0.1-18 mm under the floor: `scuffed` at the arming, no step completed, the same message on all three
    paths, naming the depth the trajectory has there (to 0.01 mm) and the arming time."""
    messages = set()
    for method in METHODS:
        model, run = walk(sunk_gait(early, late, speed), method)
        assert run.status == "scuffed" and run.n_steps == 0, (method, run.status, run.message)
        q_end = run.traj["q"][-1]
        foot = model.swing_foot(q_end)
        assert foot[0] == pytest.approx(ARM_DISTANCE, abs=1e-7)  # the run ended where the guard armed
        assert foot[1] < -FLOOR_TOLERANCE
        assert reported_depth(run.message) == pytest.approx(-foot[1], abs=1e-5)
        assert f"t={run.traj['t'][-1]:.4f} s" in run.message
        messages.add(run.message)
    assert len(messages) == 1, messages


def test_no_completed_step_has_its_armed_swing_foot_under_the_floor():
    """Over a family of gaits dipping 0-3 cm (the seed-like backward swipe included), every step the engine
    completes keeps the armed swing foot above the floor (sampled every millisecond), and every run that arms
    a foot under it ends scuffed."""
    seen = {"ok": 0, "scuffed": 0}
    for early in (0.0, 1.0, 2.5):
        for late in (0.0, 0.2, 0.6, 1.2):
            model, run = walk(sunk_gait(early, late), "compiled", 2)
            t, q = run.traj["t"], run.traj["q"]
            foot = model.swing_foot(q)
            ends = [s.t_touchdown for s in run.steps]
            done = t <= (ends[-1] if ends else -1.0)
            armed = foot[:, 0] >= ARM_DISTANCE
            assert np.all(foot[done & armed, 1] >= -FLOOR_TOLERANCE), (early, late, run.status)
            if run.status == "scuffed":
                assert foot[-1, 1] < -FLOOR_TOLERANCE and "when its guard armed" in run.message
            seen[run.status] = seen.get(run.status, 0) + 1
    assert seen["ok"] >= 3 and seen["scuffed"] >= 3, seen  # both kinds occur in the family


@pytest.mark.parametrize("gait", ["sunk", pytest.param("seed", marks=SLOW)])
def test_an_unarmed_dip_that_clears_before_arming_is_walked_and_recorded(gait):
    """A swing foot 1.9 cm (the seed gait: 1.29 cm) under the floor behind the stance foot but above it when the
    guard arms is the model's mid-stance pass, as today: the step completes, `ok`, and info records the step's
    dip, the depth the constraint surface gives (to 10 um, the 1 ms sampling), the same on all three paths."""
    g = sunk_gait(1.5, 0.0) if gait == "sunk" else seed_gait()
    model = ThreeLinkModel(g.params)
    s = np.linspace(0.0, 1.0, 20001)
    q1 = g.vc.q1_plus + s * (g.vc.q1_minus - g.vc.q1_plus)
    shape = model.swing_foot(np.stack([q1, g.vc.alpha[0] @ _bernstein(s, g.vc.degree), 0 * s], axis=1))
    designed = -np.min(shape[shape[:, 0] < ARM_DISTANCE, 1])
    depths = []
    for method in METHODS:
        model, run = walk(g, method, 1)
        assert run.status == "ok" and run.n_steps == 1, (method, run.message)
        dip = run.info["unarmed_dip"]
        assert len(dip["depth"]) == 1
        foot = model.swing_foot(run.traj["q"])
        assert dip["depth"][0] == pytest.approx(-np.min(foot[foot[:, 0] < ARM_DISTANCE, 1]), abs=1e-9)
        assert dip["depth"][0] == pytest.approx(designed, abs=1e-5)
        depths.append(dip["depth"][0])
    assert designed > 0.0125
    assert max(depths) - min(depths) < 1e-5


def _bernstein(s: np.ndarray, m: int) -> np.ndarray:
    """(m + 1, len(s)) Bernstein basis of degree m at s."""
    from math import comb

    return np.array([comb(m, k) * s**k * (1 - s) ** (m - k) for k in range(m + 1)])


def _armed_under(depth: float, ahead: float = 0.15) -> np.ndarray:
    """A configuration (q1, q2, q3) of the unit-leg point-foot walker with the swing foot ``ahead`` [m] in front of
    the stance foot and ``depth`` [m] under the floor (foot: x = sin(q1 + q2) - sin q1, y = cos q1 - cos(q1 + q2))."""
    from scipy.optimize import brentq

    def height(q1):
        return np.cos(q1) - np.cos(np.arcsin(ahead + np.sin(q1))) + depth

    q1 = brentq(height, -0.6, -0.5 * ahead)
    return np.array([q1, np.arcsin(ahead + np.sin(q1)) - q1, 3.0])


@pytest.mark.parametrize("depth", [1e-3, 1e-2, 3e-2])
def test_a_step_that_starts_armed_under_the_floor_is_refused_as_a_ground_strike(depth):
    """A start with the swing foot 0.15 m ahead and 1 mm to 3 cm deep is `scuffed` at t=0 on every path, with one
    message naming that depth (to 0.01 mm)."""
    g = default_gait()
    model = ThreeLinkModel(g.params)
    q = _armed_under(depth)
    assert model.swing_foot(q) == pytest.approx([0.15, -depth], abs=1e-12)
    msgs = set()
    for method in METHODS:
        run = simulate_ideal(model, HZDController(model, g.vc), q, np.array([-1.0, 0.0, 0.0]), 1, method=method)
        assert run.status == "scuffed" and run.n_steps == 0 and "t=0.0000 s" in run.message, run.message
        assert reported_depth(run.message) == pytest.approx(depth, abs=1e-5)
        msgs.add(run.message)
    assert len(msgs) == 1


def test_the_arming_verdict_separates_clear_touchdown_and_ground_strike():
    """Above the floor or rising out of its top micrometre: clear; at the floor moving down: a touchdown now;
    deeper than the tolerance: a ground strike whatever the foot's motion."""
    tol = FLOOR_TOLERANCE
    assert arming_verdict(0.01, -1.0, tol) == ARMS_CLEAR
    assert arming_verdict(-0.5 * tol, 0.3, tol) == ARMS_CLEAR
    assert arming_verdict(-0.5 * tol, -0.3, tol) == ARMS_AT_FLOOR
    assert arming_verdict(0.0, -0.3, tol) == ARMS_AT_FLOOR
    assert arming_verdict(-2 * tol, 0.3, tol) == ARMS_UNDER_FLOOR
    assert arming_verdict(-0.02, -0.3, tol) == ARMS_UNDER_FLOOR


def test_the_full_order_map_refuses_a_step_through_the_floor():
    """P(z) of a gait whose foot arms under the floor raises, naming the depth, one step at a time and in a batch."""
    g = sunk_gait(0.0, 1.0)
    model = ThreeLinkModel(g.params)
    fmap = FullOrderMap(model, HZDController(model, g.vc))
    z = state_to_z(np.asarray(g.q_minus), np.asarray(g.dq_minus))
    with pytest.raises(SimulationError, match=r"scuffed: .*mm below the floor when its guard armed"):
        fmap.step(z)
    with pytest.raises(SimulationError, match=r"mm below the floor when its guard armed"):
        fmap.batch(np.vstack([z, z + 1e-6]))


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
