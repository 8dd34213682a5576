"""The seed's walker as a description through the generic stack, with the closed form as the oracle (issue 30).

``three_link.json`` (legs of one link, point masses) goes through :class:`~walker_mj.model.planar.PlanarModel`, the
generic HZD, its ideal engine and MuJoCo on the generated MJCF; the closed-form :class:`ThreeLinkModel`, the numpy
HZD law and ideal walk on it (tests/oracle/closed_form.py) and the shipped ``models/three_link_walker.xml`` are the
independent reference.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

import walker_mj
from oracle.closed_form import HZDLaw, walk
from walker_mj.gait.library import SEED_PROBLEM
from walker_mj.cli.main import main as cli_main
from walker_mj.gait.gains import DEFAULT_GAINS
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.planar_optimize import GaitProblem, design, evaluate, unpack
from walker_mj.gait.gaitfile import seed_gait_doc, seed_hzd
from walker_mj.gait.library import resolve_gait, three_link_file
from walker_mj.model.planar import PlanarModel
from oracle.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.robot import load_robot
from walker_mj.robot.description import three_link_description
from walker_mj.robot.identity import robot_sha256

THREE_LINK_JSON = Path(walker_mj.__file__).parent / "data" / "robots" / "three_link.json"
TOL = 1e-12


@pytest.fixture(scope="module")
def robot():
    return load_robot(str(THREE_LINK_JSON))


@pytest.fixture(scope="module")
def seed_as_generic(robot, tmp_path_factory):
    """The default three-link gait packed as a generic gait file on three_link.json."""
    path = tmp_path_factory.mktemp("gaits") / "default_generic.json"
    path.write_text(json.dumps(seed_gait_doc(default_gait(), robot)))
    return resolve_gait(robot, path)


def test_description_file_is_the_seeds_params(robot):
    """The shipped file has the physics of WalkerParams' defaults (same sha256 of every physical value)."""
    assert robot_sha256(robot) == robot_sha256(three_link_description(WalkerParams()))


def test_planar_model_equals_the_closed_form(robot):
    """Mass matrix, bias, gravity, input map, energy and the impact map (post-impact state and impulse) at random
    states: the generic model of the description and the seed's closed form agree to 1e-12 (same coordinates:
    q1 absolute stance angle, q2, q3 relative to the stance leg)."""
    pm, tm = PlanarModel(robot), ThreeLinkModel(WalkerParams())
    rng = np.random.default_rng(30)
    u = rng.normal(size=2) * 20.0
    assert np.abs(pm.B - tm.B).max() <= TOL
    for _ in range(50):
        q = rng.uniform(-0.6, 0.6, 3) + np.array([0.0, 0.0, np.pi])
        dq = rng.normal(size=3) * 2.0
        assert np.abs(pm.D(q) - tm.D(q)).max() <= TOL
        assert np.abs(pm.G(q) - tm.G(q)).max() <= TOL * 100  # gravity terms are O(100) N m
        assert np.abs(pm.H(q, dq) - tm.H(q, dq)).max() <= TOL * 100
        assert np.abs(pm.accel(q, dq, u) - tm.accel(q, dq, u)).max() <= TOL * 100
        assert abs(pm.energy(q, dq) - tm.energy(q, dq)) <= TOL * 100
        for a, b in zip(pm.impact(q, dq), tm.impact(q, dq)):
            assert np.abs(np.asarray(a) - np.asarray(b)).max() <= TOL * 10


def test_generic_impact_invariance_gives_the_seeds_coefficients(robot):
    """Packing the default gait and unpacking it on the generic model recomputes alpha_0, alpha_1 (impact invariance)
    and theta+-: the seed's to 1e-12."""
    g = default_gait()
    hzd = seed_hzd(g, robot)
    doc = seed_gait_doc(g, robot)
    back, _ = unpack(hzd.model, GaitProblem(degree=g.vc.degree), np.array(doc["x"]))
    assert np.abs(back.alpha - g.vc.alpha).max() <= TOL
    assert abs(back.theta_plus - g.vc.q1_plus) <= TOL and abs(back.theta_minus - g.vc.q1_minus) <= TOL


