"""The RES-CLF QP with the motor box on RABBIT's four outputs, in the ideal engine."""

from __future__ import annotations

import numpy as np
import pytest

from walker_mj.gait.planar_gaitfile import GAIT_DIR, load_planar_gait
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.sim.planar_ideal import simulate_planar

pytest.importorskip("quadprog")
from walker_mj.control.planar_clf_qp import PlanarCLFQP  # noqa: E402


@pytest.fixture(scope="module")
def gait():
    """The committed gait, its design peak torque and a post-impact start with dq perturbed (0.2 rad/s rms)."""
    hzd, _, doc = load_planar_gait(GAIT_DIR / "rabbit_frost.json")
    zd = PlanarZeroDynamics.build(hzd, 401)
    q0, dq0, _ = hzd.model.impact(zd.q[-1], zd.orbit()["dq"][-1])
    dq0 = dq0 + 0.2 * np.random.default_rng(0).standard_normal(dq0.size)
    return hzd, doc["metrics"]["peak_torque"], q0, dq0


def _above_the_peak(gait, steps: int):
    hzd, peak, q0, dq0 = gait
    ctrl = PlanarCLFQP(hzd, torque_limit=100.0)
    qp = simulate_planar(hzd, q0, dq0, steps=steps, controller=ctrl)
    fl = simulate_planar(hzd, q0, dq0, steps=steps)
    assert 100.0 > peak and qp.status == fl.status == "ok"
    assert np.abs(np.array(qp.periods) - fl.periods).max() < 1e-10
    assert np.abs(np.array(qp.q_minus) - fl.q_minus).max() < 1e-9
    assert np.abs(np.array(qp.dq_minus) - fl.dq_minus).max() < 1e-9
    assert ctrl.saturated_ticks == 0 and ctrl.relaxed_ticks == 0


def test_box_above_the_peak_gives_feedback_linearisation(gait):
    """Box 100 N m (design peak 26.8): three steps from a perturbed start equal feedback linearisation's walk
    (periods 1e-10 s, pre-impact states 1e-9), with no motor bound active and the CLF condition never relaxed."""
    _above_the_peak(gait, 3)


@pytest.mark.slow
def test_box_above_the_peak_gives_feedback_linearisation_over_ten_steps(gait):
    """The same over ten steps from the perturbed start (the perturbation decays, the walks stay equal)."""
    _above_the_peak(gait, 10)


def _box_walk(gait, limit: float, steps: int):
    hzd, peak, q0, dq0 = gait
    ctrl = PlanarCLFQP(hzd, torque_limit=limit)
    walk = simulate_planar(hzd, q0, dq0, steps=steps, controller=ctrl)
    fl = simulate_planar(hzd, q0, dq0, steps=steps)
    assert limit < fl.peak_torque and limit < peak  # the box binds
    assert ctrl.saturated_ticks > 0
    assert ctrl.tau_peak <= limit * (1.0 + 1e-9) and walk.peak_torque <= limit * (1.0 + 1e-9)
    return walk


def test_box_below_the_peak_keeps_the_torques_in_it(gait):
    """Box 24 N m (design peak 26.8): three steps with every applied |tau| <= 24 N m (1e-9 relative), walking."""
    assert _box_walk(gait, 24.0, 3).status == "ok"


@pytest.mark.slow
@pytest.mark.parametrize("limit", [24.0, 20.0])
def test_box_below_the_peak_ten_steps(gait, limit):
    """Boxes 24 and 20 N m: ten steps walked with every applied |tau| within the box (1e-9 relative)."""
    walk = _box_walk(gait, limit, 10)
    assert walk.status == "ok" and len(walk.periods) == 10


def test_bad_arguments_are_refused(gait):
    """A non-positive torque limit or eps and an unknown reference are refused naming the argument."""
    hzd = gait[0]
    for kwargs, name in (
        ({"torque_limit": 0.0}, "torque_limit"),
        ({"eps": -1.0}, "eps"),
        ({"reference": "x"}, "reference"),
    ):
        with pytest.raises(ValueError, match=name):
            PlanarCLFQP(hzd, **kwargs)
    with pytest.raises(TypeError, match="hzd"):
        PlanarCLFQP("rabbit")
