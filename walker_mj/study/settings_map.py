"""The settings map: MuJoCo's steady-state and impact errors against the ideal model, one setting at a time.

:func:`run_map` measures every point of :func:`walker_mj.study.grid.axes` (plus the presets and MuJoCo's defaults one
at a time) for every map gait, in parallel on :func:`walker_mj.runner.tasks.run_tasks`; :func:`fit_slope` gives the
convergence order of an error along a log axis; :func:`expectations` the table 'what to expect at MuJoCo's defaults'.
The result is one JSON-ready dict (see :func:`run_map`).  One map for every robot: the seed's walker (its library
gaits) and any described robot (its gaits) get the same points and the same measures
(:func:`walker_mj.study.measure.measure_point`, on the generic stack).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import platform
import time

import mujoco
import numpy as np

from walker_mj.gait.library import map_gaits
from walker_mj.provenance import stamp
from walker_mj.robot import load_robot
from walker_mj.study import backend, grid
from walker_mj.runner.tasks import run_tasks
from walker_mj.runner.journal import Journal
from walker_mj.study.measure import THREE_LINK, failed_point, map_gait, measure_point

METRICS = (
    ("walk", "period_rel_error", "period"),
    ("walk", "dq1_minus_rel_error", "dq1-"),
    ("impact", "dq_plus_error", "impact dq+"),
)
"""(section, key, label) of the three errors the map plots."""

MIN_EXCESS = 2e-4
"""Excess errors below this (0.02 %, about the per-step jitter of a regular walk) are not fitted."""

MIN_R2 = 0.8
"""Below this coefficient of determination the fit is reported as 'no power law'."""


JOURNAL = "points.jsonl"
"""The map's results journal in its output folder while it runs (one JSON line per finished point)."""


def build_tasks(
    gaits, quick: bool, n_steps: int, tail: int, fine: bool = False, robot: dict | None = None
) -> list[dict]:
    """Keyword arguments of :func:`measure_point` for every (gait, axis, value), presets and default rows;
    ``robot``: the tasks' ``robot`` and ``other_robot`` (default the seed's walker)."""
    rows = [(ax.name, v, p) for ax in grid.axes(quick, fine) for v, p in zip(ax.values, ax.points)]
    rows += [("preset", name, {"preset": name}) for name in backend.presets()]
    rows += [("default_alone", label, p) for label, p in grid.default_alone(quick)]
    run = {"n_steps": n_steps, "tail": tail} | (robot or {"robot": THREE_LINK, "other_robot": False})
    return [{"gait_spec": g, "point": p, "axis": a, "value": v} | run for g in gaits for a, v, p in rows]


def dedupe(tasks: list[dict]) -> tuple[list[dict], list[int]]:
    """The tasks with distinct (gait, effective MuJoCo settings), and each task's index among them."""
    first: dict = {}  # (gait, effective settings) -> (its index among the distinct tasks, the first such task)
    index = []
    for t in tasks:
        st = {k: v for k, v in backend.settings(t["point"]).to_dict().items() if k != "name"}
        index.append(first.setdefault((t["gait_spec"], json.dumps(st, sort_keys=True)), (len(first), t))[0])
    return [t for _, t in first.values()], index


def figure(res: dict, section: str, key: str) -> float:
    """A point's figure ``res[section][key]`` as a float (nan where missing or not finite)."""
    v = res.get(section, {}).get(key)
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else math.nan


def rows_of(mp: dict, axis: str, gait: str | None = None) -> list[dict]:
    """The map's points on ``axis`` (of ``gait``; None: every gait), by gait then value."""
    return sorted(
        (r for r in mp["results"] if r["axis"] == axis and (gait is None or r["gait"] == gait)),
        key=lambda r: (r["gait"], r["value"]),
    )


def point(results: list[dict], axis: str, gait: str, value) -> dict:
    """The result of the map's point (``axis``, ``gait``, ``value``)."""
    return next(r for r in results if r["axis"] == axis and r["gait"] == gait and r["value"] == value)


