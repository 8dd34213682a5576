"""What a status and a record mean (issue 20): one rule in every engine, records of what happened."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from walker_mj.control import controller_for
import walker_mj
from walker_mj.gait.gaitfile import default_gait
from walker_mj.gait.robot_gait import as_robot_gait, orbit_reference
from walker_mj.robot.description import THREE_LINK, load_robot
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.sim.mujoco_plant import MujocoPlant
from walker_mj.sim.mujoco_sim import MujocoOptions
from walker_mj.walk.loop import ContactWalk
from walker_mj.walk.outcome import STATUSES, OrbitReference, OrbitRule, exit_code, worst_exit_code

ROOT = Path(__file__).resolve().parents[1]
ENV = {"PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg", "MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin"}
GAIT = default_gait()
HEAVY = dataclasses.replace(GAIT, params=dataclasses.replace(GAIT.params, m_torso=3 * GAIT.params.m_torso))
"""The default gait's file with a torso three times as heavy: its metrics are not its parameters' orbit."""


def _cli(args, cwd, timeout=120):
    return subprocess.run(
        [sys.executable, "-m", "walker_mj.cli.main", *map(str, args)],
        cwd=cwd,
        env=ENV,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


# ---------------------------------------------------------------- the record: the last state before contact
@pytest.mark.parametrize("settings", [None, {"timestep": 1e-3, "integrator": "rk4"}], ids=["default", "rk4-1ms"])
def test_pre_impact_record_is_before_the_contact(settings):
    """dq1- is the same every step (spread < 1 %) and within 1 % of the orbit's; peaks within 15 % of the design's."""
    run = walker_mj.simulate(GAIT, engine="mujoco", steps=8, settings=settings)
    assert run.n_steps == 8, run.message
    dq1 = run.column("dq1_minus")
    ref = orbit_reference(GAIT)
    assert (dq1.max() - dq1.min()) / abs(dq1.mean()) < 0.01, dq1
    assert abs(dq1.mean() / ref.dq1_minus - 1) < 0.01, dq1
    assert run.column("peak_motor_torque").max() < 1.15 * GAIT.metrics["max_torque"]
    assert "dq1-" not in run.message, run.message


# ---------------------------------------------------------------- slipping
def test_a_sliding_walk_says_so_with_its_slip_and_friction():
    """A gait needing friction 0.36 on a 0.30 floor (elliptic cone) is 'slipping', naming mm/step, ms off the floor and both frictions."""
    gait = walker_mj.load_gait("speed-0.90")
    run = walker_mj.simulate(gait, engine="mujoco", steps=10, settings={"friction": 0.3, "cone": "elliptic"})
    assert run.status == "slipping", (run.status, run.message)
    slide = run.info["stance_slide"]
    tail = run.steps[-slide["tail"] :]
    assert slide["slip_per_step"] == pytest.approx(np.mean([abs(s.slip) for s in tail]), rel=1e-12)
    assert slide["airborne_per_step"] == pytest.approx(np.mean([s.stance_off_time for s in tail]), rel=1e-12)
    assert slide["slip_per_step"] > 5e-4 and slide["friction"] == pytest.approx(0.3)
    assert slide["friction_needed"] == pytest.approx(gait.file_metrics["max_friction_ratio"], rel=1e-6)
    for text in (
        f"{1e3 * slide['slip_per_step']:.2f} mm",
        f"{1e3 * slide['airborne_per_step']:.1f} ms",
        "0.36",
        "0.30",
    ):
        assert text in run.message, (text, run.message)


def test_the_matched_floor_does_not_slide():
    """On the MJCF's floor the default gait slips < 0.1 mm and is never off the floor per step: 'ok', not slipping."""
    run = walker_mj.simulate(GAIT, engine="mujoco", steps=6)
    assert run.status == "ok", run.message
    assert run.info["stance_slide"]["slip_per_step"] < 1e-4 and run.info["stance_slide"]["airborne_per_step"] == 0


