"""Both controllers of a described robot in all three engines (issue 30, item 4): RABBIT's RES-CLF QP with the motor
box, through the registry, keeps every motor inside the box in the ideal engine, MuJoCo and Drake; where the box does
not bind it is feedback linearisation (the same ideal walk), and where it binds the walk is ``saturated``, not ``ok``."""

from __future__ import annotations

import pytest

from walker_mj.control import controller_for
import walker_mj
from walker_mj import engines
from walker_mj.control.planar_clf_qp import PlanarCLFQPController
from walker_mj.gait.library import resolve_gait

BOX = 24.0
"""A motor box [N m] below RABBIT's design peak (26.8 N m on the orbit): it binds on every step."""


@pytest.fixture(scope="module")
def gait():
    return resolve_gait(walker_mj.load_robot("rabbit"))


def _run(gait, engine, steps, controller="clf-qp", limit=BOX):
    return engines.get(engine).run(gait, steps, gains=gait.default_gains, controller=controller, torque_limit=limit)


def test_the_gait_builds_the_clf_qp():
    g = resolve_gait(walker_mj.load_robot("rabbit"))
    ctrl = controller_for(g, g.default_gains, torque_limit=BOX, kind="clf-qp")
    assert isinstance(ctrl, PlanarCLFQPController) and ctrl.torque_limit == BOX
    with pytest.raises(walker_mj.WalkerError, match="clf-qp"):
        controller_for(g, kind="pd-ish")


def test_unbound_box_is_feedback_linearisation_in_the_ideal_engine(gait):
    """A 100 N m box never binds on the orbit: the QP's walk is feedback linearisation's to 1e-7 s per period."""
    qp, fl = _run(gait, "ideal", 1, limit=100.0), _run(gait, "ideal", 1, controller="fl", limit=None)
    assert qp.status == fl.status == "ok"
    assert abs(qp.steps[0].period - fl.steps[0].period) < 1e-7
    assert qp.info["saturation"]["ticks"] == 0


@pytest.mark.parametrize("engine", ["ideal", "mujoco"])
def test_binding_box_holds_and_is_saturated(gait, engine):
    """Under the 24 N m box every applied motor torque stays within it (to 1e-9 N m), the QP's unconstrained demand
    exceeds it, and the walk is ``saturated``, on the designed period within 1 %."""
    run = _run(gait, engine, 2)
    assert run.status == "saturated", run.message
    assert max(s.peak_torque for s in run.steps) <= BOX + 1e-9
    assert run.info["saturation"]["demand_peak"] > BOX
    assert abs(run.steps[-1].period / gait.reference().period - 1) < 0.01


@pytest.mark.slow
def test_binding_box_holds_in_drake(gait):
    pytest.importorskip("pydrake")
    run = _run(gait, "drake", 2)
    assert run.status == "saturated", run.message
    assert max(s.peak_torque for s in run.steps) <= BOX + 1e-9