def fit_slope(x, y) -> dict:
    """Power law of the error's excess over its value at the axis' most ideal point.

    The error at the smallest ``x`` (stiffest contact, smallest timestep or radius) is the floor left by the other
    settings, ``e0``; the factor's own contribution is ``e(x) - e0``, fitted as ``log10|e - e0| = a + p log10 x`` over
    the points whose excess is at least :data:`MIN_EXCESS`.  Returns ``slope`` p (nan with fewer than two points),
    ``coef`` (p, a), ``floor`` e0, ``sign`` of the excess, ``r2``, ``x_range``, ``n`` and ``power_law``: at least four
    points, one sign of the excess and r2 >= MIN_R2.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    good = np.isfinite(x) & np.isfinite(y) & (x > 0)
    nan = {"slope": math.nan, "coef": None, "x_range": None, "r2": math.nan, "power_law": False}
    if good.sum() < 3:
        return {**nan, "n": 0, "floor": math.nan, "sign": 0}
    x, y = x[good], y[good]
    i0 = int(np.argmin(x))
    e0 = float(y[i0])
    ex = y - e0
    sel = (np.arange(len(x)) != i0) & (np.abs(ex) >= MIN_EXCESS)
    sign = int(np.sign(np.sum(ex[sel]))) if sel.any() else 0
    monotone = bool(sel.any() and np.all(np.sign(ex[sel]) == sign))
    if sel.sum() < 2:
        return {**nan, "n": int(sel.sum()), "floor": e0, "sign": sign}
    lx, ly = np.log10(x[sel]), np.log10(np.abs(ex[sel]))
    p, a = np.polyfit(lx, ly, 1)
    res = ly - (a + p * lx)
    ss = float(np.sum((ly - ly.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / ss if ss > 0 else 1.0
    return {
        "slope": float(p),
        "coef": [float(p), float(a)],
        "n": int(sel.sum()),
        "floor": e0,
        "sign": sign,
        "r2": r2,
        "power_law": bool(r2 >= MIN_R2 and sel.sum() >= 4 and monotone),
        "x_range": [float(x[sel].min()), float(x[sel].max())],
    }


def fits(results: list[dict], gaits, axes: list[dict]) -> dict:
    """Slopes per (axis, gait, metric) on the log axes; walk errors use regular walks only."""
    out: dict = {}
    for ax in (a for a in axes if a["log"]):
        out[ax["name"]] = {}
        for g in gaits:
            rows = [r for r in results if r["axis"] == ax["name"] and r["gait"] == g]
            out[ax["name"]][g] = {}
            for sec, key, _ in METRICS:
                used = [r for r in rows if sec == "impact" or r.get("walk", {}).get("regular")]
                out[ax["name"]][g][key] = fit_slope([r["value"] for r in used], [figure(r, sec, key) for r in used])
    return out


def expectations(results: list[dict], gaits) -> list[dict]:
    """Rows of 'what to expect at MuJoCo's defaults': per default-valued setting and gait, the errors."""
    rows = []
    labels = list(dict.fromkeys(r["value"] for r in results if r["axis"] == "default_alone"))
    for label in labels:
        row = {"setting": label, "gaits": {}}
        for g in gaits:
            r = point(results, "default_alone", g, label)
            w, imp = r.get("walk", {}), r.get("impact", {})
            row["gaits"][g] = {key: figure(r, sec, key) for sec, key, _ in METRICS} | {
                "period_spread": figure(r, "walk", "period_spread"),
                "peak_torque": figure(r, "walk", "peak_torque"),
                "status": w.get("status", "error"),
                "steps": w.get("steps", 0),
                "regular": bool(w.get("regular")),
                "impact_duration": imp.get("duration"),
                "timeconst_effective": r.get("effective", {}).get("timeconst_effective"),
            }
        rows.append(row)
    return rows


def clamped_points(results: list[dict]) -> list[dict]:
    """The points where MuJoCo raised solref's time constant to 2 timesteps (one per setting)."""
    out: dict = {}
    for r in results:
        e = r.get("effective", {})
        if e.get("clamped"):
            keys = ("timestep", "timeconst_requested", "timeconst_effective")
            out.setdefault((e["timestep"], e["timeconst_requested"]), {k: e[k] for k in keys} | {"axis": r["axis"]})
    return list(out.values())


