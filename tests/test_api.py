"""The top-level Python API: load_gait, simulate, optimize, Gains, the one-line reprs, CLI gait names."""

from __future__ import annotations

import json

import numpy as np
import pytest

from walker_mj.control import controller_for
import walker_mj
from walker_mj.cli.main import main as cli_main
from walker_mj.gait.library import LIBRARY_SPEEDS, gait_names, load_library
from walker_mj.gait.robot_gait import RobotGait


def test_every_library_name_loads_its_gait():
    """load_gait('speed-v') is the library gait of speed v, a RobotGait of the seed's walker: its designed orbit's
    speed is v to 1e-6 m/s and it starts at the file's pre-impact state, for every shipped speed."""
    names = gait_names(walker_mj.load_robot("three-link"))
    by_speed = {round(float(g.metrics["speed"]), 2): g for g in load_library()}
    assert {"default", "seed"} <= set(names)
    for v in LIBRARY_SPEEDS:
        g = walker_mj.load_gait(f"speed-{v:.2f}")
        assert isinstance(g, RobotGait) and g.plant.name == "three_link"
        assert abs(g.metrics["speed"] - v) < 1e-6
        assert np.array_equal(g.recorded[0], by_speed[v].q_minus)


def test_load_gait_passes_files_and_gaits_through(tmp_path):
    """A gait is returned as is; its generic gait file's document loads back with equal constraints, on the same
    robot (the seed's walker, found by name and sha256)."""
    g = walker_mj.load_gait("speed-0.70")
    assert walker_mj.load_gait(g) is g
    path = tmp_path / "g.json"
    path.write_text(json.dumps(g.doc))
    back = walker_mj.load_gait(path)
    assert np.array_equal(back.hzd.alpha, g.hzd.alpha) and back.plant.name == "three_link"


def test_unknown_gait_name_is_one_clear_error():
    """An unknown name that is no file is a GaitError that lists the valid names."""
    with pytest.raises(walker_mj.GaitError, match="speed-0.80"):
        walker_mj.load_gait("speed-0.85")


@pytest.mark.parametrize(
    "argv", [["evaluate", "speed-0.80"], ["simulate", "--gait", "speed-0.50", "--steps", "1", "--no-plots"]]
)
def test_cli_accepts_library_names(argv, capsys):
    """The command line accepts library names where it takes a gait (exit 0)."""
    assert cli_main(argv) == 0
    out = capsys.readouterr().out
    assert "speed-0.80" in out if argv[0] == "evaluate" else "status: ok" in out


def test_simulate_ideal_walks_the_periodic_orbit():
    """simulate(engine='ideal') on a library gait repeats its designed step period (1e-4 s) and length (1e-5 m)."""
    g = walker_mj.load_gait("speed-0.60")
    run = walker_mj.simulate(g, engine="ideal", steps=2)
    assert run.status == "ok" and run.n_steps == 2
    assert np.allclose(run.column("period"), g.metrics["step_period"], atol=1e-4)
    assert np.allclose(run.column("step_length"), g.metrics["step_length"], atol=1e-5)


def test_simulate_mujoco_with_settings_agrees_with_ideal():
    """simulate(engine='mujoco', settings={...}) applies the settings and walks within 1 % of the ideal period."""
    g = walker_mj.load_gait("default")
    run = walker_mj.simulate(g, engine="mujoco", steps=2, settings={"timestep": 1e-4, "impact_max": 0.04})
    assert run.status == "ok" and run.info["timestep"] == 1e-4 and run.info["options"]["impact_max"] == 0.04
    assert np.allclose(run.column("period"), g.metrics["step_period"], rtol=0.01)


def test_simulate_rejects_unknown_engine():
    """A wrong engine name is a WalkerError naming the choices."""
    with pytest.raises(walker_mj.WalkerError, match="ideal, mujoco"):
        walker_mj.simulate("default", engine="bullet", steps=1)


