"""The settings map in MuJoCo Warp: the map's points walked as worlds of MJWarp batches, for any robot.

:func:`run_points` takes the map's distinct points (:func:`walker_mj.study.settings_map.dedupe`), groups them by
robot, gait and the settings a batch must share (:func:`walker_mj.sim.mjwarp_batch.group_key`: the foot contact's
solref, solimp and friction and the slope may differ per world), walks each group in one batch of the gait's
:class:`~walker_mj.gait.robot_gait.RobotGait` (:func:`walker_mj.study.measure.map_gait`, as the C map resolves it,
at its own gains and controller defaults), and measures each world with the C map's own
:func:`walker_mj.study.measure.measure_point`, its ``walk`` the world's MJWarp walk: the same figures, statuses and
orbit rule, in the same JSON layout.  The ``impact`` section is MuJoCo C's isolated impact (labelled
``"engine": "mujoco"``); MJWarp's own isolated impact (dq+ against the ideal impact map, duration) is
``impact_mjwarp``.  Each finished point goes to the journal, so an interrupted map resumes
(``walker-mj study --engine mjwarp --resume``).
"""

from __future__ import annotations

import sys
import time

from walker_mj.runner.journal import Journal
from walker_mj.sim.mjwarp_batch import group_key, walker_of
from walker_mj.sim.mjwarp_engine import run_many, settings_of
from walker_mj.sim.mjwarp_plant import MjwarpPlant, isolated_impact
from walker_mj.sim.mjwarp_world import Worlds, require
from walker_mj.study import backend
from walker_mj.study.measure import THREE_LINK, map_gait, measure_point
from walker_mj.walk.rules import WalkOptions

IMPACT_ENGINE = "mujoco"
"""The engine of an MJWarp map point's ``impact`` section (MuJoCo C's isolated impact: the module docstring)."""


def groups(tasks: list[dict], pending) -> list[list[int]]:
    """Indices of the pending tasks by (robot, gait, the settings one batch shares), in first-seen order."""
    out: dict = {}
    for i in pending:
        t = tasks[i]
        key = (t.get("robot", THREE_LINK), t.get("other_robot", False), t["gait_spec"])
        out.setdefault((*key, group_key(backend.settings(t["point"]))), []).append(i)
    return list(out.values())


def _warp_impact(gait, settings) -> dict:
    """MJWarp's isolated impact at ``settings`` (one world); its failure is a result, not a crash."""
    try:
        w = walker_of(gait, settings)
        return isolated_impact(MjwarpPlant(Worlds(w.model, 1), 0, w), gait)
    except Exception as exc:  # noqa: BLE001 - a setting can make the transient fail: a result, as in MuJoCo C's map
        return {"error": f"{type(exc).__name__}: {exc}"}


def _task_args(task: dict) -> dict:
    """``task``'s keyword arguments of :func:`measure_point` (the C map's task layout)."""
    keys = ("gait_spec", "point", "n_steps", "tail", "axis", "value", "robot", "other_robot")
    return {k: task[k] for k in keys if k in task}


def measure_batch(tasks: list[dict], idx: list[int]) -> list[dict]:
    """Walk the tasks ``idx`` (one robot, gait and group) as one MJWarp batch; one map result per task, measured by
    :func:`measure_point` on its world's walk."""
    t0, c0 = time.perf_counter(), time.process_time()
    first = tasks[idx[0]]
    gait = map_gait(first["gait_spec"], first.get("robot", THREE_LINK), first.get("other_robot", False))
    sts = [settings_of(backend.settings(tasks[i]["point"]))[0] for i in idx]
    runs = run_many(gait, first["n_steps"], sts, options=WalkOptions(record_traj=True))
    wall, cpu = (time.perf_counter() - t0) / len(idx), (time.process_time() - c0) / len(idx)
    out = []
    for i, st, run in zip(idx, sts, runs):
        res = measure_point(**_task_args(tasks[i]), walk=lambda g, p, n, run=run: run)
        res["impact"] = res.get("impact", {}) | {"engine": IMPACT_ENGINE}
        res.update(
            impact_mjwarp=_warp_impact(gait, st),
            engine="mjwarp",
            mjwarp=run.info.get("mjwarp", {}),
            wall_time=res.get("wall_time", 0.0) + wall,
            cpu_time=res.get("cpu_time", 0.0) + cpu,
        )
        out.append(res)
    return out


def run_points(tasks: list[dict], journal=None, resume: bool = False, progress: bool = True) -> list[dict]:
    """Every task's map result (the journal's where ``resume`` finds them), walked in MJWarp batches."""
    require()  # a missing [warp] extra is one line before any file is written
    book = Journal(journal, tasks, "settings map (mjwarp)", resume) if journal is not None else None
    done = dict(book.done) if book is not None else {}
    pending = [i for i in range(len(tasks)) if i not in done]
    for k, idx in enumerate(groups(tasks, pending)):
        if progress:
            t = tasks[idx[0]]
            where = f"robot {t.get('robot', THREE_LINK)}, gait {t['gait_spec']}"
            print(f"[study] mjwarp batch {k + 1}: {len(idx)} world(s) of {where}", file=sys.stderr, flush=True)
        for i, res in zip(idx, measure_batch(tasks, idx)):
            done[i] = book.record(i, res) if book is not None else res
    return [done[i] for i in range(len(tasks))]
