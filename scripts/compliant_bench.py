#!/usr/bin/env python
"""Per-step cost of the compliant theory against MuJoCo in the one loop, measured side by side in one run.

Usage::

    .venv/bin/python scripts/compliant_bench.py [--steps 6] [--repeats 2] [--solref 0.01,1] [--robot rabbit]

Walks the default gait ``--steps`` steps in MuJoCo (its compiled ticks included), in the compliant
theory's discretised mode and in its continuous mode (their physics steps compiled where numba is
installed: :mod:`walker_mj.sim.compliant_kernel`), with ``--numpy`` the discretised mode on its numpy
path too, and with ``--python-ticks`` both modes with every control period in the loop's Python ticks (the compiled
ticks of :mod:`walker_mj.sim.compliant_ticks` off), all under the same settings (the matched preset with ``--solref``), interleaved ``--repeats``
times, and prints the best process time per walking step of each and the ratios to MuJoCo's.  The figures
name the CPU and the load average (the machine is shared).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import walker_mj
from walker_mj import provenance
from walker_mj.sim import compliant_plant, compliant_ticks
from walker_mj.sim.mujoco_settings import resolve

ENGINES = ("mujoco", "compliant_discrete", "compliant")
NUMPY = "compliant_discrete (numpy)"
PYTHON_TICKS = ("compliant_discrete (Python ticks)", "compliant (Python ticks)")


def per_step(engine: str, steps: int, settings, robot) -> float:
    kernel, accelerator = compliant_plant.kernel, compliant_ticks.accelerator
    if engine == NUMPY:
        compliant_plant.kernel = lambda: None
    if engine in PYTHON_TICKS:
        compliant_ticks.accelerator = lambda walk: None
    try:
        t0 = time.process_time()
        run = walker_mj.simulate("default", engine=engine.split()[0], steps=steps, settings=settings, robot=robot)
        return (time.process_time() - t0) / max(1, len(run.steps))
    finally:
        compliant_plant.kernel, compliant_ticks.accelerator = kernel, accelerator


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--solref", default="0.01,1")
    ap.add_argument("--robot", default=None)
    ap.add_argument("--numpy", action="store_true", help="also time the discretised mode's numpy path")
    ap.add_argument("--python-ticks", action="store_true", help="also time both modes with the compiled ticks off")
    args = ap.parse_args(argv)
    engines = ENGINES + ((NUMPY,) if args.numpy else ()) + (PYTHON_TICKS if args.python_ticks else ())
    try:
        solref = tuple(float(v) for v in args.solref.split(","))
        st = resolve("matched", solref=solref)
    except (ValueError, walker_mj.WalkerError) as exc:
        print(f"compliant_bench: error: --solref: {exc}", file=sys.stderr)
        return 2
    robot = walker_mj.load_robot(args.robot) if args.robot else None
    per_step("mujoco", 1, st, robot)  # compile MuJoCo's ticks and load the model once, outside the timing
    per_step("compliant_discrete", 1, st, robot)  # the same for the compliant kernel
    best = {e: float("inf") for e in engines}
    for _ in range(args.repeats):
        for e in engines:
            best[e] = min(best[e], per_step(e, args.steps, st, robot))
    load = os.getloadavg()[0]
    print(f"{provenance.made_with()} Load average {load:.1f} on {os.cpu_count()} cores.")
    print(
        f"settings: matched preset, solref {solref}, {args.steps} steps, best of {args.repeats}, robot {args.robot or 'three-link'}"
    )
    print(f"compliant physics steps: {'compiled (numba)' if compliant_plant.kernel() else 'numpy'}")
    for e in engines:
        print(f"{e:>34}: {1e3 * best[e]:9.1f} ms CPU per walking step, {best[e] / best['mujoco']:7.2f} x MuJoCo's")
    return 0


if __name__ == "__main__":
    sys.exit(main())