def test_generic_ideal_engine_walks_the_default_orbit(seed_as_generic):
    """The generic ideal engine walks the default gait with the closed-form oracle's period and dq1- to 1e-6
    relative (plain outputs, the seed's gains), and its designed orbit (the generic zero dynamics' fixed point) is
    the gait file's."""
    g = default_gait()
    ref = seed_as_generic.reference()
    assert ref.period == pytest.approx(g.metrics["step_period"], rel=1e-6)
    assert ref.dq1_minus == pytest.approx(g.dq_minus[0], rel=1e-6)
    a = walker_mj.simulate(seed_as_generic, engine="ideal", steps=4)
    b = walk(HZDLaw.of_gait(g), *g.post_impact_state(), 4, rtol=1e-9, atol=1e-9)
    assert a.status == "ok" and len(b) == 4
    for sa, sb in zip(a.steps, b, strict=True):
        assert sa.period == pytest.approx(sb["period"], rel=1e-6)
        assert sa.dq1_minus == pytest.approx(sb["dq1_minus"], rel=1e-6)


def test_mujoco_generated_mjcf_walks_as_the_shipped_model(seed_as_generic):
    """MuJoCo on the MJCF generated from three_link.json and on the shipped models/three_link_walker.xml, at the
    same settings and the seed's gains: the mean period of steps 2-10 within 0.1 % (one step's period is read at the
    1 ms control tick, so single steps differ by a tick)."""
    a = walker_mj.simulate(seed_as_generic, engine="mujoco", steps=10, gains=DEFAULT_GAINS)
    b = walker_mj.simulate(default_gait(), engine="mujoco", steps=10, gains=DEFAULT_GAINS)
    assert a.status == b.status == "ok"
    pa, pb = (np.mean([s.period for s in r.steps[1:]]) for r in (a, b))
    assert abs(pa / pb - 1.0) <= 1e-3


@pytest.mark.slow
def test_drake_walks_the_description_as_the_closed_form(seed_as_generic):
    """Drake on the description and on the closed-form walker's Drake model, the seed's gains: the mean period of
    steps 2-10 within 0.1 % (measured: 0.02 %)."""
    a = walker_mj.simulate(seed_as_generic, engine="drake", steps=10, gains=DEFAULT_GAINS)
    b = walker_mj.simulate(default_gait(), engine="drake", steps=10, gains=DEFAULT_GAINS)
    assert a.status == b.status == "ok"
    pa, pb = (np.mean([s.period for s in r.steps[1:]]) for r in (a, b))
    assert abs(pa / pb - 1.0) <= 1e-3


def test_optimize_robot_designs_the_one_link_walker_and_it_walks(tmp_path, capsys):
    """``optimize --robot three_link.json`` designs a gait (legs of one link, the robot's own default problem: the
    seed's set) at the asked speed (to the grids' discretisation), and the ideal engine walks it on its designed orbit (status ok, period within 1e-6 of the
    orbit of its zero dynamics)."""
    out = tmp_path / "tl.json"
    argv = ["optimize", "--robot", str(THREE_LINK_JSON), "--speed", "0.7", "--out", str(out)]
    assert cli_main(argv) == 0, capsys.readouterr().err
    g = resolve_gait(load_robot(str(THREE_LINK_JSON)), out)
    # the design's speed equality holds on its design grid; the gait's metrics are read on the 401-point zero dynamics
    assert g.metrics["speed"] == pytest.approx(0.7, rel=1e-4)
    r = walker_mj.simulate(g, engine="ideal", steps=3)
    assert r.status == "ok"
    assert r.steps[-1].period == pytest.approx(g.reference().period, rel=1e-6)
    # the seed's walker walks under the seed's controller (Kp 3200, Kd 320, the impact-aware correction) whichever
    # file format its gait is in; RABBIT's gaits under the generic gains
    library = walker_mj.load_gait("default")
    assert (g.default_gains, g.controller_defaults) == (library.default_gains, library.controller_defaults)
    assert (g.default_gains.kp, g.default_gains.kd, g.controller_defaults) == (3200.0, 320.0, {"correction_phase": 0.2})
    assert walker_mj.load_gait("default", "rabbit").default_gains.kp == 400.0


SEED_SET = SEED_PROBLEM
"""The default gait's design settings as the generic problem states them (their one home: gait/library.py)."""


def test_seed_constraint_set_holds_at_the_closed_form_design(robot):
    """The default gait (designed by the closed form) is feasible under the generic problem's seed set on its
    101-point grid (equalities to the two quadratures' difference, 1e-4), and the generic cost (seed eq. 34, motor
    torques) on a 401-point grid is the closed form's ``cost_motor`` to 1e-9."""
    g = default_gait()
    x = np.array(seed_gait_doc(g, robot)["x"])
    model = PlanarModel(robot)
    out = evaluate(model, SEED_SET, x)
    assert out["ineq"].min() >= -1e-6
    assert np.abs(out["eq"]).max() <= 1e-4
    fine = evaluate(model, dataclasses.replace(SEED_SET, n_grid=401), x)
    assert fine["cost"] == pytest.approx(g.metrics["cost_motor"], rel=1e-9)


