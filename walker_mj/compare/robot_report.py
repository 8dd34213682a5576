"""A described robot's engine comparison (``walker-mj compare --robot NAME|FILE``): every engine on one gait.

Walks the robot's gait in the ideal engine and in each engine asked for (MuJoCo at the settings given, Drake with
its contact mapped from the MJCF), through the registry (:func:`walker_mj.engines.get`), one after the other in this
process; with the settings slice, MuJoCo also at its own defaults and at the settings given with one field at a time
set to MuJoCo's default.  Writes into the report folder

    report.md      the table, the statuses as the loop words them and the slice, stamped (engines, CPU, load)
    runs.json      every run's per-step records, the rows and the measured wall times
    periods.png    step period per step against the designed orbit's

Wall times are this machine's (the CPU named in the stamp) with whatever else runs on it: the report gives the load.
"""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path

import numpy as np

from walker_mj import engines
from walker_mj.provenance import made_with, stamp
from walker_mj.sim.mujoco_settings import MujocoSettings, default_settings, preset
from walker_mj.util.atomic import atomic_write_json, atomic_write_text, staged_folder

FILES = ("report.md", "runs.json", "periods.png")
"""The files the report writes (relative to its folder)."""

LAWS = {"fl": "feedback-linearising HZD", "clf-qp": "RES-CLF QP with the motor box (pd reference)"}
"""How the report names each controller."""

DEFAULTS = "mujoco-default"
"""The preset of MuJoCo's own defaults (the slice's other end)."""


@dataclasses.dataclass(frozen=True)
class RobotCompare:
    """What one comparison walks.

    Attributes:
        steps: Steps per walk (the loop judges the last 10 against the designed orbit).
        engines: The engines besides ``ideal`` (``mujoco``, ``drake``).
        settings: MuJoCo's settings (default: the matched contact).
        slice_steps: Steps per walk of the settings slice (None: no slice and no MuJoCo-defaults row).
        torque_limit: Every motor's limit in every engine [N m] (None: none).
        controller: ``fl`` (feedback linearisation, motors clipped) or ``clf-qp`` (the RES-CLF QP, motor box).
        command: The command line the report records.
    """

    steps: int = 40
    engines: tuple[str, ...] = ("mujoco",)
    settings: MujocoSettings | None = None
    slice_steps: int | None = None
    torque_limit: float | None = None
    controller: str = "fl"
    command: str = "walker-mj compare --robot rabbit"


def cases(spec: RobotCompare) -> list[tuple[str, str, MujocoSettings | None, bool]]:
    """(label, engine, MuJoCo settings, judged) of each walk of the table; ``judged``: at the settings given (the
    comparison's verdict), not the slice's MuJoCo-defaults row."""
    st = spec.settings or default_settings()
    out = [("ideal", "ideal", None, True)]
    for name in spec.engines:
        if name == "mujoco":
            out.append((f"mujoco ({st.name})", "mujoco", st, True))
            if spec.slice_steps and st.name != DEFAULTS:
                out.append(("mujoco (MuJoCo defaults)", "mujoco", preset(DEFAULTS), False))
        elif name == "drake":
            out.append(("drake (mapped)", "drake", None, True))
        else:  # any other registered engine (an installed plugin's): MuJoCo's settings if it takes them
            out.append((name, name, st if engines.get(name).takes_settings else None, True))
    return out


def slice_cases(settings: MujocoSettings | None) -> list[tuple[str, MujocoSettings]]:
    """(label, settings) of ``settings`` with each field that MuJoCo's defaults change set to its default."""
    base, defaults = settings or default_settings(), preset(DEFAULTS)
    fields = [f.name for f in dataclasses.fields(base) if f.name != "name"]
    return [
        (f"{k} = {getattr(defaults, k)!r}", base.replace(**{k: getattr(defaults, k)}))
        for k in fields
        if getattr(base, k) != getattr(defaults, k)
    ]