# ---------------------------------------------------------------- bouncing (issue 29, item 2)
BOUNCY = ["--contact", "matched", "--solref", "0.001 1"]
"""A 1 ms contact time constant at damping ratio 1: the library's 1.00 m/s gait (the issue's 0.95 m/s case's
nearest) walks every step near its orbit with the stance foot off the floor 7-10 ms per step."""


def _simulate_cli(tmp_path, gait: str, *extra: str):
    out = tmp_path / f"{gait}.json"
    p = _cli(["simulate", "--engine", "mujoco", "--gait", gait, "--steps", "10", "--out", out, *extra], tmp_path, 300)
    return p, json.loads(out.read_text())


def test_a_bouncing_walk_is_not_ok_and_says_how_long_the_foot_was_in_the_air(tmp_path):
    """At solref 0.001 1 the stance foot leaves the floor past the loop's 1 ms per step: 'bouncing', exit 3, the
    time in the air in the status line, per step in the table and in the JSON records."""
    p, run = _simulate_cli(tmp_path, "speed-1.00", *BOUNCY)
    slide, steps = run["info"]["stance_slide"], run["steps"]
    tail = steps[-slide["tail"] :]
    air = np.mean([s["stance_off_time"] for s in tail])
    assert run["status"] == "bouncing" and p.returncode == 3, (p.returncode, p.stderr)
    assert slide["bouncing"] and air > 1e-3 and slide["airborne_per_step"] == pytest.approx(air, rel=1e-12)
    assert f"off the floor {1e3 * air:.1f} ms (limit 1 ms) per step" in p.stderr, p.stderr
    assert "air[ms]" in p.stdout and "bounces" in p.stdout and "off the floor up to" in p.stdout, p.stdout
    row = next(line for line in p.stdout.splitlines() if line.split()[:1] == ["9"])
    assert f"{1e3 * steps[9]['stance_off_time']:.1f}" in row.split()[-2:], row


def test_the_default_gait_at_matched_contact_stays_ok_without_a_bounce(tmp_path):
    """The same loop on the default gait at the matched contact: no time off the floor, no bounce, 'ok', exit 0."""
    p, run = _simulate_cli(tmp_path, "default", "--contact", "matched")
    assert run["status"] == "ok" and p.returncode == 0, (p.returncode, p.stderr)
    assert all(s["stance_off_time"] == 0 and s["bounces"] == 0 for s in run["steps"])
    assert "bounce" not in p.stdout and "air[ms]" not in p.stdout, p.stdout


def test_a_slide_on_a_grippy_floor_is_slipping():
    """A slide past the 0.5 mm limit is 'slipping' on any floor, even one with more friction than the gait needs."""
    from walker_mj.walk.outcome import OrbitReference, OrbitRule, conclude
    from walker_mj.walk.records import StepRecord

    steps = [
        StepRecord(k, 0.5 * (k + 1), 0.5, 0.4, -1.5, [0.0] * 3, [0.0] * 3, 30.0, 300.0, slip=8e-4) for k in range(8)
    ]
    ref = OrbitReference(period=0.5, dq1_minus=-1.5, friction_ratio=0.3)
    status, message, info = conclude("ok", "", steps, ref, OrbitRule(), friction=2.0, contact=True)
    assert status == "slipping" and "0.80 mm (limit 0.5 mm)" in message, message
    assert info["stance_slide"]["sliding"] and not info["stance_slide"]["short"]
    for s in steps:
        s.slip = 4e-4
    assert conclude("ok", "", steps, ref, OrbitRule(), friction=2.0, contact=True)[0] == "ok"


# ---------------------------------------------------------------- saturation: one meaning of ok
@pytest.mark.parametrize("engine", ["ideal", "mujoco"])
def test_clipped_motors_are_saturated_not_ok(engine):
    """At a 35 N m limit (the gait needs 38.8) every engine says 'saturated', naming the steps clipped, as the sweep does."""
    run = walker_mj.simulate(GAIT, engine=engine, steps=6, torque_limit=35.0)
    sat = run.info["saturation"]
    assert run.n_steps == 6 and run.status == "saturated", (run.status, run.message)
    assert sat["torque_limit"] == 35.0 and sat["ticks"] > 0 and 1 <= sat["steps"] <= 6
    assert sat["demand_peak"] > 35.0 and f"on {sat['steps']} of 6 steps" in run.message
    assert max(s.peak_motor_torque for s in run.steps) <= 35.0 * (1 + 1e-9)


