#!/usr/bin/env python
"""The compliant-contact theory against MuJoCo: period, dq1-, step length, impact duration, bounces.

Usage::

    .venv/bin/python scripts/compliant_report.py [--steps 20] [--tail 10] [--jobs 1]
        [--points tc5,tc10,tc20,mujoco-default,matched] [--gaits default,speed-0.50,speed-0.90,rabbit]
        [--engines mujoco,compliant,compliant_discrete,mujoco_perturbed,...] [--out reports/compliant] [--force]

The committed report was made by two runs into one folder: ``--gaits default,speed-0.50,speed-0.90,rabbit
--points tc0.5,tc1,tc2,tc5,tc10,tc20,mujoco-default,matched --jobs 2`` and ``--gaits
reports/compliant/gaits/new_0.45_deg10.json,reports/compliant/gaits/new_0.75_deg6.json --jobs 2`` (the two
designed gaits at the default points), every engine at each point.

For each gait and settings point it walks MuJoCo, the compliant theory in continuous time
(``--engine compliant``) and discretised at MuJoCo's timestep (``--engine compliant_discrete``),
and reads the rigid theory's period from the gait's designed orbit (the ideal hybrid model).
Points: ``tcN`` -- the matched preset (the shipped MJCF) with solref (N ms, damping ratio 1);
``mujoco-default`` -- MuJoCo's own defaults; ``matched`` -- the shipped setting (discretised
mode only: its 0.5 ms contact is five 0.2 ms steps long, and the continuous mode is 20 RK4
evaluations per timestep there).  Means are over the last ``--tail`` of ``--steps`` steps.

Writes ``results.jsonl`` (one line per walk, appended as each ends: a rerun skips walks already
there unless ``--force``), ``report.md`` and ``compliant.png`` under ``--out``, every one stamped
with the settings, versions and CPU (:mod:`walker_mj.provenance`).  Process CPU per walk of 20 steps at
0.2 ms on the AMD EPYC, numba's compile left out: 0.1-0.3 s discretised, continuous or MuJoCo; the committed
report (6 gaits, up to 8 points, 9 walks a point: 364 walks, 4.5 min of process CPU in all, about a minute of it
each process's first compile) took 14 min of wall time with ``--jobs 2`` on 2 cores shared at a load of about 8.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import walker_mj
from walker_mj.gait.robot_gait import orbit_reference
from walker_mj import provenance
from walker_mj.api import load_gait
from walker_mj.compare.compliant_attribution import PERTURBATION, perturbed, split
from walker_mj.sim.mujoco_settings import resolve

SCATTER = tuple(f"mujoco_perturbed_{k}" for k in range(2, 7))
"""Five more perturbed MuJoCo walks (time constant scaled by 1 + k 1e-6): the spread of MuJoCo's own mean."""
ENGINES = ("mujoco", "compliant", "compliant_discrete", "mujoco_perturbed", *SCATTER)
DEFAULT_POINTS = ("tc5", "tc10", "tc20", "mujoco-default", "matched")
ORDER = ("tc0.5", "tc1", "tc2", *DEFAULT_POINTS)
DEFAULT_GAITS = ("default", "speed-0.50", "speed-0.90", "rabbit")


def settings_of(point: str):
    """The MuJoCo settings of a point name."""
    if point.startswith("tc"):
        return resolve("matched", solref=(float(point[2:]) * 1e-3, 1.0))
    return resolve(point)


def engines_of(point: str, engines: tuple = ENGINES) -> tuple:
    """The engines walked at a point: the stiff matched contact (and any under 2 ms) in the discretised mode only."""
    stiff = point == "matched" or (point.startswith("tc") and float(point[2:]) < 2.0)
    return tuple(e for e in engines if not (stiff and e == "compliant"))