def walk(gait, engine: str, settings, steps: int, spec: RobotCompare):
    """(run, wall time [s]) of one walk of ``gait`` in ``engine`` through the registry, the gait's own gains."""
    t0 = time.perf_counter()
    run = engines.get(engine).run(
        gait,
        steps,
        settings=settings,
        gains=gait.default_gains,
        torque_limit=spec.torque_limit,
        controller=spec.controller,
    )
    return run, time.perf_counter() - t0


def row(label: str, run, wall: float, gait) -> dict:
    """One line of the table: status, steps, period span and error against the designed orbit, knee max, wall."""
    ref = gait.reference()
    per = run.column("period")
    err = np.abs(per / ref.period - 1.0) if per.size else np.array([np.nan])
    knees = [i for i, j in enumerate(_joint_names(gait)) if "knee" in j]
    knee = float(run.traj["qpos"][:, knees].max()) if "qpos" in run.traj and knees else None
    return {
        "case": label,
        "status": run.status,
        "message": run.message,
        "steps": run.n_steps,
        "period_min": float(per.min()) if per.size else None,
        "period_max": float(per.max()) if per.size else None,
        "max_period_error": float(err.max()),
        "last_period_error": float(per[-1] / ref.period - 1.0) if per.size else None,
        "wall_s": wall,
        "wall_per_step_ms": 1e3 * wall / max(1, run.n_steps),
        "max_knee": knee,
        "dq1_error": (run.steps[-1].dq1_minus / ref.dq1_minus - 1.0) if run.steps else None,
    }


def _joint_names(gait) -> list[str]:
    """The MJCF's qpos names in order: the floating base's three, then each leg's joints (stance, swing)."""
    joints = [j.name for j in gait.plant.joints]
    return ["x", "z", "pitch", *joints, *joints]


def plot(runs: dict, period: float, path: Path, robot: str) -> None:
    """Step period per step in each engine, and the ok walks' error against the designed orbit [%]."""
    from walker_mj.plots import plt, save_figure  # matplotlib is heavy: loaded when a figure is drawn

    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for label, run in runs.items():
        per = run.column("period")
        ax.plot(np.arange(run.n_steps), per, ".-", ms=3, lw=0.8, label=f"{label}: {run.status}")
        if run.status == "ok":
            zoom.plot(np.arange(run.n_steps), 100 * (per / period - 1.0), ".-", ms=3, lw=0.8, label=label)
    ax.axhline(period, color="k", lw=0.8, ls="--", label=f"designed orbit {period:.4f} s")
    ax.set_ylabel("period [s]")
    ax.set_title(f"{robot}: step period in each engine")
    ax.legend(fontsize=7)
    zoom.axhline(0.0, color="k", lw=0.8, ls="--")
    zoom.set_xlabel("step")
    zoom.set_ylabel("period - designed [%]  (ok walks)")
    zoom.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def _span(r: dict) -> str:
    return "-" if r["period_min"] is None else f"{r['period_min']:.4f}-{r['period_max']:.4f}"


