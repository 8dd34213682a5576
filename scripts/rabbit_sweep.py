#!/usr/bin/env python3
"""RABBIT push sweep in MuJoCo: horizontal impulses on the torso at mid-step, each walk judged by the loop's statuses.

Walks the shipped RABBIT gait in MuJoCo at the matched contact (the MJCF's own settings) through the one walking
loop, with the motors limited to the FROST problem's 100 N m, once unpushed and once per push: a horizontal impulse
P [N s] on the torso body (at its centre of mass), applied as the constant force P / control_dt through MuJoCo's
``xfrc_applied`` during the one control period of step ``--push-step`` in which the gait phase first reaches
``--phase`` (the three-link push sweep's hook, :class:`walker_mj.robust.sweeps._Push`).  Each walk is judged by the
loop against the designed orbit (``ok``: walked every step, back on the orbit over the last steps, within the motor
limit; ``saturated``: walked, but the motors saturated; ``other_orbit``, ``fell``, ``scuffed``, ...).  Writes

    reports/rabbit/sweep.json   every walk's inputs, status, message, steps, push time, peaks and per-step periods
    reports/rabbit/sweep.png    steps walked against the impulse, and the per-step period after the push

and replaces (or appends) the section ``## Push sweep`` at the end of reports/rabbit/report.md (which
scripts/rabbit_report.py rewrites without it: rerun this script with ``--section-only`` to put it back from
sweep.json without walking).

Usage: .venv/bin/python scripts/rabbit_sweep.py [--impulses 10,20,...] [--steps N] [--out reports/rabbit] [--force]

Wall times are this machine's (the CPU named in the stamp), with whatever else runs on it: say so when quoting.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout without installing

import walker_mj  # noqa: E402
from walker_mj.exceptions import WalkerError  # noqa: E402
from walker_mj.gait.robot_gait import robot_gait  # noqa: E402
from walker_mj.provenance import made_with, stamp  # noqa: E402
from walker_mj.util.atomic import atomic_write_json, atomic_write_text  # noqa: E402
from walker_mj.util.jsonfile import read_json  # noqa: E402

SECTION = "## Push sweep"
"""The heading of the report's section this script owns (from it to the end of report.md)."""
TORQUE_LIMIT = 100.0
"""Motor limit of every walk [N m]: the FROST RABBIT problem's |u| <= 100 N m."""


def torso_body(gait) -> int:
    """The torso body's id in the robot's MJCF at the matched settings (the model each walk compiles)."""
    import mujoco

    from walker_mj.sim.mujoco_robot import RobotWalker

    m = RobotWalker(gait.plant).model
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, gait.plant.torso.name)


def push_walk(gait, body: int, impulse: float, steps: int, push_step: int, phase: float) -> dict:
    """One walk in MuJoCo with one push (``impulse`` 0: none) on ``body``, as a JSON-ready row."""
    from walker_mj import engines
    from walker_mj.robust.sweeps import _Push, quiet_mujoco_warnings
    from walker_mj.sim.mujoco_settings import default_settings

    hook = _Push(body, push_step, phase, impulse, default_settings().control_substeps()[1]) if impulse else None
    t0 = time.perf_counter()
    with quiet_mujoco_warnings():
        run = engines.get("mujoco").run(
            gait, steps, settings=None, gains=gait.default_gains, torque_limit=TORQUE_LIMIT, hook=hook
        )
    wall = time.perf_counter() - t0
    return {
        "impulse": impulse,
        "status": run.status,
        "message": run.message,
        "steps": run.n_steps,
        "push_time": None if hook is None else hook.t_applied,
        "wall_s": wall,
        "peak_motor_torque": float(max(s.peak_torque for s in run.steps)) if run.steps else None,
        "periods": run.column("period").tolist(),
        "dq1_minus": run.column("dq1_minus").tolist(),
    }


def survived(rows: list[dict], sign: float) -> float:
    """The largest impulse [N s] in direction ``sign`` up to which every push walked ``ok`` (0: the smallest failed)."""
    best = 0.0
    for r in sorted((r for r in rows if r["impulse"] * sign > 0), key=lambda r: abs(r["impulse"])):
        if r["status"] != "ok":
            break
        best = abs(r["impulse"])
    return best


