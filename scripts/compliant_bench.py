#!/usr/bin/env python
"""Per-step cost of the compliant theory against MuJoCo in the one loop, both robots side by side in one run.

Usage::

    .venv/bin/python scripts/compliant_bench.py [--steps 6] [--repeats 6] [--solref 0.01,1] [--robots three-link,rabbit]

For each robot, walks its default gait in MuJoCo (its compiled ticks included), in the compliant theory's
discretised mode and in its continuous mode (their physics steps compiled where numba is installed:
:mod:`walker_mj.sim.compliant_kernel`), with ``--numpy`` the discretised mode on its numpy path too, and with
``--python-ticks`` both modes with every control period in the loop's Python ticks (the compiled ticks of
:mod:`walker_mj.sim.compliant_ticks` off), all under the same settings (the matched preset with ``--solref``),
interleaved ``--repeats`` times.  A walking step's cost is the process time of a walk of ``1 + steps`` steps less
that of a walk of one step, over ``steps`` (the engine's setup -- building and compiling the model, the controller,
the first step -- left out and printed apart); the best of the repeats and its ratio to MuJoCo's best on the same
robot, and the median of the repeats' paired ratios (each engine's walks measured right after MuJoCo's or before, the
order reversed every other repeat: the shared host's speed wanders by up to 2x within minutes).
The figures name the CPU and the load average (the machine is shared).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import walker_mj
from walker_mj import provenance
from walker_mj.sim import compliant_plant, compliant_ticks
from walker_mj.sim.mujoco_settings import resolve

ENGINES = ("mujoco", "compliant_discrete", "compliant")
NUMPY = "compliant_discrete (numpy)"
PYTHON_TICKS = ("compliant_discrete (Python ticks)", "compliant (Python ticks)")


def walk_time(engine: str, steps: int, settings, robot) -> float:
    """Process time [s] of one walk of ``steps`` steps in ``engine`` (a label of ENGINES, NUMPY, PYTHON_TICKS)."""
    kernel, accelerator = compliant_plant.kernel, compliant_ticks.accelerator
    if engine == NUMPY:
        compliant_plant.kernel = lambda: None
    if engine in PYTHON_TICKS:
        compliant_ticks.accelerator = lambda walk: None
    try:
        t0 = time.process_time()
        run = walker_mj.simulate("default", engine=engine.split()[0], steps=steps, settings=settings, robot=robot)
        if len(run.steps) < steps:
            raise SystemExit(
                f"compliant_bench: error: {engine} walked {len(run.steps)} of {steps} steps: {run.message}"
            )
        return time.process_time() - t0
    finally:
        compliant_plant.kernel, compliant_ticks.accelerator = kernel, accelerator


def measure(engines, steps: int, repeats: int, settings, robot) -> dict:
    """{engine: (best per-step cost [s], setup [s], [per-repeat ratio of MuJoCo's cost to this engine's])} for one
    robot; the engines' order reversed every other repeat, so a drift of the host's speed does not favour one."""
    for e in engines:  # compile the ticks and load the models once, outside the timing
        walk_time(e, 1, settings, robot)
    best, ratios = {e: (float("inf"), 0.0) for e in engines}, {e: [] for e in engines}
    for r in range(repeats):
        per = {}
        for e in engines if r % 2 == 0 else engines[::-1]:
            one, more = walk_time(e, 1, settings, robot), walk_time(e, 1 + steps, settings, robot)
            per[e] = (more - one) / steps
            best[e] = min(best[e], (per[e], one - per[e]))
        for e in engines:
            ratios[e].append(per["mujoco"] / per[e])
    return {e: (*best[e], ratios[e]) for e in engines}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=6)
    ap.add_argument("--solref", default="0.01,1")
    ap.add_argument("--robots", default="three-link,rabbit", help="comma-separated robots (library names)")
    ap.add_argument("--numpy", action="store_true", help="also time the discretised mode's numpy path")
    ap.add_argument("--python-ticks", action="store_true", help="also time both modes with the compiled ticks off")
    args = ap.parse_args(argv)
    engines = ENGINES + ((NUMPY,) if args.numpy else ()) + (PYTHON_TICKS if args.python_ticks else ())
    try:
        solref = tuple(float(v) for v in args.solref.split(","))
        st = resolve("matched", solref=solref)
        robots = {n: None if n == "three-link" else walker_mj.load_robot(n) for n in args.robots.split(",")}
    except (ValueError, walker_mj.WalkerError) as exc:
        print(f"compliant_bench: error: {exc}", file=sys.stderr)
        return 2
    if args.steps < 1 or args.repeats < 1:
        print("compliant_bench: error: --steps and --repeats must be at least 1", file=sys.stderr)
        return 2
    results = {name: measure(engines, args.steps, args.repeats, st, robot) for name, robot in robots.items()}
    print(f"{provenance.made_with()} Load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores.")
    print(f"settings: matched preset, solref {solref}, {args.steps} steps after the first, best of {args.repeats}")
    print(f"compliant physics steps: {'compiled (numba)' if compliant_plant.kernel() else 'numpy'}")
    print("best: ms CPU per walking step (setup ms) and its ratio to MuJoCo's best; paired: the median (min-max) of")
    print("the repeats' ratios, each of two walks measured one after the other (the host's speed wanders)")
    print(f"{'engine':>34}: " + " | ".join(f"{n:>38}" for n in robots))
    for e in engines:
        cells = []
        for name in robots:
            (per, setup, ratios), mj = results[name][e], results[name]["mujoco"][0]
            paired = f"{statistics.median(ratios):5.2f}x ({min(ratios):.2f}-{max(ratios):.2f})"
            cells.append(f"{1e3 * per:6.2f} ({1e3 * setup:4.0f}) {mj / per:5.2f}x {paired}")
        print(f"{e:>34}: " + " | ".join(f"{c:>38}" for c in cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
