"""A described robot's settings map (``walker-mj study --robot NAME|FILE``): MuJoCo's steady walk against the
designed orbit, one setting at a time.

The points are the three-link map's (:func:`walker_mj.study.grid.axes`, the presets, MuJoCo's defaults alone;
:mod:`walker_mj.study.backend` turns each into MuJoCo settings); each is walked by the registered MuJoCo engine
(:func:`walker_mj.engines.get`) on the robot's generated MJCF from the gait's post-impact state, feedback
linearisation at the gait's gains, and measured against the zero dynamics' designed orbit: the mean period and
pre-impact stance rate dq1- of the last ``tail`` steps (errors relative to the designed values), the per-step
period spread, the peak motor torque and the loop's status.  What the three-link map adds is not measured here:
the isolated impact (``compare.impact``, written for the three-link walker), the stance foot's sink and the
fitted convergence slopes.  Writes ``settings_map.json``, ``report.md`` and ``errors.png`` into the output folder.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import numpy as np

from walker_mj import engines
from walker_mj.provenance import made_with, stamp
from walker_mj.robust.runner import run_tasks
from walker_mj.sim.outcome import completed
from walker_mj.study import backend, grid
from walker_mj.util.atomic import atomic_write_json, atomic_write_text, check_writable, staged_folder
from walker_mj.walk.rules import WalkOptions

FILES = ("settings_map.json", "report.md", "errors.png")
"""What the map writes (relative to its folder)."""


def tasks(gait, quick: bool, fine: bool, n_steps: int, tail: int) -> list[dict]:
    """Keyword arguments of :func:`robot_point` for every axis value, preset and default-alone row."""
    out = [
        {"gait": gait, "point": p, "axis": ax.name, "value": v}
        for ax in grid.axes(quick, fine)
        for v, p in zip(ax.values, ax.points)
    ]
    out += [{"gait": gait, "point": {"preset": n}, "axis": "preset", "value": n} for n in backend.presets()]
    out += [
        {"gait": gait, "point": p, "axis": "default_alone", "value": label} for label, p in grid.default_alone(quick)
    ]
    for t in out:
        t.update(n_steps=n_steps, tail=tail)
    return out


def _tail(run, key: str, tail: int) -> float:
    values = run.column(key)
    return float(np.mean(values[-tail:])) if values.size >= tail else math.nan


def walk_figures(gait, run, n_steps: int, tail: int) -> dict:
    """A walk's figures against the designed orbit (see the module docstring)."""
    ref = gait.reference()
    per, dq1 = _tail(run, "period", tail), _tail(run, "dq1_minus", tail)
    last = run.column("period")[-tail:]
    return {
        "status": run.status,
        "message": run.message,
        "steps": run.n_steps,
        "walked": completed(run.status) and run.n_steps >= n_steps,
        "period": per,
        "period_rel_error": per / ref.period - 1.0,
        "dq1_minus_rel_error": dq1 / ref.dq1_minus - 1.0,
        "period_spread": float((last.max() - last.min()) / last.mean()) if last.size >= tail else math.nan,
        "peak_torque": float(max(s.peak_torque for s in run.steps)) if run.steps else math.nan,
    }


def robot_point(gait, point: dict, n_steps: int, tail: int, axis: str, value) -> dict:
    """Walk and measure one point (a picklable task); a walk that cannot run is recorded as its ``error``."""
    t0 = time.perf_counter()
    out = {"axis": axis, "value": value, "point": dict(point)}
    try:
        st = backend.settings(point)
        run = engines.get("mujoco").run(
            gait, n_steps, settings=st, gains=gait.default_gains, options=WalkOptions(record_traj=False)
        )
        out["walk"] = walk_figures(gait, run, n_steps, tail)
        eff = run.info.get("mujoco", {})
        out["effective"] = {"name": st.name, "warnings": list(eff.get("warnings", []))}
    except Exception as exc:  # noqa: BLE001 - a setting MuJoCo cannot run is a result of the map, not a crash
        out["error"] = f"{type(exc).__name__}: {exc}"
    out["wall_time"] = time.perf_counter() - t0
    return out


def run_robot_map(gait, quick: bool, fine: bool, n_steps: int, tail: int, jobs: int, progress: bool, scheduler=None):
    """Measure every point; the map's document."""
    todo = tasks(gait, quick, fine, n_steps, tail)
    load0, t0 = os.getloadavg()[0], time.perf_counter()
    results = run_tasks(robot_point, todo, jobs=jobs, label="settings map", progress=progress, scheduler=scheduler)
    return {
        "identity": gait.identity(),
        "gait": gait.name,
        "designed": {"period": gait.reference().period, "dq1_minus": gait.reference().dq1_minus},
        "gains": {"kp": gait.default_gains.kp, "kd": gait.default_gains.kd},
        "axes": [
            {"name": a.name, "title": a.title, "unit": a.unit, "scale": a.scale, "log": a.log}
            for a in grid.axes(quick, fine)
        ],
        "matched": grid.matched_text(),
        "quick": quick,
        "fine": fine,
        "n_steps": n_steps,
        "tail": tail,
        "jobs": jobs,
        "results": results,
        "n_points": len(results),
        "wall_time": time.perf_counter() - t0,
        "load_average": [load0, os.getloadavg()[0]],
        "cpus": os.cpu_count(),
        "provenance": stamp(),
    }


