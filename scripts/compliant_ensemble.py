#!/usr/bin/env python
"""The compliant theory against MuJoCo as ensembles of long walks: the steady means where one walk is one draw.

Usage::

    .venv/bin/python scripts/compliant_ensemble.py [--steps 120] [--tail 100] [--members 7] [--jobs 2]
        [--points tc0.5,...,mujoco-default,matched] [--gaits default,...,rabbit,<gait files>]
        [--out reports/compliant/ensemble] [--force]

Many of ``reports/compliant/report.md``'s walks are irregular (``slipping``, ``other_orbit``, ``bouncing``): their
step periods scatter by 1-4 % and a 10-step mean is one draw of that scatter, which MuJoCo's own perturbed copies
show (their means 0.5-4 % apart at MuJoCo's defaults).  Here every gait and point is walked ``--members`` times in
MuJoCo and in the theory (discretised at MuJoCo's timestep), member k with the solref
time constant scaled by 1 + k 1e-6 (k = 0 the setting itself) on both sides, so each pair of members runs under the
same settings; each member's mean is over its last ``--tail`` of ``--steps`` steps, and the two ensembles' means are
compared with their standard error (:func:`walker_mj.compare.compliant_attribution.ensemble`).  The walk is
:func:`compliant_report.walk_one`, the report's own.

Writes ``results.jsonl`` (one line per walk, appended as each ends; a rerun skips walks already there unless
``--force``), ``report.md``, ``ensemble.png`` and ``summary.json`` (each point's comparison: the README's row) under ``--out``, stamped with the settings, versions, CPU and load.  Prints each walk
with an estimate of the time left.  The committed folder: two runs at the defaults (six gaits: the library's
default, ``speed-0.50``, ``speed-0.90``, RABBIT and the two gaits designed for the check, ``reports/compliant/gaits/``;
eight points), the second ``--members 21 --points mujoco-default`` (14 more members where the walks scatter most):
840 walks, 9 min of wall time with ``--jobs 2`` on the 2-core AMD EPYC at a load of about 2.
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

from compliant_report import (
    ORDER,
    engines_of,
    label,
    load,
    rigid_orbit,
    settings_of,
    walk_one,
)  # scripts/ is on the path
from walker_mj import WalkerError, provenance
from walker_mj.compare.compliant_attribution import ensemble
from walker_mj.util.report import md_lines

ENGINES = ("mujoco", "compliant_discrete")
"""The continuous mode is left out: its walk-length guard refuses 120 steps at 0.2 ms (up to 40 min a walk), and
it does not model MuJoCo's timestep (``../report.md`` compares it on 20-step walks)."""
GAITS = (
    "default,speed-0.50,speed-0.90,rabbit,"
    "reports/compliant/gaits/new_0.45_deg10.json,reports/compliant/gaits/new_0.75_deg6.json"
)
TARGETS = {"matched": 0.001}
"""Issue 31's targets on the steady period: 0.1 % at the matched preset (discretised mode), 0.5 % elsewhere."""
TARGET = 0.005


def member(engine: str, k: int) -> str:
    """The walk's engine label of member k (compliant_report.walk_one's naming)."""
    return engine if k == 0 else f"{engine}_perturbed_{k}"


def jobs_of(args, done: set) -> list[tuple]:
    return [
        (g, p, member(e, k), args.steps, args.tail)
        for g in args.gaits.split(",")
        for p in args.points.split(",")
        for e in engines_of(p, ENGINES)
        for k in range(args.members)
        if (g, p, member(e, k)) not in done
    ]


def walk_all(jobs: list[tuple], path: Path, n_jobs: int) -> None:
    """Walk ``jobs``, appending each result to ``path`` as it ends, with the time left estimated."""
    t0 = time.monotonic()
    with ProcessPoolExecutor(max_workers=n_jobs) as pool:
        for i, (job, res) in enumerate(zip(jobs, pool.map(walk_one, jobs)), 1):
            res["stamp"], res["steps"], res["tail"] = provenance.stamp(), job[3], job[4]
            del res["dq1"]  # the per-step dq1- list (the periods are kept): the file stays a few MB
            with path.open("a") as fh:
                fh.write(json.dumps(res) + "\n")
            left = (time.monotonic() - t0) / i * (len(jobs) - i)
            print(
                f"[{i}/{len(jobs)}, about {left / 60:.0f} min left] {label(res['gait'])} {res['point']} "
                f"{res['engine']}: {res['status']}, {res['n_steps']} steps, period {res['period']:.5f}",
                flush=True,
            )


def check(args, rows: list[dict]) -> str | None:
    """Why the request cannot run (one line), else None: every gait and point resolved before any walk, and the
    folder's earlier walks of the same length (a rerun adds members, it never mixes lengths)."""
    try:
        for g in args.gaits.split(","):
            rigid_orbit(g)
        for p in args.points.split(","):
            settings_of(p)
    except (ValueError, WalkerError) as exc:
        return str(exc)
    if not (1 <= args.tail <= args.steps and 1 <= args.members <= 50 and 1 <= args.jobs <= (os.cpu_count() or 1)):
        return "need 1 <= --tail <= --steps, 1-50 members and 1 to the machine's cores of jobs"
    other = {(r.get("steps"), r.get("tail")) for r in rows} - {(args.steps, args.tail)}
    if other:
        return (
            f"{args.out / 'results.jsonl'} holds walks of other lengths {sorted(other)}: use another --out or --force"
        )
    return None


