"""The one walking loop: engines are adapters behind ContactPlant, registered by name, walked by one loop."""

from __future__ import annotations

import json

import numpy as np
import pytest

import walker_mj
from walker_mj import engines
from walker_mj.cli.main import main as cli_main
from walker_mj.sim.contact import Feet, Rewinder, step_releasing
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.walk import plant


class ToyFeet(plant.Feet):
    """The seam's foot queries, forwarded one by one (nothing else of MuJoCo's reaches the loop)."""

    def __init__(self, walker):
        self._f = Feet(walker)

    time = property(lambda self: self._f.time)

    def normal_force(self, leg):
        return self._f.normal_force(leg)

    def off_floor(self, leg):
        return self._f.off_floor(leg)

    def force(self, leg):
        return self._f.force(leg)

    def rolling_x(self, leg):
        return self._f.rolling_x(leg)

    def bottom(self, leg):
        return self._f.bottom(leg)

    def normal_velocity(self, leg):
        return self._f.normal_velocity(leg)

    def enable(self, leg, on):
        self._f.enable(leg, on)


class ToyPlant(plant.ContactPlant):
    """A test engine: the robot's MJCF walker stepped through its own adapter code, not MujocoPlant."""

    engine, label = "toy", "Toy"

    def __init__(self, gait):
        import mujoco

        self._mj = mujoco
        w = RobotWalker(gait.plant)
        super().__init__(w, ToyFeet(w), w.r, w.foot_radius, float(w.model.opt.timestep), w.substeps, w.layout)
        self.rew = Rewinder(w.model, w.data)

    def start(self, q0, dq0):
        self._mj.mj_resetData(self.walker.model, self.walker.data)
        self.feet.enable(0, True)
        self.feet.enable(1, False)
        self.walker.set_resting_state(q0, dq0)

    def qpos(self):
        return self.walker.data.qpos.tolist()

    def qvel(self):
        return self.walker.data.qvel.tolist()

    def seed_state(self, stance):
        return self.walker.seed_state(stance)

    def set_motors(self, tau0, tau1):
        self.walker.data.ctrl[:] = (tau0, tau1)

    def step(self, n=1):
        for _ in range(n):
            self._mj.mj_step(self.walker.model, self.walker.data)

    def step_watching(self, new_leg, old_leg, release):
        return step_releasing(self.feet._f, self.rew, new_leg, old_leg, release)


@pytest.fixture
def toy_engine():
    engines.register("toy", engines.contact_engine(lambda gait, settings: ToyPlant(gait)), doc="a test engine")
    yield "toy"
    engines.ENGINES.pop("toy", None)


def test_toy_engine_walks_through_the_front_door(toy_engine):
    """A registered toy adapter walks through walker_mj.simulate and gives MuJoCo's own records: periods to 1e-12, dq-
    to 1e-10 (the toy's own reset and feet code: round-off that the contacts grow, measured 9e-12 over 3 steps)."""
    toy = walker_mj.simulate("default", engine=toy_engine, steps=3)
    ref = walker_mj.simulate("default", engine="mujoco", steps=3)
    assert toy.engine == "toy" and toy.status == ref.status == "ok"
    for a, b in zip(toy.steps, ref.steps, strict=True):
        assert abs(a.period - b.period) < 1e-12
        np.testing.assert_allclose(a.dq_minus, b.dq_minus, rtol=0, atol=1e-10)


def test_toy_engine_walks_through_the_cli(toy_engine, tmp_path):
    """The command line takes a registered engine by name without any change to it."""
    out = tmp_path / "toy.json"
    assert (
        cli_main(["simulate", "--engine", toy_engine, "--steps", "2", "--no-plots", "--quiet", "--out", str(out)]) == 0
    )
    data = json.loads(out.read_text())
    assert data["engine"] == "toy" and len(data["steps"]) == 2


def test_unknown_engine_names_the_registry():
    """An unknown engine is refused with the registered names."""
    with pytest.raises(walker_mj.WalkerError, match="choose from ideal, mujoco, drake"):
        walker_mj.simulate("default", engine="bullet", steps=1)