def walk_one(job: tuple) -> dict:
    """One walk: (gait, point, engine, steps, tail) -> its summary; ``engine`` ``X_perturbed`` or ``X_perturbed_k``
    walks engine X with the solref time constant scaled by 1 + k PERTURBATION (k = 1 for the first)."""
    gait_name, point, engine, steps, tail = job
    robot = walker_mj.load_robot("rabbit") if gait_name == "rabbit" else None
    st = settings_of(point)
    walked, marker, _ = engine.partition("_perturbed")
    if marker:  # ENGINE_perturbed (k = 1) or ENGINE_perturbed_k: the time constant scaled by 1 + k PERTURBATION
        k = int(engine.rsplit("_", 1)[1]) if engine[-1].isdigit() else 1
        st = perturbed(st, k)
    t0 = time.process_time()
    run = walker_mj.simulate("default" if robot else gait_name, engine=walked, steps=steps, robot=robot, settings=st)
    cpu = time.process_time() - t0
    last = run.steps[-tail:] if len(run.steps) >= tail else []
    mean = lambda key: float(np.mean([getattr(s, key) for s in last])) if last else math.nan  # noqa: E731
    return {
        "gait": gait_name,
        "point": point,
        "engine": engine,
        "status": run.status,
        "message": run.message,
        "n_steps": len(run.steps),
        "period": mean("period"),
        "dq1_minus": mean("dq1_minus"),
        "step_length": mean("step_length"),
        "impact_duration": mean("impact_duration"),
        "bounces": mean("bounces"),
        "stance_off_time": mean("stance_off_time"),
        "periods": [s.period for s in run.steps],
        "dq1": [s.dq1_minus for s in run.steps],
        "cpu_s": cpu,
        "settings": st.to_dict(),
        "timestep": run.info.get("timestep"),
    }


def rigid_orbit(gait_name: str) -> dict:
    """The designed orbit's period, dq1- and step length (the rigid theory)."""
    if gait_name == "rabbit":
        ref = load_gait("default", "rabbit").reference()
    else:
        ref = orbit_reference(walker_mj.load_gait(gait_name))
    return {"period": float(ref.period), "dq1_minus": float(ref.dq1_minus), "step_length": ref.step_length}


def attribution(rows: list[dict], rigid: dict) -> list[str]:
    """MuJoCo's period residual against the rigid orbit split into what the compliant theory predicts
    (compliance: continuous vs rigid; discretisation: discrete vs continuous) and the unexplained rest
    (MuJoCo vs discrete), all in % of the rigid period."""
    by = {(r["gait"], r["point"], r["engine"]): r for r in rows}
    out = [
        "| gait | point | MuJoCo residual | compliance | discretisation | unexplained | explained share |",
        "|---|---|---|---|---|---|---|",
    ]
    rank = lambda gp: (gp[0], ORDER.index(gp[1]) if gp[1] in ORDER else len(ORDER), gp[1])  # noqa: E731
    for gait, point in sorted({(r["gait"], r["point"]) for r in rows}, key=rank):
        mj, c, d = (by.get((gait, point, e)) for e in ENGINES[:3])
        if mj is None or d is None:
            continue
        p0 = rigid[gait]["period"]
        a = split(p0, mj["period"], c["period"] if c else None, d["period"])
        res, comp, disc, rest, share = (
            a[k] for k in ("residual", "compliance", "discretisation", "unexplained", "explained")
        )
        f = lambda v: "-" if not math.isfinite(v) else f"{100 * v:+.3f} %"  # noqa: E731
        comp_s = f(comp) if c else f"{f(comp)} (with discretisation)"
        share_s = f"{100 * share:.1f} %" if abs(res) >= 1e-3 else "- (residual under 0.1 %)"
        out.append(f"| {label(gait)} | {point} | {f(res)} | {comp_s} | {f(disc)} | {f(rest)} | {share_s} |")
    return out


def label(gait: str) -> str:
    """A gait's name in tables and figures (a gait file's stem)."""
    return Path(gait).stem if gait.endswith(".json") else gait


