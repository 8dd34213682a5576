"""The fast ideal engines (compiled kernel; scalar closed form on Fortran DOP853) against the solve_ivp reference."""

from pathlib import Path

import numpy as np
import pytest

from walker_mj.control.base import Controller
from walker_mj.control.hzd import HZDController
from walker_mj.gait.gaitfile import default_gait, seed_gait
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.sim.ideal import scalar_law, simulate_ideal
from walker_mj.sim.scalar_plant import ScalarPlant
from conftest import random_params


def test_scalar_plant_matches_the_numpy_model(rng):
    """Scalar accelerations, ground force and guard geometry equal the numpy model to 1e-12 relative."""
    for _ in range(20):
        model = ThreeLinkModel(random_params(rng))
        plant = ScalarPlant(model)
        q, dq, u = rng.normal(size=3), 3 * rng.normal(size=3), 20 * rng.normal(size=2)
        ddq = model.accel(q, dq, u)
        np.testing.assert_allclose(plant.accel(*q, *dq, *u), ddq, rtol=1e-12, atol=1e-12 * np.max(np.abs(ddq)))
        F = model.stance_force(q, dq, ddq)
        np.testing.assert_allclose(plant.stance_force(*q, *dq, *ddq), F, rtol=1e-12, atol=1e-10)
        foot = model.swing_foot(q)
        assert plant.foot_height(q[0], q[1]) == pytest.approx(foot[1], abs=1e-14)
        assert plant.foot_ahead(q[0], q[1]) == pytest.approx(foot[0], abs=1e-14)
        vy = model.point_velocity("swing_foot", q, dq)[1]
        assert plant.foot_height_rate(q[0], q[1], dq[0], dq[1]) == pytest.approx(vy, abs=1e-13)
        vx = model.point_velocity("swing_foot", q, dq)[0]
        assert plant.foot_ahead_rate(q[0], q[1], dq[0], dq[1]) == pytest.approx(vx, abs=1e-13)
        assert plant.hip_height(q[0]) == pytest.approx(model.hip(q)[1], abs=1e-14)


def test_scalar_law_equals_the_controller_torque(rng):
    """The law the engine integrates gives the controller's own torques (the one packed law: to the bit)."""
    g = default_gait()
    ctrl = HZDController(ThreeLinkModel(g.params), g.vc, torque_limit=40.0)
    law = scalar_law(ctrl)
    q0, dq0 = g.post_impact_state()
    for _ in range(20):
        q, dq = q0 + 0.05 * rng.normal(size=3), dq0 + 0.3 * rng.normal(size=3)
        assert law(*q, *dq) == tuple(ctrl.torque(q, dq).tolist())


FAST = ("compiled", "dop853")


@pytest.fixture(scope="module")
def reference_runs():
    out = {}
    for name in ("default", "seed"):
        g = default_gait() if name == "default" else seed_gait()
        model = ThreeLinkModel(g.params)
        q0, dq0 = g.post_impact_state()
        out[name] = (g, simulate_ideal(model, HZDController(model, g.vc), q0, dq0, 3, method="solve_ivp"))
    return out


@pytest.fixture(scope="module", params=[(gait, m) for gait in ("default", "seed") for m in FAST])
def both_runs(request, reference_runs):
    name, method = request.param
    g, ref = reference_runs[name]
    model = ThreeLinkModel(g.params)
    q0, dq0 = g.post_impact_state()
    run = simulate_ideal(model, HZDController(model, g.vc), q0, dq0, 3, method=method)
    assert run.info["method"] == method
    return run, ref


def test_same_per_step_figures_as_the_reference(both_runs):
    """Touchdown times, pre-impact states, lengths and impulses agree with solve_ivp to 1e-8; peaks to 1e-6."""
    fast, ref = both_runs
    assert fast.status == ref.status == "ok" and fast.n_steps == ref.n_steps == 3
    for a, b in zip(fast.steps, ref.steps):
        assert a.t_touchdown == pytest.approx(b.t_touchdown, abs=1e-9)
        np.testing.assert_allclose(a.q_minus, b.q_minus, atol=1e-9)
        np.testing.assert_allclose(a.dq_minus, b.dq_minus, atol=2e-9)
        np.testing.assert_allclose(a.impulse, b.impulse, atol=1e-8)
        assert a.step_length == pytest.approx(b.step_length, abs=1e-9)
        assert a.peak_torque == pytest.approx(b.peak_torque, rel=1e-6)
        assert a.peak_normal_force == pytest.approx(b.peak_normal_force, rel=1e-6)


