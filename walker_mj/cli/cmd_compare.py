"""``walker-mj compare``: cross-check MuJoCo against the ideal hybrid model and write the report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.cli.common import add_gait_argument, pos_int, resolve_gait
from walker_mj.cli.mujoco_args import add_settings_args, settings_from_args


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``compare`` sub-command."""
    p = sub.add_parser("compare", help="compare MuJoCo with the ideal hybrid model; write report.md, figures, "
                                       "metrics.json")
    add_gait_argument(p)
    p.add_argument("--steps", type=pos_int, default=40, help="steps in each engine (default 40; >= 20)")
    p.add_argument("--out", default="reports/compare", help="output folder (default reports/compare)")
    p.add_argument("--contact-study", action="store_true",
                   help="also run the contact-option sweep (a few minutes on 2 cores)")
    p.add_argument("--study-json", default=None,
                   help="use a finished contact study (JSON from scripts/contact_study.py) instead of running it")
    p.add_argument("--study-steps", type=pos_int, default=100, help="steps per sweep point (default 100)")
    p.add_argument("--jobs", type=pos_int, default=2, help="worker processes for the sweep (default 2)")
    p.add_argument("--force", action="store_true", help="overwrite an existing report")
    add_settings_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute ``compare``."""
    from walker_mj.cli.common import check_output
    from walker_mj.compare.report import build_report, load_study
    from walker_mj.exceptions import WalkerError

    if args.steps < 12:
        raise WalkerError(f"--steps must be at least 12 (the steady state averages the last 10), got {args.steps}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise WalkerError(f"output '{out}' exists and is not a folder")
    for name in ("report.md", "metrics.json"):
        check_output(out / name, args.force)
    settings = settings_from_args(args)
    gait = resolve_gait(args.gait)
    study = load_study(args.study_json) if args.study_json else bool(args.contact_study)
    print(f"[compare] gait '{gait.name or args.gait}', {args.steps} steps per engine -> {out}/", file=sys.stderr)
    print(f"[compare] MuJoCo settings ({settings.name}): {settings.text()}", file=sys.stderr)
    metrics = build_report(gait, out, n_steps=args.steps, settings=settings, contact_study=study, study_steps=args.study_steps,
                           jobs=args.jobs, progress=lambda s: print(s, file=sys.stderr))
    print(f"{'measure':<56} {'target':>10} {'measured':>10}  met")
    for h in metrics["headline"]:
        fmt = (lambda v: f"{v:.2e}") if h["kind"] == "sci" else (lambda v: f"{100 * v:.2f} %")
        val = h["measured"]
        print(f"{h['measure']:<56} {fmt(h['target']):>10} {fmt(val) if val is not None else '—':>10}  "
              f"{'yes' if h['met'] else 'no'}")
    st = metrics["closed_loop"]["status"]
    return 0 if st["ideal"] == "ok" and st["mujoco"] == "ok" else 1
