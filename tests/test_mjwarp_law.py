"""The batch's law for described robots: RABBIT's robot-generic compiled law of several MJWarp worlds in one call.

No MJWarp is needed: the law is numba's (the [fast] extra), the same for any engine.
"""

from __future__ import annotations

import numpy as np
import pytest

import walker_mj
from walker_mj.control import build_controller
from walker_mj.gait.robot_gait import as_robot_gait

pytest.importorskip("numba")

from walker_mj.sim.mjwarp_law import BatchLaw, why_not  # noqa: E402
from walker_mj.sim import mjwarp_law  # noqa: E402


@pytest.fixture(scope="module")
def rabbit():
    return walker_mj.api.load_gait("default", "rabbit")


def _states(gait, k: int) -> list[tuple]:
    """``k`` states near the gait's post-impact state, each off the orbit differently."""
    q0, dq0 = gait.post_impact_state()
    rng = np.random.default_rng(7)
    return [
        (*(q0 + 0.02 * rng.standard_normal(q0.size)), *(dq0 * (1.0 + 0.1 * rng.standard_normal(dq0.size))))
        for _ in range(k)
    ]


def test_rabbits_worlds_get_their_own_scalar_law_from_one_call(rabbit, monkeypatch):
    """Three RABBIT worlds (two gain pairs) and a world of the seed's walker (``three_link.json``, its impact-aware
    correction armed) in one evaluation: each world's torques equal its controller's own scalar law (the compiled
    robot-generic law, corrected where armed) to round-off; one compiled call per law shape."""
    ctrls = [build_controller(rabbit, rabbit.default_gains, None, None) for _ in range(3)]
    ctrls[2].kp, ctrls[2].kd = 900.0, 60.0  # another world's gains: the batch takes each world's own
    law = BatchLaw(4)
    states = dict(enumerate(_states(rabbit, 3)))
    for w, c in enumerate(ctrls):
        assert why_not(c) == "" and c.compiled is not None
        law.join(w, c)
    three = as_robot_gait(walker_mj.load_gait("default"))
    c3 = build_controller(three, three.default_gains, None, None)
    q0, dq0 = three.post_impact_state()
    c3.on_impact(q0, dq0 * 1.05)
    assert c3.corr_packed is not None
    law.join(3, c3)
    states[3] = (*(q0 + 0.01), *(dq0 * 0.9))
    calls = []
    real = mjwarp_law._compile()
    monkeypatch.setattr(mjwarp_law, "_batch", lambda *a: (calls.append(a[0].shape[0]), real(*a))[1])
    got = law.evaluate(states)
    assert calls == [3, 1]  # the three RABBIT worlds in one compiled call, the seed's walker in its own
    assert law.calls == 1
    for w, c in enumerate(ctrls):
        want = np.array(c.scalar()(*states[w]))
        assert len(got[w]) == want.size == c.n - 1
        np.testing.assert_allclose(got[w], want, rtol=1e-12, atol=1e-9 * np.abs(want).max())
    assert not np.allclose(got[0], got[1])  # the worlds' states differ: not one world's torques copied
    assert got[3] == tuple(c3.scalar()(*states[3]))  # the corrected generic law, to the bit


def test_rabbit_with_a_motor_limit_keeps_its_own_law(rabbit):
    limited = build_controller(rabbit, rabbit.default_gains, None, 30.0)
    assert "motor limit" in why_not(limited)
