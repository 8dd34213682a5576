"""Three-way validation of MuJoCo Warp: MJWarp against MuJoCo C at the same settings, both against the ideal model.

Usage (from the repository root, with the ``[warp]`` extra; on this machine's CPU about 15 minutes with ``nice``)::

    nice python scripts/mjwarp_report.py [--out reports/mjwarp] [--steps 20] [--rabbit-steps 10] [--force]
    python scripts/mjwarp_report.py --maps C_MAP.json WARP_MAP.json [--out reports/mjwarp] [--force]
        # map_compare.md and .json by scripts/mjwarp_map_compare.py (WARP_MAP may be a journal: a partial map)
    python scripts/mjwarp_report.py --from-json     # report.md and drift.png again from mjwarp.json

Cases: the default gait and the 0.8 m/s library gait (one MJWarp batch of two worlds: they share the model) and
RABBIT, at the matched contact with noslip off in both engines; the default gait again at the matched contact as
shipped (noslip 5: MJWarp 4.2 has a noslip solver); the isolated impact from each gait's ideal pre-impact state;
and the float32 floor (MuJoCo C walked from the start state rounded to float32).  Writes ``report.md`` and
``mjwarp.json``, stamped with the settings, versions, CPU and load (:mod:`walker_mj.provenance`).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

import mjwarp_map_compare  # noqa: E402  (the maps' comparison: scripts/mjwarp_map_compare.py, this folder)
import walker_mj  # noqa: E402
from walker_mj import engines  # noqa: E402
from walker_mj.control import build_controller  # noqa: E402
from walker_mj.gait.robot_gait import as_robot_gait  # noqa: E402
from walker_mj.provenance import made_with, stamp  # noqa: E402
from walker_mj.sim import mjwarp_world  # noqa: E402
from walker_mj.sim.mjwarp_batch import walk_batch, walker_of  # noqa: E402
from walker_mj.sim.mjwarp_engine import settings_of  # noqa: E402
from walker_mj.sim.mjwarp_plant import MjwarpPlant, isolated_impact  # noqa: E402
from walker_mj.sim.mjwarp_world import Worlds  # noqa: E402
from walker_mj.sim.mujoco_plant import MujocoPlant  # noqa: E402
from walker_mj.sim.mujoco_sim import MujocoOptions  # noqa: E402
from walker_mj.util.atomic import atomic_write_text  # noqa: E402
from walker_mj.walk.loop import walk  # noqa: E402

NOSLIP_OFF = {"noslip_iterations": 0}
"""The validation's settings: the matched contact with noslip off in both engines."""


def records(run) -> dict:
    return {
        "status": run.status,
        "message": run.message,
        "steps": run.n_steps,
        "period": [float(v) for v in run.column("period")],
        "dq1_minus": [float(v) for v in run.column("dq1_minus")],
        "step_length": [float(v) for v in run.column("step_length")],
        "impact_duration": [float(s.impact_duration) for s in run.steps],
    }


