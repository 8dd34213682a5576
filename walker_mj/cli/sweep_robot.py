"""``walker-mj sweep push --robot NAME|FILE``: a described robot's push sweep in MuJoCo.

:func:`walker_mj.robust.robot_push.run_robot_push` with the sweep command's options (``--n`` levels, ``--steps``
after the push, ``--torque-limit``, ``--no-scuff-check``, the MuJoCo settings options); the other kinds, the CLF-QP,
``--jobs`` and a Dask scheduler are refused with one line (one process, one walk after the other).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.cli.common import check_output, refuse_for_robot, resolve_robot_gait
from walker_mj.cli.mujoco_args import settings_from_args
from walker_mj.exceptions import WalkerError
from walker_mj.robust.robot_push import FILES, run_robot_push
from walker_mj.robust.sweeps import SweepSpec, check_sweep_work, make_cases


def run_robot(args: argparse.Namespace) -> int:
    """Execute ``sweep push --robot``."""
    if args.kind != "push":
        raise WalkerError(f"sweep {args.kind}: --robot {args.robot} takes the push sweep only (yet)")
    refuse_for_robot(
        args,
        **{
            "--controller clf-qp": args.controller != "fl",
            "--jobs (one process)": args.jobs is not None,
            "--scheduler": getattr(args, "scheduler", None) is not None,
        },
    )
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise WalkerError(f"output folder '{out}' is a file")
    for name in FILES:
        check_output(out / name, args.force)
    gait = resolve_robot_gait(args)
    settings = settings_from_args(args)
    spec = SweepSpec(
        n=args.n or 9,
        steps=args.steps,
        scuff_check=not args.no_scuff_check,
        mujoco=settings.to_dict(),
        torque_limit=args.torque_limit,
    )
    check_sweep_work(spec, make_cases("push", spec))
    note = (lambda s: None) if args.quiet else (lambda s: print(s, file=sys.stderr))
    note(f"[sweep] robot '{gait.robot.name}', gait '{gait.name}'; MuJoCo settings ({settings.name}): {settings.text()}")
    doc = run_robot_push(gait, spec, settings, out, note)
    print(
        f"push sweep of {doc['robot']} ({len(doc['runs'])} walks, motors <= {doc['motor_torque_limit']:.1f} N m): "
        f"largest push walked 'ok' [N s]"
    )
    s = doc["summary"]["largest_push_survived"]
    print(f"{'phase':>6} {'forward':>8} {'backward':>9}")
    for ph in s["forward"]:
        print(f"{ph:>6} {s['forward'][ph]:>8.2f} {s['backward'][ph]:>9.2f}")
    return 0
