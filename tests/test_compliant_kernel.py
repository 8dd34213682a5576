"""The compliant plant's compiled physics steps (walker_mj.sim.compliant_kernel) against its numpy path: the same
accelerations and contact forces to rounding at pressed states (one and two contacts, both cones, noslip), and
the same walk records to rounding (not bit for bit: LAPACK's and the kernel's eliminations round differently)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from walker_mj.control import controller_for
import walker_mj
from walker_mj.sim import compliant_plant
from walker_mj.sim.compliant_plant import from_walker
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_settings import resolve
from walker_mj.control.flat_law import LI_CORR

pytestmark = pytest.mark.skipif(compliant_plant.kernel() is None, reason="numba is not installed")

REL = 1e-9
"""Relative agreement of the two paths (measured: about 1e-13 on single evaluations, 1e-12 on records)."""


@pytest.fixture(scope="module")
def gait():
    """The seed's default gait on the generic stack (its description's generated MJCF, the generic model)."""
    return as_robot_gait(walker_mj.load_gait("default"))


def kernel_accel(p, x, v):
    k = p.kernel
    acc, forces = np.empty(len(x)), np.zeros((2, 2))
    p.on_flags[:] = p.on
    assert k.accel(np.array(x), np.array(v), p.qfrc, p.on_flags, p.geo, p.sc, p.warm_sets, acc, forces, p.ws)
    return acc, forces


def pressed_states(p, rng, n, both):
    """Random states with leg 0's sphere pressed into the floor by up to 2 mm (``both``: leg 1's too, its joint
    angles leg 0's)."""
    nv, N = len(p.x), p.legs.N
    for _ in range(n):
        x, v = rng.normal(size=nv) * 0.2, rng.normal(size=nv)
        if both:
            x[3 + N : 3 + 2 * N] = x[3 : 3 + N]
        x[1] -= p.legs.sphere(x, 0)[1] - p.legs.rho + rng.uniform(0.0, 2e-3)
        yield x, v


@pytest.mark.parametrize(
    "cone, impratio, noslip", [("pyramidal", 1.0, 0), ("elliptic", 3.0, 0), ("pyramidal", 2.0, 4), ("elliptic", 1.0, 4)]
)
@pytest.mark.parametrize("robot", [None, "rabbit"])
def test_compiled_acceleration_is_the_numpy_paths(gait, robot, cone, impratio, noslip):
    st = resolve("matched", cone=cone, impratio=impratio, noslip_iterations=noslip, solref=(0.005, 1.0))
    w = RobotWalker(gait.plant if robot is None else walker_mj.load_robot(robot), st)
    p = from_walker(w, discrete=True)
    assert p.kernel is not None
    rng = np.random.default_rng(11)
    p.qfrc[3:] = rng.normal(size=len(p.x) - 3) * 5.0
    touched = 0
    for both in (False, True):
        p.on = [True, both]
        for x, v in pressed_states(p, rng, 4, both):
            ref_acc, ref_f = p.accel(x, v)
            acc, forces = kernel_accel(p, x, v)
            touched += int(ref_f[0, 1] > 0) + int(ref_f[1, 1] > 0)
            assert np.abs(acc - ref_acc).max() <= REL * (1.0 + np.abs(ref_acc).max())
            assert np.abs(forces - ref_f).max() <= REL * (1.0 + np.abs(ref_f).max())
    assert touched >= 9  # the states do load the feet, both of them in some


def plain(robot, torque_limit=None):
    """(the robot's default gait, its HZD law on plain outputs: the seed's walker's default corrects the impact,
    s_c = 0.2, RABBIT's does not; the corrected law's ticks: test_corrected_ticks_are_the_loops)."""
    g = walker_mj.api.load_gait("default", robot)
    return g, controller_for(g, g.default_gains, torque_limit=torque_limit, correction_phase=None)


def walk_pair(monkeypatch, engine, steps, settings, robot=None):
    run = walker_mj.simulate("default", engine=engine, steps=steps, settings=settings, robot=robot)
    with monkeypatch.context() as m:
        m.setattr(compliant_plant, "kernel", lambda: None)
        ref = walker_mj.simulate("default", engine=engine, steps=steps, settings=settings, robot=robot)
    assert (
        run.info["compliant"]["physics_steps"] == "compiled (numba)"
        and ref.info["compliant"]["physics_steps"] == "numpy"
    )
    return run, ref