def run_map(
    gaits=None,
    quick: bool = False,
    n_steps: int = 24,
    tail: int = 8,
    jobs: int = 2,
    progress: bool = True,
    fine: bool = False,
    scheduler=None,
    journal=None,
    resume: bool = False,
    keep_going: bool = False,
    engine: str = "mujoco",
    robot: dict | None = None,
) -> dict:
    """Measure the map of ``gaits`` (default: the robot's map gaits, :func:`~walker_mj.gait.library.map_gaits`) of
    ``robot`` (``{"robot": name or description file, "other_robot": bool}``, default the seed's walker; ``engine``:
    ``mujoco``, or ``mjwarp``: the points as worlds of MJWarp batches, :mod:`walker_mj.study.mjwarp_map`).

    ``fine`` takes :data:`walker_mj.study.grid.FINE` times as many points per axis; the points run on
    :func:`walker_mj.runner.tasks.run_tasks` (``jobs`` local Dask workers, or the cluster at ``scheduler``), streamed
    to ``journal`` (``resume``: skip the points it holds); a point whose worker dies stops the map, or with
    ``keep_going`` is recorded as an error.

    Returns a JSON-ready dict: ``results`` (one per point and gait, see :func:`measure_point`), ``fits``,
    ``expectations``, ``clamped``, ``axes`` (name, title, unit, scale, held, values, log), ``presets`` (resolved
    overrides), and the run's ``n_steps``, ``tail``, ``jobs``, ``quick``, ``fine``, ``wall_time`` [s] (of this run;
    ``n_resumed`` points came from the journal), ``cpu_seconds`` (process CPU time summed over the measured points),
    ``load_average`` (the machine's 1-minute load at start and end), ``n_points``, ``n_measured`` (distinct settings
    actually run; a setting on several axes runs once and its copies say ``shared``) and ``platform``.
    """
    robot = robot or {"robot": THREE_LINK, "other_robot": False}
    gaits = list(gaits or map_gaits(load_robot(robot["robot"])))
    first = map_gait(gaits[0], **robot)  # a gait that cannot be resolved fails here, before any point runs
    tasks = build_tasks(gaits, quick, n_steps, tail, fine, robot)
    unique, index = dedupe(tasks)
    n_resumed = len(Journal(journal, unique, "settings map", True).done) if resume and journal else 0
    load0 = os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan
    t0 = time.perf_counter()
    runner = {"jobs": jobs, "scheduler": scheduler, "journal": journal, "resume": resume, "keep_going": keep_going}
    done = measure(unique, engine, progress, **runner)
    wall = time.perf_counter() - t0
    results = point_results(tasks, index, unique, done)
    mp = {
        "results": results,
        "gaits": gaits,
        "presets": backend.presets(),
        "axes": axes_dicts(quick, fine),
        "matched": grid.matched_text(),
        "gains": {"kp": first.default_gains.kp, "kd": first.default_gains.kd},
        "robot": robot,
        "identity": first.identity(),
        "labels": {g: gait_text(g, robot) for g in gaits},
        "quick": quick,
        "fine": fine,
        "n_steps": n_steps,
        "tail": tail,
        "scheduler": _where(scheduler),
        "jobs": jobs,
        "wall_time": wall,
        "n_resumed": n_resumed,
        "cpu_seconds": float(sum(r.get("cpu_time", 0.0) for r in done)),
        "load_average": [load0, os.getloadavg()[0] if hasattr(os, "getloadavg") else math.nan],
        "n_points": len(results),
        "n_measured": len(unique),
        "platform": {"python": platform.python_version(), "machine": platform.machine(), "mujoco": mujoco.__version__},
        "provenance": stamp(),
        "engine": engine,
    }
    return summarize(mp)


def measure(unique: list[dict], engine: str, progress: bool, *, jobs, scheduler, journal, resume, keep_going):
    """Every distinct point measured: MuJoCo's on :func:`~walker_mj.runner.tasks.run_tasks` (Dask), MJWarp's as the
    worlds of its batches in this process."""
    if engine == "mjwarp":
        from walker_mj.study.mjwarp_map import run_points  # the [warp] extra, imported on use

        return run_points(unique, journal=journal, resume=resume, progress=progress)
    on_death = failed_point if keep_going else None
    runner = {"jobs": jobs, "scheduler": scheduler, "journal": journal, "resume": resume, "on_death": on_death}
    return run_tasks(measure_point, unique, label="settings map", progress=progress, **runner)


def point_results(tasks: list[dict], index: list[int], unique: list[dict], done: list[dict]) -> list[dict]:
    """One result per task: its distinct point's measure, under the task's own axis and value (a setting reached
    from several axes is measured once, its copies ``shared``)."""
    return [
        {
            **done[i],
            "axis": t["axis"],
            "value": t["value"],
            "point": dict(t["point"]),
            "shared": unique[i]["axis"] != t["axis"] or unique[i]["value"] != t["value"],
        }
        for t, i in zip(tasks, index)
    ]


def gait_text(spec: str, robot: dict) -> str:
    """A map gait in words: the seed's walker's library names (:data:`~walker_mj.study.grid.GAIT_LABELS`), else the
    gait's name and its designed speed."""
    if spec in grid.GAIT_LABELS:
        return grid.GAIT_LABELS[spec]
    gait = map_gait(spec, **robot)
    return f"{gait.name} {gait.metrics['speed']:.2f} m/s"


def _where(scheduler) -> str:
    """Where the map ran, in words (a scheduler address, or the local default)."""
    if scheduler is None:
        return "local"
    return scheduler if isinstance(scheduler, str) else str(getattr(scheduler, "scheduler", scheduler))


def axes_dicts(quick: bool, fine: bool = False) -> list[dict]:
    """The map's axes as JSON-ready dicts (name, title, unit, scale, held, values, log)."""
    return [
        {k: v for k, v in dataclasses.asdict(a).items() if k != "points"} | {"values": list(a.values)}
        for a in grid.axes(quick, fine)
    ]


def summarize(mp: dict) -> dict:
    """Add (or recompute) the map's derived parts from its ``results``: ``fits``, ``expectations``, ``clamped``,
    ``axes`` and ``presets`` (so a replot applies the current analysis)."""
    gaits, results = mp["gaits"], mp["results"]
    if "axes" not in mp:  # the axes of a map are those it was run with (a replot keeps them)
        mp["axes"] = axes_dicts(mp["quick"])
    if "presets" not in mp:
        mp["presets"] = backend.presets()
    mp.update(
        fits=fits(results, gaits, mp["axes"]),
        expectations=expectations(results, gaits),
        clamped=clamped_points(results),
    )
    return mp
