"""The push sweep of a described robot in MuJoCo: ``walker-mj sweep push --robot NAME|FILE``.

The three-link push sweep's cases (:func:`walker_mj.robust.sweeps.make_cases`: horizontal impulses P on the torso,
forward and backward, at the gait phases ``push_phases`` of step :data:`~walker_mj.robust.sweeps.PUSH_STEP`, P up
to ``push_max`` in ``n`` levels), each walked through the registered MuJoCo engine (:mod:`walker_mj.engines`) with
the push as the loop's hook (:class:`~walker_mj.robust.sweeps.Push`: the force P / control period on the torso
body's centre of mass for one control period) and the motors limited (default
:data:`~walker_mj.robust.sweeps.LIMIT_FACTOR` times the gait's design peak), judged by the loop against the
designed orbit.  One process, one walk after the other.  Writes ``sweep_push.json`` (every walk: inputs, status,
message, steps, push time, peak motor torque, periods; the settings, limit, provenance) and ``sweep_push.png``.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from pathlib import Path

import numpy as np

from walker_mj import engines
from walker_mj.plots import plt, save_figure
from walker_mj.provenance import stamp
from walker_mj.robust.sweeps import LIMIT_FACTOR, PUSH_STEP, Push, SweepSpec, make_cases, quiet_mujoco_warnings
from walker_mj.util.atomic import atomic_write_json

FILES = ("sweep_push.json", "sweep_push.png")
"""What the sweep writes into its folder."""


def sweep_limit(gait, spec: SweepSpec) -> float:
    """The motor limit of every walk [N m]: ``spec.torque_limit``, else LIMIT_FACTOR x the design peak."""
    return float(spec.torque_limit) if spec.torque_limit is not None else LIMIT_FACTOR * gait.metrics["max_torque"]


def _walk(gait, case: dict, settings, options, body: int, control_dt: float, limit: float) -> dict:
    """One pushed walk as a JSON-ready row."""
    push = case["push"]
    hook = Push(body, push["step"], push["phase"], push["impulse"], control_dt)
    t0 = time.perf_counter()
    with quiet_mujoco_warnings():
        run = engines.get("mujoco").run(
            gait,
            int(case["n_steps"]),
            settings=settings,
            gains=gait.default_gains,
            torque_limit=limit,
            hook=hook,
            options=options,
        )
    return {
        "inputs": {"push": dict(push), "n_steps": int(case["n_steps"])},
        "status": run.status,
        "message": run.message,
        "steps": run.n_steps,
        "push_time": hook.t_applied,
        "peak_motor_torque": float(max(s.peak_torque for s in run.steps)) if run.steps else None,
        "periods": run.column("period").tolist(),
        "wall_s": time.perf_counter() - t0,
    }


def largest_survived(runs: list[dict]) -> dict:
    """Per direction and phase, the largest impulse up to which every push walked ``ok`` [N s] (0: the smallest
    failed)."""
    out = {}
    for direction, sign in (("forward", 1.0), ("backward", -1.0)):
        per = {}
        for ph in sorted({r["inputs"]["push"]["phase"] for r in runs}):
            sel = sorted(
                (abs(r["inputs"]["push"]["impulse"]), r["status"] == "ok")
                for r in runs
                if r["inputs"]["push"]["phase"] == ph and math.copysign(1.0, r["inputs"]["push"]["impulse"]) == sign
            )
            best = 0.0
            for mag, ok in sel:
                if not ok:
                    break
                best = mag
            per[f"{ph:g}"] = best
        out[direction] = per
    return out


def run_robot_push(gait, spec: SweepSpec, settings=None, out: str | Path | None = None, progress=None) -> dict:
    """Run the sweep (module docstring); write its files into ``out`` (if given); returns the document."""
    import mujoco  # on use, as in walker_mj.robust.sweeps: importing this module must not load mujoco before MUJOCO_GL

    from walker_mj.sim.mujoco_robot import RobotWalker  # (imports mujoco)
    from walker_mj.sim.mujoco_sim import mujoco_settings  # (imports mujoco)

    progress = progress or (lambda line: None)
    st, opt = mujoco_settings(settings)
    if not spec.scuff_check:
        opt = dataclasses.replace(opt, scuff_depth=None)
    walker = RobotWalker(gait.plant, st)
    body = mujoco.mj_name2id(walker.model, mujoco.mjtObj.mjOBJ_BODY, gait.plant.torso.name)
    limit = sweep_limit(gait, spec)
    cases = make_cases("push", spec)
    load0, runs = os.getloadavg()[0], []
    for k, case in enumerate(cases):
        runs.append(_walk(gait, case, st, opt, body, walker.control_dt, limit))
        r = runs[-1]
        progress(
            f"[sweep] {k + 1}/{len(cases)}: {case['push']['impulse']:+g} N s at s = {case['push']['phase']:g}: {r['status']}"
        )
    doc = {
        "kind": "push",
        "robot": gait.robot.name,
        "gait": str(gait.path),
        "designed_period": gait.reference().period,
        "design_peak_motor_torque": gait.metrics["max_torque"],
        "motor_torque_limit": limit,
        "push_step": PUSH_STEP,
        "mujoco": st.text(),
        "scuff_check": spec.scuff_check,
        "summary": {"largest_push_survived": largest_survived(runs), "unit": "N s"},
        "runs": runs,
        "load_average": [load0, os.getloadavg()[0]],
        "provenance": stamp(),
    }
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        plot(doc, out / FILES[1])
        atomic_write_json(out / FILES[0], doc)
    return doc


def plot(doc: dict, path: Path) -> None:
    """Steps walked after the push against the signed impulse, one line per push phase."""
    fig, ax = plt.subplots(figsize=(7, 3.4))
    runs = doc["runs"]
    for ph in sorted({r["inputs"]["push"]["phase"] for r in runs}):
        sel = sorted(
            (r["inputs"]["push"]["impulse"], r["steps"], r["status"])
            for r in runs
            if r["inputs"]["push"]["phase"] == ph
        )
        line = ax.plot([s[0] for s in sel], [s[1] for s in sel], "-", lw=0.8, label=f"s = {ph:g}")[0]
        bad = [s for s in sel if s[2] != "ok"]
        ax.plot([s[0] for s in bad], [s[1] for s in bad], "x", color=line.get_color(), ms=6)
    ax.set_xlabel("push impulse on the torso [N s] (+: forward); x: not ok")
    ax.set_ylabel("steps walked")
    ax.set_title(
        f"{doc['robot']} in MuJoCo, pushes in step {doc['push_step']}, motors <= {doc['motor_torque_limit']:.1f} N m",
        fontsize=9,
    )
    ax.legend(fontsize=7, title="push phase", title_fontsize=7)
    ax.set_ylim(0, max(r["inputs"]["n_steps"] for r in runs) + 1)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_xlim(np.array(ax.get_xlim()))
    fig.tight_layout()
    save_figure(fig, path)
