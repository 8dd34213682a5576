"""The settings map in MuJoCo Warp: the map's points walked as worlds of MJWarp batches.

:func:`run_points` takes the map's distinct points (:func:`walker_mj.study.settings_map.dedupe`), groups them by
gait and by the settings a batch must share (:func:`walker_mj.sim.mjwarp_batch.group_key`: the foot contact's
solref, solimp and friction and the slope may differ per world), walks each group in one batch, and measures
each world as :func:`walker_mj.study.measure.measure_point` measures a MuJoCo C walk (the same ``walk`` figures,
statuses and orbit rule).  The ``impact`` section (its momentum and rebound diagnosis is MuJoCo C code) is MuJoCo
C's isolated impact, labelled ``"engine": "mujoco"``; MJWarp's own isolated impact (dq+ against the ideal map,
duration) is ``impact_mjwarp``.  Each finished batch goes to the journal, so an
interrupted map resumes (``walker-mj study --engine mjwarp --resume``).
"""

from __future__ import annotations

import sys
import time

from walker_mj.control.hzd import DEFAULT_CORRECTION_PHASE
from walker_mj.runner.journal import Journal
from walker_mj.sim.mjwarp_batch import group_key, walker_of
from walker_mj.sim.mjwarp_plant import MjwarpPlant, isolated_impact
from walker_mj.sim.mjwarp_world import Worlds, require
from walker_mj.sim.mjwarp_engine import run_many, settings_of
from walker_mj.sim.mujoco_sim import MujocoOptions
from walker_mj.study import backend
from walker_mj.study.measure import _impact_figures, _walk_figures, ideal_reference, load_gait

IMPACT_ENGINE = "mujoco"
"""The engine of an MJWarp map point's ``impact`` section: MuJoCo C's isolated impact with all its diagnosis
(:func:`walker_mj.study.measure._impact_figures`, labelled ``"engine": "mujoco"``); MJWarp's own isolated impact
(dq+ error against the ideal map and duration) is the point's ``impact_mjwarp``."""


def groups(tasks: list[dict], pending) -> list[list[int]]:
    """Indices of the pending tasks by (gait, the settings one batch shares), in first-seen order."""
    out: dict = {}
    for i in pending:
        t = tasks[i]
        out.setdefault((t["gait_spec"], group_key(backend.settings(t["point"]))), []).append(i)
    return list(out.values())


def _warp_impact(gait, settings) -> dict:
    """MJWarp's isolated impact at ``settings`` (one world); its failure is a result, not a crash."""
    try:
        w = walker_of(gait, settings)
        return isolated_impact(MjwarpPlant(Worlds(w.model, 1), 0, w), gait)
    except Exception as exc:  # a setting can make the transient fail: recorded, as the map records MuJoCo C's
        return {"error": f"{type(exc).__name__}: {exc}"}


def measure_batch(tasks: list[dict], idx: list[int]) -> list[dict]:
    """Walk the tasks ``idx`` (one gait, one group) as one batch; one map result per task."""
    t0, c0 = time.perf_counter(), time.process_time()
    first = tasks[idx[0]]
    gait = load_gait(first["gait_spec"])
    ref = ideal_reference(gait)
    sts = [settings_of(gait, backend.settings(tasks[i]["point"]))[0] for i in idx]
    runs = run_many(
        gait,
        first["n_steps"],
        sts,
        gains=backend.GAINS,
        options=MujocoOptions(record_traj=True),
        controller_options={"correction_phase": DEFAULT_CORRECTION_PHASE},
    )
    wall, cpu = (time.perf_counter() - t0) / len(idx), (time.process_time() - c0) / len(idx)
    out = []
    for i, run in zip(idx, runs):
        t = tasks[i]
        eff = backend.effective(t["point"], gait.params)
        walk = _walk_figures(gait, run, ref, eff["foot_radius"], gait.params.r, t["n_steps"], t["tail"])
        out.append(
            {
                "gait": t["gait_spec"],
                "axis": t["axis"],
                "value": t["value"],
                "point": dict(t["point"]),
                "effective": eff,
                "impact": _impact_figures(gait, t["point"], ref) | {"engine": IMPACT_ENGINE},
                "impact_mjwarp": _warp_impact(gait, sts[idx.index(i)]),
                "walk": walk,
                "engine": "mjwarp",
                "mjwarp": run.info.get("mjwarp", {}),
                "wall_time": wall,
                "cpu_time": cpu,
            }
        )
    return out


def run_points(tasks: list[dict], journal=None, resume: bool = False, progress: bool = True) -> list[dict]:
    """Every task's map result (the journal's where ``resume`` finds them), walked in MJWarp batches."""
    require()  # a missing [warp] extra is one line before any file is written
    book = Journal(journal, tasks, "settings map (mjwarp)", resume) if journal is not None else None
    done = dict(book.done) if book is not None else {}
    pending = [i for i in range(len(tasks)) if i not in done]
    for k, idx in enumerate(groups(tasks, pending)):
        if progress:
            gait = tasks[idx[0]]["gait_spec"]
            print(f"[study] mjwarp batch {k + 1}: {len(idx)} world(s) of gait {gait}", file=sys.stderr, flush=True)
        for i, res in zip(idx, measure_batch(tasks, idx)):
            done[i] = book.record(i, res) if book is not None else res
    return [done[i] for i in range(len(tasks))]