def load(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def pct(a: float, b: float) -> str:
    return "-" if not (math.isfinite(a) and math.isfinite(b)) else f"{100 * (a / b - 1):+.3f} %"


def per_step(a: dict, b: dict) -> str:
    """Largest per-step |a / b - 1| of period and dq1- over the steps both walked [%]."""
    if not a or not b:
        return "-"
    pa = [abs(x / y - 1) for x, y in zip(a["periods"], b["periods"])]
    da = [abs(x / y - 1) for x, y in zip(a["dq1"], b["dq1"])]
    return f"{100 * max(pa, default=math.nan):.2f} / {100 * max(da, default=math.nan):.2f}"


def scatter(by: dict, gait: str, point: str) -> str:
    """The range of MuJoCo's perturbed means against MuJoCo's own [%] (all six perturbations)."""
    mj = by[(gait, point, "mujoco")]["period"]
    vals = [by[(gait, point, e)]["period"] / mj - 1 for e in ("mujoco_perturbed", *SCATTER) if (gait, point, e) in by]
    return f"range of {len(vals)}: {100 * min(vals):+.2f} to {100 * max(vals):+.2f} %" if vals else "-"


def table(rows: list[dict], rigid: dict) -> list[str]:
    """The markdown tables: period, dq1-, step length, impact, bounces per gait and point."""
    by = {(r["gait"], r["point"], r["engine"]): r for r in rows}
    out = [
        "| gait | point | MuJoCo period [s] (status) | rigid vs MuJoCo | compliant vs MuJoCo | discrete vs MuJoCo "
        "| MuJoCo perturbed vs MuJoCo | dq1- compliant / discrete vs MuJoCo | step length compliant / discrete "
        "| impact [ms] MuJoCo / compliant / discrete | bounces per step MuJoCo / compliant / discrete "
        "| stance off [ms/step] MuJoCo / compliant / discrete | per step, largest period / dq1- dev. [%] "
        "compliant; discrete |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    rank = lambda gp: (gp[0], ORDER.index(gp[1]) if gp[1] in ORDER else len(ORDER), gp[1])  # noqa: E731
    for gait, point in sorted({(r["gait"], r["point"]) for r in rows}, key=rank):
        mj = by.get((gait, point, "mujoco"))
        if mj is None:
            continue
        c = by.get((gait, point, "compliant"), {})
        d = by.get((gait, point, "compliant_discrete"), {})
        pm = by.get((gait, point, "mujoco_perturbed"), {})
        g = lambda r, k: r.get(k, math.nan)  # noqa: E731
        out.append(
            f"| {label(gait)} | {point} | {mj['period']:.5f} ({mj['status']}) | {pct(rigid[gait]['period'], mj['period'])} "
            f"| {pct(g(c, 'period'), mj['period'])} | {pct(g(d, 'period'), mj['period'])} "
            f"| {pct(g(pm, 'period'), mj['period'])} (per step {per_step(pm, mj)}; {scatter(by, gait, point)}) "
            f"| {pct(g(c, 'dq1_minus'), mj['dq1_minus'])} / {pct(g(d, 'dq1_minus'), mj['dq1_minus'])} "
            f"| {pct(g(c, 'step_length'), mj['step_length'])} / {pct(g(d, 'step_length'), mj['step_length'])} "
            f"| {1e3 * mj['impact_duration']:.2f} / {1e3 * g(c, 'impact_duration'):.2f} / "
            f"{1e3 * g(d, 'impact_duration'):.2f} "
            f"| {mj['bounces']:.1f} / {g(c, 'bounces'):.1f} / {g(d, 'bounces'):.1f} "
            f"| {1e3 * mj['stance_off_time']:.1f} / {1e3 * g(c, 'stance_off_time'):.1f} / "
            f"{1e3 * g(d, 'stance_off_time'):.1f} | {per_step(c, mj)}; {per_step(d, mj)} |"
        )
    return out


def figure(rows: list[dict], rigid: dict, path: Path, stamp_line: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gaits = sorted({r["gait"] for r in rows})
    quantities = (
        ("period", "period vs rigid [%]", lambda r, g: 100 * (r["period"] / rigid[g]["period"] - 1)),
        ("dq1_minus", "dq1- vs rigid [%]", lambda r, g: 100 * (r["dq1_minus"] / rigid[g]["dq1_minus"] - 1)),
        ("impact", "impact duration [ms]", lambda r, g: 1e3 * r["impact_duration"]),
        ("off", "stance foot off the floor [ms/step]", lambda r, g: 1e3 * r["stance_off_time"]),
    )
    fig, axes = plt.subplots(len(quantities), len(gaits), figsize=(4.0 * len(gaits), 2.6 * len(quantities)))
    axes = np.atleast_2d(axes).reshape(len(quantities), len(gaits))
    for j, gait in enumerate(gaits):
        pts = [p for p in ORDER if any(r["gait"] == gait and r["point"] == p for r in rows)]
        for i, (_, ylabel, value) in enumerate(quantities):
            ax = axes[i][j]
            for engine, mark in (("mujoco", "o"), ("compliant", "s"), ("compliant_discrete", "x")):
                ys = []
                for p in pts:
                    r = next((r for r in rows if (r["gait"], r["point"], r["engine"]) == (gait, p, engine)), None)
                    ys.append(value(r, gait) if r else math.nan)
                ax.plot(range(len(pts)), ys, mark + "-", label=engine, ms=5, mfc="none")
            if i < 2:
                ax.axhline(0.0, color="k", lw=0.8, label="rigid theory")
            ax.set_xticks(range(len(pts)), pts if i == len(quantities) - 1 else [""] * len(pts), rotation=30)
            ax.set_ylabel(ylabel, fontsize=8)
            ax.grid(alpha=0.3)
        axes[0][j].set_title(label(gait))
    axes[0][0].legend(fontsize=7)
    fig.suptitle("MuJoCo and the compliant theory (means over the last steps of each walk)", fontsize=10)
    fig.text(0.01, 0.003, stamp_line, fontsize=6)
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    fig.savefig(path, dpi=80)
    plt.close(fig)


def write_report(out: Path, rows: list[dict], args) -> None:
    gaits = sorted({r["gait"] for r in rows})
    rigid = {g: rigid_orbit(g) for g in gaits}
    st = provenance.stamp()
    line = provenance.made_with(st)
    load_avg = os.getloadavg()
    md = [
        "# The compliant-contact theory against MuJoCo",
        "",
        f"Generated by `scripts/compliant_report.py --steps {args.steps} --tail {args.tail}` (the runs that "
        f"filled `results.jsonl`: the script's docstring). {line} "
        f"Load average at the end: {load_avg[0]:.1f} on {os.cpu_count()} cores.",
        "",
        "Points: `tcN` is the matched preset (the shipped MJCF: 0.2 ms Euler-like implicitfast, pyramidal cone, "
        "impratio 1, noslip 5, friction 2, solimp (0.9, 0.999, 0.2 mm, 0.5, 2), foot radius 1 mm) with solref "
        "(N ms, damping ratio 1); `mujoco-default` is MuJoCo's own defaults (2 ms timestep, solref (20 ms, 1), "
        "solimp (0.9, 0.95, 1 mm, 0.5, 2), no noslip); `matched` the shipped setting. Periods, dq1- and step "
        f"lengths are means over the last {args.tail} of {args.steps} steps; 'X vs MuJoCo' is X / MuJoCo - 1. "
        "The rigid theory is the designed orbit (the ideal hybrid model). 'MuJoCo perturbed' is MuJoCo with the "
        f"solref time constant scaled by 1 + {PERTURBATION:g} (and the range over k = 1..6 times that): where the "
        "walk is irregular this scatter of MuJoCo's own mean is the floor under any prediction. Each walk's full "
        "settings are in `results.jsonl`.",
        "",
        *table(rows, rigid),
        "",
        "## Attribution of MuJoCo's period residual against the rigid orbit",
        "",
        "In % of the rigid period: compliance = continuous theory - rigid; discretisation = discretised - "
        "continuous theory; unexplained = MuJoCo - discretised theory (what points at the engine, or at "
        "the walk's own step-to-step scatter: MuJoCo's periods lie on its 0.2 ms or 2 ms timestep grid); "
        "explained share = 1 - |unexplained| / |residual|.",
        "",
        *attribution(rows, rigid),
        "",
        "![period](compliant.png)",
        "",
    ]
    (out / "report.md").write_text("\n".join(md))
    settings_line = (
        f"{args.steps} steps, means of the last {args.tail}; tcN: matched preset (0.2 ms implicitfast, pyramidal, "
        "impratio 1, noslip 5, friction 2) with solref (N ms, 1); mujoco-default: MuJoCo's defaults (2 ms Euler, "
        "solref (20 ms, 1)); matched: the shipped MJCF. "
    )
    figure(rows, rigid, out / "compliant.png", settings_line + line)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--tail", type=int, default=10)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--points", default=",".join(DEFAULT_POINTS))
    ap.add_argument("--gaits", default=",".join(DEFAULT_GAITS))
    ap.add_argument("--engines", default=",".join(ENGINES), help="a subset of " + ",".join(ENGINES))
    ap.add_argument("--out", type=Path, default=Path("reports/compliant"))
    ap.add_argument("--force", action="store_true", help="redo walks already in results.jsonl")
    args = ap.parse_args(argv)
    if not 1 <= args.tail <= args.steps:
        print("compliant_report: error: need 1 <= --tail <= --steps", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "results.jsonl"
    if args.force and path.exists():
        path.unlink()
    done = {(r["gait"], r["point"], r["engine"]) for r in load(path)}
    jobs = [
        (g, p, e, args.steps, args.tail)
        for g in args.gaits.split(",")
        for p in args.points.split(",")
        for e in engines_of(p, tuple(args.engines.split(",")))
        if (g, p, e) not in done
    ]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for res in pool.map(walk_one, jobs):
            res["stamp"] = provenance.stamp()
            with path.open("a") as fh:
                fh.write(json.dumps(res) + "\n")
            print(
                f"{res['gait']:>11} {res['point']:>15} {res['engine']:>18} {res['status']:>12} "
                f"period {res['period']:.5f} dq1- {res['dq1_minus']:.4f} cpu {res['cpu_s']:.0f} s",
                flush=True,
            )
    write_report(args.out, load(path), args)
    print(f"wrote {args.out / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