def grouped(rows: list[dict]) -> dict:
    """The walks by (gait, point, engine), the members of a perturbed engine with their engine's."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["gait"], r["point"], r["engine"].partition("_perturbed")[0]), []).append(r)
    return groups


def members_of(groups: dict, gait: str, point: str, engine: str, key: str) -> list[float]:
    """The members' means of ``key`` (walks that reached the tail only)."""
    return [r[key] for r in groups.get((gait, point, engine), []) if math.isfinite(r[key])]


def compare_cell(groups, gait, point, engine, key) -> tuple[str, dict | None]:
    """'diff ± se' of ``engine``'s ensemble mean of ``key`` against MuJoCo's."""
    a, b = members_of(groups, gait, point, "mujoco", key), members_of(groups, gait, point, engine, key)
    if not a or not b:
        return "-", None
    e = ensemble(a, b)
    return f"{100 * e['diff']:+.3f} ± {100 * e['se']:.3f} %", e


def statuses(groups, gait, point, engine) -> str:
    """'ok 5, slipping 2' over the members."""
    seen: dict[str, int] = {}
    for r in groups.get((gait, point, engine), []):
        seen[r["status"]] = seen.get(r["status"], 0) + 1
    return ", ".join(f"{s} {n}" for s, n in sorted(seen.items()))


def off_cell(groups, gait, point) -> str:
    """The stance foot's time off the floor [ms per step] and bounces per step, MuJoCo / discretised."""
    m = {e: np.mean(members_of(groups, gait, point, e, "stance_off_time") or [math.nan]) for e in ENGINES[:2]}
    b = {e: np.mean(members_of(groups, gait, point, e, "bounces") or [math.nan]) for e in ENGINES[:2]}
    return f"{1e3 * m['mujoco']:.2f} / {1e3 * m['compliant_discrete']:.2f} ({b['mujoco']:.2f} / {b['compliant_discrete']:.2f})"


def row_of(groups, rigid, gait, point) -> tuple[list[str], dict | None, float]:
    """The table's row of a gait and point, the period's comparison (None: a side without members) and the rigid
    orbit's period against MuJoCo's ensemble mean [%]."""
    mj = members_of(groups, gait, point, "mujoco", "period")
    period, disc = compare_cell(groups, gait, point, "compliant_discrete", "period")
    others = [compare_cell(groups, gait, point, "compliant_discrete", k)[0] for k in ("dq1_minus", "step_length")]
    target = TARGETS.get(point, TARGET)
    verdict = "-" if disc is None else ("yes" if abs(disc["diff"]) <= target else "no")
    rigid_pct = 100 * (rigid["period"] / np.mean(mj) - 1)
    cells = [
        label(gait),
        point,
        f"{np.mean(mj):.5f} ({len(mj)}; {statuses(groups, gait, point, 'mujoco')})",
        f"{rigid_pct:+.3f} %",
        period,
        *others,
        off_cell(groups, gait, point),
        f"{verdict} ({100 * target:g} %)",
    ]
    return cells, disc, rigid_pct


HEADER = [
    "gait",
    "point",
    "MuJoCo period [s] (members; statuses)",
    "rigid vs MuJoCo",
    "discretised vs MuJoCo",
    "dq1- discretised",
    "step length discretised",
    "stance off [ms/step] (bounces per step) MuJoCo / discretised",
    "period within target",
]


def summary(found: list[tuple]) -> list[str]:
    """The counts of the points within their targets, and each miss with its standard error, from the data."""
    hits = [f for f in found if abs(f[2]["diff"]) <= TARGETS.get(f[1], TARGET)]
    misses = [f for f in found if f not in hits]
    quarter = [f for f in found if f[1] not in TARGETS and abs(f[2]["diff"]) <= 0.0025]
    soft = [f for f in found if f[1] not in TARGETS]
    out = [
        f"The discretised theory's ensemble-mean period is within its target of MuJoCo's at {len(hits)} of "
        f"{len(found)} points (0.5 %, issue 31's goal of 0.25 % at {len(quarter)} of the {len(soft)} points off the "
        "matched preset; 0.1 % at the matched preset)."
    ]
    for g, p, e in misses:
        z = abs(e["diff"]) / e["se"] if e["se"] > 0 else math.inf
        out.append(
            f"Missed: {label(g)} at {p}, {100 * e['diff']:+.3f} ± {100 * e['se']:.3f} % ({z:.1f} standard errors)."
        )
    return out