def test_same_sampled_trajectory_as_the_reference(both_runs):
    """The sampled trajectories (same grid) agree to 1e-8 rad and 1e-7 rad/s."""
    fast, ref = both_runs
    np.testing.assert_allclose(fast.traj["t"], ref.traj["t"], atol=1e-9)
    np.testing.assert_allclose(fast.traj["q"], ref.traj["q"], atol=1e-8)
    np.testing.assert_allclose(fast.traj["dq"], ref.traj["dq"], atol=1e-7)


class _Counting(Controller):
    """An HZD law that counts on_impact calls and checks the state it is given is post-impact."""

    def __init__(self, inner, model):
        self.inner, self.model_, self.calls = inner, model, []

    def torque(self, q, dq):
        return self.inner.torque(q, dq)

    def on_impact(self, q_plus, dq_plus):
        self.calls.append((np.array(q_plus), np.array(dq_plus)))


def test_on_impact_is_called_after_every_impact():
    """The run's start and every impact call on_impact once, with the (relabelled) post-impact state."""
    g = default_gait()
    model = ThreeLinkModel(g.params)
    ctrl = _Counting(HZDController(model, g.vc), model)
    q0, dq0 = g.post_impact_state()
    run = simulate_ideal(model, ctrl, q0, dq0, 3, rtol=1e-8, atol=1e-8)
    assert run.status == "ok" and len(ctrl.calls) == 1 + 3
    np.testing.assert_array_equal(ctrl.calls[0][0], q0)
    np.testing.assert_array_equal(ctrl.calls[0][1], dq0)
    for st, (qp, dqp) in zip(run.steps, ctrl.calls[1:]):
        q_exp, dq_exp, _ = model.impact(np.array(st.q_minus), np.array(st.dq_minus))
        np.testing.assert_allclose(qp, q_exp, atol=1e-14)
        np.testing.assert_allclose(dqp, dq_exp, atol=1e-12)


@pytest.mark.parametrize("method", FAST)
def test_mismatched_plant_runs_the_controller_model(method):
    """With a heavier plant than the controller's model the fast path still agrees with the reference (1e-8)."""
    g = default_gait()
    plant = ThreeLinkModel(WalkerParams(m_torso=11.0))
    ctrl = HZDController(ThreeLinkModel(g.params), g.vc)
    q0, dq0 = g.post_impact_state()
    a = simulate_ideal(plant, ctrl, q0, dq0, 2, method=method)
    b = simulate_ideal(plant, ctrl, q0, dq0, 2, method="solve_ivp")
    assert a.status == b.status and a.n_steps == b.n_steps
    for sa, sb in zip(a.steps, b.steps):
        np.testing.assert_allclose(sa.dq_minus, sb.dq_minus, atol=1e-8)


def test_plain_function_controller_gives_the_same_walk():
    """A plain (q, dq) -> u function walks the Controller's step (1e-9) on the Fortran path; 'compiled' refuses it."""
    g = default_gait()
    model = ThreeLinkModel(g.params)
    ctrl = HZDController(model, g.vc)
    q0, dq0 = g.post_impact_state()
    a = simulate_ideal(model, lambda q, dq: ctrl.torque(q, dq), q0, dq0, 1, rtol=1e-8, atol=1e-8)
    b = simulate_ideal(model, ctrl, q0, dq0, 1, rtol=1e-8, atol=1e-8)
    assert a.status == b.status == "ok"
    assert (a.info["method"], b.info["method"]) == ("dop853", "compiled")
    np.testing.assert_allclose(a.steps[0].dq_minus, b.steps[0].dq_minus, atol=1e-9)
    with pytest.raises(ValueError, match="HZD law only"):
        simulate_ideal(model, lambda q, dq: ctrl.torque(q, dq), q0, dq0, 1, method="compiled")


@pytest.mark.parametrize("method", FAST)
@pytest.mark.parametrize("speed", [0.4, 0.6])
def test_off_manifold_start_gets_the_reference_status(speed, method):
    """Perturbed starts of library gaits end with the reference's status (fell / lost_contact) and message."""
    from walker_mj.gait.library import nearest_gait

    g = nearest_gait(speed)
    model = ThreeLinkModel(g.params)
    q0, dq0 = g.post_impact_state()
    dq = dq0 + np.array([0.1, -0.3, 0.2])
    a, b = (
        simulate_ideal(model, HZDController(model, g.vc), q0, dq, 2, sample_dt=5e-3, method=m)
        for m in (method, "solve_ivp")
    )
    assert a.status == b.status != "ok"
    assert a.message.split(" at t=")[0] == b.message.split(" at t=")[0]


def _pair(g, ctrl_kw=None, steps=3, **kw):
    """The compiled and the solve_ivp run of gait g (same controller settings)."""
    model = ThreeLinkModel(g.params)
    q0, dq0 = g.post_impact_state()
    ctrls = [HZDController(model, g.vc, **(ctrl_kw or {})) for _ in range(2)]
    runs = [simulate_ideal(model, c, q0, dq0, steps, method=m, **kw) for c, m in zip(ctrls, ("compiled", "solve_ivp"))]
    return runs, ctrls