def table(rows: list[dict]) -> list[str]:
    """The engines' table."""
    lines = [
        "| walk | status | steps | period min-max [s] | max period error | knee max [rad] | wall per step [ms] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        knee = "-" if r["max_knee"] is None else f"{r['max_knee']:.4f}"
        lines.append(
            f"| {r['case']} | {r['status']} | {r['steps']} | {_span(r)} | {100 * r['max_period_error']:.2f} % | "
            f"{knee} | {r['wall_per_step_ms']:.0f} |"
        )
    return lines


def slice_table(rows: list[dict], steps: int, base: str) -> list[str]:
    """The settings slice's table."""
    lines = [
        "",
        f"## Settings slice: `{base}` with one of MuJoCo's defaults ({steps} steps each)",
        "",
        "| MuJoCo setting changed | status | steps | period min-max [s] | max period error | dq1- / designed - 1 (last step) |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        dq1 = "-" if r["dq1_error"] is None else f"{100 * r['dq1_error']:+.2f} %"
        lines.append(
            f"| {r['case']} | {r['status']} | {r['steps']} | {_span(r)} | {100 * r['max_period_error']:.2f} % | {dq1} |"
        )
    return lines


def markdown(doc: dict, gait) -> str:
    """The report's text from its document (:func:`build_robot_report`)."""
    ref, spec = gait.reference(), doc["spec"]
    load = doc["load_average"]
    lines = [
        f"# {gait.plant.name} in every engine",
        "",
        f"Gait `{gait.name}` of robot `{gait.plant.name}` (sha256 {doc['identity']['robot_sha256'][:12]}), designed "
        f"orbit from its zero dynamics: period {ref.period:.6f} s, step length {ref.step_length:.4f} m, dq1- "
        f"{ref.dq1_minus:.4f} rad/s.  Controller: {LAWS[spec['controller']]}, Kp {gait.default_gains.kp:g}, Kd "
        f"{gait.default_gains.kd:g}"
        + ("" if spec["torque_limit"] is None else f", motors limited to {spec['torque_limit']:g} N m")
        + f".  {spec['steps']} steps per walk.  Generated by `{spec['command']}`.",
        "",
        *table(doc["rows"]),
        "",
        "Statuses other than `ok`, as the loop words them:",
        "",
    ]
    lines += [f"* {r['case']}: {r['message']}" for r in doc["rows"] if r["status"] != "ok"] or ["* none"]
    lines += [
        "",
        "Wall time per step: the whole walk's wall time (start-up included) over its steps, the walks run one after "
        "the other in one process. Knee max: the largest knee angle in the sampled trajectory (upper limit 0: no "
        f"hyperextension); the ideal run records no trajectory. Load average (1 min) at the start and the end: "
        f"{load[0]:.1f}, {load[1]:.1f} on {doc['cpus']} CPUs. The MuJoCo period's resolution is its time step.",
        "",
        "![periods](periods.png)",
    ]
    if doc["slice"]:
        lines += slice_table(doc["slice"], spec["slice_steps"], doc["settings"])
    lines += ["", made_with(doc["provenance"]), ""]
    return "\n".join(lines)


def build_robot_report(gait, out: str | Path, spec: RobotCompare, progress=None) -> dict:
    """Walk :func:`cases` (and the slice) for ``gait``; write :data:`FILES` into ``out`` (all or none); the document."""
    say = progress or (lambda msg: None)
    runs, rows, load0 = {}, [], os.getloadavg()[0]
    for label, engine, st, judged in cases(spec):
        run, wall = walk(gait, engine, st, spec.steps, spec)
        runs[label] = run
        rows.append(row(label, run, wall, gait) | {"judged": judged})
        say(f"[compare] {label}: {run.status}, {run.n_steps} steps, {rows[-1]['wall_per_step_ms']:.0f} ms/step")
    sliced = []
    for label, st in slice_cases(spec.settings) if spec.slice_steps and "mujoco" in spec.engines else ():
        run, wall = walk(gait, "mujoco", st, spec.slice_steps, spec)
        sliced.append(row(label, run, wall, gait))
        say(f"[compare] slice {label}: {run.status}")
    doc = {
        "provenance": stamp(),
        "load_average": [load0, os.getloadavg()[0]],
        "cpus": os.cpu_count(),
        "identity": gait.identity(),
        "gait": gait.name,
        "designed_period": gait.reference().period,
        "settings": (spec.settings or default_settings()).name,
        "spec": dataclasses.asdict(spec) | {"settings": (spec.settings or default_settings()).to_dict()},
        "rows": rows,
        "slice": sliced,
        "runs": {k: r.to_dict() for k, r in runs.items()},
    }
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with staged_folder(out) as stage:  # the report is published whole, or not at all
        atomic_write_json(stage / "runs.json", doc)
        plot(runs, doc["designed_period"], stage / "periods.png", gait.plant.name)
        atomic_write_text(stage / "report.md", markdown(doc, gait))
    return doc
