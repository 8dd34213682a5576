"""A described robot's MuJoCo settings map: ``walker-mj study [--quick] --robot NAME|FILE``.

The three-link map's points (:func:`walker_mj.study.grid.axes`: one setting at a time on the matched contact, the
presets, :func:`~walker_mj.study.grid.default_alone`'s rows), each a MuJoCo walk of the robot's gait through the
registered engine (:mod:`walker_mj.engines`) at that point's :class:`~walker_mj.sim.mujoco_settings.MujocoSettings`
(:func:`walker_mj.study.backend.settings`), under the gait's own law.  Each point records the loop's status, the
steps walked, the steady period, step length and dq1- (mean of the last ``tail`` steps) against the designed orbit
(the zero dynamics' fixed point, which the ideal engine walks to about 1e-10: docs/robots.md), MuJoCo's effective
contact time constant (after its safety clamp) and the wall time.  One process, one point after the other.  Writes
``robot_map.json``, ``report.md`` and ``figures/robot_map.png`` into one staged folder.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from walker_mj import engines
from walker_mj.plots import plt, save_figure
from walker_mj.provenance import made_with, stamp
from walker_mj.sim.outcome import COMPLETED
from walker_mj.study import backend, grid
from walker_mj.util.atomic import atomic_write_json, atomic_write_text, staged_folder
from walker_mj.util.report import md_table, pct

FILES = ("report.md", "robot_map.json", "figures/robot_map.png")
"""What the map writes, relative to its folder."""
MEASURES = ("period", "step_length", "dq1_minus")


def points(quick: bool) -> list[dict]:
    """(axis, value, point) of every point of the map, settings that coincide kept once (the first)."""
    rows = [(ax.name, v, p) for ax in grid.axes(quick) for v, p in zip(ax.values, ax.points)]
    rows += [("preset", name, {"preset": name}) for name in backend.presets()]
    rows += [("default_alone", label, p) for label, p in grid.default_alone(quick)]
    seen, out = set(), []
    for axis, value, point in rows:
        st = backend.settings(point).to_dict()
        st.pop("name", None)
        key = json.dumps(st, sort_keys=True)
        if key not in seen:
            seen.add(key)
            out.append({"axis": axis, "value": value, "point": point})
    return out


def measure(gait, point: dict, steps: int, tail: int) -> dict:
    """One walk at ``point``: status, steps, steady errors against the design, MuJoCo's effective settings."""
    from walker_mj.sim.mujoco_robot import RobotWalker  # imports mujoco: not at this module's import (MUJOCO_GL)

    st = backend.settings(point)
    eff = RobotWalker(gait.plant, st).effective
    ref = gait.reference()
    design = {"period": ref.period, "step_length": ref.step_length, "dq1_minus": ref.dq1_minus}
    t0 = time.perf_counter()
    run = engines.get("mujoco").run(gait, steps, settings=st, gains=gait.default_gains)
    wall = time.perf_counter() - t0
    errors = {k: None for k in MEASURES}
    if run.steps:
        for k in MEASURES:
            errors[k] = float((np.mean(run.column(k)[-tail:]) - design[k]) / abs(design[k]))
    contact = eff["contact"]
    return {
        "status": run.status,
        "message": run.message,
        "steps": len(run.steps),
        "vs_design": errors,
        "settings": st.text(),
        "timeconst_requested": contact.get("timeconst_requested"),
        "timeconst_effective": contact.get("timeconst"),
        "wall_s": wall,
    }


def run_robot_map(gait, quick: bool, steps: int, tail: int, progress=None) -> dict:
    """Every point of the map (module docstring); the map's document."""
    progress = progress or (lambda line: None)
    pts, results = points(quick), []
    load0, t0 = os.getloadavg()[0], time.perf_counter()
    for k, p in enumerate(pts):
        results.append({**p, **measure(gait, p["point"], steps, tail)})
        progress(f"[study] {k + 1}/{len(pts)} {p['axis']} = {p['value']}: {results[-1]['status']}")
    return {
        "robot": gait.robot.name,
        "gait": str(gait.path),
        "designed_period": gait.reference().period,
        "quick": quick,
        "steps": steps,
        "tail": tail,
        "results": results,
        "wall_s": time.perf_counter() - t0,
        "load_average": [load0, os.getloadavg()[0]],
        "provenance": stamp(),
    }


def _table(mp: dict) -> str:
    rows = [["axis", "value", "status", "steps", "period, step, dq1- vs design", "time constant (effective) [s]"]]
    for r in mp["results"]:
        walked = r["status"] in COMPLETED
        errs = ", ".join(pct(r["vs_design"][k], sign=True) if walked else "-" for k in MEASURES)
        tc = r["timeconst_effective"]
        rows.append([r["axis"], r["value"], r["status"], r["steps"], errs, "-" if tc is None else f"{tc:g}"])
    return md_table(rows)


def _figure(mp: dict, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 3.4))
    for name in dict.fromkeys(r["axis"] for r in mp["results"] if r["axis"] not in ("preset", "default_alone")):
        sel = [r for r in mp["results"] if r["axis"] == name and r["vs_design"]["period"] is not None]
        if sel:
            x = [float(r["value"]) for r in sel]
            y = [100 * abs(r["vs_design"]["period"]) for r in sel]
            ax.plot(x, y, "o-", ms=4, lw=1, label=name)
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_xlabel("the axis' setting (SI units)")
    ax.set_ylabel("|steady period - designed| [%]")
    ax.set_title(f"{mp['robot']} in MuJoCo: one setting at a time on the matched contact", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def write_robot_map(mp: dict, out: str | Path, command: str = "") -> Path:
    """``report.md``, ``robot_map.json`` and the figure into ``out`` (one staged folder); the report's path."""
    load = mp["load_average"]
    text = "\n".join(
        [
            f"# {mp['robot']}: MuJoCo's errors over its settings" + (" (quick: few points)" if mp["quick"] else ""),
            "",
            f"Gait `{mp['gait']}` (designed period {mp['designed_period']:.4f} s), {mp['steps']} steps per point, steady "
            f"figures the mean of the last {mp['tail']} steps against the designed orbit (the zero dynamics' fixed "
            f"point); every point a walk through the registered MuJoCo engine under the gait's own law. `{command}`",
            "",
            _table(mp),
            "",
            "![period error against each setting](figures/robot_map.png)",
            "",
            f"{len(mp['results'])} points in {mp['wall_s']:.1f} s wall, one after the other in one process (load "
            f"average {load[0]:.1f} at the start, {load[1]:.1f} at the end, {os.cpu_count()} CPUs). {made_with(mp['provenance'])}",
            "",
        ]
    )
    with staged_folder(out) as stage:
        (stage / "figures").mkdir()
        _figure(mp, stage / "figures" / "robot_map.png")
        atomic_write_json(stage / "robot_map.json", {**mp, "command": command})
        atomic_write_text(stage / "report.md", text)
    return Path(out) / "report.md"
