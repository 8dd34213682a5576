"""Peaks from the dense solution in the ideal engines (issue 29, item 6c): the largest motor torque of a step is the
walk's, not the largest at the integrator's accepted points (RABBIT read 26.73 N m where its walk peaks at 26.83)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from walker_mj.control import controller_for
import walker_mj
from walker_mj.gait.library import resolve_gait
from walker_mj.robot.description import load_robot
from walker_mj.sim.planar_ideal import closed_loop_law, simulate_planar


@pytest.fixture(scope="module")
def rabbit():
    return resolve_gait(load_robot("rabbit"))


def _brute_force_peak(gait, n_grid: int = 4000) -> tuple[float, float]:
    """(the largest |motor torque| on a uniform grid of the first step's solve_ivp dense solution (numpy law),
    the largest at its accepted points)."""
    hzd, m = gait.hzd, gait.model()
    ctrl = controller_for(gait)
    law = closed_loop_law(hzd, ctrl.kp, ctrl.kd, method="reference")
    n = m.n
    q, dq = gait.post_impact_state()

    def touchdown(_t, x):
        return float(m.swing_foot(x[:n])[1])

    touchdown.terminal, touchdown.direction = True, -1.0
    rhs = lambda _t, x: np.concatenate([x[n:], law(x[:n], x[n:])[1]])  # noqa: E731
    sol = solve_ivp(
        rhs, (0, 2), np.concatenate([q, dq]), "DOP853", events=touchdown, rtol=1e-10, atol=1e-10, dense_output=True
    )
    tau = lambda x: float(np.abs(hzd.motor_torque(law(x[:n], x[n:])[0])).max())  # noqa: E731
    grid = sol.sol(np.linspace(0.0, sol.t_events[0][0], n_grid)).T
    return max(tau(x) for x in grid), max(tau(x) for x in sol.y.T)


def test_rabbit_ideal_peak_is_the_dense_solutions(rabbit):
    """The compiled phase and the ideal engine's step record give the peak of a 4000-point grid of an independent
    solve_ivp dense solution (to 1e-3 N m; the grid reads at most that low), 0.05 N m and more above the accepted
    points' (the figure before)."""
    dense, accepted = _brute_force_peak(rabbit)
    assert dense > accepted + 0.05  # the case: the accepted points miss the peak between them
    ctrl = controller_for(rabbit)
    q, dq = rabbit.post_impact_state()
    for method in ("compiled", "reference"):
        w = simulate_planar(rabbit.hzd, q, dq, steps=1, kp=ctrl.kp, kd=ctrl.kd, method=method)
        assert dense - 1e-9 <= w.peak_torque <= dense + 1e-3, (method, w.peak_torque, dense)
    run = walker_mj.simulate(rabbit, engine="ideal", steps=1)
    assert run.steps[0].peak_torque == pytest.approx(dense, abs=1e-3)


@pytest.mark.parametrize("method", ["compiled", "reference"])
def test_three_link_ideal_peak_is_the_dense_solutions(method):
    """The seed's walker's ideal step peak (the generic engine, on its dense solution) is the walk's own samples' at
    a 10 us spacing (the 1.00 m/s gait; 1 ms samples read up to 2e-3 N m low): to 1e-6 N m in the compiled phase; to
    1e-4 N m on solve_ivp's dense output (the reference), whose refinement meets the torque's jump where the
    impact-aware correction ends (p'' is not zero at s_c): measured 8e-5 N m low."""
    run = walker_mj.simulate("speed-1.00", engine="ideal", steps=2, settings={"method": method, "sample_dt": 1e-5})
    tau, stance = np.abs(run.traj["tau"]).max(axis=1), run.traj["stance"]
    for k, step in enumerate(run.steps):
        sampled = tau[stance == k % 2][: None if k else np.count_nonzero(stance == 0)].max()
        tol = 1e-6 if method == "compiled" else 1e-4
        assert step.peak_torque == pytest.approx(sampled, abs=tol)
        assert method != "compiled" or step.peak_torque >= sampled - 1e-12
