"""Shared fixtures: seeded random states, default model."""

import numpy as np
import pytest

from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams


@pytest.fixture
def rng():
    """A seeded generator: every random test is reproducible."""
    return np.random.default_rng(20261213)


@pytest.fixture
def model():
    """The analytic model with default parameters."""
    return ThreeLinkModel(WalkerParams())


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