def agreement(a: dict, b: dict) -> dict:
    """Per-step relative differences of ``a`` against ``b`` over their common steps, and their drift."""
    n = min(a["steps"], b["steps"])
    out = {"steps": n}
    for key in ("period", "dq1_minus", "step_length"):
        x, y = np.array(a[key][:n]), np.array(b[key][:n])
        rel = (x / y - 1.0).tolist() if n else []
        out[key] = rel
        out[f"{key}_max"] = float(np.max(np.abs(rel))) if n else math.nan
        k = max(1, n // 4)
        out[f"{key}_first"] = float(np.mean(np.abs(rel[:k]))) if n else math.nan
        out[f"{key}_last"] = float(np.mean(np.abs(rel[-k:]))) if n else math.nan
    return out


def ideal_errors(rec: dict, ref) -> dict:
    """Last step's period and dq1- against the designed fixed point (relative)."""
    if ref is None or not rec["steps"]:
        return {}
    return {
        "period": rec["period"][-1] / ref.period - 1.0,
        "dq1_minus": rec["dq1_minus"][-1] / ref.dq1_minus - 1.0,
    }


def mjwarp_walks(gaits: list, steps: int, settings) -> list:
    """The gaits (sharing one model) walked as the worlds of one MJWarp batch."""
    sts = [settings_of(settings)[0] for g in gaits]
    walkers = [walker_of(g, st) for g, st in zip(gaits, sts)]

    def one(k, plant):
        g = gaits[k]
        ctrl = build_controller(g, g.default_gains, None, sts[k].torque_limit)  # with the gait's controller_defaults
        q0, dq0 = g.post_impact_state()
        return walk(plant, ctrl, q0, dq0, steps, MujocoOptions(), reference=g.reference())

    return walk_batch(walkers, one)


def impacts(gait, settings) -> dict:
    st = settings_of(settings)[0]
    w = walker_of(gait, st)
    ideal_c = isolated_impact(MujocoPlant(walker_of(gait, st)), gait)
    warp = isolated_impact(MjwarpPlant(Worlds(w.model, 1), 0, w), gait)
    return {
        "mujoco": ideal_c,
        "mjwarp": warp,
        "difference": float(
            np.linalg.norm(np.subtract(warp["dq_plus"], ideal_c["dq_plus"])) / np.linalg.norm(ideal_c["dq_plus"])
        ),
    }


def float32_floor(gait, steps: int, settings) -> dict:
    """MuJoCo C from the start state rounded to float32 against MuJoCo C: the float32 sensitivity of the walk."""
    q0, dq0 = gait.post_impact_state()
    r32 = lambda v: np.asarray(v, float).astype(np.float32).astype(float)  # noqa: E731
    run = engines.get("mujoco").run
    base = run(gait, steps, settings=settings, gains=gait.default_gains, start=(q0, dq0))
    f32 = run(gait, steps, settings=settings, gains=gait.default_gains, start=(r32(q0), r32(dq0)))
    return agreement(records(f32), records(base))


def case(name: str, gait, c_run, w_run, ideal_run, tail_ref) -> dict:
    c, w, i = records(c_run), records(w_run), records(ideal_run)
    return {
        "name": name,
        "mujoco": c,
        "mjwarp": w,
        "ideal": i,
        "mjwarp_vs_mujoco": agreement(w, c),
        "mujoco_vs_ideal": ideal_errors(c, tail_ref),
        "mjwarp_vs_ideal": ideal_errors(w, tail_ref),
        "mjwarp_info": w_run.info.get("mjwarp", {}),
    }


def run_all(steps: int, rabbit_steps: int, noslip_steps: int) -> dict:
    mjwarp_world.set_device("cpu")
    t0 = time.perf_counter()
    load0 = os.getloadavg()[0]
    default, lib = (as_robot_gait(walker_mj.load_gait(n)) for n in ("default", "speed-0.80"))  # three_link.json
    rabbit = walker_mj.api.load_gait("default", "rabbit")
    out = {"cases": [], "impacts": {}, "float32_floor": {}}
    sim = lambda g, eng, n, st=NOSLIP_OFF: walker_mj.simulate(g, engine=eng, steps=n, settings=st)  # noqa: E731
    w_default, w_lib = mjwarp_walks([default, lib], steps, NOSLIP_OFF)
    for name, g, wr in (("default 0.6 m/s", default, w_default), ("library speed-0.80", lib, w_lib)):
        ideal = walker_mj.simulate(g, engine="ideal", steps=steps)
        out["cases"].append(case(name, g, sim(g, "mujoco", steps), wr, ideal, g.reference()))
    (w_rabbit,) = mjwarp_walks([rabbit], rabbit_steps, NOSLIP_OFF)
    ideal_r = walker_mj.simulate(rabbit, engine="ideal", steps=rabbit_steps)
    out["cases"].append(
        case("RABBIT", rabbit, sim(rabbit, "mujoco", rabbit_steps), w_rabbit, ideal_r, rabbit.reference())
    )
    shipped = {}
    (w_ns,) = mjwarp_walks([default], noslip_steps, shipped)
    ideal_ns = walker_mj.simulate(default, engine="ideal", steps=noslip_steps)
    out["cases"].append(
        case(
            "default, matched as shipped (noslip 5)",
            default,
            sim(default, "mujoco", noslip_steps, shipped),
            w_ns,
            ideal_ns,
            default.reference(),
        )
    )
    for name, g in (("default", default), ("speed-0.80", lib), ("RABBIT", rabbit)):
        out["impacts"][name] = impacts(g, NOSLIP_OFF)
    for name, g in (("default", default), ("speed-0.80", lib)):
        out["float32_floor"][name] = float32_floor(g, steps, NOSLIP_OFF)
    out["sizes"] = {"steps": steps, "rabbit_steps": rabbit_steps, "noslip_steps": noslip_steps}
    out["settings"] = {
        "validation": "matched contact, noslip_iterations 0 in both engines",
        "shipped": "matched (noslip 5)",
    }
    out["wall_time"] = time.perf_counter() - t0
    out["load_average"] = [load0, os.getloadavg()[0]]
    out["provenance"] = stamp() | mjwarp_world.versions() | {"device": "cpu"}
    return out


def drift_figure(d: dict, path: Path) -> None:
    """Per-step period difference MJWarp - MuJoCo C (and MuJoCo C's float32 floor) against the step, per case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.6))
    for c in d["cases"]:
        rel = np.array(c["mjwarp_vs_mujoco"]["period"]) * 100
        ax.plot(np.arange(len(rel)), rel, marker="o", ms=3, label=f"MJWarp - C: {c['name']}")
    for name, f in d["float32_floor"].items():
        rel = np.array(f["period"]) * 100
        ax.plot(np.arange(len(rel)), rel, ls="--", lw=1, label=f"C float32 start - C: {name}")
    ax.axhline(0.1, color="k", lw=0.5, ls=":")
    ax.axhline(-0.1, color="k", lw=0.5, ls=":")
    ax.set_xlabel("step")
    ax.set_ylabel("period difference [%]")
    ax.set_title("Per-step period: MJWarp against MuJoCo C (dotted: 0.1 %)", fontsize=9)
    ax.legend(fontsize=6, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.16))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def pct(v) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{100 * v:.3f} %"


def report(d: dict) -> str:
    lines = [
        "# MuJoCo Warp against MuJoCo C and the ideal model",
        "",
        f"Generated by `scripts/mjwarp_report.py` ({d['sizes']}); settings: {d['settings']['validation']} unless the "
        f"case says otherwise. {made_with(d['provenance'])} mujoco_warp {d['provenance']['mujoco_warp']}, warp "
        f"{d['provenance']['warp']} on the {d['provenance']['device']} (no GPU lent). Wall time "
        f"{d['wall_time']:.0f} s, load average {d['load_average'][0]:.1f} at start, {d['load_average'][1]:.1f} at end "
        "(2 cores shared by other sessions).",
        "",
        "## Walks",
        "",
        "| case | statuses ideal / MuJoCo C / MJWarp | steps | max per-step period diff MJWarp vs C | mean first / last quarter | max dq1- diff | period vs ideal fixed point C / MJWarp |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in d["cases"]:
        a = c["mjwarp_vs_mujoco"]
        lines.append(
            f"| {c['name']} | {c['ideal']['status']} / {c['mujoco']['status']} / {c['mjwarp']['status']} | "
            f"{a['steps']} | {pct(a['period_max'])} | {pct(a['period_first'])} / {pct(a['period_last'])} | "
            f"{pct(a['dq1_minus_max'])} | {pct(c['mujoco_vs_ideal'].get('period'))} / "
            f"{pct(c['mjwarp_vs_ideal'].get('period'))} |"
        )
    lines += [
        "",
        "![per-step period differences](drift.png)",
        "",
        "The per-step differences jitter by whole physics steps (0.024 % of the default gait's period) and are of the "
        "size of the float32 floor below (MuJoCo C parting from itself after a float32 rounding of its start state); "
        "with noslip 5 the difference grows step after step instead (see the table), a difference of the two noslip "
        "solvers (or of their float32 and float64 arithmetic), measured here over its 5 steps only.",
    ]
    lines += ["", "MJWarp's float32 clock against the float64 step count at each walk's end:", ""]
    for c in d["cases"]:
        info = c["mjwarp_info"]
        lines.append(
            f"- {c['name']}: drift {info.get('mjwarp_clock_drift', math.nan) * 1e3:.3f} ms after {info.get('mjwarp_clock', math.nan):.2f} s"
        )
    lines += [
        "",
        "## Isolated impact (from the ideal pre-impact state, passive, old stance foot released)",
        "",
        "| gait | dq+ error vs ideal map: MuJoCo C | MJWarp | MJWarp vs C | duration C / MJWarp [ms] |",
        "|---|---|---|---|---|",
    ]
    for name, imp in d["impacts"].items():
        lines.append(
            f"| {name} | {pct(imp['mujoco']['dq_plus_error'])} | {pct(imp['mjwarp']['dq_plus_error'])} | "
            f"{pct(imp['difference'])} | {1e3 * imp['mujoco']['duration']:.2f} / {1e3 * imp['mjwarp']['duration']:.2f} |"
        )
    lines += [
        "",
        "## The float32 floor",
        "",
        "MuJoCo C walked from the start state rounded to float32 against MuJoCo C from the float64 state (no orbit"
        " judged): how far a float32 rounding of the state alone moves the per-step records.",
        "",
        "| gait | max per-step period diff | max dq1- diff |",
        "|---|---|---|",
    ]
    for name, f in d["float32_floor"].items():
        lines.append(f"| {name} | {pct(f['period_max'])} | {pct(f['dq1_minus_max'])} |")
    lines += ["", "Per-step records of every engine are in `mjwarp.json`.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="reports/mjwarp")
    ap.add_argument("--steps", type=int, default=20, help="steps of the two three-link gaits (default 20)")
    ap.add_argument("--rabbit-steps", type=int, default=10, help="steps of RABBIT (default 10)")
    ap.add_argument("--noslip-steps", type=int, default=5, help="steps of the noslip-5 case (default 5)")
    ap.add_argument("--force", action="store_true", help="overwrite an existing report")
    ap.add_argument("--from-json", action="store_true", help="report.md and drift.png again from the folder's JSON")
    ap.add_argument(
        "--maps", nargs=2, metavar=("C_MAP", "WARP_MAP"), help="compare two maps (scripts/mjwarp_map_compare.py)"
    )
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.maps:
        return mjwarp_map_compare.main([*args.maps, "--out", str(out), *(["--force"] if args.force else [])])
    if args.from_json:
        try:
            d = json.loads((out / "mjwarp.json").read_text())
        except (OSError, ValueError) as exc:
            print(f"mjwarp_report: error: cannot read '{out}/mjwarp.json': {exc}", file=sys.stderr)
            return 2
        drift_figure(d, out / "drift.png")
        atomic_write_text(out / "report.md", report(d), force=True)
        print(f"wrote {out}/report.md and {out}/drift.png from {out}/mjwarp.json")
        return 0
    if (out / "report.md").exists() and not args.force:
        print(f"mjwarp_report: error: '{out}/report.md' exists (--force to overwrite)", file=sys.stderr)
        return 2
    try:
        mjwarp_world.require()
    except walker_mj.WalkerError as exc:
        print(f"mjwarp_report: error: {exc}", file=sys.stderr)
        return 2
    d = run_all(args.steps, args.rabbit_steps, args.noslip_steps)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "mjwarp.json", json.dumps(d, indent=1, allow_nan=True) + "\n", force=True)
    drift_figure(d, out / "drift.png")
    atomic_write_text(out / "report.md", report(d), force=True)
    print(f"wrote {out}/report.md, drift.png and mjwarp.json in {d['wall_time']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
