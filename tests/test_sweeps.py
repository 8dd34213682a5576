"""Robustness sweeps and the basin: each perturbation does what it says, tiny sweeps of every kind run,
and results do not depend on the number of jobs."""

import json
import math

import mujoco
import numpy as np
import pytest

from walker_mj import engines
from walker_mj.exceptions import WalkerError
from walker_mj.gait.gaitfile import default_gait
from walker_mj.params import WalkerParams
from walker_mj.robot.description import three_link_description
from walker_mj.robust import perturb, sweeps
from walker_mj.robust.basin import BasinSpec, basin_point, perturbed_state, run_basin
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.robust.sweeps import KINDS, SweepSpec, for_gait, make_cases, run_sweep, summarise


@pytest.fixture(scope="module")
def gait():
    """The shipped default gait."""
    return default_gait()


def tiny(kind):
    """A sweep spec with 2 levels and very short runs."""
    return SweepSpec(n=2, steps=1, push_phases=(0.5,), noise_repeats=1, seed=3)


# ---------------------------------------------------------------------- the perturbations
def _spied(gait, case, spy, monkeypatch):
    """Walk ``case`` on the generic stack with ``spy(walker, n, s)`` called every control period after the case's own
    hook; returns (run, controller)."""
    real = sweeps.case_hooks

    def with_spy(case, robot):
        hooks = real(case, robot)
        inner = hooks.get("hook")

        def hook(w, n, s):
            if inner is not None:
                inner(w, n, s)
            spy(w, n, s)

        hooks["hook"] = hook
        return hooks

    monkeypatch.setattr(sweeps, "case_hooks", with_spy)
    request, ctrl = sweeps.case_request(gait, case)
    return engines.run(request), ctrl


def test_slope_tilts_gravity_keeping_its_magnitude(gait, monkeypatch):
    """A slope of a degrees uphill gives gravity g (-sin a, 0, -cos a): same |g|, pointing back."""
    seen = []
    _spied(
        gait, {"n_steps": 1, "slope_deg": 3.0}, lambda w, n, s: seen.append(np.array(w.model.opt.gravity)), monkeypatch
    )
    g, a = seen[0], math.radians(3.0)
    assert np.allclose(g, gait.params.g * np.array([-math.sin(a), 0.0, -math.cos(a)]), atol=1e-12)
    assert abs(np.linalg.norm(g) - gait.params.g) < 1e-12


def test_mismatch_changes_the_plant_not_the_controller(gait, monkeypatch):
    """Description scale factors change MuJoCo's torso mass and leg length; the controller keeps the nominal model."""
    seen = []
    case = {"n_steps": 1, "plant": {"torso.mass": 1.2, "leg[0].length": 0.9}}
    _, ctrl = _spied(gait, case, lambda w, n, s: seen.append(w), monkeypatch)
    m = seen[0].model
    torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
    foot = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "foot_0_site")
    nominal = as_robot_gait(gait).plant
    assert abs(m.body_mass[torso] - 1.2 * nominal.torso.mass) < 1e-9
    assert abs(-m.site_pos[foot][2] - 0.9 * nominal.leg[0].length) < 1e-9
    assert ctrl.hzd.model.robot == nominal


def test_noise_is_seeded_zero_mean_with_the_requested_std():
    """The measurement noise repeats for a seed, and its sample std matches sigma within 5 %."""
    a = perturb.StateNoise(0.01, 0.2, seed=5)
    b = perturb.StateNoise(0.01, 0.2, seed=5)
    xa = np.array([a(0, 0, 0, 0, 0, 0) for _ in range(4000)])
    xb = np.array([b(0, 0, 0, 0, 0, 0) for _ in range(4000)])
    assert np.array_equal(xa, xb)
    assert np.all(np.abs(xa[:, :3].std(axis=0) / 0.01 - 1) < 0.05)
    assert np.all(np.abs(xa[:, 3:].std(axis=0) / 0.2 - 1) < 0.05)
    assert np.all(np.abs(xa.mean(axis=0)) < 4 * np.array([0.01] * 3 + [0.2] * 3) / math.sqrt(4000))


def test_torque_limit_caps_the_motor_torques(gait, monkeypatch):
    """With a limit L below the gait's peak torque, MuJoCo's motor torques never exceed L (and reach it)."""
    limit = 20.0
    seen = []
    _spied(
        gait,
        {"n_steps": 1, "torque_limit": limit},
        lambda w, n, s: seen.append(np.abs(w.data.actuator_force).max()),
        monkeypatch,
    )
    seen = np.array(seen[1:])  # actuator forces of the previous control period
    assert seen.max() <= limit + 1e-9
    assert seen.max() > 0.99 * limit


