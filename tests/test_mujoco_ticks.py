"""The compiled quiet ticks of the MuJoCo walk give the Python loop's records bit for bit, in every case they run."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from walker_mj.control import controller_for
import walker_mj
from walker_mj.sim import mujoco_ticks

pytestmark = pytest.mark.skipif(mujoco_ticks._module() is None, reason="numba missing: no compiled ticks")


def _walk(monkeypatch, compiled: bool, **kw):
    if compiled:
        monkeypatch.delenv("WALKER_MJ_NO_JIT", raising=False)
    else:
        monkeypatch.setenv("WALKER_MJ_NO_JIT", "1")
    calls = []
    real = mujoco_ticks.QuietTicks.advance

    def counted(self):
        t0 = self.walk.ticks
        code = real(self)
        calls.append(self.walk.ticks - t0)
        return code

    monkeypatch.setattr(mujoco_ticks.QuietTicks, "advance", counted)
    run = walker_mj.simulate(kw.pop("gait", "default"), engine="mujoco", **kw)
    return run, sum(calls)


def _same(a, b):
    """Statuses, messages, every step record, the trajectory and the info (bar the options' object) are equal."""
    assert (a.status, a.message) == (b.status, b.message)
    assert [dataclasses.asdict(s) for s in a.steps] == [dataclasses.asdict(s) for s in b.steps]
    assert a.traj.keys() == b.traj.keys()
    for k in a.traj:
        np.testing.assert_array_equal(a.traj[k], b.traj[k], err_msg=k)
    assert a.info == b.info


CASES = {
    "default": dict(steps=3),
    "torque-limit-30": dict(steps=3, torque_limit=30.0),
    "mujoco-default": dict(steps=3, settings="mujoco-default"),
    "no-trajectory": dict(steps=3, settings={"record_traj": False}),
    "speed-0.80": dict(gait="speed-0.80", steps=3),
    "rk4": dict(steps=2, settings={"integrator": "rk4", "timestep": 1e-3}),
    "rabbit": dict(robot="rabbit", steps=3),
    "rabbit-mujoco-default": dict(robot="rabbit", steps=2, settings="mujoco-default"),
    "rabbit-no-trajectory": dict(robot="rabbit", steps=2, settings={"record_traj": False}),
    "rabbit-rk4": dict(robot="rabbit", steps=2, settings={"integrator": "rk4", "timestep": 1e-3}),
    "rabbit-torque-limit-25": dict(robot="rabbit", steps=3, torque_limit=25.0),
    # issue 29: the stance foot off the floor 7-10 ms per step (the 'bouncing' status reads the compiled ticks'
    # time off the floor and bounces: they must be the loop's)
    "bouncing": dict(gait="speed-1.00", steps=6, settings={"solref": (0.001, 1.0)}),
}


@pytest.mark.parametrize("name", list(CASES))
def test_compiled_ticks_equal_the_python_loop(monkeypatch, name):
    """Records, trajectory and info of a MuJoCo walk are identical with and without the compiled quiet ticks."""
    py, n_py = _walk(monkeypatch, False, **CASES[name])
    fast, n_fast = _walk(monkeypatch, True, **CASES[name])
    _same(py, fast)
    assert n_py == 0 and n_fast > 0.8 * fast.info["ticks"], (n_py, n_fast, fast.info["ticks"])


@pytest.mark.parametrize(
    "kw, status",
    [
        ({"settings": {"torso_limit": 0.2}}, "fell"),
        ({"settings": {"t_max_step": 0.5}}, "no_impact"),
        ({"torque_limit": 3.0}, "scuffed"),
    ],
)
def test_compiled_ticks_hand_an_early_end_to_the_loop(monkeypatch, kw, status):
    """A walk that ends mid-step (torso past its limit at 0.68 s, no impact in 0.5 s, a 3 N m scuff at 0.2 s) ends
    with the Python loop's status and message, at the same tick."""
    py, _ = _walk(monkeypatch, False, steps=3, **kw)
    fast, n_fast = _walk(monkeypatch, True, steps=3, **kw)
    assert py.status == status and py.info["ticks"] > 100, py.message
    _same(py, fast)
    assert n_fast > 100


@pytest.mark.parametrize(
    "kw, status",
    [({"settings": {"torso_limit": 0.17}}, "fell"), ({"settings": {"t_max_step": 0.3}}, "no_impact")],
)
def test_rabbit_compiled_ticks_hand_an_early_end_to_the_loop(monkeypatch, kw, status):
    """RABBIT's walk ending mid-step (its torso leans 0.153-0.179 rad: past a 0.17 rad limit at 0.054 s; no impact in
    0.3 s) ends with the Python loop's status and message, at the same tick, after compiled ticks."""
    py, _ = _walk(monkeypatch, False, robot="rabbit", steps=2, **kw)
    fast, n_fast = _walk(monkeypatch, True, robot="rabbit", steps=2, **kw)
    assert py.status == status and py.info["ticks"] > 50, py.message
    _same(py, fast)
    assert n_fast > 50


def test_rabbit_compiled_ticks_refuse_what_they_do_not_run():
    """Another controller keeps a described robot's walk in Python, saying why; a torque limit does not."""
    from walker_mj.control.planar import PlanarHZDController
    from walker_mj.gait.library import resolve_gait
    from walker_mj.robot import load_robot
    from walker_mj.sim.mujoco_robot import RobotWalker

    g = resolve_gait(load_robot("rabbit"))
    layout = RobotWalker(g.robot).layout
    assert mujoco_ticks.planar_why_not(PlanarHZDController(g.hzd), layout) == ""
    assert mujoco_ticks.planar_why_not(PlanarHZDController(g.hzd, torque_limit=50.0), layout) == ""
    assert "robot-generic HZD law only" in mujoco_ticks.planar_why_not(object(), layout)


def test_compiled_ticks_hand_a_reset_to_the_loop(monkeypatch):
    """A MuJoCo reset inside a compiled tick (absurd impratio) ends the walk ``diverged`` as the loop does."""
    settings = {"impratio": 1e300}
    py, _ = _walk(monkeypatch, False, steps=2, settings=settings)
    fast, _ = _walk(monkeypatch, True, steps=2, settings=settings)
    assert py.status == "diverged", py.message
    _same(py, fast)


def test_no_compiled_ticks_with_a_hook():
    """A walk with a perturbation hook runs every tick in Python (the hook sees each one)."""
    from walker_mj.sim.mujoco_robot import RobotWalker
    from walker_mj.sim.mujoco_sim import run_mujoco

    g = walker_mj.api.load_gait("default", None)  # the seed's walker on its description
    seen = []
    run = run_mujoco(
        RobotWalker(g.plant),
        controller_for(g, g.default_gains),
        *g.post_impact_state(),
        2,
        hook=lambda w, n, s: seen.append(s),
    )
    assert run.status == "ok" and len(seen) == run.info["ticks"] and all(math.isfinite(s) for s in seen)


@pytest.mark.parametrize("robot", [None, "rabbit"])
def test_the_loop_takes_only_the_events(monkeypatch, robot):
    """The loop acts only at events: at most four ticks a step are its own (the first contact, the impact, the
    switch, the impulse window's close; arming runs compiled).  The 10 ms impulse window after each switch (50
    physics steps at 0.2 ms from the first contact, a few of them the impact's) runs compiled: of its physics steps
    the loop takes at most those of two control periods per step (the switch's tick, the rest of which is in the
    window, and the tick in which it closes), where alone it takes them all; the records are the loop's."""
    from walker_mj.walk import loop

    seen = []
    real = loop.ContactWalk._impulse_window

    def counted(self):
        seen.append(self.p.time)
        real(self)

    monkeypatch.setattr(loop.ContactWalk, "_impulse_window", counted)
    py, _ = _walk(monkeypatch, False, robot=robot, steps=3)
    n_py = len(seen)
    seen.clear()
    fast, n_fast = _walk(monkeypatch, True, robot=robot, steps=3)
    _same(py, fast)
    assert fast.info["ticks"] - n_fast <= 4 * len(fast.steps), (fast.info["ticks"], n_fast)
    window = round(fast.info["options"]["impulse_window"] / fast.info["timestep"])
    assert n_py >= len(py.steps) * window // 2, n_py  # the window counts from the first contact, the impact first
    assert len(seen) <= 2 * fast.info["substeps"] * len(fast.steps), (len(seen), fast.info["substeps"])
    assert all(np.linalg.norm(s.impulse) > 0.0 for s in fast.steps)