def test_sweep_and_simulate_agree_on_saturation():
    """The sweep's case and simulate give the same status and clipped-evaluation count for one walk."""
    from walker_mj.robust.sweeps import run_case

    case = run_case(GAIT, {"n_steps": 4, "torque_limit": 35.0})
    run = walker_mj.simulate(GAIT, engine="mujoco", steps=4, torque_limit=35.0)
    assert case["status"] == run.status == "saturated"
    assert case["saturated_ticks"] == run.info["saturation"]["ticks"]


# ---------------------------------------------------------------- one orbit rule, a computed reference
def test_ideal_engine_checks_the_orbit():
    """A gait file whose torso is 3x its design's walks ~43 % off the file's period: the ideal engine says other_orbit."""
    run = walker_mj.simulate(HEAVY, engine="ideal", steps=6)
    assert run.n_steps == 6 and run.status == "other_orbit", (run.status, run.message)
    ref = run.info["orbit"]["reference"]
    assert ref["source"] == "zero dynamics" and "not its parameters' fixed point" in ref["note"]
    assert abs(run.steps[-1].period / GAIT.metrics["step_period"] - 1) > 0.3


def test_reference_is_the_fixed_point_of_the_files_parameters():
    """The computed reference of the heavy-torso file is the orbit the ideal engine converges to (period within 0.5 %)
    on a floor of friction 1; on its design's floor (mu 0.45) the heavy torso's stance foot would slip (0.476 at step
    2), and the ideal engine says so."""
    ref = orbit_reference(HEAVY)
    early = walker_mj.simulate(HEAVY, engine="ideal", steps=4)  # not yet on the orbit: other_orbit, and it says why
    assert early.status == "other_orbit" and "the stance foot would slip" in early.message, early.message
    run = walker_mj.simulate(HEAVY, engine="ideal", steps=40, settings={"mu": 1.0})
    assert run.status == "ok", run.message
    assert run.steps[-1].period == pytest.approx(ref.period, rel=5e-3)
    assert run.steps[-1].dq1_minus == pytest.approx(ref.dq1_minus, rel=5e-3)


def test_the_shipped_gait_keeps_its_own_figures():
    """A gait file that agrees with its parameters is checked against its own period and dq1- (unchanged figures)."""
    ref = orbit_reference(GAIT)
    assert ref.source == "gait file" and ref.note == ""
    assert (ref.period, ref.dq1_minus) == (GAIT.metrics["step_period"], float(GAIT.dq_minus[0]))


@pytest.mark.parametrize("value", ["0.848", [0.848], None, "missing"])
def test_unusable_step_period_falls_back_to_the_computed_orbit(value):
    """metrics.step_period as a string, a list, null or missing: the reference is the computed fixed point (no TypeError)."""
    metrics = {k: v for k, v in GAIT.metrics.items() if k != "step_period"}
    if value != "missing":
        metrics["step_period"] = value
    ref = orbit_reference(dataclasses.replace(GAIT, metrics=metrics))
    assert ref.source == "zero dynamics" and ref.period == pytest.approx(GAIT.metrics["step_period"], rel=1e-9)


def test_mujoco_walk_of_a_gait_without_period_is_judged():
    """A gait without metrics.step_period walks in MuJoCo and is judged against the computed orbit ('ok', reference named)."""
    gait = dataclasses.replace(GAIT, metrics={k: v for k, v in GAIT.metrics.items() if k != "step_period"})
    run = walker_mj.simulate(gait, engine="mujoco", steps=4)
    assert run.status == "ok", run.message
    assert run.info["orbit"]["reference"]["source"] == "zero dynamics"


