"""scripts/arc_feet_residual.py's energy book sees every physics step of the walk it analyses: the book wraps
Python's ``mujoco.mj_step``, which the walk's compiled quiet ticks bypass, so it switches them off while open
(the regeneration of reports/arc_feet/residual.json failed on a step the book had not seen)."""

import importlib.util
import os
from pathlib import Path

import numpy as np

from walker_mj.gait.gaitfile import Gait

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("arc_feet_residual", ROOT / "scripts" / "arc_feet_residual.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_energy_book_has_every_step_start_and_restores_the_jit_switch(monkeypatch):
    monkeypatch.delenv("WALKER_MJ_NO_JIT", raising=False)
    mod = _script()
    gait = Gait.load(ROOT / "reports" / "arc_feet" / "gaits" / "rho_1mm.json")
    run, ctrl, book = mod.mujoco_walk(gait, 3, {})
    assert "WALKER_MJ_NO_JIT" not in os.environ  # the switch is the book's only while it is open
    assert run.n_steps == 3
    dt = 2e-4  # the matched timestep: the book has one entry per physics step, none skipped
    keys = np.array(sorted(book.energy))
    assert np.all(np.diff(keys) == round(dt * 1e7))
    for k in range(1, run.n_steps):  # every stance phase and impact the script books
        t_sw, prev, cur = ctrl.log[k][0], run.steps[k - 1], run.steps[k]
        dE, W = book.between(t_sw, cur.t_touchdown)
        assert np.isfinite(dE) and np.isfinite(W) and W != 0.0
        assert np.isfinite(book.between(prev.t_touchdown, t_sw)[0])