CLOSED_FORM_OPTIMUM = 291.2149232
"""The former closed-form design's optimum [N^2 m s] at the default gait's settings with the torque bound and cost in
the motor basis (gait/optimize.py, removed in issue 30; docs/gait_design.md states it as 291.2149), on its 401-point
metrics grid."""


@pytest.mark.slow
def test_generic_design_reaches_the_closed_form_optimum(robot):
    """The generic design of three_link.json with the seed's set at the default gait's settings, torque bound in the
    motor basis, reaches the former closed-form design's optimum: the same cost to 1e-6 relative (401-point grid)."""
    model = PlanarModel(robot)
    gen = design(model, SEED_SET)
    assert gen["ok"]
    cost = evaluate(model, dataclasses.replace(SEED_SET, n_grid=401), gen["x"])["cost"]
    assert cost == pytest.approx(CLOSED_FORM_OPTIMUM, rel=1e-6)


@pytest.mark.parametrize("robot_spec", ["three-link-described", str(THREE_LINK_JSON)])
def test_described_walker_default_gait_is_the_seeds(robot_spec):
    """``--robot three-link-described`` (or the file) with the default gait walks the seed's default gait through the
    generic stack, at the seed's gains: the closed-form ideal engine's period and dq1- to 1e-6."""
    a = walker_mj.simulate("default", robot=robot_spec, engine="ideal", steps=3)
    b = walker_mj.simulate(default_gait(), engine="ideal", steps=3)
    assert a.status == b.status == "ok"
    assert (a.info["kp"], a.info["kd"]) == (DEFAULT_GAINS.kp, DEFAULT_GAINS.kd)
    for sa, sb in zip(a.steps, b.steps, strict=True):
        assert sa.period == pytest.approx(sb.period, rel=1e-6)
        assert sa.dq1_minus == pytest.approx(sb.dq1_minus, rel=1e-6)


def test_as_robot_gait_walks_a_library_gait_on_the_generic_stack():
    """Every three-link library gait enters the generic stack by one seam, keeping its name and its orbit: the
    generic ideal engine's per-step period equals the closed-form oracle's to 1e-8 relative (0.8 m/s library gait,
    the seed's gains and impact-aware correction, s_c = 0.2)."""
    from walker_mj.gait.robot_gait import RobotGait, as_robot_gait

    g = three_link_file(None, "speed-0.80")
    r = as_robot_gait(g)
    assert isinstance(r, RobotGait) and r.name == "speed-0.80" and as_robot_gait(r) is r
    assert r.controller_defaults == {"correction_phase": 0.2}
    generic = walker_mj.simulate(r, engine="ideal", steps=2)
    closed = walk(HZDLaw.of_gait(g, correction_phase=0.2), *g.post_impact_state(), 2)
    assert generic.status == "ok" and len(closed) == 2
    for a, b in zip(generic.steps, closed, strict=True):
        assert abs(a.period - b["period"]) <= 1e-8 * b["period"]


def test_the_corrected_compiled_phase_walks_the_closed_forms_perturbed_steps():
    """Off the orbit (post-impact rates x1.03) the impact-aware correction is armed at every impact: the generic
    engine's compiled phase (the correction inside the flat law) gives the closed-form oracle's periods and dq1- to
    1e-9 relative and its peak motor torques to 1e-5 N m over 4 steps, and equals its own solve_ivp reference's
    periods."""
    from walker_mj import engines
    from walker_mj.gait.robot_gait import as_robot_gait

    g = three_link_file(None, "default")
    rg = as_robot_gait(g)
    q, dq = rg.post_impact_state()
    start = (q, 1.03 * dq)
    ideal = engines.get("ideal")
    fast = ideal.run(rg, 4, gains=rg.default_gains, start=start)
    ref = ideal.run(rg, 4, gains=rg.default_gains, start=start, settings={"method": "reference"})
    closed = walk(HZDLaw.of_gait(g, correction_phase=0.2), *start, 4)
    assert fast.n_steps == ref.n_steps == len(closed) == 4
    for a, b, c in zip(fast.steps, ref.steps, closed):
        assert a.period == pytest.approx(b.period, rel=1e-9) and a.period == pytest.approx(c["period"], rel=1e-9)
        assert a.dq1_minus == pytest.approx(c["dq1_minus"], rel=1e-9)
        assert a.peak_torque == pytest.approx(c["peak_torque"], abs=1e-5)