def plot(data: dict, path: Path) -> None:
    """Steps walked against the signed impulse (marker: status), and the period per step of each walk."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    rows, period = data["rows"], data["designed_period"]
    statuses = sorted({r["status"] for r in rows}, key=lambda s: (s != "ok", s))
    markers = dict(zip(statuses, "os^vDPX*"))
    fig, (ax, per) = plt.subplots(2, 1, figsize=(9, 7))
    for status in statuses:
        sel = [r for r in rows if r["status"] == status]
        ax.plot([r["impulse"] for r in sel], [r["steps"] for r in sel], markers[status], ms=8, ls="none", label=status)
    ax.axhline(data["steps"], color="k", lw=0.6, ls=":", label=f"all {data['steps']} steps")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylim(0, data["steps"] + 1)
    ax.set_xlabel("push impulse on the torso [N s] (+: forward)")
    ax.set_ylabel("steps walked")
    ax.set_title(
        f"RABBIT in MuJoCo (matched contact), push at phase {data['phase']:g} of step {data['push_step']}, "
        f"motors <= {data['torque_limit']:g} N m",
        fontsize=9,
    )
    ax.legend(title="status", fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    cmap = plt.get_cmap("coolwarm")
    big = max(abs(r["impulse"]) for r in rows) or 1.0
    for r in sorted(rows, key=lambda r: r["impulse"]):
        if r["periods"]:
            colour = "k" if r["impulse"] == 0 else cmap(0.5 + 0.5 * r["impulse"] / big)
            per.plot(
                np.arange(len(r["periods"])),
                100 * (np.array(r["periods"]) / period - 1.0),
                ".-",
                ms=3,
                lw=0.8,
                color=colour,
                label=f"{_label(r['impulse'])}: {r['status']}",
            )
    per.axvline(data["push_step"], color="k", lw=0.6, ls=":")
    per.xaxis.set_major_locator(MaxNLocator(integer=True))
    per.set_xlabel("step (dotted: the pushed step)")
    per.set_ylabel("period - designed [%]")
    per.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _label(impulse: float) -> str:
    return "unpushed" if impulse == 0 else f"{impulse:+g} N s"


def section(data: dict) -> str:
    """The report's push-sweep section, from the sweep's data."""
    rows = data["rows"]
    lines = [
        SECTION,
        "",
        f"Horizontal impulses on RABBIT's torso (at its centre of mass, as the constant force P / control period "
        f"through MuJoCo's `xfrc_applied` for one {1e3 * data['control_dt']:g} ms control period) when the gait "
        f"phase first reaches {data['phase']:g} in step {data['push_step']}, shipped gait, MuJoCo at the matched "
        f"contact, motors limited to {data['torque_limit']:g} N m, {data['steps']} steps per walk, each judged "
        f"by the loop against the designed orbit (its last steps).  Generated by `scripts/rabbit_sweep.py` "
        f"(data: `sweep.json`).",
        "",
        "| impulse [N s] | status | steps | peak motor torque [N m] | period of the last step [s] | wall [s] |",
        "|---|---|---|---|---|---|",
    ]
    for r in sorted(rows, key=lambda r: r["impulse"]):
        peak = "-" if r["peak_motor_torque"] is None else f"{r['peak_motor_torque']:.1f}"
        last = f"{r['periods'][-1]:.4f}" if r["periods"] else "-"
        lines.append(
            f"| {_label(r['impulse']).removesuffix(' N s')} | {r['status']} | {r['steps']} | {peak} | {last} | {r['wall_s']:.1f} |"
        )
    lines += [
        "",
        f"Largest push up to which every push walked `ok`: forward {survived(rows, 1.0):g} N s, backward "
        f"{survived(rows, -1.0):g} N s (designed period {data['designed_period']:.4f} s).  Statuses other than "
        "`ok`, as the loop words them:",
        "",
    ]
    lines += [
        f"* {_label(r['impulse'])}: {r['message']}"
        for r in sorted(rows, key=lambda r: r["impulse"])
        if r["status"] != "ok"
    ] or ["* none"]
    lines += [
        "",
        f"Wall time: each walk's, one after the other in one process, {sum(r['wall_s'] for r in rows):.0f} s "
        f"in all; load average (1 min) {data['load_average'][0]:.1f} at the start, {data['load_average'][1]:.1f} "
        f"at the end on {data['cpus']} CPUs (machine shared with other work).",
        "",
        "![push sweep](sweep.png)",
        "",
        made_with(data["provenance"]),
        "",
    ]
    return "\n".join(lines)


def write_section(report: Path, text: str) -> None:
    """Replace the report's push-sweep section (from its heading to the end) or append it."""
    old = report.read_text() if report.exists() else "# RABBIT\n"
    head = old.split("\n" + SECTION + "\n")[0].rstrip("\n")
    atomic_write_text(report, head + "\n\n" + text)


