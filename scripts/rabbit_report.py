#!/usr/bin/env python3
"""RABBIT in every engine through the one walking loop: statuses, periods against the ideal orbit, wall time per step.

Walks the shipped RABBIT gait in the ideal engine, in MuJoCo at the matched contact and at MuJoCo's defaults, and in
Drake (contact mapped from the MJCF), one after the other in this process, and writes

    reports/rabbit/report.md      the table and what it says, stamped with engine versions and the CPU
    reports/rabbit/runs.json      every run's per-step records and the measured wall times
    reports/rabbit/periods.png    step period per step against the designed orbit's

and a settings slice: MuJoCo at the matched contact with one setting at a time set to MuJoCo's default (which of
them takes the walk off the orbit).

Usage: .venv/bin/python scripts/rabbit_report.py [--steps N] [--drake-steps N] [--out reports/rabbit] [--force]

Wall times are this machine's (the CPU named in the stamp), with whatever else runs on it: say so when quoting.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout without installing

import walker_mj  # noqa: E402
from walker_mj.gait.robot_gait import robot_gait  # noqa: E402
from walker_mj.provenance import made_with, stamp  # noqa: E402
from walker_mj.util.atomic import atomic_write_json, atomic_write_text  # noqa: E402

CASES = (
    ("ideal", "ideal", None),
    ("mujoco (matched)", "mujoco", None),
    ("mujoco (MuJoCo defaults)", "mujoco", "mujoco-default"),
    ("drake (mapped)", "drake", None),
)
"""(label, engine, settings) of each walk."""


def slice_cases() -> list[tuple[str, dict]]:
    """(label, settings) of the matched contact with each field that MuJoCo's defaults change set to its default."""
    import dataclasses

    from walker_mj.sim.mujoco_settings import default_settings, preset

    matched, defaults = default_settings(), preset("mujoco-default")
    fields = [f.name for f in dataclasses.fields(matched) if f.name != "name"]
    return [
        (f"{name} = {getattr(defaults, name)!r}", {name: getattr(defaults, name)})
        for name in fields
        if getattr(matched, name) != getattr(defaults, name)
    ]


def walk(engine: str, settings, steps: int) -> tuple:
    """(run, wall time [s]) of one walk."""
    t0 = time.perf_counter()
    run = walker_mj.simulate(robot="rabbit", engine=engine, steps=steps, settings=settings)
    return run, time.perf_counter() - t0


def row(label: str, run, wall: float, period: float, dq1: float | None = None) -> dict:
    per = run.column("period")
    err = np.abs(per / period - 1.0) if per.size else np.array([np.nan])
    knee = float(run.traj["qpos"][:, [4, 6]].max()) if "qpos" in run.traj else None
    return {
        "case": label,
        "status": run.status,
        "message": run.message,
        "steps": run.n_steps,
        "period_min": float(per.min()) if per.size else None,
        "period_max": float(per.max()) if per.size else None,
        "max_period_error": float(err.max()),
        "wall_s": wall,
        "wall_per_step_ms": 1e3 * wall / max(1, run.n_steps),
        "max_knee": knee,
        "dq1_error": (run.steps[-1].dq1_minus / dq1 - 1.0) if dq1 and run.steps else None,
    }