def _cell(r: dict) -> str:
    w = r.get("walk")
    if w is None:
        return f"error: {r.get('error', '')}"
    if not w["walked"]:
        return f"{w['status']} after {w['steps']} steps"
    return f"{100 * w['period_rel_error']:+.2f} % / {100 * w['dq1_minus_rel_error']:+.2f} % ({w['status']})"


def _value_text(axis: dict | None, value) -> str:
    if axis is None or not isinstance(value, (int, float)):
        return str(value)
    return f"{value * axis['scale']:g} {axis['unit']}".strip()


def markdown(doc: dict) -> str:
    """The map's report."""
    ident, axes = doc["identity"], {a["name"]: a for a in doc["axes"]}
    lines = [
        f"# MuJoCo settings map of robot `{ident['robot']}`: its walk against the designed orbit",
        "",
        f"Each point walks gait `{doc['gait']}` of robot `{ident['robot']}` (sha256 {ident['robot_sha256'][:12]}) "
        f"{doc['n_steps']} steps in MuJoCo from its post-impact state (feedback linearisation, Kp "
        f"{doc['gains']['kp']:g}, Kd {doc['gains']['kd']:g}) and measures the mean period and dq1- of the last "
        f"{doc['tail']} steps against the designed orbit's (period {doc['designed']['period']:.6f} s, dq1- "
        f"{doc['designed']['dq1_minus']:.4f} rad/s). One setting varies at a time, the others stay at `matched` "
        f"({doc['matched']}). Not measured for a described robot (the three-link map has them): the isolated "
        "impact's dq+, the stance foot's sink, fitted slopes."
        + (" **Quick mode (few points): not the full map.**" if doc["quick"] else ""),
        "",
        f"{doc['n_points']} points on {doc['jobs']} worker(s): {doc['wall_time']:.0f} s wall; load average "
        f"{doc['load_average'][0]:.1f} at the start, {doc['load_average'][1]:.1f} at the end on {doc['cpus']} CPUs.",
    ]
    for name in dict.fromkeys(r["axis"] for r in doc["results"]):
        title = axes[name]["title"] if name in axes else {"preset": "presets"}.get(name, "MuJoCo's defaults alone")
        lines += ["", f"## {title[0].upper() + title[1:]}", "", "| value | period / dq1- error (status) |", "|---|---|"]
        lines += [
            f"| {_value_text(axes.get(name), r['value'])} | {_cell(r)} |" for r in doc["results"] if r["axis"] == name
        ]
    lines += ["", "![errors](errors.png)", "", made_with(doc["provenance"]), ""]
    return "\n".join(lines)


def plot(doc: dict, path: Path) -> Path:
    """Period and dq1- errors against each axis' values (walks of every step only)."""
    from walker_mj.plots import plt, save_figure  # matplotlib is heavy: loaded when a figure is drawn

    axes = doc["axes"]
    fig, grid_ax = plt.subplots(1, len(axes), figsize=(3.2 * len(axes), 3.2), squeeze=False, layout="constrained")
    for ax, a in zip(grid_ax[0], axes):
        rows = [r for r in doc["results"] if r["axis"] == a["name"] and r.get("walk", {}).get("walked")]
        x = [r["value"] * a["scale"] for r in rows]
        for key, label in (("period_rel_error", "period"), ("dq1_minus_rel_error", "dq1-")):
            ax.plot(x, [100 * r["walk"][key] for r in rows], "o-", ms=4, label=label)
        if a["log"]:
            ax.set_xscale("log")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_title(a["title"], fontsize=7)
        ax.set_xlabel(a["unit"] or "value")
    grid_ax[0][0].set_ylabel("error against the designed orbit [%]")
    grid_ax[0][0].legend(fontsize=7)
    return save_figure(fig, path)


def check_outputs(folder: Path, force: bool) -> None:
    """Refuse existing outputs (unless ``force``) before any work."""
    for name in FILES:
        check_writable(folder / name, force)


def write_robot_map(doc: dict, folder: str | Path) -> Path:
    """Write :data:`FILES` into ``folder`` (all or none); report.md's path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with staged_folder(folder) as stage:
        atomic_write_json(stage / "settings_map.json", doc)
        plot(doc, stage / "errors.png")
        atomic_write_text(stage / "report.md", markdown(doc))
    return folder / "report.md"
