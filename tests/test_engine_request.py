"""A walk is one request: ``engines.run(Request(...))`` hands the registered engine exactly the fields the request
sets (a runner need take only those), the gait's own gains where it names none."""

import pytest

from walker_mj import engines
from walker_mj.gait.gains import Gains
from walker_mj.exceptions import WalkerError
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.robot_gait import as_robot_gait


@pytest.fixture
def toy():
    """A registered engine whose runner takes only gains and a start, recording what it is given."""
    seen = []

    def run(gait, steps, *, gains, start=None):
        seen.append({"gait": gait, "steps": steps, "gains": gains, "start": start})
        return "walked"

    engines.register("toy_request", run)
    yield seen
    engines.ENGINES.pop("toy_request", None)


def test_a_request_gives_its_engine_the_fields_it_sets_and_the_gaits_gains(toy):
    gait = as_robot_gait(default_gait())
    start = gait.post_impact_state()
    assert engines.run(engines.Request(gait, 3.0, "toy_request")) == "walked"
    assert engines.run(engines.Request(gait, 2, "toy_request", start=start, gains=Gains(10.0, 1.0))) == "walked"
    assert toy[0] == {"gait": gait, "steps": 3, "gains": gait.default_gains, "start": None}
    assert toy[1]["gains"] == Gains(10.0, 1.0) and toy[1]["start"] is start and toy[1]["steps"] == 2
    with pytest.raises(TypeError, match="hook"):  # a field the runner does not take reaches it, and is refused
        engines.run(engines.Request(gait, 1, "toy_request", hook=lambda *a: None))


def test_a_request_for_an_unknown_engine_names_the_registered_ones():
    with pytest.raises(WalkerError, match="unknown engine 'nope'.*mujoco"):
        engines.run(engines.Request(as_robot_gait(default_gait()), 1, "nope"))
