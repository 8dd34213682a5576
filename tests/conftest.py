"""Shared fixtures: seeded random states, default model."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from oracle.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams


@pytest.fixture
def rng():
    """A seeded generator: every random test is reproducible."""
    return np.random.default_rng(20261213)


@pytest.fixture
def model():
    """The analytic model with default parameters."""
    return ThreeLinkModel(WalkerParams())


def zero_dynamics_ode(model: ThreeLinkModel, vc, dq1_start: float):
    """An independent zero dynamics of the seed's walker: the unactuated first row of the closed-form model's
    D ddq + H = B u (B's first row is zero) on the surface q = (q1, b(q1)) of the virtual constraints ``vc``,
    integrated from q1+ at ``dq1_start`` to q1- (DOP853, 1e-11): (t_end, dq1 at q1-, the dense solution)."""

    def rhs(t, y):
        q1, dq1 = y
        b, db, ddb = vc.eval_q1(np.array(q1))
        q, qp, qpp = np.r_[q1, b], np.r_[1.0, db], np.r_[0.0, ddb]
        row = model.D(q)[0]
        return [dq1, -(row @ qpp * dq1**2 + model.H(q, qp * dq1)[0]) / (row @ qp)]

    def end(t, y):
        return y[0] - vc.q1_minus

    end.terminal = True
    sol = solve_ivp(rhs, (0, 5), [vc.q1_plus, dq1_start], method="DOP853", rtol=1e-11, atol=1e-11, events=end,
                    dense_output=True)  # fmt: skip
    assert sol.t_events[0].size == 1
    return float(sol.t_events[0][0]), float(sol.y_events[0][0][1]), sol


def random_params(rng: np.random.Generator) -> WalkerParams:
    """Parameters scaled randomly by factors in [0.5, 2]."""
    base = WalkerParams().to_dict()
    return WalkerParams(**{k: v * float(rng.uniform(0.5, 2.0)) for k, v in base.items()})


def chain_robot(n_links: int, foot_radius: float = 0.0):
    """A made-up biped of the described family: legs of ``n_links`` links, uneven values, all actuated."""
    from walker_mj.robot.description import Foot, Joint, Link, RobotDescription

    leg = tuple(
        Link(f"link{k}", 2.0 + 0.7 * k, 0.5 - 0.06 * k, 0.21 - 0.02 * k, 0.05 + 0.01 * k) for k in range(n_links)
    )
    joints = tuple(
        Joint(f"joint{k}", 20.0 + 10 * k, 1e-4 * (k + 1), None if k == 0 else -2.0, None if k == 0 else 0.1)
        for k in range(n_links)
    )
    foot = Foot("arc", foot_radius) if foot_radius else Foot("point", 0.0)
    return RobotDescription(
        name=f"chain{n_links}",
        torso=Link("torso", 9.0, 0.6, 0.27, 0.9),
        leg=leg,
        joints=joints,
        foot=foot,
        gravity=9.81,
    )
