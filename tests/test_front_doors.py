"""Every front door to a MuJoCo or ideal walk (simulate, simulate_mujoco, the compare runners, a sweep case, a study
point) resolves the same settings and controller and gives the same step records as walker_mj.simulate."""

from __future__ import annotations

import dataclasses

import pytest

import walker_mj
from walker_mj.compare import registry_report as R
from walker_mj.gait.gaitfile import default_gait
from walker_mj.robust.sweeps import walk_mujoco
from walker_mj.sim.mujoco_settings import preset
from walker_mj.sim.mujoco_sim import simulate_mujoco
from walker_mj.study import backend

GAIT = default_gait()
N = 3


def _steps(run) -> list[dict]:
    return [dataclasses.asdict(s) for s in run.steps]


@pytest.fixture(scope="module")
def limited():
    """The front door's walk: 3 MuJoCo steps at 1 ms under a 40 N m motor limit."""
    st = preset("matched").replace(timestep=1e-3, torque_limit=40.0)
    return st, walker_mj.simulate(GAIT, engine="mujoco", steps=N, settings=st)


def test_every_mujoco_door_walks_the_front_doors_records(limited):
    """simulate_mujoco, compare's walk, a sweep case and a study point give simulate's step records exactly."""
    st, ref = limited
    assert ref.n_steps == N  # a walk of every step: the records compared are whole steps
    doors = {
        "simulate_mujoco": simulate_mujoco(GAIT, N, timestep=1e-3, torque_limit=40.0),
        "compare": R.walk(R.Subject.of(GAIT), R.Case("mujoco", "mujoco", st), N, R.RegistryCompare(torque_limit=40.0))[
            0
        ],
        "sweep case": walk_mujoco(GAIT, {"n_steps": N, "torque_limit": 40.0, "mujoco": st.to_dict()}),
    }
    for name, run in doors.items():
        assert _steps(run) == _steps(ref), name


def test_a_study_point_walks_the_front_doors_records():
    """A settings-map point's walk (the seed's walker's map gait on the generic stack) gives simulate's records."""
    from walker_mj.study.measure import map_gait

    point = {"preset": "matched", "timestep": 1e-3}
    study = backend.walk(map_gait("default"), point, N)
    assert _steps(study) == _steps(walker_mj.simulate(GAIT, engine="mujoco", steps=N, settings=backend.settings(point)))


def test_the_ideal_compare_walk_is_the_front_door():
    """compare's ideal walk gives walker_mj.simulate's ideal records."""
    ref = walker_mj.simulate(GAIT, engine="ideal", steps=N, torque_limit=45.0)
    run = R.walk(R.Subject.of(GAIT), R.Case("ideal", "ideal"), N, R.RegistryCompare(torque_limit=45.0))[0]
    assert _steps(run) == _steps(ref) and ref.n_steps == N