def assert_same_records(run, ref):
    assert run.status == ref.status
    assert len(run.steps) == len(ref.steps) > 0
    for a, b in zip(run.steps, ref.steps, strict=True):
        for name in ("t_touchdown", "period", "step_length", "dq1_minus", "peak_normal_force", "impact_duration"):
            assert getattr(a, name) == pytest.approx(getattr(b, name), rel=REL, abs=1e-12), name
        assert np.allclose(a.q_minus, b.q_minus, rtol=REL, atol=1e-12)
        assert np.allclose(a.impulse, b.impulse, rtol=REL, atol=1e-10)


def assert_same_walk(fast, slow, n_steps=2):
    """The compiled ticks' walk is the loop's own ticks' to rounding: the same status, message, events and trajectory
    length, every record and sample within REL (the compiled ticks run the flat law of
    walker_mj.sim.planar_compiled._flat_law, the loop's ticks the controller's law: equal to about 1e-13)."""
    assert (fast.status, fast.message) == (slow.status, slow.message) and len(fast.steps) == len(slow.steps) == n_steps
    for a, b in zip(fast.steps, slow.steps, strict=True):
        da, db = a.to_dict(), b.to_dict()
        assert da.keys() == db.keys()
        for name, va in da.items():
            if isinstance(va, (float, list)):
                assert np.allclose(va, db[name], rtol=REL, atol=1e-12), name
            else:
                assert va == db[name], name
    assert fast.traj.keys() == slow.traj.keys() and len(fast.traj["t"]) > 100
    assert all(np.allclose(fast.traj[k], slow.traj[k], rtol=REL, atol=1e-9) for k in fast.traj)


def test_discrete_walk_records_are_the_numpy_paths(monkeypatch):
    st = resolve("matched", solref=(0.01, 1.0))
    assert_same_records(*walk_pair(monkeypatch, "compliant_discrete", 2, st))


def test_continuous_walk_records_are_the_numpy_paths(monkeypatch):
    st = resolve("matched", solref=(0.02, 1.0))  # a soft contact: few fine steps, a short numpy walk
    assert_same_records(*walk_pair(monkeypatch, "compliant", 1, st))


@pytest.mark.slow
def test_rabbit_discrete_walk_records_are_the_numpy_paths(monkeypatch):
    st = resolve("matched", solref=(0.005, 1.0))
    assert_same_records(*walk_pair(monkeypatch, "compliant_discrete", 2, st, walker_mj.load_robot("rabbit")))


@pytest.mark.parametrize(
    "engine, preset, changes, robot",
    [
        ("compliant_discrete", "matched", {}, None),
        ("compliant_discrete", "mujoco-default", {}, None),
        ("compliant", "matched", {"solref": (0.02, 1.0)}, None),
        ("compliant_discrete", "matched", {"solref": (0.005, 1.0)}, "rabbit"),
        ("compliant_discrete", "matched", {"solref": (0.005, 1.0), "torque_limit": 25.0}, "rabbit"),  # it binds
    ],
)
def test_compiled_quiet_ticks_are_the_loops(monkeypatch, engine, preset, changes, robot):
    """The accelerator (walker_mj.sim.compliant_ticks; RABBIT's: CompliantPlanarTicks, with and without a motor
    limit that binds) changes only the time per tick: the records, trajectory samples, statuses and messages are the
    loop's own ticks' (the same compiled physics under both; the law's rounding: assert_same_walk)."""
    from walker_mj.sim import compliant_ticks

    st = resolve(preset, **changes)
    g, ctrl = plain(walker_mj.load_robot(robot) if robot else None, changes.get("torque_limit"))
    ticks = []
    accelerator = compliant_ticks.accelerator
    with monkeypatch.context() as m:
        m.setattr(compliant_ticks, "accelerator", lambda walk: ticks.append(accelerator(walk)) or ticks[-1])
        fast = walker_mj.simulate(g, engine=engine, steps=2, settings=st, controller=ctrl)
    assert ticks and ticks[0] is not None  # the compiled ticks did run
    with monkeypatch.context() as m:
        m.setattr(compliant_ticks, "accelerator", lambda walk: None)
        slow = walker_mj.simulate(g, engine=engine, steps=2, settings=st, controller=ctrl)
    assert_same_walk(fast, slow)
    if "torque_limit" in changes:  # the limit binds (the saturated ticks counted by the compiled law are the loop's)
        assert fast.info["saturation"]["ticks"] == slow.info["saturation"]["ticks"] > 0


