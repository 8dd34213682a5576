#!/usr/bin/env python
"""Run the five MuJoCo robustness sweeps and the basin with moderate sizes (a few minutes on 2 cores).

Writes ``out/sweeps/sweep_<kind>.json`` + ``.png`` and ``basin.json`` + ``.png``,
copies the plots to ``docs/figures/sweep_<kind>.png`` (``sweep_basin.png``) and
prints the headline numbers (also saved as ``out/sweeps/headline.json``).

    .venv/bin/python scripts/run_sweeps.py [--jobs 2] [--out out/sweeps] [--only push slope ...]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from walker_mj.gait.gaitfile import default_gait
from walker_mj.robust.basin import BasinSpec, run_basin
from walker_mj.robust.sweeps import KINDS, SweepSpec, run_sweep
from walker_mj.util.atomic import atomic_write_bytes, atomic_write_json

ROOT = Path(__file__).resolve().parents[1]

SPECS = {
    # 1.5 N s resolution up to 24 N s, 5 phases, both directions, 20 steps after the push
    "push": SweepSpec(n=16, push_max=24.0),
    # downhill -8 .. -0.5 deg in 0.5 deg steps, then -0.4 .. +1.0 deg in 0.1 deg steps (uphill fails early), 50 steps
    "slope": SweepSpec(
        slopes=tuple([-8.0 + 0.5 * i for i in range(16)] + [round(-0.4 + 0.1 * i, 1) for i in range(15)])
    ),
    # one description field at a time -50 .. +50 % in 12.5 % steps; torso.mass x leg[0].length map, 18 random samples (+-20 %)
    "mismatch": SweepSpec(n=9, mismatch_wide=0.5, mismatch=0.2, map_n=5),
    # 8 levels x 3 seeded repeats per channel
    "noise": SweepSpec(n=8, sigma_q_max=0.016, sigma_dq_max=0.32, noise_repeats=3),
    # 16 .. 40 N m in 2 N m steps
    "torque_limit": SweepSpec(n=13, torque_min=16.0, torque_max=40.0),
}
# the same without the scuff status (only falls, divergence and missed impacts end a run)
SPECS_NOSCUFF = {
    "push": SweepSpec(n=8, push_max=24.0, scuff_check=False),
    "noise": SweepSpec(n=8, sigma_q_max=0.02, sigma_dq_max=0.4, noise_repeats=3, scuff_check=False),
}
BASIN = BasinSpec(n=9, rate_span=0.6, torso_span=0.3, n_steps=15, tol=0.02)


JOBS = list(KINDS) + ["basin"] + [f"{k}_noscuff" for k in SPECS_NOSCUFF]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "out" / "sweeps"))
    ap.add_argument("--only", nargs="+", default=JOBS, choices=JOBS)
    ap.add_argument("--no-figures", action="store_true", help="do not copy the plots to docs/figures")
    args = ap.parse_args()
    gait = default_gait()
    out = Path(args.out)
    headline_path = out / "headline.json"
    headline = json.loads(headline_path.read_text()) if headline_path.is_file() else {}
    for name in args.only:
        t0 = time.perf_counter()
        if name == "basin":
            doc = run_basin(gait, BASIN, jobs=args.jobs, out=out, force=True)
            png = out / "basin.png"
        elif name.endswith("_noscuff"):
            kind = name[: -len("_noscuff")]
            doc = run_sweep(kind, gait, SPECS_NOSCUFF[kind], jobs=args.jobs, out=out / "noscuff", force=True)
            png = out / "noscuff" / f"sweep_{kind}.png"
        else:
            doc = run_sweep(name, gait, SPECS[name], jobs=args.jobs, out=out, force=True)
            png = out / f"sweep_{name}.png"
        dt = time.perf_counter() - t0
        headline[name] = {
            "summary": doc["summary"],
            "n_runs": doc["n_runs"],
            "wall_s": round(dt, 1),
            "jobs": args.jobs,
            "gait": doc["gait"],
        }
        print(f"[run_sweeps] {name}: {doc['n_runs']} runs in {dt:.1f} s", file=sys.stderr)
        if not args.no_figures and not name.endswith("_noscuff"):
            dest = ROOT / "docs" / "figures" / f"sweep_{name}.png"
            atomic_write_bytes(dest, png.read_bytes())
        atomic_write_json(headline_path, headline)
    print(json.dumps({k: v["summary"] for k, v in headline.items()}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