def plot(runs: dict, period: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for label, run in runs.items():
        per = run.column("period")
        ax.plot(np.arange(run.n_steps), per, ".-", ms=3, lw=0.8, label=f"{label}: {run.status}")
        if run.status == "ok":
            zoom.plot(np.arange(run.n_steps), 100 * (per / period - 1.0), ".-", ms=3, lw=0.8, label=label)
    ax.axhline(period, color="k", lw=0.8, ls="--", label=f"designed orbit {period:.4f} s")
    ax.set_ylabel("period [s]")
    ax.set_title("RABBIT, shipped gait: step period in each engine")
    ax.legend(fontsize=7)
    zoom.axhline(0.0, color="k", lw=0.8, ls="--")
    zoom.set_xlabel("step")
    zoom.set_ylabel("period - designed [%]  (ok walks)")
    zoom.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def slice_table(rows: list[dict], steps: int) -> list[str]:
    lines = [
        "",
        f"## Settings slice: the matched contact with one of MuJoCo's defaults ({steps} steps each)",
        "",
        "| MuJoCo setting changed | status | steps | period min-max [s] | max period error | dq1- / designed - 1 (last step) |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        span = "-" if r["period_min"] is None else f"{r['period_min']:.4f}-{r['period_max']:.4f}"
        dq1 = "-" if r["dq1_error"] is None else f"{100 * r['dq1_error']:+.2f} %"
        lines.append(
            f"| {r['case']} | {r['status']} | {r['steps']} | {span} | {100 * r['max_period_error']:.2f} % | {dq1} |"
        )
    return lines


def markdown(
    rows: list[dict], gait, st: dict, steps: int, drake_steps: int, load: tuple, sliced: list[dict], slice_steps: int
) -> str:
    ref = gait.reference()
    lines = [
        "# RABBIT through the one walking loop",
        "",
        f"Gait `{gait.name}` (`{gait.path.relative_to(ROOT)}`), designed orbit from its zero dynamics: period "
        f"{ref.period:.6f} s, step length {ref.step_length:.4f} m, dq1- {ref.dq1_minus:.4f} rad/s.  Controller: "
        f"feedback-linearising HZD, Kp {gait.default_gains.kp:g}, Kd {gait.default_gains.kd:g}.  {steps} steps "
        f"per walk ({drake_steps} in Drake).  Generated by `scripts/rabbit_report.py`.",
        "",
        "| walk | status | steps | period min-max [s] | max period error | knee max [rad] | wall per step [ms] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        span = "-" if r["period_min"] is None else f"{r['period_min']:.4f}-{r['period_max']:.4f}"
        knee = "-" if r["max_knee"] is None else f"{r['max_knee']:.4f}"
        lines.append(
            f"| {r['case']} | {r['status']} | {r['steps']} | {span} | {100 * r['max_period_error']:.2f} % | "
            f"{knee} | {r['wall_per_step_ms']:.0f} |"
        )
    lines += ["", "Statuses other than `ok`, as the loop words them:", ""]
    lines += [f"* {r['case']}: {r['message']}" for r in rows if r["status"] != "ok"] or ["* none"]
    lines += [
        "",
        "Wall time per step: the whole walk's wall time (start-up included) over its steps, the walks run "
        "one after the other in one process; machine shared with other work. Knee max: the largest knee angle "
        "in the sampled trajectory (upper limit 0: no hyperextension); the ideal run records no trajectory. "
        f"Load average (1 min) at the start and the end: {load[0]:.1f}, {load[1]:.1f} on "
        f"{os.cpu_count()} CPUs. The MuJoCo period's resolution is its 0.2 ms time step (2 ms at MuJoCo's "
        "defaults).",
        "",
        "![periods](periods.png)",
    ]
    lines += slice_table(sliced, slice_steps)
    lines += ["", made_with(st), ""]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--drake-steps", type=int, default=30)
    ap.add_argument("--slice-steps", type=int, default=30)
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "rabbit")
    ap.add_argument("--force", action="store_true", help="overwrite existing outputs")
    args = ap.parse_args()
    if not all(1 <= n <= 200 for n in (args.steps, args.drake_steps, args.slice_steps)):
        print("error: --steps, --drake-steps and --slice-steps must be in 1..200", file=sys.stderr)
        return 2
    paths = [args.out / n for n in ("report.md", "runs.json", "periods.png")]
    if not args.force and any(p.exists() for p in paths):
        print(f"error: {args.out} holds a report; pass --force to replace it", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    gait = robot_gait(walker_mj.load_robot("rabbit"))
    period = gait.reference().period
    runs, rows, load0 = {}, [], os.getloadavg()[0]
    for label, engine, settings in CASES:
        n = args.drake_steps if engine == "drake" else args.steps
        run, wall = walk(engine, settings, n)
        runs[label] = run
        rows.append(row(label, run, wall, period))
        print(
            f"{label}: {run.status}, {run.n_steps} steps, {rows[-1]['wall_per_step_ms']:.0f} ms/step", file=sys.stderr
        )
    sliced, dq1 = [], gait.reference().dq1_minus
    for label, settings in slice_cases():
        run, wall = walk("mujoco", settings, args.slice_steps)
        sliced.append(row(label, run, wall, period, dq1))
        print(f"slice {label}: {run.status}", file=sys.stderr)
    st, load = stamp(), (load0, os.getloadavg()[0])
    atomic_write_json(
        paths[1],
        {
            "provenance": st,
            "load_average": list(load),
            "rows": rows,
            "slice": sliced,
            "runs": {k: r.to_dict() for k, r in runs.items()},
        },
        force=True,
    )
    plot(runs, period, paths[2])
    atomic_write_text(paths[0], markdown(rows, gait, st, args.steps, args.drake_steps, load, sliced, args.slice_steps))
    print(f"wrote {', '.join(str(p) for p in paths)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