def test_push_is_applied_once_at_the_requested_step_and_phase(gait, monkeypatch):
    """The push force acts for one control period, in step k, once the phase reaches s, with F dt = P, and its moment
    about the torso's centre of mass is that of a force at the torso's top (torso.length from the hip)."""
    log = []

    def spy(w, n, s):
        body = mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, "torso")
        f = w.data.xfrc_applied[body].copy()
        top = w.data.xpos[body] + w.data.xmat[body].reshape(3, 3)[:, 2] * as_robot_gait(gait).plant.torso.length
        log.append((n, s, f, top - w.data.xipos[body], w.control_dt))

    _spied(gait, {"n_steps": 3, "push": {"step": 1, "phase": 0.4, "impulse": 3.0}}, spy, monkeypatch)
    on = [row for row in log if row[2][0] != 0.0]
    assert len(on) == 1
    n, s, f, arm, dt = on[0]
    assert n == 1 and s >= 0.4
    assert abs(f[0] * dt - 3.0) < 1e-12 and f[1] == f[2] == 0.0
    assert np.allclose(f[3:], np.cross(arm, f[:3]), rtol=1e-9, atol=1e-9) and abs(f[4]) > 0.1 * abs(f[0])
    earlier = [row[1] for row in log if row[0] == 1 and row[1] < s]
    assert earlier and max(earlier) < 0.4  # the first period past the phase


def _angular_momentum_about_foot(w, offset: float) -> tuple[float, float]:
    """The robot's angular momentum about its lower foot's lowest point (y component) [kg m^2/s], and the height
    above that point of the point ``offset`` above the hip along the torso [m], from the state now (a fresh
    ``MjData``: after ``mj_step`` the walker's own derived fields are the last step's)."""
    m, d = w.model, mujoco.MjData(w.model)
    d.qpos[:], d.qvel[:] = w.data.qpos, w.data.qvel
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    foot = min((d.geom_xpos[g] for g in w.foot_geom), key=lambda x: x[2]) - np.array([0.0, 0.0, w.foot_radius])
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
    point = d.xpos[body] + d.xmat[body].reshape(3, 3)[:, 2] * offset
    com, mass = d.subtree_com[0], float(np.sum(m.body_mass))
    return float(d.subtree_angmom[0][1] + np.cross(com - foot, mass * d.subtree_linvel[0])[1]), point[2] - foot[2]


@pytest.mark.parametrize("at", ["top", "com"])
def test_a_push_adds_its_impulses_moment_about_the_stance_foot(gait, monkeypatch, at):
    """The physics of a push, on the seed's walker: over the control period it acts, the robot's angular momentum
    about the stance foot grows by the impulse's moment h P more than in the same walk unpushed (the ground's force
    acts at the foot, gravity's moment is the same in both walks), h the height above the foot of the point pushed:
    ``torso.length`` above the hip along the torso (``top``, the seed's torso point mass), or the torso's centre of
    mass (``com``); within 0.1 % (measured 3e-5 and 1e-6: the foot's contact point moves on its 1 mm sphere)."""
    impulse, push = 4.0, {"step": 1, "phase": 0.5}
    torso = as_robot_gait(gait).plant.torso
    offset = torso.length if at == "top" else torso.com
    changes = []
    for p in (impulse, 0.0):
        log = []
        with monkeypatch.context() as mp:
            spy = lambda w, n, s: log.append((n, s, *_angular_momentum_about_foot(w, offset)))  # noqa: E731
            _spied(gait, {"n_steps": 2, "push": dict(push, impulse=p, at=at)}, spy, mp)
        i = next(k for k, row in enumerate(log) if row[0] == 1 and row[1] >= 0.5)  # the period the push acts
        changes.append(log[i + 1][2] - log[i][2])
        height = log[i][3]
    assert abs((changes[0] - changes[1]) / (height * impulse) - 1) < 1e-3, (changes, height)
    assert height > 0.5


