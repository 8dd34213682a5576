"""The robot-generic CLF-QP's stance-foot rows (normal force, friction cone; Galloway et al. 2015): the torques of an
independent closed-form three-link QP (tests/oracle) on three_link.json, and the contact limits kept on RABBIT where
feedback linearisation breaks them."""

from __future__ import annotations

import numpy as np
import pytest

from oracle.closed_form import HZDLaw, clf_qp
from walker_mj.control.planar import PlanarHZDController
from walker_mj.gait.gaitfile import seed_hzd
from walker_mj.gait.library import resolve_gait, three_link_file
from walker_mj.robot import load_robot
from walker_mj.robot.description import RobotDescription, robots_dir

pytest.importorskip("quadprog")
from walker_mj.control.planar_clf_qp import DEFAULT_FRICTION, PlanarCLFQP  # noqa: E402


def _force(hzd, q, dq, u):
    """The stance force [N] (F_x, F_y) that input u gives at (q, dq) on the model."""
    io = hzd.io_map(q, dq)
    return hzd.model.stance_force(q, dq, io["DiB"] @ u - io["DiH"])


@pytest.mark.parametrize("limit", [None, 200.0])
def test_generic_qp_equals_the_closed_form_on_three_link(limit):
    """The 0.8 m/s library gait on three_link.json, the outputs' correction armed (s_c = 0.3) at the same perturbed
    post-impact state: at 40 states off the orbit the generic QP's torques equal the closed-form oracle's (the
    seed's model, its HZD outputs in numpy and the QP solved by enumerating its active sets; same eps, penalty,
    friction 0.8, normal force >= 0, gains, box) to 1e-6 of their size, and the contact rows bind at some of them
    (with the box of 200 N m and without one)."""
    gait = three_link_file(None, "speed-0.80")
    hzd = seed_hzd(gait, RobotDescription.from_json(robots_dir() / "three_link.json"))
    law = HZDLaw.of_gait(gait, correction_phase=0.3)
    generic = PlanarCLFQP(hzd, torque_limit=limit, kp=law.kp, kd=law.kd, correction_phase=0.3)
    assert generic.friction == DEFAULT_FRICTION == 0.8
    rng = np.random.default_rng(1)
    q0, dq0 = gait.post_impact_state()
    qp, dqp = q0 + rng.normal(0.0, 0.02, 3), dq0 + rng.normal(0.0, 0.2, 3)
    law.on_impact(qp, dqp)
    generic.on_impact(qp, dqp)
    worst = 0.0
    for s in rng.uniform(0.0, 1.0, 40):
        q = qp + (gait.q_minus - qp) * s + rng.normal(0.0, 0.03, 3)
        dq = dqp + rng.normal(0.0, 0.3, 3)
        a, b = clf_qp(law, q, dq, torque_limit=limit), generic(q, dq)
        worst = max(worst, float(np.abs(a - b).max()) / max(1.0, float(np.abs(a).max())))
    assert worst < 1e-6
    assert generic.contact_ticks > 0 and generic.infeasible_ticks == 0


@pytest.fixture(scope="module")
def rabbit():
    """RABBIT's shipped gait and a mid-step state of its orbit (s = 0.5)."""
    g = resolve_gait(load_robot("rabbit"))
    q, dq, _ = g.hzd.surface_at_phase(np.array(0.5))
    return g, q, dq * g.orbit["w"][len(g.orbit["w"]) // 2]


@pytest.mark.parametrize(
    ("joint", "offset", "broken"),
    [(1, -0.2, "friction"), (4, 0.2, "friction"), (2, -0.6, "normal"), (1, 0.6, "normal")],
)
def test_contact_rows_hold_where_feedback_linearisation_breaks_them(rabbit, joint, offset, broken):
    """A mid-step state of RABBIT's orbit with one joint offset: feedback linearisation's stance force leaves the
    friction cone (|F_x| > 0.8 F_y) or pulls on the floor (F_y < 0); the QP's input keeps F_y >= 0 and
    |F_x| <= 0.8 F_y (1e-9 relative), a contact row active, without a box."""
    g, q, dq = rabbit
    q = q.copy()
    q[joint] += offset
    F = _force(g.hzd, q, dq, PlanarHZDController(g.hzd).torque(q, dq))
    assert (F[1] < 0.0) if broken == "normal" else (F[1] > 0.0 and abs(F[0]) > DEFAULT_FRICTION * F[1])
    qp = PlanarCLFQP(g.hzd)
    Fq = _force(g.hzd, q, dq, qp(q, dq))
    tol = 1e-9 * float(np.abs(Fq).max())
    assert Fq[1] >= -tol and abs(Fq[0]) <= DEFAULT_FRICTION * Fq[1] + tol
    assert qp.contact_ticks == 1 and qp.infeasible_ticks == 0


def test_rows_off_and_inactive_rows_leave_the_qp_as_it_was(rabbit):
    """With the rows switched off the QP at the friction-breaking state is feedback linearisation (no box:
    1e-9 N m); at the orbit's own state, where no row binds, the QP with rows gives the same torques bit for bit
    as without them."""
    g, q, dq = rabbit
    off = PlanarCLFQP(g.hzd, friction=None, min_normal_force=None)
    q_bad = q.copy()
    q_bad[1] -= 0.2
    np.testing.assert_allclose(off(q_bad, dq), PlanarHZDController(g.hzd).torque(q_bad, dq), rtol=0, atol=1e-9)
    on = PlanarCLFQP(g.hzd)
    np.testing.assert_array_equal(on(q, dq), off(q, dq))
    assert on.contact_ticks == off.contact_ticks == 0


def test_stance_rows_are_the_models_stance_force(rabbit):
    """The QP's affine stance force f + G mu equals PlanarModel.stance_force at the accelerations that mu gives
    (1e-9 relative), at an off-orbit state and three output accelerations."""
    g, q, dq = rabbit
    q = q + np.array([0.0, 0.1, -0.2, 0.05, 0.1])
    qp = PlanarCLFQP(g.hzd)
    io = g.hzd.io_map(q, dq)
    Ainv = np.linalg.inv(io["LgLf"])
    f, G = qp.stance_rows(q, dq, io, Ainv)
    for mu in np.random.default_rng(2).normal(0.0, 50.0, (3, 4)):
        F = g.hzd.model.stance_force(q, dq, io["DiB"] @ (io["u0"] + Ainv @ mu) - io["DiH"])
        np.testing.assert_allclose(f + G @ mu, F, rtol=1e-9, atol=1e-9 * float(np.abs(F).max()))


def test_bad_contact_settings_are_refused(rabbit):
    g = rabbit[0]
    for kwargs, name in (({"friction": 0.0}, "friction"), ({"min_normal_force": -1.0}, "min_normal_force")):
        with pytest.raises(ValueError, match=name):
            PlanarCLFQP(g.hzd, **kwargs)