def test_gains_default_is_the_seed_and_reaches_the_controller():
    """DEFAULT_GAINS is (3200, 320) and the seed's walker's controller uses it; explicit gains override it."""
    from walker_mj.gait.robot_gait import as_robot_gait

    g = as_robot_gait(walker_mj.load_gait("default"))
    assert (walker_mj.DEFAULT_GAINS.kp, walker_mj.DEFAULT_GAINS.kd) == (3200.0, 320.0)
    c = controller_for(g)
    assert (c.kp, c.kd) == (3200.0, 320.0) and c.hzd is g.hzd
    c2 = controller_for(g, walker_mj.Gains(kp=100.0, kd=20.0), torque_limit=30.0)
    assert (c2.kp, c2.kd, c2.torque_limit) == (100.0, 20.0, 30.0)
    with pytest.raises(walker_mj.WalkerError):
        walker_mj.Gains(kp=-1.0)


def test_optimize_names_the_gait_and_applies_settings():
    """optimize(speed=..., name=..., degree=...) writes the name and the requested problem into the gait (the
    generic design under the seed's set, its other settings kept)."""
    res = walker_mj.optimize(speed=0.6, degree=6, maxiter=2, name="mine")
    st = res.gait.doc["problem"]
    assert res.gait.name == "mine" and st["speed"] == 0.6 and st["degree"] == 6
    assert st["constraints"] == "seed" and st["torque_max"] == 40.0
    with pytest.raises(walker_mj.WalkerError):
        walker_mj.optimize(no_such_setting=1)


@pytest.mark.slow  # about 20 s: RABBIT's full design
def test_optimize_designs_a_described_robot_that_walks():
    """optimize(robot="rabbit"): the generic design under FROST's problem gives RABBIT's RobotGait at 0.75 m/s (its
    201-point check grid, 1e-4) within its 100 N m motor bound, which the ideal engine walks ok at its orbit's period
    (1e-6); params and robust are a three-link walker's only."""
    res = walker_mj.optimize(robot="rabbit", name="r")
    assert res.success and res.gait.plant.name == "rabbit"
    assert res.metrics["speed"] == pytest.approx(0.75, rel=1e-4) and res.metrics["peak_torque"] <= 100 * (1 + 1e-6)
    run = walker_mj.simulate(res.gait, engine="ideal", steps=2)
    assert run.status == "ok" and run.steps[-1].period == pytest.approx(res.gait.reference().period, rel=1e-6)
    with pytest.raises(walker_mj.WalkerError, match="robust"):
        walker_mj.optimize(robot="rabbit", robust=True)


def test_reprs_are_one_informative_line():
    """The main objects print as one short line naming their key numbers (no array dumps)."""
    g = walker_mj.load_gait("speed-0.80")
    run = walker_mj.simulate(g, steps=1)
    for obj, must in [
        (walker_mj.WalkerParams(), "r=1.0"),
        (g.model(), "PlanarModel"),
        (g, "speed-0.80"),
        (run, "status='ok'"),
    ]:
        text = repr(obj)
        assert must in text and "\n" not in text and len(text) < 300 and "array(" not in text


def test_one_step_count_check_names_the_argument_in_every_engine():
    """0, 2.5, True and MAX_STEPS + 1 steps: a ValueError/TypeError naming the argument (also a SimulationError)
    from simulate, the ideal engine and the contact loop alike."""
    from walker_mj import engines
    from walker_mj.exceptions import SimulationError
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.util.limits import MAX_STEPS
    from walker_mj.walk.loop import walk

    g = default_gait()
    rg = as_robot_gait(g)
    q0, dq0 = g.post_impact_state()
    doors = [
        ("steps", lambda n: walker_mj.simulate(g, steps=n)),
        ("n_steps", lambda n: engines.get("ideal").run(rg, n, gains=rg.default_gains)),
        ("n_steps", lambda n: walk(None, None, q0, dq0, n)),  # refused before the plant is touched
    ]
    for name, door in doors:
        for bad, kind in (
            (0, ValueError),
            (MAX_STEPS + 1, ValueError),
            (2.5, TypeError),
            (True, TypeError),
            (np.float64(3.0), TypeError),
        ):
            with pytest.raises(kind, match=f"^{name} must be") as err:
                door(bad)
            assert isinstance(err.value, SimulationError), (name, bad)


def test_the_ideal_settings_have_one_home():
    """The API checks exactly the generic ideal engine's settings (their defaults live in robot_engines)."""
    from walker_mj import api
    from walker_mj.sim.robot_engines import IDEAL_SETTINGS

    assert set(api._IDEAL_SETTINGS) == set(IDEAL_SETTINGS)
