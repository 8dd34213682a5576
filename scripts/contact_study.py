#!/usr/bin/env python
"""Contact study: sweep MuJoCo's contact options against the ideal hybrid model (prints a table).

Usage::

    .venv/bin/python scripts/contact_study.py [--quick] [--steps N] [--jobs J] [--gait G.json]
                                              [--out reports/default/contact_study.json] [--force]

Each point: impact errors, a walk of N steps (default 100), steady-state errors, wall
time.  The full sweep (~30 points) takes about 2-3 minutes with 2 jobs on this machine;
``--quick`` runs 4 points.  The JSON can be fed to ``walker-mj compare --study-json``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from walker_mj.compare.contact_study import default_points, quick_points, run_study, table_rows
from walker_mj.exceptions import WalkerError
from walker_mj.util.atomic import atomic_write_json


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="4 points only")
    p.add_argument("--steps", type=int, default=100, help="steps per walk (default 100)")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--gait", default=None, help="gait JSON (default: the shipped default gait)")
    p.add_argument("--out", default=None, help="write the study as JSON here")
    p.add_argument("--force", action="store_true", help="overwrite --out")
    args = p.parse_args(argv)
    try:
        if args.steps < 12 or args.jobs < 1:
            raise WalkerError("--steps must be >= 12 and --jobs >= 1")
        if args.out and Path(args.out).exists() and not args.force:
            raise WalkerError(f"output '{args.out}' exists (use --force to overwrite)")
        if args.gait and not Path(args.gait).is_file():
            raise WalkerError(f"gait file '{args.gait}' does not exist")
        pts = quick_points() if args.quick else default_points()
        print(f"contact study: {len(pts)} points x {args.steps} steps, {args.jobs} jobs", file=sys.stderr)
        t0 = time.perf_counter()
        study = run_study(pts, gait_json=args.gait, n_steps=args.steps, jobs=args.jobs)
        study["wall_time_total"] = time.perf_counter() - t0
        rows = table_rows(study)
        widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
        for r in rows:
            print("  ".join(c.ljust(w) for c, w in zip(r, widths)))
        b = study["best"]
        if b is not None:
            print(f"best (score {study['points'][b]['score']:.2f}): {study['points'][b]['label']}")
        print(f"total wall time {study['wall_time_total']:.1f} s", file=sys.stderr)
        if args.out:
            from walker_mj.util.report import clean

            atomic_write_json(args.out, clean(study), force=True)
            print(f"wrote {args.out}", file=sys.stderr)
    except WalkerError as exc:
        print(f"contact_study: error: {exc}", file=sys.stderr)
        return 2
    return 0 if b is not None and math.isfinite(study["points"][b]["score"]) else 1


if __name__ == "__main__":
    sys.exit(main())
