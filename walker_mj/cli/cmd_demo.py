"""``walker-mj demo``: the main job (ideal run of the default gait, plots, metrics)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.cli.common import pos_int


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` sub-command."""
    p = sub.add_parser("demo", help="run the default gait and write metrics, plots (and later report, video)")
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.add_argument("--steps", type=pos_int, default=10, help="number of steps (default 10)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute ``demo``."""
    from walker_mj.cli.cmd_simulate import print_table, simulate
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.plots import joint_trajectories, phase_portrait
    from walker_mj.util.atomic import atomic_write_json

    out = Path(args.out)
    gait = default_gait()
    print(f"[demo] ideal hybrid model, gait '{gait.name}', {args.steps} steps", file=sys.stderr)
    ideal = simulate("ideal", gait, args.steps)
    print_table(ideal)
    atomic_write_json(out / "ideal_metrics.json", ideal.to_dict())
    phase_portrait([ideal], out / "phase_ideal.png")
    joint_trajectories(ideal, out / "joints_ideal.png")
    print(f"[demo] wrote {out}/ideal_metrics.json, phase_ideal.png, joints_ideal.png", file=sys.stderr)
    return 0 if ideal.status == "ok" else 1
