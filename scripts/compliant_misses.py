#!/usr/bin/env python
"""The three points where the committed compliant report misses issue 31's targets, walked longer.

Usage::

    .venv/bin/python scripts/compliant_misses.py [--lengths 20:10,40:30,60:40] [--scatter 6]
    .venv/bin/python scripts/compliant_misses.py --timesteps 0.2,0.1,0.05

The misses of ``reports/compliant/report.md``: ``new_0.75_deg6`` at solref (20 ms, 1) (the discretised theory
-0.59 % from MuJoCo's steady period, target 0.5 %), ``new_0.45_deg10`` at the matched preset (+0.118 %, target
0.1 %), and the default gait at solref (0.5 ms, 1) (the stance foot's time off the floor 1.04 ms per step from
MuJoCo's, limit 1 ms).  Each point is walked in MuJoCo, in the theory (discretised; continuous too at 20 ms) and in
MuJoCo with the time constant scaled by 1 + k 1e-6 (k = 1..``--scatter``: MuJoCo's own spread, as the report's
``mujoco_perturbed``), for each ``steps:tail`` of ``--lengths`` (the means over the last ``tail`` steps), with
:func:`compliant_report.walk_one`, the report's own walk.  Prints, per point and length, the theory's and the
perturbed walks' mean period (and time off the floor) against MuJoCo's, stamped with the versions, CPU and load.

``--timesteps`` instead walks the first point (``new_0.75_deg6`` at 20 ms, 40 steps, last 30) in MuJoCo and both
modes of the theory at each MuJoCo timestep [ms] (the 1 ms control period kept): whether MuJoCo approaches the
continuous theory as its timestep shrinks, i.e. whether the continuous mode's miss there is MuJoCo's timestep's part.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

import walker_mj
from compliant_report import settings_of, walk_one  # the report's own (scripts/ is on the path when this runs)
from walker_mj import provenance

GAITS = "reports/compliant/gaits"
CASES = (
    (f"{GAITS}/new_0.75_deg6.json", "tc20", ("compliant_discrete", "compliant")),
    (f"{GAITS}/new_0.45_deg10.json", "matched", ("compliant_discrete",)),
    ("default", "tc0.5", ("compliant_discrete",)),
)


def pct(a: float, b: float) -> str:
    return f"{100.0 * (a / b - 1.0):+.3f} %"


def one_case(gait: str, point: str, theories: tuple, steps: int, tail: int, scatter: int) -> None:
    mj = walk_one((gait, point, "mujoco", steps, tail))
    perturbed = [walk_one((gait, point, f"mujoco_perturbed_{k}", steps, tail)) for k in range(1, scatter + 1)]
    spread = [r["period"] / mj["period"] - 1.0 for r in perturbed]
    off = [1e3 * r["stance_off_time"] for r in perturbed]
    name = gait.rsplit("/", 1)[-1].removesuffix(".json")
    print(
        f"{name} {point}, {steps} steps, last {tail}: MuJoCo {mj['period']:.5f} s ({mj['status']}), stance off "
        f"{1e3 * mj['stance_off_time']:.2f} ms/step; MuJoCo perturbed {100 * min(spread):+.3f} to "
        f"{100 * max(spread):+.3f} % (off {min(off):.2f} to {max(off):.2f} ms/step)"
    )
    for engine in theories:
        th = walk_one((gait, point, engine, steps, tail))
        print(
            f"    {engine}: {pct(th['period'], mj['period'])} ({th['status']}), stance off "
            f"{1e3 * th['stance_off_time']:.2f} ms/step, bounces {th['bounces']:.2f} (MuJoCo {mj['bounces']:.2f}); "
            f"last-10 periods' trend {trend(th['periods'])} vs MuJoCo's {trend(mj['periods'])} ms/step"
        )


def trend(periods: list) -> str:
    """The slope of the last 10 periods [ms per step] (a walk still in its transient has one)."""
    p = np.asarray(periods[-10:], dtype=float)
    return f"{1e3 * np.polyfit(np.arange(p.size), p, 1)[0]:+.2f}" if p.size >= 3 else "nan"


def timestep_series(timesteps: list, steps: int = 40, tail: int = 30) -> None:
    """The first case at each MuJoCo timestep [s]: MuJoCo's and both modes' steady period and time off the floor."""
    gait, point, _ = CASES[0]
    base = settings_of(point)
    for dt in timesteps:
        st = base.replace(timestep=dt)
        line = f"timestep {1e3 * dt:g} ms:"
        for engine in ("mujoco", "compliant_discrete", "compliant"):
            run = walker_mj.simulate(gait, engine=engine, steps=steps, settings=st)
            last = run.steps[-tail:]
            period, off = np.mean([s.period for s in last]), 1e3 * np.mean([s.stance_off_time for s in last])
            line += f" {engine} {period:.5f} s ({run.status}, off {off:.2f} ms/step);"
        print(line, flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--lengths", default="20:10,40:30,60:40", help="steps:tail pairs")
    ap.add_argument("--scatter", type=int, default=6, help="perturbed MuJoCo walks per point")
    ap.add_argument("--timesteps", default=None, help="MuJoCo timesteps [ms] for the first point's series instead")
    args = ap.parse_args(argv)
    try:
        lengths = [tuple(int(v) for v in item.split(":")) for item in args.lengths.split(",")]
        if any(len(pair) != 2 or not 0 < pair[1] <= pair[0] for pair in lengths) or args.scatter < 1:
            raise ValueError("each length is steps:tail with 0 < tail <= steps, and --scatter >= 1")
        timesteps = [1e-3 * float(v) for v in args.timesteps.split(",")] if args.timesteps else []
        if any(not 0 < dt <= 1e-3 for dt in timesteps):
            raise ValueError("each timestep is in (0, 1] ms")
    except ValueError as exc:
        print(f"compliant_misses: error: {exc}", file=sys.stderr)
        return 2
    if timesteps:
        try:
            timestep_series(timesteps)
        except walker_mj.WalkerError as exc:  # a timestep the settings refuse
            print(f"compliant_misses: error: {exc}", file=sys.stderr)
            return 2
        print(f"{provenance.made_with()} Load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores.")
        return 0
    for gait, point, theories in CASES:
        for steps, tail in lengths:
            one_case(gait, point, theories, steps, tail, args.scatter)
    print(f"{provenance.made_with()} Load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