def _impulses(text: str) -> list[float]:
    vals = [float(v) for v in text.split(",") if v.strip()]
    if not vals or not all(math.isfinite(v) and 0 < v <= 200 for v in vals):
        raise ValueError("--impulses must be a comma-separated list of magnitudes in (0, 200] N s")
    return sorted(set(vals))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--impulses", default="2.5,5,7.5,10,15,20", help="push magnitudes [N s], each both ways")
    ap.add_argument("--steps", type=int, default=30, help="steps per walk (the loop judges the last 10)")
    ap.add_argument("--push-step", type=int, default=2)
    ap.add_argument("--phase", type=float, default=0.5)
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "rabbit")
    ap.add_argument("--force", action="store_true", help="overwrite an existing sweep.json / sweep.png")
    ap.add_argument("--section-only", action="store_true", help="rewrite report.md's section from sweep.json")
    args = ap.parse_args()
    paths = {k: args.out / f"{k}" for k in ("sweep.json", "sweep.png", "report.md")}
    if args.section_only:
        try:
            data = read_json(paths["sweep.json"], "sweep")
        except WalkerError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
        write_section(paths["report.md"], section(data))
        print(f"wrote {paths['report.md']}", file=sys.stderr)
        return 0
    try:
        mags = _impulses(args.impulses)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not (4 <= args.steps <= 100 and 0 <= args.push_step < args.steps - 1 and 0.0 <= args.phase < 1.0):
        print("error: --steps must be in 4..100, --push-step below the last step, --phase in [0, 1)", file=sys.stderr)
        return 2
    if not args.force and any(paths[k].exists() for k in ("sweep.json", "sweep.png")):
        print(f"error: {args.out} holds a sweep; pass --force to replace it", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    from walker_mj.sim.mujoco_settings import default_settings

    gait = robot_gait(walker_mj.load_robot("rabbit"))
    body, load0, rows = torso_body(gait), os.getloadavg()[0], []
    for impulse in [0.0] + [s * m for m in mags for s in (1.0, -1.0)]:
        rows.append(push_walk(gait, body, impulse, args.steps, args.push_step, args.phase))
        r = rows[-1]
        print(f"{impulse:+g} N s: {r['status']}, {r['steps']} steps, {r['wall_s']:.1f} s", file=sys.stderr)
    data = {
        "provenance": stamp(),
        "load_average": [load0, os.getloadavg()[0]],
        "cpus": os.cpu_count(),
        "gait": gait.name,
        "designed_period": gait.reference().period,
        "steps": args.steps,
        "push_step": args.push_step,
        "phase": args.phase,
        "torque_limit": TORQUE_LIMIT,
        "control_dt": default_settings().control_substeps()[1],
        "body": gait.plant.torso.name,
        "rows": rows,
    }
    atomic_write_json(paths["sweep.json"], data, force=True)
    plot(data, paths["sweep.png"])
    write_section(paths["report.md"], section(data))
    print(f"wrote {', '.join(str(p) for p in paths.values())}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