@pytest.mark.parametrize("engine", ["compliant_discrete", "compliant"])
def test_corrected_ticks_are_the_loops(monkeypatch, engine):
    """The seed's walker under its default law (the impact-aware correction armed at each step until s_c = 0.2): the
    compiled ticks run the flat law with the correction armed (walker_mj.sim.planar_compiled.arm_correction) and the
    records, trajectory, statuses and messages are the loop's own ticks' (assert_same_walk); the loop's Python ticks
    are only those holding an event."""
    from walker_mj.sim import compliant_ticks
    from walker_mj.walk import loop

    st = resolve("matched", solref=(0.01, 1.0))
    armed, calls = [], []
    advance, tick = compliant_ticks.CompliantPlanarTicks.advance, loop.ContactWalk.tick
    with monkeypatch.context() as m:
        m.setattr(
            compliant_ticks.CompliantPlanarTicks,
            "advance",
            lambda s: (advance(s), armed.append(s.law[0][s.law[1][LI_CORR]]))[0],
        )
        m.setattr(loop.ContactWalk, "tick", lambda self, motors=None: calls.append(1) or tick(self, motors))
        fast = walker_mj.simulate("default", engine=engine, steps=2, settings=st)
    assert sum(armed) > 0  # the compiled ticks ran with the correction armed (past s_c it is the plain law)
    assert len(calls) <= 2 * 2 + 1, len(calls)
    with monkeypatch.context() as m:
        m.setattr(compliant_ticks, "accelerator", lambda walk: None)
        slow = walker_mj.simulate("default", engine=engine, steps=2, settings=st)
    assert_same_walk(fast, slow)


@pytest.mark.parametrize("solref", [(0.01, 1.0), (0.02, 1.0)])
def test_spanned_control_periods_keep_the_continuous_walk(monkeypatch, solref):
    """The continuous mode's settled control periods spanned by a few RK4 steps (compliant_plant.SETTLED_SPEED)
    walk as stepping each timestep: per-step period, dq1- and step length within 0.1 %, the same status."""
    st = resolve("matched", solref=solref)
    span = walker_mj.simulate("default", engine="compliant", steps=3, settings=st)
    monkeypatch.setattr(compliant_plant, "SETTLED_SPEED", -1.0)  # never settled: every timestep its own steps
    each = walker_mj.simulate("default", engine="compliant", steps=3, settings=st)
    assert span.status == each.status and len(span.steps) == len(each.steps) == 3
    for a, b in zip(span.steps, each.steps, strict=True):
        for name in ("period", "dq1_minus", "step_length"):
            assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-5), name  # measured: 2e-7 at most
    assert span.info["compliant"]["mode"].startswith("continuous (RK4: ")


def test_a_settled_stance_spans_the_control_period_and_an_impact_does_not(gait):
    """On the numpy path: a control period of a foot resting in the floor takes rk4_steps(substeps) RK4 steps
    (fewer evaluations than one RK4 step per timestep), one whose foot is driven into the floor at 0.5 m/s takes
    fine_steps per timestep; both end at the same time on the timestep grid."""
    p = from_walker(RobotWalker(gait.plant, resolve("matched", solref=(0.02, 1.0))), False, False)
    n = p.substeps
    assert p.rk4_steps(n) < n * p.fine_steps
    calls = []
    accel = p.accel
    p.accel = lambda x, v: calls.append(1) or accel(x, v)
    x, _ = next(pressed_states(p, np.random.default_rng(3), 1, False))
    for vz, evals in ((0.0, 4 * p.rk4_steps(n)), (-0.5, 4 * n * p.fine_steps)):
        p.x, p.v, p.t, p.on = x.copy(), np.zeros(len(x)), 0.0, [True, False]  # leg 0 up to 2 mm in the floor
        p.v[1] = vz
        assert p.settled() == (vz == 0.0)
        calls.clear()
        p.step(n)
        assert len(calls) == evals and p.t == pytest.approx(n * p.dt, rel=1e-12)


