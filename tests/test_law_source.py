"""One source for the three-link laws: the packed HZD law and the CLF-QP give the same bits interpreted and
compiled, and the packed law is the controller's numpy torque in the motor basis."""

from __future__ import annotations

import numpy as np
import pytest

from walker_mj.control import clf_qp, hzd_fast
from walker_mj.control.clf_qp import CLFQPController
from walker_mj.control.hzd import HZDController
from walker_mj.gait.gaitfile import default_gait

pytest.importorskip("numba")


@pytest.fixture(scope="module")
def gait():
    return default_gait()


def _states(vc, rng, n):
    out = []
    for s in rng.uniform(-0.05, 1.05, n):
        q = vc.q_of_s(np.array(s)) + rng.normal(scale=0.05, size=3) * np.array([0, 1, 1])
        dq = rng.normal(scale=1.0, size=3) + np.array([-1.5, 0.0, 0.0])
        out.append((*(float(v) for v in q), *(float(v) for v in dq)))
    return out


@pytest.mark.parametrize("limit", [None, 8.0])
def test_compiled_hzd_law_is_the_interpreted_one_to_the_bit(gait, rng, limit):
    """kernel.law (hzd_fast.law compiled) and hzd_fast.law interpreted on lists give the same torques and the
    same saturation counts at 200 states, before and after the impact-aware correction is armed."""
    from walker_mj.sim import compiled

    kernel = compiled._kernel()
    if kernel is None:
        pytest.skip(compiled.unavailable())
    model, vc = gait.model(), gait.vc
    ctrl = HZDController(model, vc, torque_limit=limit)
    lp, bz = hzd_fast.law_array(ctrl), hzd_fast.bezier_array(ctrl)
    lp_list, bz_list = lp.tolist(), bz.tolist()
    st_c, st_p = np.zeros(3), [0.0, 0.0, 0.0]
    xs = _states(vc, rng, 200)
    for i, x in enumerate(xs):
        if i == 100:
            q_plus, dq_plus = gait.post_impact_state()
            ctrl.on_impact(q_plus + np.array([0.0, 0.02, -0.03]), dq_plus * 1.05)
            hzd_fast.arm_law(lp, ctrl)
            hzd_fast.arm_law(lp_list, ctrl)
            assert lp[hzd_fast.LP_ARMED] == 1.0
        assert kernel.law(*x, lp, bz, st_c) == hzd_fast.law(*x, lp_list, bz_list, st_p)
    assert st_c.tolist() == st_p
    assert (st_c[1] > 0) == (limit is not None)  # with the limit the clip branch is exercised


@pytest.mark.parametrize("options", [dict(torque_limit=8.0), dict(reference="min-norm", min_normal_force=None)])
def test_compiled_clf_qp_is_the_interpreted_one_to_the_bit(gait, rng, options):
    """The CLF-QP's compiled core and clf_qp_torque interpreted give the same (u, delta, active, status, demand)
    at 150 states on the same packed arrays, with constraints binding and the relaxation active somewhere."""
    ctrl = CLFQPController(gait.model(), gait.vc, **options)
    core = clf_qp._core()
    if core is clf_qp.clf_qp_torque:
        pytest.skip("the CLF-QP core is not compiled here (WALKER_MJ_NO_JIT set)")
    xs = _states(gait.vc, rng, 150)
    q_plus, dq_plus = gait.post_impact_state()
    ctrl.on_impact(q_plus + np.array([0.0, 0.02, -0.03]), dq_plus * 1.05)
    assert ctrl.correction is not None
    active, relaxed = 0, 0
    for x in xs:
        lp, bz, cp = ctrl._layouts()
        got, want = core(x, lp, bz, cp), clf_qp.clf_qp_torque(x, lp, bz, cp)
        assert got == want
        active |= want[3]
        relaxed += want[2] > 0.0
    assert active and relaxed, (active, relaxed)  # constraints bind and the CLF condition relaxes somewhere
