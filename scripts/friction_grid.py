"""Friction x cone grid of the shipped gaits in MuJoCo, and every gait at MuJoCo's defaults.

For every gait in ``walker_mj/data/gaits`` and each friction coefficient (0.6, 0.8, 1.0, 2)
with both friction cones, the gait walks 30 steps from its post-impact state at the base
settings (default: the ``matched`` preset; any ``--contact`` / ``--settings`` / single flag
changes the base) with only ``friction`` and ``cone`` changed.  A run is on the designed
orbit when the loop's own orbit check passes (per-step period spread < 0.5 % and period
within 1 % of the ideal over the last 10 steps; status ``ok``).  Then every gait walks 30
steps at the ``mujoco-default`` preset, where the question is only whether it walks (no
scuff, no fall) and by how much it is off.

Usage::

    nice -n 10 .venv/bin/python scripts/friction_grid.py [--jobs 2] [--json out/friction_grid.json]

Prints two markdown tables (and the wall time); ``--json`` keeps every run's figures.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from walker_mj.util.report import pct

FRICTIONS = (0.6, 0.8, 1.0, 2.0)
CONES = ("pyramidal", "elliptic")
N_STEPS = 30


def run_one(gait_path: str, settings: dict, n_steps: int = N_STEPS) -> dict:
    """Walk one gait at one setting; a JSON-ready summary (a picklable task)."""
    from walker_mj.gait.gaitfile import Gait
    from walker_mj.robust.sweeps import quiet_mujoco_warnings
    from walker_mj.sim.mujoco_settings import MujocoSettings
    from walker_mj.sim.mujoco_sim import simulate_mujoco

    gait = Gait.load(gait_path)
    st = MujocoSettings.from_dict(settings)
    with quiet_mujoco_warnings():
        run = simulate_mujoco(gait, n_steps, settings=st, record_traj=False)
    orbit = run.info.get("orbit", {})
    steps = run.steps
    return {
        "gait": Path(gait_path).stem,
        "friction": st.friction,
        "cone": st.cone,
        "status": run.status,
        "message": run.message,
        "steps": run.n_steps,
        "period_rel_error": orbit.get("period_rel_error"),
        "dq1_minus_rel_error": orbit.get("dq1_minus_rel_error"),
        "period_spread": orbit.get("period_spread"),
        "max_off_ms": max((1e3 * s.stance_off_time for s in steps[1:]), default=0.0),
        "peak_motor_torque": max((s.peak_torque for s in steps), default=0.0),
        "impact_ms": (1e3 * steps[-1].impact_duration) if steps else None,
        "warnings": run.info.get("mujoco", {}).get("warnings", []),
    }


def grid_table(rows: list[dict], gaits: list[str]) -> str:
    """Markdown: one row per gait, one column per (cone, friction): status and period error."""
    head = ["gait"] + [f"{c[:4]} mu={mu:g}" for c in CONES for mu in FRICTIONS]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g in gaits:
        cells = [g]
        for c in CONES:
            for mu in FRICTIONS:
                r = next(x for x in rows if x["gait"] == g and x["cone"] == c and x["friction"] == mu)
                mark = "ok" if r["status"] == "ok" else f"**{r['status']}**"
                extra = f" off {r['max_off_ms']:.0f} ms" if r["max_off_ms"] > 0.5 else ""
                cells.append(
                    f"{mark} {pct(r['period_rel_error'], sign=True)} (spread {100 * (r['period_spread'] or 0):.2f} %)"
                    f"{extra}"
                )
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


def default_table(rows: list[dict]) -> str:
    """Markdown: every gait at mujoco-default."""
    out = [
        "| gait | status | steps | period err | dq1- err | spread | impact [ms] | peak motor torque [N m] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['gait']} | {r['status']} | {r['steps']} | {pct(r['period_rel_error'], sign=True)} | "
            f"{pct(r['dq1_minus_rel_error'], sign=True)} | {100 * (r['period_spread'] or 0):.2f} % | "
            f"{r['impact_ms']:.1f} | {r['peak_motor_torque']:.0f} |"
        )
    return "\n".join(out)


def main(argv=None) -> int:
    from walker_mj.cli.mujoco_args import add_settings_args, settings_from_args
    from walker_mj.runner.tasks import run_tasks
    from walker_mj.sim.mujoco_settings import preset

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--json", default=None, help="write every run's figures to this JSON file")
    p.add_argument("--no-default", action="store_true", help="skip the mujoco-default table")
    p.add_argument("--gaits", nargs="*", default=None, help="gait names to run (default: every shipped gait)")
    add_settings_args(p)
    args = p.parse_args(argv)
    if args.contact is None:
        args.contact = "matched"
    base = settings_from_args(args)
    gdir = Path(__file__).resolve().parents[1] / "walker_mj" / "data" / "gaits"
    library = sorted([gdir / "default.json", *gdir.glob("speed_*.json")])  # the walking library (not seed, index)
    gaits = [g for g in library if not args.gaits or g.stem in args.gaits]
    tasks = [
        {"gait_path": str(g), "settings": base.replace(friction=mu, cone=c).to_dict()}
        for g in gaits
        for c in CONES
        for mu in FRICTIONS
    ]
    if not args.no_default:
        tasks += [{"gait_path": str(g), "settings": preset("mujoco-default").to_dict()} for g in gaits]
    t0 = time.perf_counter()
    res = run_tasks(run_one, tasks, jobs=args.jobs, label="friction grid")
    wall = time.perf_counter() - t0
    n_grid = len(gaits) * len(CONES) * len(FRICTIONS)
    grid, dflt = res[:n_grid], res[n_grid:]
    print(f"Base settings ({base.name}): {base.text()}; friction and cone varied; {N_STEPS} steps per run.\n")
    print(grid_table(grid, [g.stem for g in gaits]))
    held = sum(r["status"] == "ok" for r in grid)
    print(f"\n{held} of {len(grid)} runs on the designed orbit.\n")
    if dflt:
        print(f"mujoco-default preset: {preset('mujoco-default').text()}\n")
        print(default_table(dflt))
    print(f"\n[friction_grid] {len(res)} runs in {wall:.0f} s with {args.jobs} job(s)", file=sys.stderr)
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(
            json.dumps({"base": base.to_dict(), "grid": grid, "mujoco_default": dflt, "wall_time": wall}, indent=1)
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