def figure(found: list[tuple], rigid_rows: dict, path: Path, stamp_line: str) -> None:
    """Two panels over the points, one series per gait: the discretised theory's ensemble-mean period against
    MuJoCo's (± one standard error, the target band shaded) and the rigid orbit's (|%|, log scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = [p for p in ORDER if any(f[1] == p for f in found)]
    gaits = sorted({f[0] for f in found})
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9.5, 6.4), sharex=True)
    for i, g in enumerate(gaits):
        shift = 0.08 * (i - (len(gaits) - 1) / 2)  # side by side, so the error bars do not cover each other
        mine = {f[1]: f[2] for f in found if f[0] == g}
        xs = [j + shift for j, p in enumerate(pts) if p in mine]
        top.errorbar(
            xs,
            [100 * mine[p]["diff"] for p in pts if p in mine],
            [100 * mine[p]["se"] for p in pts if p in mine],
            fmt="o",
            ms=4,
            capsize=2,
            label=label(g),
        )
        bottom.semilogy(xs, [abs(rigid_rows[(g, p)]) for p in pts if p in mine], "s", ms=4, mfc="none")
    for j, p in enumerate(pts):
        t = 100 * TARGETS.get(p, TARGET)
        top.fill_between([j - 0.4, j + 0.4], -t, t, color="0.88", lw=0)
    top.axhline(0.0, color="k", lw=0.8)
    top.set_ylabel("theory vs MuJoCo, period [%]\n(ensemble means ± s.e.; grey: target)", fontsize=8)
    bottom.set_ylabel("|rigid vs MuJoCo|, period [%]", fontsize=8)
    bottom.set_xticks(range(len(pts)), pts, rotation=20)
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    top.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), title="gait", title_fontsize=7)
    fig.suptitle("The discretised compliant theory against MuJoCo, ensembles of long walks", fontsize=10)
    fig.text(0.01, 0.005, stamp_line, fontsize=6, wrap=True)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_report(out: Path, rows: list[dict], args) -> None:
    rank = lambda gp: (gp[0], ORDER.index(gp[1]) if gp[1] in ORDER else len(ORDER), gp[1])  # noqa: E731
    pairs = sorted({(r["gait"], r["point"]) for r in rows}, key=rank)
    rigid = {g: rigid_orbit(g) for g in {g for g, _ in pairs}}
    table, found, rigid_rows, groups = [HEADER], [], {}, grouped(rows)
    for g, p in pairs:
        cells, disc, rigid_rows[(g, p)] = row_of(groups, rigid[g], g, p)
        table.append(cells)
        if disc is not None:
            found.append((g, p, disc))
    load_avg = os.getloadavg()
    md = [
        "# The compliant theory against MuJoCo: ensembles of long walks",
        "",
        f"Generated by `scripts/compliant_ensemble.py --steps {args.steps} --tail {args.tail}` (the runs that filled "
        f"`results.jsonl`: the script's docstring). {provenance.made_with()} Load average at the end: "
        f"{load_avg[0]:.1f} on {os.cpu_count()} cores. Points as in `../report.md` (tcN: the matched preset with "
        "solref (N ms, 1); `mujoco-default`: MuJoCo's defaults; `matched`: the shipped MJCF).",
        "",
        "Each gait and point is walked by an ensemble of members in MuJoCo and in the theory (7 members, 21 at "
        "MuJoCo's defaults, where the walks scatter most), member k with the solref time constant scaled by 1 + k "
        f"1e-6 on both sides; each member's mean is over its last {args.tail} of {args.steps} steps (members that "
        "fell before that would be left out: the count in brackets); "
        "'X vs MuJoCo' is the ensemble mean of X / MuJoCo's - 1 ± its standard error (the members' spread, "
        "std / sqrt(K), on both sides in quadrature). The members differ because a 1e-6 change moves the walks' "
        "events on the timestep grid: a regular walk's members stay close, an irregular walk's are independent "
        "draws of its scatter.",
        "",
        *summary(found),
        "",
        *md_lines(table),
        "",
        "![ensembles](ensemble.png)",
        "",
    ]
    (out / "report.md").write_text("\n".join(md))
    line = f"{args.steps} steps, means of the last {args.tail}, members as in report.md. {provenance.made_with()}"
    figure(found, rigid_rows, out / "ensemble.png", line)
    points = [{"gait": label(g), "point": p, **e, "target": TARGETS.get(p, TARGET)} for g, p, e in found]
    summary_doc = {"steps": args.steps, "tail": args.tail, "provenance": provenance.stamp(), "points": points}
    (out / "summary.json").write_text(json.dumps(summary_doc, indent=1) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--steps", type=int, default=120)
    ap.add_argument("--tail", type=int, default=100)
    ap.add_argument("--members", type=int, default=7)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--points", default=",".join(ORDER))
    ap.add_argument("--gaits", default=GAITS)
    ap.add_argument("--out", type=Path, default=Path("reports/compliant/ensemble"))
    ap.add_argument("--force", action="store_true", help="redo walks already in results.jsonl")
    args = ap.parse_args(argv)
    path = args.out / "results.jsonl"
    rows = [] if args.force else load(path)
    why = check(args, rows)
    if why:
        print(f"compliant_ensemble: error: {why}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    if args.force and path.exists():
        path.unlink()
    walk_all(jobs_of(args, {(r["gait"], r["point"], r["engine"]) for r in rows}), path, args.jobs)
    write_report(args.out, load(path), args)
    print(f"wrote {args.out / 'report.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