def test_compiled_kernel_saturates_like_the_controller():
    """With a 25 N m motor limit the compiled walk equals the reference (1e-8) and peaks at the same demand (1e-4)."""
    (a, b), (ca, cb) = _pair(default_gait(), {"torque_limit": 25.0})
    assert a.status == b.status and a.n_steps == b.n_steps >= 1
    for sa, sb in zip(a.steps, b.steps):
        np.testing.assert_allclose(sa.dq_minus, sb.dq_minus, atol=1e-8)
        assert sa.peak_motor_torque == pytest.approx(sb.peak_motor_torque, rel=1e-6)
        assert sa.peak_motor_torque <= 25.0 + 1e-9
    assert ca.n_saturated > 0 and cb.n_saturated > 0
    # the demand peak is a max over every law evaluation, trial stages and the event search included, on a steep
    # post-impact spike (about 1057 N m): the two paths' libm and search iterates move it by 9e-6 relative on an
    # AMD EPYC (within 1e-6 on the Intel Xeon of earlier sessions), while the walk itself agrees to 1e-8
    assert ca.demand_peak == pytest.approx(cb.demand_peak, rel=1e-4) and ca.demand_peak > 25.0


def test_compiled_kernel_rolls_arc_feet():
    """With 2 cm arc feet the compiled walk equals the reference: touchdown 1e-9 s, pre-impact rates 1e-8."""
    from pathlib import Path

    from walker_mj.gait.gaitfile import Gait

    g = Gait.load(Path(__file__).resolve().parents[1] / "reports" / "arc_feet" / "gaits" / "rho_20mm.json")
    assert g.params.foot_radius == pytest.approx(0.02)
    (a, b), _ = _pair(g, steps=2)
    assert a.status == b.status == "ok"
    for sa, sb in zip(a.steps, b.steps):
        assert sa.t_touchdown == pytest.approx(sb.t_touchdown, abs=1e-9)
        np.testing.assert_allclose(sa.dq_minus, sb.dq_minus, atol=1e-8)


def test_compiled_kernel_reports_slip_like_the_reference():
    """With friction 0.2 the compiled run stops lost_contact with the reference's slip message (to the time)."""
    (a, b), _ = _pair(default_gait(), steps=2, mu=0.2)
    assert a.status == b.status == "lost_contact"
    assert a.message.split(" at t=")[0] == b.message.split(" at t=")[0]
    ta, tb = (float(r.message.split(" at t=")[1].split(" s")[0]) for r in (a, b))
    assert abs(ta - tb) <= 2e-3  # the reference checks its 1 ms samples, the kernel every accepted step


@pytest.mark.slow  # the default suite stays under 5 minutes; run with -m slow
def test_batch_steps_equal_the_reference_steps(rng):
    """Six perturbed starts in one compiled call reach the reference's pre-impact states (1e-9) and times (1e-9 s)."""
    from walker_mj.sim.compiled import step_batch

    g = default_gait()
    model = ThreeLinkModel(g.params)
    q0, dq0 = g.post_impact_state()
    Q, DQ = q0 + 0.003 * rng.normal(size=(6, 3)), dq0 + 0.03 * rng.normal(size=(6, 3))
    y, t, why = step_batch(model, HZDController(model, g.vc), Q, DQ)
    assert why == [""] * 6
    for i in range(6):
        ref = simulate_ideal(model, HZDController(model, g.vc), Q[i], DQ[i], 1, method="solve_ivp")
        assert ref.status == "ok"
        st = ref.steps[0]
        assert t[i] == pytest.approx(st.t_touchdown, abs=1e-9)
        np.testing.assert_allclose(y[i], st.q_minus + st.dq_minus, atol=1e-9)


def test_kernel_cache_follows_every_compiled_source(tmp_path):
    """The kernel's numba cache folder changes when any file it compiles changes (no stale kernel)."""
    import shutil

    from walker_mj.sim import compiled

    root = Path(compiled.__file__).resolve().parents[1]
    for rel in compiled.KERNEL_SOURCES:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(root / rel, tmp_path / rel)
    first = compiled.cache_dir(tmp_path)
    assert first == compiled.cache_dir(tmp_path)
    seen = {first}
    for rel in compiled.KERNEL_SOURCES:
        with open(tmp_path / rel, "a") as fh:
            fh.write("\n# edited\n")
        seen.add(compiled.cache_dir(tmp_path))
    assert len(seen) == 1 + len(compiled.KERNEL_SOURCES)
