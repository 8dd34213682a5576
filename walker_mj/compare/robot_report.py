"""A described robot's engines against its designed orbit and against the ideal engine: ``compare --robot``.

:func:`build_robot_report` walks one :class:`~walker_mj.gait.robot_gait.RobotGait` in each requested registered
engine (:mod:`walker_mj.engines`: ideal, MuJoCo at the given settings, Drake mapped from the MJCF), under the gait's
own feedback-linearising law, and measures over the last :data:`STEADY` steps each walk's period, step length and
dq1- against the designed orbit (the zero dynamics' fixed point, :meth:`RobotGait.reference`) and against the ideal
engine's walk.  It writes ``report.md`` (the table, the settings, engine versions and the CPU), ``metrics.json``
and ``figures/periods.png`` (each step's period, every engine) into one staged folder: all or nothing.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from walker_mj import engines
from walker_mj.plots import plt, save_figure
from walker_mj.provenance import made_with, stamp
from walker_mj.sim.outcome import COMPLETED
from walker_mj.util.atomic import atomic_write_json, atomic_write_text, staged_folder
from walker_mj.util.report import md_table, pct

STEADY = 10
"""Steps at the end of each walk over which its steady figures are taken."""
FILES = ("report.md", "metrics.json", "figures/periods.png")
"""What the report writes, relative to its folder."""
MEASURES = ("period", "step_length", "dq1_minus")
"""The per-step records compared."""


def _walk(gait, engine: str, steps: int, settings, torque_limit, progress) -> tuple:
    """(run, wall s) of one registered engine (MuJoCo alone takes ``settings``)."""
    t0 = time.perf_counter()
    run = engines.get(engine).run(
        gait,
        steps,
        settings=settings if engine == "mujoco" else None,
        gains=gait.default_gains,
        torque_limit=torque_limit,
        progress=progress,
    )
    return run, time.perf_counter() - t0


def _steady(run) -> dict:
    """Each measure's mean over the last STEADY steps (None where the walk has no steps)."""
    if not run.steps:
        return {k: None for k in MEASURES}
    return {k: float(np.mean(run.column(k)[-STEADY:])) for k in MEASURES}


def _rel(value, ref) -> float | None:
    return None if value is None or ref is None else (value - ref) / abs(ref)


def engine_rows(gait, engine_names, steps: int, settings, torque_limit, progress) -> dict:
    """Each engine's walk: status, message, steps, periods, steady figures and their errors against the design."""
    ref = gait.reference()
    design = {"period": ref.period, "step_length": ref.step_length, "dq1_minus": ref.dq1_minus}
    rows = {}
    for name in engine_names:
        progress(f"[compare] {gait.robot.name}: {name}, {steps} steps")
        run, wall = _walk(gait, name, steps, settings, torque_limit, None)
        steady = _steady(run)
        periods = run.column("period") if run.steps else np.zeros(0)
        rows[name] = {
            "status": run.status,
            "message": run.message,
            "steps": len(run.steps),
            "periods": periods.tolist(),
            "steady": steady,
            "vs_design": {k: _rel(steady[k], design[k]) for k in MEASURES},
            "largest_period_error": float(np.max(np.abs(periods / ref.period - 1.0))) if periods.size else None,
            "wall_s": wall,
        }
    ideal = rows.get("ideal")
    for r in rows.values():
        r["vs_ideal"] = {k: _rel(r["steady"][k], ideal["steady"][k] if ideal else None) for k in MEASURES}
    return {"design": design, "engines": rows}


def _table(m: dict) -> str:
    head = ["engine", "status", "steps", "period [s] (steady)", "vs design: period, step, dq1-", "largest period err"]
    rows = [head]
    for name, r in m["engines"].items():
        walked = r["status"] in COMPLETED
        d = r["vs_design"]
        errs = ", ".join(pct(d[k], sign=True) if walked and d[k] is not None else "-" for k in MEASURES)
        period = f"{r['steady']['period']:.4f}" if r["steady"]["period"] is not None else "-"
        largest = pct(r["largest_period_error"]) if r["largest_period_error"] is not None else "-"
        rows.append([name, r["status"], r["steps"], period, errs, largest])
    return md_table(rows)


def _figure(m: dict, path: Path, title: str) -> None:
    fig, ax = plt.subplots(figsize=(7, 3.2))
    for name, r in m["engines"].items():
        if r["periods"]:
            ax.plot(np.arange(len(r["periods"])), r["periods"], "o-", ms=3, lw=1, label=f"{name} ({r['status']})")
    ax.axhline(m["design"]["period"], color="k", ls="--", lw=0.8, label="designed orbit")
    ax.set_xlabel("step")
    ax.set_ylabel("period [s]")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def build_robot_report(
    gait,
    out: str | Path,
    engine_names=("ideal", "mujoco"),
    steps: int = 40,
    settings=None,
    torque_limit: float | None = None,
    command: str = "",
    progress=None,
) -> dict:
    """Walk ``gait`` in each engine and write the report into ``out`` (see the module docstring); returns the
    metrics (``metrics.json``'s content)."""
    progress = progress or (lambda line: None)
    m = engine_rows(gait, engine_names, steps, settings, torque_limit, progress)
    m.update(
        robot=gait.robot.name,
        gait=str(gait.path),
        steps=steps,
        steady_steps=STEADY,
        mujoco_settings=None if settings is None or "mujoco" not in engine_names else settings.text(),
        command=command,
        provenance=stamp(),
    )
    title = f"{gait.robot.name}, gait {gait.name}: each step's period"
    text = "\n".join(
        [
            f"# {gait.robot.name}: the engines against the designed orbit",
            "",
            f"Gait `{gait.path}` (designed period {m['design']['period']:.4f} s, step {m['design']['step_length']:.4f} m, "
            f"dq1- {m['design']['dq1_minus']:.4f} rad/s: the zero dynamics' fixed point), {steps} steps per engine, "
            f"the gait's feedback-linearising law (kp {gait.default_gains.kp:g}, kd {gait.default_gains.kd:g})"
            + (f", motor limit {torque_limit:g} N m" if torque_limit is not None else "")
            + f". Steady figures: the mean of the last {STEADY} steps. `{command}`",
            "",
            _table(m),
            "",
            f"MuJoCo settings: {m['mujoco_settings'] or 'not run'}. Drake (where run): its contact mapped from the MJCF.",
            "",
            "![each step's period](figures/periods.png)",
            "",
            made_with(m["provenance"]),
            "",
        ]
    )
    with staged_folder(out) as stage:
        (stage / "figures").mkdir()
        _figure(m, stage / "figures" / "periods.png", title)
        atomic_write_json(stage / "metrics.json", m)
        atomic_write_text(stage / "report.md", text)
    return m