def test_large_backward_push_is_not_survived_but_none_is(gait):
    """With no push the gait walks; a 30 N s backward push on the torso ends the walk early."""
    ok = sweeps.run_case(gait, {"n_steps": 4, "push": {"step": 1, "phase": 0.5, "impulse": 0.0}})
    bad = sweeps.run_case(gait, {"n_steps": 4, "push": {"step": 1, "phase": 0.5, "impulse": -30.0}})
    assert ok["status"] == "ok" and ok["steps"] == 4
    assert bad["status"] != "ok" and bad["steps"] < 4


# ---------------------------------------------------------------------- summaries (synthetic runs)
def _run(inputs, ok):
    return {"inputs": inputs, "status": "ok" if ok else "fell", "steps": 0, "message": ""}


def test_summary_takes_the_contiguous_range_only():
    """Headline limits stop at the first failure from the nominal side, ignoring isolated later successes."""
    runs = [
        _run({"n_steps": 5, "torque_limit": v}, ok)
        for v, ok in [(10.0, True), (15.0, False), (20.0, True), (25.0, True), (30.0, True)]
    ]
    assert summarise("torque_limit", runs)["lowest_torque_limit_walking"] == 20.0
    runs = [
        _run({"n_steps": 5, "slope_deg": a}, ok)
        for a, ok in [(-2.0, True), (-1.0, False), (0.0, True), (1.0, True), (2.0, False), (3.0, True)]
    ]
    assert summarise("slope", runs)["slope_range_deg"] == [0.0, 1.0]
    runs = [
        _run({"n_steps": 5, "push": {"step": 2, "phase": 0.5, "impulse": p}}, ok)
        for p, ok in [(2.0, True), (4.0, True), (6.0, False), (8.0, True), (-2.0, False), (-4.0, True)]
    ]
    s = summarise("push", runs)["largest_push_survived"]
    assert s["forward"]["0.5"] == 4.0 and s["backward"]["0.5"] == 0.0