def test_impact_aware_effect_without_step_period():
    """compare's impact-aware figures take the computed orbit for the seed gait (no step_period) instead of KeyError."""
    from walker_mj.compare.impact_aware import impact_aware_effect
    from walker_mj.gait.robot_gait import as_robot_gait

    g = as_robot_gait(walker_mj.load_gait("seed"))
    out = impact_aware_effect(g, g.default_gains, n_steps=1)
    assert out["ideal_period"] == pytest.approx(orbit_reference(walker_mj.load_gait("seed")).period)
    assert out["ideal_period"] > 0 and math.isfinite(out["ideal_dq1_minus"])


def test_study_reference_without_step_period():
    """The map's reference for a gait file lacking step_period and step_length (the generic stack's designed orbit,
    :meth:`RobotGait.reference` through :func:`as_robot_gait`) is the computed orbit."""
    from walker_mj.gait.robot_gait import as_robot_gait

    ref = as_robot_gait(dataclasses.replace(GAIT, metrics={})).reference()
    assert ref.period == pytest.approx(GAIT.metrics["step_period"], rel=1e-9)
    assert ref.step_length == pytest.approx(GAIT.metrics["step_length"], rel=1e-6)


@pytest.mark.parametrize(
    "steps,error", [(-5, ValueError), (0, ValueError), (True, TypeError), (2.5, TypeError), ("3", TypeError)]
)
def test_api_refuses_bad_steps(steps, error):
    """walker_mj.simulate refuses steps that are not an int >= 1 (ValueError; TypeError for a non-integer) naming 'steps'."""
    with pytest.raises(error, match="steps"):
        walker_mj.simulate(GAIT, steps=steps)


def test_statuses_are_defined_once():
    """Every status a command can print is in the one list, and the exit code says walked / not the designed walk / ended early."""
    assert {exit_code(s) for s in STATUSES} == {0, 1, 3}
    assert [s for s in STATUSES if exit_code(s) == 0] == ["ok"]
    assert {s for s in STATUSES if exit_code(s) == 3} == {"saturated", "slipping", "bouncing", "other_orbit"}
    assert (worst_exit_code(["ok", "other_orbit"]), worst_exit_code(["fell", "other_orbit"])) == (3, 1)


# ---------------------------------------------------------------- a swing foot under the floor at its guard
def _plant(engine: str):
    """The contact engine's plant of the gait's robot (Drake skips without pydrake)."""
    if engine == "mujoco":
        return MujocoPlant(RobotWalker(load_robot(THREE_LINK)))
    pytest.importorskip("pydrake")
    from walker_mj.sim.drake_model import DrakeContact, DrakeWalker
    from walker_mj.sim.drake_sim import DrakePlant

    return DrakePlant(DrakeWalker(GAIT.params, DrakeContact.from_mujoco(GAIT.params, GAIT.q_minus)))


@pytest.mark.parametrize("engine", ["mujoco", "drake"])
@pytest.mark.parametrize("rate", [-1.3, 1.3], ids=["descending", "rising"])
def test_foot_under_the_floor_at_the_guard_is_a_strike(engine, rate):
    """A swing foot 0.12 rad more upright than the stance leg, past the guard, is a 'scuffed' ground strike naming its
    depth (0.02 mm), in every contact engine (one loop)."""
    q1 = -0.12
    q = np.array([q1, -q1, GAIT.q_minus[2]])  # swing leg vertical: its foot r (1 - cos q1) below the stance foot
    plant = _plant(engine)
    ctrl = controller_for(as_robot_gait(GAIT))
    walk = ContactWalk(plant, ctrl, MujocoOptions(), 3)
    walk.start(q, np.array([rate, 0.0, 0.0]))
    assert walk.check(walk.read())
    depth = (plant.r - plant.foot_radius) * (1 - math.cos(q1))  # the foot spheres' lowest points
    assert walk.status == "scuffed" and not walk.armed, walk.message
    assert "ground strike" in walk.message, walk.message
    said = float(walk.message.split("swing foot ")[1].split(" mm")[0])
    assert said == pytest.approx(1e3 * depth, abs=0.02), walk.message


