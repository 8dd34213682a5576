#!/usr/bin/env python
"""Design the shipped gaits: the library across speeds and the default gait.

Writes walker_mj/data/gaits/speed_0.40.json .. speed_1.00.json and default.json
(the library gait at walker_mj.gait.library.DEFAULT_SPEED), and the plot
docs/figures/gait_library_cost.png (cost and mechanical cost of transport
against speed).  Progress goes to stderr, one line per speed.

Usage: .venv/bin/python scripts/make_gait_library.py [--out DIR] [--figure PNG] [--force]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    from walker_mj.gait.library import (DEFAULT_SPEED, LIBRARY_SPEEDS, ROBUST_SETTINGS, design_library,
                                        dump_table, library_filename)
    from walker_mj.util.atomic import atomic_path, check_writable

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "walker_mj" / "data" / "gaits"), help="output folder")
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "gait_library_cost.png"))
    ap.add_argument("--force", action="store_true", help="overwrite existing files")
    args = ap.parse_args()
    out = Path(args.out)
    names = [library_filename(v) for v in LIBRARY_SPEEDS] + ["default.json"]
    for n in names:
        check_writable(out / n, args.force)
    print(f"designing {len(LIBRARY_SPEEDS)} gaits with {ROBUST_SETTINGS}", file=sys.stderr)
    lib = design_library(LIBRARY_SPEEDS, settings=ROBUST_SETTINGS,
                         progress=lambda line: print(f"  {line}", file=sys.stderr))
    for v, g in lib.items():
        g.save(out / library_filename(v), force=True)
    default = dataclasses.replace(lib[DEFAULT_SPEED], name="default")
    default.extra["description"] = (f"default gait: library gait at {DEFAULT_SPEED} m/s "
                                    "(walker_mj.gait.library.ROBUST_SETTINGS)")
    default.save(out / "default.json", force=True)
    print(dump_table(lib.values()))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    v = [g.metrics["speed"] for g in lib.values()]
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=110)
    ax.plot(v, [g.metrics["cost"] for g in lib.values()], "o-", label="seed eq. 34: int u.u dt / L")
    ax.set_xlabel("average speed [m/s]")
    ax.set_ylabel("cost [N$^2$ m s]")
    ax2 = ax.twinx()
    ax2.plot(v, [g.metrics["mechanical_cot"] for g in lib.values()], "s--", color="C1",
             label="mechanical CoT")
    ax2.set_ylabel("mechanical CoT int|u.dq| dt / (m g L) [-]")
    ax.set_title("Gait library (M=8, |u|<=40 N m, mu<=0.45, 5 cm clearance)", fontsize=9)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig_path = Path(args.figure)
    fig_path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(fig_path, force=True) as tmp:
        fig.savefig(tmp, format="png")
    print(f"wrote {len(names)} gait files to {out} and {fig_path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
