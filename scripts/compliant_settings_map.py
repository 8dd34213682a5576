#!/usr/bin/env python
"""The settings map's compliant column: every point of the committed map walked also by the discretised theory.

Usage::

    .venv/bin/python scripts/compliant_settings_map.py [--map reports/settings_map/settings_map.json]
        [--out reports/compliant/settings_map_compliant.json] [--force] [--limit N]

Reads the committed map (the points, their gaits, steps and steady tail), walks each distinct (gait, settings)
point in ``compliant_discrete`` (MuJoCo's documented contact law and semi-implicit Euler at the point's timestep,
on the analytic model) with the map's steps, and writes one row per point: MuJoCo's steady errors from the map,
the theory's against the same rigid orbit, MuJoCo's residual against the theory (the unexplained rest) and the
explained share ``1 - |MuJoCo - theory| / |MuJoCo - rigid|`` of the period error, with the statuses of both. Points the
theory refuses (arc-foot gaits, slopes) are rows with the refusal.  The output names the map's commit, this run's
provenance and its load; the map itself is not touched (another file, another owner).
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

import walker_mj
from walker_mj.gait.robot_gait import orbit_reference
from walker_mj import provenance
from walker_mj.sim.mujoco_settings import resolve
from walker_mj.util.atomic import atomic_write_json, check_writable

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("period", "dq1_minus", "step_length")


def gait_name(name: str) -> str:
    """The library name of a map's gait entry (``speed_0.40.json`` -> ``speed-0.40``)."""
    return name[: -len(".json")].replace("_", "-") if name.startswith("speed_") else name


def settings_of(point: dict):
    return resolve(dict(point) if "preset" in point else {"preset": "matched", **point})


def theory_row(gait, settings, steps: int, tail: int) -> dict:
    ref = orbit_reference(gait)
    t0 = time.process_time()
    try:
        run = walker_mj.simulate(gait, engine="compliant_discrete", steps=steps, settings=settings)
    except walker_mj.WalkerError as exc:
        return {"status": "refused", "message": str(exc)}
    out = {"status": run.status, "message": run.message, "n_steps": run.n_steps, "cpu_s": time.process_time() - t0}
    for key in KEYS:
        values = run.column(key)
        out[f"{key}_rel_error"] = (
            float(np.mean(values[-tail:])) / float(getattr(ref, key)) - 1.0 if values.size >= tail else math.nan
        )
    return out


def share(mj: float, th: float) -> float:
    """The explained share of MuJoCo's period error ``mj`` by the theory's ``th`` (nan where MuJoCo is exact)."""
    return 1.0 - abs(mj - th) / abs(mj) if mj and math.isfinite(mj) and math.isfinite(th) else math.nan


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--map", default=str(ROOT / "reports" / "settings_map" / "settings_map.json"))
    ap.add_argument("--out", default=str(ROOT / "reports" / "compliant" / "settings_map_compliant.json"))
    ap.add_argument("--force", action="store_true", help="overwrite an existing --out")
    ap.add_argument("--limit", type=int, default=None, help="the first N distinct points only (a quick check)")
    args = ap.parse_args(argv)
    try:
        doc = json.loads(Path(args.map).read_text())
        out = check_writable(args.out, args.force)
    except (OSError, ValueError, walker_mj.WalkerError) as exc:
        print(f"compliant_settings_map: error: {exc}", file=sys.stderr)
        return 2
    steps, tail = int(doc["n_steps"]), int(doc["tail"])
    cache, rows, gaits = {}, [], {}
    t0, load0 = time.time(), os.getloadavg()[0]
    for r in doc["results"]:
        key = (r["gait"], json.dumps(r["point"], sort_keys=True))
        if key not in cache:
            if args.limit is not None and len(cache) >= args.limit:
                continue
            g = gaits.setdefault(r["gait"], walker_mj.load_gait(gait_name(r["gait"])))
            cache[key] = theory_row(g, settings_of(r["point"]), steps, tail)
            print(f"{len(cache):4d} {r['gait']} {r['point']}: {cache[key]['status']}", file=sys.stderr, flush=True)
        th, w = cache[key], r["walk"]
        rows.append(
            {
                "axis": r["axis"],
                "gait": r["gait"],
                "point": r["point"],
                "value": r["value"],
                "mujoco": {k: w.get(f"{k}_rel_error") for k in KEYS} | {"status": w.get("status")},
                "compliant_discrete": th,
                "unexplained_period": (w.get("period_rel_error") or math.nan) - th.get("period_rel_error", math.nan),
                "explained_share_period": share(
                    w.get("period_rel_error") or math.nan, th.get("period_rel_error", math.nan)
                ),
            }
        )
    result = {
        "map": os.path.relpath(args.map, ROOT),
        "map_commit": doc.get("commit"),
        "n_steps": steps,
        "tail": tail,
        "rows": rows,
        "provenance": provenance.stamp(),
        "wall_time": time.time() - t0,
        "load_average": [load0, os.getloadavg()[0]],
        "note": "errors are relative (fractions) against the rigid orbit, as in the map; MuJoCo's from the map",
    }
    atomic_write_json(out, result, force=True)
    print(f"{len(cache)} points walked, {len(rows)} rows; wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
