#!/usr/bin/env python3
"""Feedback linearisation (clipped) against the CLF-QP (constrained) under the same motor limits, in MuJoCo.

At the matched contact (the MJCF's), default gait, for each controller and each motor limit
(1.0x, 1.25x, 1.5x the design peak motor torque): pushes on the torso (forward, backward, at
three phases), model mismatch (one plant field at a time) and a basin-of-attraction grid
(dq1+ and q3+ offsets); and a torque-limit scan for both.  A run *walks on* when it ends
``ok`` under the orbit check: no fall, scuff or divergence, all steps walked, and the
``--tail`` steps after ``--recover`` steps past the perturbation on the designed orbit
(MuJoCo's orbit rule: per-step period spread <= 0.5 %, period within 1 %, dq1- within 2 % of
the ideal fixed point).  The applied torques are within the limit by construction (clipped
for feedback linearisation, constrained for the CLF-QP; the actuators' ctrlrange clamps too);
the ticks at which the limit bound are counted (``saturated_ticks``), with the CLF-QP's
relaxation and active-constraint statistics.

Writes reports/controllers/ (runs.json, report.md, plots); report.md states the grid.

Usage: .venv/bin/python scripts/controller_study.py [--jobs 2] [--out reports/controllers] [--quick]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

FACTORS = (1.0, 1.25, 1.5)
CONTROLLERS = ("fl", "clf-qp")
PUSH_PHASES = (0.1, 0.5, 0.9)
PUSH_MAGS = (4.0, 8.0, 12.0)
MISMATCH = {"torso.mass": (0.8, 1.2), "leg[0].length": (0.9, 1.1)}
"""The description fields scaled (:func:`walker_mj.robust.perturb.plant_fields`)."""
BASIN_RATE = (-0.3, 0.3)
BASIN_TORSO = (-0.1, 0.1)
TORQUE_LIMITS = (16.0, 22.0, 28.0, 34.0, 40.0)
ON_ORBIT = ("ok", "saturated")
"""Statuses of a walk on the designed orbit: ``saturated`` is the designed walk with the motors clipped at the
limit, which this study applies by construction (a run walks on in either)."""


def walk(gait_name: str, case: dict, recover: int, tail: int, start: dict | None = None) -> dict:
    """One MuJoCo run of ``case`` (sweeps' case format, :func:`walker_mj.robust.sweeps.case_request`) under the
    orbit check (a walk the engine does not judge, from a perturbed start or of a mismatched plant, is classified
    against the designed orbit here); a JSON-ready summary."""
    from walker_mj import engines
    from walker_mj.api import load_gait as load_library_gait
    from walker_mj.gait.robot_gait import as_robot_gait
    from walker_mj.robust.basin import perturbed_state
    from walker_mj.robust.sweeps import case_request, quiet_mujoco_warnings
    from walker_mj.walk.outcome import OrbitRule, classify_orbit

    gait = as_robot_gait(load_library_gait(gait_name))
    request, ctrl = case_request(gait, case, perturbed_state(gait, **start) if start else None)
    request.options.orbit_tail = tail
    t0 = time.perf_counter()
    with quiet_mujoco_warnings():
        run = engines.run(request)
    if request.start is not None and len(run.steps) >= tail:
        run.info["orbit"] = classify_orbit(
            run.steps, gait.reference(), OrbitRule(orbit_tail=tail), run.info.get("timestep")
        )
        if run.status == "ok" and run.info["orbit"]["on_orbit"] is False:
            run.status = "other_orbit"
    out = {
        "inputs": case,
        "start": start,
        "status": run.status,
        "steps": run.n_steps,
        "message": run.message,
        "wall_s": time.perf_counter() - t0,
        "saturated_ticks": int(ctrl.n_saturated),
        "demand_peak_motor_torque": float(ctrl.demand_peak),
        "orbit": run.info.get("orbit"),
    }
    if run.steps:
        out["peak_motor_torque"] = float(max(s.peak_torque for s in run.steps))
        out["periods"] = [float(s.period) for s in run.steps]
    if hasattr(ctrl, "stats"):
        out["qp"] = ctrl.stats()
    out["walks_on"] = run.status in ON_ORBIT
    return out


def make_tasks(gait_name: str, peak: float, recover: int, tail: int, quick: bool) -> list[dict]:
    """Every run of the study as keyword arguments of :func:`walk` (with a ``study`` tag)."""
    from walker_mj.robust.sweeps import PUSH_STEP

    tasks = []
    factors = FACTORS[-1:] if quick else FACTORS
    mags = PUSH_MAGS[1:2] if quick else PUSH_MAGS
    for ctrl in CONTROLLERS:
        base = {"controller": ctrl}
        for f in factors:
            lim = round(f * peak, 3)
            common = dict(base, torque_limit=lim, factor=f)
            for sgn in (1.0, -1.0):
                for ph in PUSH_PHASES:
                    for p in mags:
                        case = dict(
                            common,
                            n_steps=PUSH_STEP + 1 + recover + tail,
                            push={"step": PUSH_STEP, "phase": ph, "impulse": sgn * p},
                        )
                        tasks.append({"study": "push", "case": case})
            for field, levels in MISMATCH.items():
                for s in levels:
                    tasks.append({"study": "mismatch", "case": dict(common, n_steps=recover + tail, plant={field: s})})
            for dr in BASIN_RATE:
                for dt in BASIN_TORSO:
                    tasks.append(
                        {
                            "study": "basin",
                            "case": dict(common, n_steps=recover + tail),
                            "start": {"d_rate": dr, "d_torso": dt},
                        }
                    )
            tasks.append({"study": "nominal", "case": dict(common, n_steps=recover + tail)})
        for lim in TORQUE_LIMITS[::2] if quick else TORQUE_LIMITS:
            tasks.append({"study": "torque_limit", "case": dict(base, torque_limit=lim, n_steps=recover + tail)})
    for t in tasks:
        t.update(gait_name=gait_name, recover=recover, tail=tail)
    return tasks


def run_task(study: str, gait_name: str, case: dict, recover: int, tail: int, start: dict | None = None) -> dict:
    """:func:`walk` with the task's study tag kept (module level: picklable for the pool)."""
    out = walk(gait_name, {k: v for k, v in case.items() if k != "factor"}, recover, tail, start)
    out["study"], out["factor"] = study, case.get("factor")
    return out


# ------------------------------------------------------------------ report
def _sel(runs, **kw):
    return [
        r
        for r in runs
        if all((r.get(k) if k in ("study", "factor") else r["inputs"].get(k)) == v for k, v in kw.items())
    ]


def _walked(r) -> bool:
    """Walked every step without a fall, scuff or divergence (on any orbit)."""
    from walker_mj.walk.outcome import COMPLETED

    return r["status"] in COMPLETED


def _largest(rs, good=lambda r: r["walks_on"]) -> float:
    """Largest |impulse| such that every smaller one tried is ``good`` (default: walks on; 0 if the smallest is not)."""
    best = 0.0
    for r in sorted(rs, key=lambda r: abs(r["inputs"]["push"]["impulse"])):
        if not good(r):
            break
        best = abs(r["inputs"]["push"]["impulse"])
    return best


def _qp_line(rs) -> str:
    qs = [r["qp"] for r in rs if r.get("qp")]
    if not qs:
        return "-"
    ticks = sum(q["ticks"] for q in qs) or 1
    frac = {
        k: sum(q[k] for q in qs) / ticks
        for k in ("saturated_ticks", "contact_active_ticks", "relaxed_ticks", "infeasible_ticks")
    }
    return (
        f"box {100 * frac['saturated_ticks']:.1f} %, contact {100 * frac['contact_active_ticks']:.2f} %, "
        f"relaxed {100 * frac['relaxed_ticks']:.1f} %, infeasible {100 * frac['infeasible_ticks']:.2f} %, "
        f"max delta {max(q['delta_max'] for q in qs):.3g}"
    )


def write_report(out: Path, runs: list[dict], meta: dict, provenance: dict | None = None) -> Path:
    """report.md and the plots of a study (from its runs, meta and the provenance stamp of the run)."""
    from walker_mj.plots import plt  # the Agg backend is chosen there, once

    out.mkdir(parents=True, exist_ok=True)
    L = [
        "# Feedback linearisation (clipped) against the CLF-QP (constrained), MuJoCo, matched contact",
        "",
        f"Default gait, design peak motor torque {meta['design_peak']:.1f} N m; motor limits "
        + ", ".join(f"{f:g}x" for f in meta["factors"])
        + ".  A run walks on when it ends `ok` (or `saturated`: the designed walk with the motors clipped at "
        "the limit) under the orbit "
        f"check with the {meta['tail']} steps after {meta['recover']} recovery steps on the designed orbit "
        "(spread <= 0.5 %, period within 1 %, dq1- within 2 % of the ideal); torques are within the limit by "
        "construction (clipped / constrained).",
        "",
        f"Grid: pushes {meta['push_mags']} N s forward and backward at phases {meta['push_phases']} of step 2; "
        f"mismatch {meta['mismatch']} (one field at a time); basin offsets dq1+ {meta['basin_rate']} rad/s x "
        f"q3+ {meta['basin_torso']} rad; torque-limit scan {meta['torque_limits']} N m.  {meta['n_runs']} runs, "
        f"{meta['wall_s']:.0f} s wall with {meta['jobs']} jobs ({(provenance or {}).get('cpu', 'CPU not recorded')}, "
        "as the run's stamp read it).",
        "",
    ]
    L += [
        "## Nominal (no perturbation)",
        "",
        "| controller | limit | status | mean period of the tail [s] | saturated ticks | QP statistics |",
        "|---|---|---|---|---|---|",
    ]
    for r in _sel(runs, study="nominal"):
        per = (r.get("orbit") or {}).get("period")
        L.append(
            f"| {r['inputs']['controller']} | {r['factor']:g}x | {r['status']} | "
            f"{'-' if per is None else f'{per:.5f}'} | {r['saturated_ticks']} | {_qp_line([r])} |"
        )
    L += [
        "",
        "## Largest push after which the controller walks on [N s]",
        "",
        "| limit | direction | phase | fl | clf-qp | fl: largest walked (any orbit) | clf-qp: largest walked |",
        "|---|---|---|---|---|---|---|",
    ]
    fig, axes = plt.subplots(
        1, len(meta["factors"]), figsize=(4 * len(meta["factors"]), 3.2), squeeze=False, layout="constrained"
    )
    for ax, f in zip(axes[0], meta["factors"]):
        labels, vals = [], {c: [] for c in CONTROLLERS}
        for sgn, name in ((1.0, "fwd"), (-1.0, "bwd")):
            for ph in meta["push_phases"]:
                row = []
                walked = []
                for c in CONTROLLERS:
                    rs = [
                        r
                        for r in _sel(runs, study="push", factor=f, controller=c)
                        if r["inputs"]["push"]["phase"] == ph
                        and math.copysign(1, r["inputs"]["push"]["impulse"]) == sgn
                    ]
                    row.append(_largest(rs))
                    vals[c].append(row[-1])
                    walked.append(f"{_largest(rs, _walked):g}")
                labels.append(f"{name} {ph:g}")
                L.append(f"| {f:g}x | {name} | {ph:g} | {row[0]:g} | {row[1]:g} | {walked[0]} | {walked[1]} |")
        x = range(len(labels))
        for i, c in enumerate(CONTROLLERS):
            ax.bar([v + 0.4 * (i - 0.5) for v in x], vals[c], width=0.4, label=c)
        ax.set_xticks(list(x), labels, rotation=45, fontsize=7)
        ax.set_title(f"motor limit {f:g}x design peak", fontsize=9)
        ax.set_ylabel("largest push walked on [N s]")
    axes[0][0].legend(fontsize=8)
    fig.savefig(out / "push.png", dpi=110)
    plt.close(fig)
    L += [
        "",
        "![pushes](push.png)",
        "",
        "## Push runs: statuses and QP statistics",
        "",
        "| limit | controller | walks on | walked all steps (any orbit) | statuses | saturated ticks (mean) | "
        "QP statistics |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in meta["factors"]:
        for c in CONTROLLERS:
            rs = _sel(runs, study="push", factor=f, controller=c)
            st = {}
            for r in rs:
                st[r["status"]] = st.get(r["status"], 0) + 1
            L.append(
                f"| {f:g}x | {c} | {sum(r['walks_on'] for r in rs)}/{len(rs)} | {sum(map(_walked, rs))}/{len(rs)} | "
                + ", ".join(f"{k} {v}" for k, v in sorted(st.items()))
                + f" | {sum(r['saturated_ticks'] for r in rs) / max(1, len(rs)):.0f} | {_qp_line(rs)} |"
            )
    L += [
        "",
        "## Every CLF-QP run: relaxation and active constraints",
        "",
        "| study | limit | perturbation | status (steps) | box active | contact active | relaxed | max delta | "
        "peak demand [N m] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    qruns = [r for r in runs if r.get("qp")]
    for r in qruns:
        q, n = r["qp"], max(1, r["qp"]["ticks"])
        what = (
            r["inputs"].get("push")
            or r["inputs"].get("plant")
            or r.get("start")
            or (f"limit {r['inputs']['torque_limit']:g} N m" if r["study"] == "torque_limit" else "-")
        )
        if isinstance(what, dict) and "impulse" in what:
            what = f"push {what['impulse']:+g} N s at s = {what['phase']:g}"
        L.append(
            f"| {r['study']} | {r['factor'] or '-'} | {what} | {r['status']} ({r['steps']}) | "
            f"{100 * q['saturated_ticks'] / n:.1f} % | {100 * q['contact_active_ticks'] / n:.2f} % | "
            f"{100 * q['relaxed_ticks'] / n:.1f} % | {q['delta_max']:.3g} | {q['demand_peak_motor_torque']:.0f} |"
        )
    fig, ax = plt.subplots(figsize=(5.6, 3.6), layout="constrained")
    for ok, col, lab in ((True, "C2", "walks on"), (False, "C3", "does not")):
        sel = [r for r in qruns if r["walks_on"] == ok]
        ax.scatter(
            [100 * r["qp"]["saturated_ticks"] / max(1, r["qp"]["ticks"]) for r in sel],
            [100 * r["qp"]["relaxed_ticks"] / max(1, r["qp"]["ticks"]) for r in sel],
            s=14,
            c=col,
            label=lab,
        )
    ax.set_xlabel("ticks with a motor bound active [%]")
    ax.set_ylabel("ticks with the CLF condition relaxed [%]")
    ax.set_title("CLF-QP runs (all studies)", fontsize=9)
    ax.legend(fontsize=8)
    fig.savefig(out / "qp_stats.png", dpi=110)
    plt.close(fig)
    L += ["", "![QP statistics per run](qp_stats.png)"]
    for study, title in (
        ("mismatch", "Model mismatch (plant scaled, controller nominal)"),
        ("basin", "Basin of attraction (post-impact state offsets)"),
    ):
        L += ["", f"## {title}", "", "| limit | case | fl | clf-qp |", "|---|---|---|---|"]
        for f in meta["factors"]:
            fl = _sel(runs, study=study, factor=f, controller="fl")
            qp_ = _sel(runs, study=study, factor=f, controller="clf-qp")
            for a, b in zip(fl, qp_):
                what = a["inputs"].get("plant") or a.get("start")
                L.append(f"| {f:g}x | {what} | {a['status']} ({a['steps']}) | {b['status']} ({b['steps']}) |")
    L += ["", "## Torque-limit scan (no perturbation)", "", "| limit [N m] | fl | clf-qp |", "|---|---|---|"]
    fl, qp_ = _sel(runs, study="torque_limit", controller="fl"), _sel(runs, study="torque_limit", controller="clf-qp")
    for a, b in zip(fl, qp_):
        L.append(f"| {a['inputs']['torque_limit']:g} | {a['status']} ({a['steps']}) | {b['status']} ({b['steps']}) |")
    L += ["", "Cells: status (steps walked).  Generated by scripts/controller_study.py.", ""]
    if provenance:
        from walker_mj.provenance import made_with

        L += [made_with(provenance) + (f" ({provenance['note']})" if provenance.get("note") else ""), ""]
    path = out / "report.md"
    path.write_text("\n".join(L))
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--out", default="reports/controllers", help="output folder")
    parser.add_argument("--recover", type=int, default=10, help="steps allowed to return to the orbit (default 10)")
    parser.add_argument("--tail", type=int, default=5, help="steps then checked on the orbit (default 5)")
    parser.add_argument("--quick", action="store_true", help="a smaller grid (1.5x only, fewer pushes)")
    parser.add_argument("--report-only", action="store_true", help="rewrite report.md and plots from runs.json")
    args = parser.parse_args(argv)
    if args.jobs < 1 or args.recover < 1 or args.tail < 1:
        print("controller_study: --jobs, --recover and --tail must be >= 1", file=sys.stderr)
        return 2

    from walker_mj.api import load_gait as load_library_gait
    from walker_mj.runner.tasks import run_tasks
    from walker_mj.robust.sweeps import design_peak
    import json

    out = Path(args.out)
    if args.report_only:
        doc = json.loads((out / "runs.json").read_text())
        print(f"report: {write_report(out, doc['runs'], doc['meta'], doc.get('provenance'))}")
        return 0
    gait = load_library_gait("default")
    peak = design_peak(gait)
    tasks = make_tasks("default", peak, args.recover, args.tail, args.quick)
    t0 = time.perf_counter()
    runs = run_tasks(run_task, tasks, jobs=args.jobs, label="controllers")
    wall = time.perf_counter() - t0
    meta = {
        "gait": "default",
        "design_peak": peak,
        "factors": list(FACTORS[-1:] if args.quick else FACTORS),
        "recover": args.recover,
        "tail": args.tail,
        "n_runs": len(runs),
        "wall_s": wall,
        "jobs": args.jobs,
        "push_phases": list(PUSH_PHASES),
        "push_mags": sorted({abs(t["case"]["push"]["impulse"]) for t in tasks if t["study"] == "push"}),
        "mismatch": MISMATCH,
        "basin_rate": list(BASIN_RATE),
        "basin_torso": list(BASIN_TORSO),
        "torque_limits": sorted({t["case"]["torque_limit"] for t in tasks if t["study"] == "torque_limit"}),
    }
    from walker_mj.util.atomic import atomic_write_json

    out.mkdir(parents=True, exist_ok=True)
    from walker_mj.provenance import stamp

    prov = stamp()
    atomic_write_json(out / "runs.json", {"meta": meta, "runs": runs, "provenance": prov})
    path = write_report(out, runs, meta, prov)
    print(f"{len(runs)} runs in {wall:.0f} s ({args.jobs} jobs); report: {path}")
    return 0 if math.isfinite(wall) else 1


if __name__ == "__main__":
    sys.exit(main())
