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
