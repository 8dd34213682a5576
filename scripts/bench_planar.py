#!/usr/bin/env python3
"""Per-call cost of the general planar model against the three-link closed form, side by side.

For the three-link walker both models compute the same numbers (tests/test_planar_model.py);
this times D, H (= C dq + G), De and the impact map per call, at one state (the hot
path of an integrator step) and per state in a batch of 1000, each the least CPU time
over 5 rounds taken round-robin across the models so that a change of the machine's
load hits both alike.  RABBIT's general model is timed too (n = 5 against 3).

Usage: .venv/bin/python scripts/bench_planar.py [--calls 2000]
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the closed form is the tests' oracle


def _rounds(calls: dict, n: int, rounds: int = 5) -> dict:
    """Least CPU seconds per call of each callable over ``rounds`` round-robin batches of n calls."""
    best = {k: float("inf") for k in calls}
    for _ in range(rounds):
        for key, fn in calls.items():
            c0 = time.process_time()
            for _ in range(n):
                fn()
            best[key] = min(best[key], (time.process_time() - c0) / n)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=2000, help="calls per round at one state")
    args = parser.parse_args()

    from oracle.three_link import ThreeLinkModel
    from walker_mj.model.planar import PlanarModel
    from walker_mj.robot import load_robot, three_link_description
    from walker_mj.util.machine import cpu_model

    rng = np.random.default_rng(0)
    models = {
        "three-link closed form": ThreeLinkModel(),
        "three-link general": PlanarModel(three_link_description()),
        "rabbit general": PlanarModel(load_robot("rabbit")),
    }
    ops = {
        "D": lambda m, q, dq: m.D(q),
        "H": lambda m, q, dq: m.H(q, dq),
        "De": lambda m, q, dq: m.De(q),
        "impact": lambda m, q, dq: m.impact(q, dq),
    }
    print(
        f"CPU: {cpu_model()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} "
        f"(a shared machine: compare the ratios, measured in this one run)"
    )
    for batch in (None, 1000):
        shape = () if batch is None else (batch,)
        calls = {}
        for name, m in models.items():
            n = 5 if name.startswith("rabbit") else 3
            q, dq = rng.uniform(-1, 1, shape + (n,)), rng.uniform(-2, 2, shape + (n,))
            for op, f in ops.items():
                calls[(name, op)] = lambda f=f, m=m, q=q, dq=dq: f(m, q, dq)
        per = _rounds(calls, args.calls if batch is None else max(1, args.calls // 100))
        scale = 1.0 if batch is None else 1.0 / batch
        label = "one state" if batch is None else f"per state, batch of {batch}"
        print(f"\n{label} [microseconds of CPU per call]")
        print(f"{'op':8s}" + "".join(f"{k:>26s}" for k in models) + f"{'general / closed':>20s}")
        for op in ops:
            row = [per[(k, op)] * scale * 1e6 for k in models]
            print(f"{op:8s}" + "".join(f"{v:26.2f}" for v in row) + f"{row[1] / row[0]:20.2f}")


if __name__ == "__main__":
    main()