# ---------------------------------------------------------------- the command line's wording and exit code
def test_completed_walk_on_another_orbit_is_not_an_early_end(tmp_path):
    """simulate of a walk of every step on another orbit: a warning naming it, never 'ended early', exit 3, JSON written."""
    path = tmp_path / "heavy.json"
    path.write_text(json.dumps(HEAVY.to_dict()))
    p = _cli(["simulate", "--gait", path, "--steps", 4, "--no-plots", "--quiet", "--out", "run.json"], tmp_path)
    assert p.returncode == 3, (p.returncode, p.stderr)
    assert "ended early" not in p.stderr and "Traceback" not in p.stderr
    assert "walked all 4 steps, but not the designed walk: other_orbit" in p.stderr, p.stderr
    assert json.loads((tmp_path / "run.json").read_text())["status"] == "other_orbit"


def test_early_end_keeps_its_wording(tmp_path):
    """A walk that stops early still says 'ended early after k of n steps' and exits 1."""
    d = GAIT.to_dict()
    d["fixed_point"]["q_minus"] = [3.0, -6.0, 10.0]
    path = tmp_path / "absurd.json"
    path.write_text(json.dumps(d))
    p = _cli(["simulate", "--gait", path, "--steps", 2, "--no-plots", "--quiet"], tmp_path)
    assert p.returncode == 1 and "ended early after 0 of 2 steps" in p.stderr, (p.returncode, p.stderr)


@pytest.mark.slow  # the default suite stays under 5 minutes; run with -m slow
def test_render_of_a_walk_on_another_orbit_writes_the_video_and_exits_3(tmp_path):
    """render of the heavy-torso file (ideal engine, 2 steps): the mp4 is written, one warning names other_orbit, exit 3."""
    path = tmp_path / "heavy.json"
    path.write_text(json.dumps(HEAVY.to_dict()))
    out = tmp_path / "walk.mp4"
    p = _cli(
        [
            "render",
            "--gait",
            path,
            "--engine",
            "ideal",
            "--steps",
            2,
            "--width",
            64,
            "--height",
            48,
            "--fps",
            10,
            "--out",
            out,
            "--quiet",
        ],
        tmp_path,
    )
    assert p.returncode == 3, (p.returncode, p.stderr)
    assert out.stat().st_size > 0 and "ended early" not in p.stderr
    assert "walked all 2 steps, but not the designed walk: other_orbit" in p.stderr, p.stderr


def test_compare_report_names_the_slide(tmp_path, capsys):
    """compare's report on a 0.30 floor for a gait needing 0.36: status, ms off the floor and both frictions."""
    from walker_mj.compare.registry_report import RegistryCompare, build_registry_report
    from walker_mj.sim.mujoco_settings import default_settings

    gait = walker_mj.api.load_gait("speed-0.90", "three-link")
    spec = RegistryCompare(steps=10, tail=5, settings=default_settings().replace(friction=0.3, cone="elliptic"))
    doc = build_registry_report(gait, tmp_path, spec)
    mj = doc["rows"][1]
    assert mj["status"] == "slipping" and [r["steps"] for r in doc["rows"]] == [10, 10]
    text = (tmp_path / "report.md").read_text()
    slide = mj["slide"]
    assert slide["short"] and slide["friction_needed"] == pytest.approx(gait.reference().friction_ratio)
    assert f"| {1e3 * slide['airborne_per_step']:.2f} |" in text and "| 0.36 | 0.30 | short |" in text, text
    assert f"* {mj['case']}: walked 10 steps sliding" in text
    # the summary the command prints: the stance foot's largest per-step figures, none for the pinned ideal foot
    from walker_mj.cli.cmd_compare import print_contact

    assert doc["rows"][0]["contact"] == "" and mj["contact"].startswith("stance foot: "), mj["contact"]
    runs = json.loads((tmp_path / "runs.json").read_text())["runs"]
    worst = max(abs(s["slip"]) for s in runs[mj["case"]]["steps"])
    assert f"slides up to {1e3 * worst:.2f} mm per step" in mj["contact"], mj["contact"]
    print_contact({r["case"]: r["contact"] for r in doc["rows"]})
    out = capsys.readouterr().out
    assert out == f"{mj['case']}: {mj['contact']}\n", out