# ---------------------------------------------------------------------- tiny sweeps
@pytest.mark.parametrize("kind", KINDS)
def test_tiny_sweep_of_each_kind_writes_json_and_png(kind, gait, tmp_path, capsys):
    """Every sweep kind runs its cases, records inputs/status/steps of each, writes JSON + PNG, prints a table."""
    doc = run_sweep(kind, gait, tiny(kind), jobs=1, out=tmp_path, progress=False)
    data = json.loads((tmp_path / f"sweep_{kind}.json").read_text())
    assert data == json.loads(json.dumps(doc))
    assert data["n_runs"] == len(make_cases(kind, for_gait(tiny(kind), gait))) == len(data["runs"]) > 0
    for r in data["runs"]:
        assert {"inputs", "status", "steps", "message"} <= set(r)
        assert 0 <= r["steps"] <= r["inputs"]["n_steps"]
        assert r["status"] != "ok" or r["steps"] == r["inputs"]["n_steps"]
        assert r["status"] == "ok" or r["message"]
    png = (tmp_path / f"sweep_{kind}.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) < 300_000
    assert f"sweep {kind}:" in capsys.readouterr().out


def test_sweep_results_identical_for_one_and_two_jobs(gait):
    """The seeded noise sweep gives identical runs with 1 job and with 2 worker processes."""
    spec = SweepSpec(n=2, steps=2, noise_repeats=2, seed=11, sigma_q_max=0.002, sigma_dq_max=0.02)
    one = run_sweep("noise", gait, spec, jobs=1, progress=False, stream=None)
    two = run_sweep("noise", gait, spec, jobs=2, progress=False, stream=None)
    assert one == two
    seeds = [r["inputs"]["noise"]["seed"] for r in one["runs"]]
    assert len(set(seeds)) == len(seeds)


def test_interrupted_sweep_leaves_previous_output_intact(gait, tmp_path, monkeypatch):
    """A sweep interrupted mid-way (Ctrl-C) leaves the old JSON as it was and no temporary files."""
    old = tmp_path / "sweep_slope.json"
    old.write_text('{"old": true}\n')
    calls = []

    def interrupted(gait, case):
        calls.append(case)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return {"inputs": case, "status": "ok", "steps": case["n_steps"], "message": ""}

    monkeypatch.setattr(sweeps, "run_case", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep("slope", gait, SweepSpec(n=3, steps=1), jobs=1, out=tmp_path, force=True, progress=False, stream=None)
    assert old.read_text() == '{"old": true}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep_slope.json"]


def test_refuses_existing_output_without_force(gait, tmp_path):
    """run_sweep refuses to overwrite an existing output unless force, before running anything."""
    (tmp_path / "sweep_slope.png").write_text("x")
    with pytest.raises(FileExistsError):
        run_sweep("slope", gait, SweepSpec(n=2, steps=1), out=tmp_path, force=False, progress=False)


# ---------------------------------------------------------------------- basin
def test_basin_nominal_point_converges_and_a_large_slow_down_falls(gait):
    """The unperturbed post-impact state is on the orbit (converges, its stance force inside MuJoCo's friction cone of
    1); slowing dq1+ by 0.6 rad/s makes the ideal walk's unarmed swing foot dip more than 5 mm into the floor in its
    first step (scuffed, as MuJoCo's), and its pinned foot would slip; without the scuff check it walks on.  A start
    whose stance foot the ideal model would have to pull on the ground ends lost_contact (the closed form's rule)."""
    ref = list(np.r_[gait.q_minus, gait.dq_minus])
    r = basin_point(gait, "ideal", 0.0, 0.0, 2, ref, 0.02)
    assert r["converged"] and r["final_error"] < 1e-5 and r["contact_violation"] == ""
    r = basin_point(gait, "ideal", 0.6, 0.0, 2, ref, 0.02)
    assert not r["converged"] and r["status"] == "scuffed" and r["steps"] == 0
    assert r["contact_violation"].startswith("slip")
    assert basin_point(gait, "ideal", 0.6, 0.0, 1, ref, 0.02, scuff_depth=None)["status"] != "scuffed"
    r = basin_point(gait, "ideal", -0.45, -0.225, 2, ref, 0.02)  # a torque spike pulls the pinned foot up at 20 ms
    assert r["status"] == "lost_contact" and not r["converged"] and r["contact_violation"].startswith("lift-off")


def test_perturbed_state_moves_only_the_requested_coordinates(gait):
    """d_rate changes only dq1+ and d_torso only q3+; the feet stay where they were."""
    q0, dq0 = gait.post_impact_state()
    q, dq = perturbed_state(gait, 0.1, -0.2)
    assert np.allclose(q - q0, [0, 0, -0.2]) and np.allclose(dq - dq0, [0.1, 0, 0])


@pytest.mark.slow  # the default suite stays under 5 minutes; run with -m slow
def test_tiny_basin_both_engines(gait, tmp_path):
    """A 2 x 2 basin runs in both engines, writes basin.json + basin.png, identical for 1 and 2 jobs."""
    spec = BasinSpec(n=2, rate_span=0.1, torso_span=0.05, n_steps=2, tol=0.5, n_ref=3)
    a = run_basin(gait, spec, jobs=1, out=tmp_path, progress=False, stream=None)
    b = run_basin(gait, spec, jobs=2, progress=False, stream=None)
    assert a == b
    assert {r["inputs"]["engine"] for r in a["runs"]} == {"ideal", "mujoco"} and a["n_runs"] == 8
    assert (tmp_path / "basin.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((tmp_path / "basin.json").read_text())["n_runs"] == 8


def test_saturated_run_is_not_counted_as_survived():
    """A run that walked with saturating motors is left out of the headline but counted in 'walked_saturating'."""
    runs = [_run({"n_steps": 5, "push": {"step": 2, "phase": 0.5, "impulse": p}}, True) for p in (2.0, 4.0, 6.0)]
    runs[1]["status"] = "saturated"
    s = summarise("push", runs)
    assert s["largest_push_survived"]["forward"]["0.5"] == 2.0
    assert s["walked_saturating"]["largest_push_survived"]["forward"]["0.5"] == 6.0
    assert s["n_saturated"] == 1


def test_a_walk_off_the_designed_orbit_walked_but_did_not_survive():
    """A run that walked every step off the designed orbit (other_orbit) is out of the headline, in the walked figure
    and counted; a slope or a plant mismatch is not judged against the designed orbit, a push or noise is."""
    runs = [_run({"n_steps": 5, "push": {"step": 2, "phase": 0.5, "impulse": p}}, True) for p in (2.0, 4.0, 6.0)]
    runs[1]["status"] = "other_orbit"
    s = summarise("push", runs)
    assert s["largest_push_survived"]["forward"]["0.5"] == 2.0
    assert s["walked_saturating"]["largest_push_survived"]["forward"]["0.5"] == 6.0
    assert s["n_off_orbit"] == 1 and s["n_saturated"] == 0
    assert not sweeps.judged({"slope_deg": 1.0}) and not sweeps.judged({"plant": {"torso.mass": 1.1}})
    assert sweeps.judged({"push": {"step": 2}}) and sweeps.judged({"noise": {"sigma_q": 0.01}})


def test_run_needing_more_than_the_limit_is_reported_saturated(gait):
    """Under a motor limit below the design peak a walk is 'saturated': demand above the limit, applied within it."""
    from walker_mj.robust.sweeps import run_case

    limit = 0.8 * float(gait.metrics["max_torque_motor"])
    r = run_case(gait, {"n_steps": 2, "torque_limit": limit})
    assert r["status"] == "saturated" and "limit" in r["message"]
    assert r["demand_peak_motor_torque"] > limit >= r["peak_motor_torque"] - 1e-9
    assert r["saturated_ticks"] > 0


def test_sweeps_run_under_the_default_motor_limit(gait):
    """Without a stated limit every case carries LIMIT_FACTOR x the design peak motor torque; the torque sweep keeps its own."""
    from walker_mj.robust.sweeps import LIMIT_FACTOR, sweep_limit

    spec = tiny("slope")
    limit = sweep_limit(gait, spec)
    assert limit == pytest.approx(LIMIT_FACTOR * gait.metrics["max_torque_motor"])
    assert all(c["torque_limit"] == limit for c in make_cases("slope", spec, limit))
    tl = make_cases("torque_limit", tiny("torque_limit"), limit)
    assert len({c["torque_limit"] for c in tl}) == len(tl) > 1


def test_a_registered_sweep_kind_runs_through_the_driver_unchanged(gait, tmp_path, monkeypatch):
    """A toy kind (its cases, summary, lines, plot) added to the registry runs, prints and writes like the others."""
    import io

    from walker_mj.robust import sweeps as S

    toy = S.SweepKind(
        "toy",
        lambda spec: [{"n_steps": 1, "slope_deg": a} for a in (-1.0, 0.0)],
        lambda runs, ok: {"n_ok": sum(map(ok, runs))},
        lambda summary: [f"toy ok: {summary['n_ok']}"],
        lambda plt, runs: S.plot_steps_curve(plt, runs, "slope_deg", "slope [deg]"),
        "toy sweep",
    )
    monkeypatch.setitem(S.SWEEPS, "toy", toy)
    text = io.StringIO()
    doc = run_sweep("toy", gait, SweepSpec(), jobs=1, out=tmp_path, progress=False, stream=text)
    assert [r["inputs"]["slope_deg"] for r in doc["runs"]] == [-1.0, 0.0] and doc["n_runs"] == 2
    assert f"toy ok: {doc['summary']['n_ok']}" in text.getvalue()
    assert (tmp_path / "sweep_toy.json").is_file() and (tmp_path / "sweep_toy.png").stat().st_size > 0
    with pytest.raises(WalkerError, match="unknown sweep kind 'nope'"):
        run_sweep("nope", gait, SweepSpec(), progress=False)


def test_a_three_link_mismatch_is_the_seeds_scaled_plant_and_moves_the_walk(gait):
    """The mismatch of the seed's walker's leg 5 % longer and 10 % lighter is the description of the seed's plant of
    those parameters (the oracle: ``three_link_description`` of the scaled :class:`WalkerParams`, to 1e-12: the same
    mass at the same stretched centre of mass); walked in MuJoCo under the nominal controller it walks every step,
    its mean period (steps 2-8) moved by more than 0.5 % from the nominal walk's."""
    scaled = perturb.perturbed_robot(as_robot_gait(gait).plant, {"leg[0].length": 1.05, "leg[0].mass": 0.9})
    p = WalkerParams()
    oracle = three_link_description(p.replace(r=1.05 * p.r, m=0.9 * p.m))
    for got, want in zip(scaled.leg, oracle.leg):
        for field in ("mass", "length", "com", "inertia"):
            assert getattr(got, field) == pytest.approx(getattr(want, field), rel=1e-12, abs=1e-12)
    base = {"n_steps": 8, "torque_limit": 80.0}
    mismatched = sweeps.walk_mujoco(gait, dict(base, plant={"leg[0].length": 1.05, "leg[0].mass": 0.9}))
    nominal = sweeps.walk_mujoco(gait, base)
    assert mismatched.status == nominal.status == "ok", (mismatched.message, nominal.message)
    pm, pn = (np.mean([s.period for s in r.steps[1:]]) for r in (mismatched, nominal))
    assert abs(pm / pn - 1) > 5e-3
