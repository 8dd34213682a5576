"""scripts/controller_study.py counts a walk on the designed orbit whose motors were clipped (status `saturated`,
the study's limits being applied by construction) as walking on, and every completed status as walked."""

import importlib.util
from pathlib import Path

from walker_mj.walk.outcome import COMPLETED

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("controller_study", ROOT / "scripts" / "controller_study.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_a_clipped_walk_on_the_designed_orbit_walks_on():
    mod = _script()
    # the default gait at exactly its design peak (38.8 N m): the motors clip right after each finite impact
    run = mod.walk("default", {"controller": "fl", "n_steps": 15, "torque_limit": 38.811}, recover=10, tail=5)
    assert run["status"] == "saturated" and run["saturated_ticks"] > 0
    assert run["orbit"]["on_orbit"] and run["walks_on"]
    assert all(mod._walked({"status": s}) for s in COMPLETED)
    assert not any(mod._walked({"status": s}) for s in ("fell", "scuffed", "no_impact", "diverged"))
