#!/usr/bin/env python
"""``walker-mj optimize`` (the seed's walker, its defaults) in this checkout against another checkout, side by side.

Runs ``walker-mj optimize --quiet --out FILE [ARGS]`` from each checkout's own source tree (a fresh process each
time, round-robin over ``--repeat`` rounds, so that a shared machine's load falls on both alike) and prints, for
each, the best and median process wall time (start-up included), the best design time the command itself prints
(start-up taken out), the designed gait's cost (``metrics.cost`` of the file written) and the ratios this / other.
The provenance (versions, CPU) and the load average go first and last.  Usage::

    .venv/bin/python scripts/bench_optimize.py --baseline ../walker_mj_main [--repeat 3] [-- optimize options]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout without installing

from walker_mj.provenance import made_with  # noqa: E402

CHILD = "import sys; sys.path.insert(0, sys.argv[1]); from walker_mj.cli.main import main; sys.exit(main(sys.argv[2:]))"
"""A checkout's command line, imported from that checkout's source tree."""

DESIGN_TIME = re.compile(r"SLSQP iterations .*?, ([0-9.]+) s:")
"""The design's own wall time in the command's summary line."""


def run_once(checkout: Path, args: list[str], out: Path) -> tuple[float, float, float]:
    """(process wall [s], the design's own wall [s], the gait's cost [N^2 m s]) of one ``optimize`` in ``checkout``."""
    argv = [sys.executable, "-c", CHILD, str(checkout), "optimize", "--quiet", "--force", "--out", str(out), *args]
    t0 = time.perf_counter()
    proc = subprocess.run(argv, cwd=checkout, capture_output=True, text=True, timeout=1800)
    wall = time.perf_counter() - t0
    found = DESIGN_TIME.search(proc.stderr)
    if proc.returncode != 0 or found is None:
        raise SystemExit(f"bench_optimize: {checkout}: exit {proc.returncode}: {proc.stderr.strip()[-500:]}")
    return wall, float(found.group(1)), float(json.loads(out.read_text())["metrics"]["cost"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", required=True, help="root of the other checkout (its walker_mj/ is run)")
    ap.add_argument("--repeat", type=int, default=3, help="rounds (default 3)")
    ap.add_argument("args", nargs="*", help="options handed to both optimize commands (after --)")
    opts = ap.parse_args()
    sides = {"this": ROOT, "baseline": Path(opts.baseline).resolve()}
    print(made_with())
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs; optimize {' '.join(opts.args)}")
    runs: dict[str, list] = {name: [] for name in sides}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(opts.repeat):
            for name, checkout in sides.items():
                runs[name].append(run_once(checkout, opts.args, Path(tmp) / f"{name}.json"))
    for name, rows in runs.items():
        walls, designs, costs = zip(*rows)
        print(
            f"{name} ({sides[name]}): process {min(walls):.2f} s best, {statistics.median(walls):.2f} s median; "
            f"design {min(designs):.2f} s best; cost {costs[-1]:.7f} N^2 m s"
        )
    best = {name: (min(r[0] for r in rows), min(r[1] for r in rows)) for name, rows in runs.items()}
    print(
        f"this / baseline: process {best['this'][0] / best['baseline'][0]:.2f}x, design "
        f"{best['this'][1] / best['baseline'][1]:.2f}x; cost {runs['this'][-1][2] / runs['baseline'][-1][2] - 1:+.2e}"
    )
    print(f"load average {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