# ---------------------------------------------------------------- the orbit rule on a timestep grid (issue 29, item 6d)
def _steps_with_periods(periods, dq1=-1.3137):
    from walker_mj.walk.records import StepRecord

    t = np.cumsum(periods)
    return [
        StepRecord(k, float(t[k]), float(T), 0.5, dq1, [0.0] * 3, [dq1, 0, 0], 30.0, 300.0)
        for k, T in enumerate(periods)
    ]


def test_the_spread_rule_allows_the_timesteps_resolution_and_says_so():
    """At a 5 ms timestep a periodic 0.8505 s walk's periods are 170 or 171 timesteps (0.850 / 0.855 s): a
    spread of one timestep, 0.59 %, is the clock's, not the walk's.  The rule allows max(0.5 %, 1 timestep) and
    states it; a spread of two timesteps is still another orbit, named in timesteps."""
    from walker_mj.walk.outcome import OrbitRule, classify_orbit

    ref = OrbitReference(period=0.8505, dq1_minus=-1.3137)
    dt = 5e-3
    one = classify_orbit(_steps_with_periods([0.850, 0.855] * 6), ref, OrbitRule(), timestep=dt)
    assert one["on_orbit"] is True, one["reason"]
    assert one["period_spread"] > OrbitRule.orbit_spread and one["period_spread_steps"] == 1
    assert one["spread_allowance"] == pytest.approx(dt / one["period"], rel=1e-12)
    assert "1 timestep of 5 ms" in one["spread_rule"], one["spread_rule"]
    two = classify_orbit(_steps_with_periods([0.850, 0.855, 0.860] * 4), ref, OrbitRule(), timestep=dt)
    assert two["on_orbit"] is False and "(2 timesteps of 5 ms)" in two["reason"], two["reason"]
    assert classify_orbit(_steps_with_periods([0.850, 0.855] * 6), ref, OrbitRule())["on_orbit"] is False  # no grid


def test_a_fine_grid_keeps_the_rule_and_states_its_resolution():
    """At 1 ms a 0.6 s walk spread over 3 timesteps (0.498 %) passes the 0.5 % rule, and the verdict says it was
    3 timesteps against an allowance of 3.01 (the periods' resolution 0.166 %); 4 timesteps fail."""
    from walker_mj.walk.outcome import OrbitRule, classify_orbit

    ref = OrbitReference(period=0.6015, dq1_minus=-1.3137)
    three = classify_orbit(_steps_with_periods([0.600, 0.603] * 6), ref, OrbitRule(), timestep=1e-3)
    assert three["on_orbit"] is True and three["period_spread_steps"] == 3
    assert three["spread_allowance"] == OrbitRule.orbit_spread and "3.01 timesteps of 1 ms" in three["spread_rule"]
    four = classify_orbit(_steps_with_periods([0.600, 0.604] * 6), ref, OrbitRule(), timestep=1e-3)
    assert four["on_orbit"] is False and "(4 timesteps of 1 ms)" in four["reason"], four["reason"]


def test_rabbit_at_a_1_ms_timestep_states_its_spread_in_timesteps(tmp_path):
    """RABBIT in MuJoCo at 1 ms: its periods are whole timesteps (their spread an integer number of them), and the
    verdict names the timestep and the rule's allowance in timesteps (the issue's 0.498 % was 3 of them)."""
    out = tmp_path / "rabbit.json"
    p = _cli(
        ["simulate", "--robot", "rabbit", "--engine", "mujoco", "--timestep", "1e-3", "--steps", "20", "--out", out],
        tmp_path,
        300,
    )
    orbit = json.loads(out.read_text())["info"]["orbit"]
    assert p.returncode in (0, 3) and orbit["timestep"] == 1e-3, p.stderr
    k = orbit["period_spread_steps"]
    assert k == round(k) and orbit["period_spread"] == pytest.approx(k * 1e-3 / orbit["period"], rel=1e-6)
    allowed = OrbitRule.orbit_spread * orbit["period"] / 1e-3
    assert f"= {allowed:.2f} timesteps of 1 ms" in orbit["spread_rule"], orbit["spread_rule"]
    assert orbit["on_orbit"] is (k <= allowed), orbit