@pytest.mark.parametrize("robot", [None, "rabbit"])
def test_the_loop_ticks_in_python_only_at_events(monkeypatch, robot):
    """With the compiled ticks the loop's own (Python) ticks are those holding an event -- the first contact and the
    switch, two per step, and the last step's impulse window closing (arming and the other windows' close run
    compiled); a 10 ms contact's impact alone spans 10 control periods, which run compiled (as do the quiet ones:
    hundreds per step)."""
    from walker_mj.walk import loop

    calls = []
    tick = loop.ContactWalk.tick
    monkeypatch.setattr(loop.ContactWalk, "tick", lambda self, motors=None: calls.append(1) or tick(self, motors))
    st = resolve("matched", solref=(0.01, 1.0))
    g, ctrl = plain(walker_mj.load_robot(robot) if robot else None)
    run = walker_mj.simulate(g, engine="compliant_discrete", steps=3, settings=st, controller=ctrl)
    assert len(run.steps) == 3 and min(s.impact_duration for s in run.steps) > 8e-3  # 8+ control periods each
    assert len(calls) <= 2 * 3 + 1, len(calls)


@pytest.mark.parametrize(
    "changes", [{"impact_torque": "hold"}, {"impact_torque": "old"}, {"release_at_contact": False}]
)
def test_loop_options_keep_the_compiled_ticks_the_loops(monkeypatch, gait, changes):
    """Under the loop's other impact policies (a held or the law's torque during the impact: its ticks stay the
    loop's; the old stance foot kept: both feet in the compiled impact) the records are the loop's (assert_same_walk)."""
    import dataclasses

    from walker_mj.sim import compliant_ticks
    from walker_mj.walk.loop import walk
    from walker_mj.walk.rules import WalkOptions

    def one():
        walker = RobotWalker(gait.plant, resolve("matched", solref=(0.01, 1.0)))
        ctrl = controller_for(gait, gait.default_gains, correction_phase=None)  # plain outputs: the compiled ticks run
        q0, dq0 = gait.post_impact_state()
        return walk(from_walker(walker, True), ctrl, q0, dq0, 2, dataclasses.replace(WalkOptions(), **changes))

    fast = one()
    with monkeypatch.context() as m:
        m.setattr(compliant_ticks, "accelerator", lambda walk: None)
        slow = one()
    assert_same_walk(fast, slow)


_FRESH = """
import numpy as np
from numba import njit
from walker_mj.control import flat_law as pc

@njit(_nrt=False)
def maps(x, rows, Ainv, offset, q, dq, T, u, tau, stats):
    pc.layout_state(x, x, rows, Ainv, offset, q, dq)
    pc.saturate(T, T, 0.5, u, stats)
    pc.layout_motors(T, u, rows, tau)

x, Ainv, T = np.arange(5.0), np.array([[1.0, 2.0], [0.0, 1.0]]), np.eye(2)
q, dq, u, tau, stats = np.zeros(2), np.zeros(2), np.array([2.0, -3.0]), np.zeros(2), np.zeros(3)
maps(x, np.array([1, 0]), Ainv, np.array([0.1, -0.2]), q, dq, T, u, tau, stats)
print(q.tolist(), tau.tolist(), stats[1])
"""


def test_the_shared_helpers_compile_under_a_caller_without_reference_counting(tmp_path):
    """The compliant ticks are compiled without numba's reference counting and call planar_compiled's layout and
    motor maps, which allocate: in a fresh process with an empty cache they compile under such a caller and map as
    the layout does (q = Ainv (pitch, stance-first joints) + offset mapped; torques clipped to 0.5 and reordered).
    Before, a fresh cache's first compliant walk failed to compile."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", _FRESH], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    # y = (x[2] + 0.1, x[4] - 0.2) = (2.1, 3.8); q = Ainv y; tau = clip(u) reordered by rows (1, 0)
    assert out.stdout.split() == ["[9.7,", "3.8]", "[-0.5,", "0.5]", "1.0"]
