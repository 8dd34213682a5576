"""``walker-mj sweep``: robustness sweeps in MuJoCo (push, slope, mismatch, noise, torque_limit)
and the basin of attraction (ideal model next to MuJoCo).

Each writes ``<out>/sweep_<kind>.json`` (every run: inputs, status, steps walked)
and ``<out>/sweep_<kind>.png`` (``basin.json`` / ``basin.png`` for ``basin``),
atomically, and prints a short summary table.  Results do not depend on
``--jobs``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from walker_mj.cli.common import (
    add_runner_args,
    add_controller_argument,
    add_gait_argument,
    check_output,
    checked,
    comma_list,
    job_count,
    parse_int,
    pos_float,
    pos_int,
    resolve_robot_gait,
    step_count,
)
from walker_mj.cli.mujoco_args import add_settings_args, refuse_unused_settings, settings_from_args
from walker_mj.exceptions import WalkerError
from walker_mj.robust.basin import ENGINES, BasinSpec, check_engine, run_basin
from walker_mj.runner.tasks import default_jobs
from walker_mj.robust.sweeps import (
    SweepSpec,
    check_sweep_work,
    design_peak,
    for_gait,
    limit_record,
    make_cases,
    mujoco_warnings,
    output_paths,
    run_sweep,
)
from walker_mj.robust.sweeps import kinds as sweep_kinds


_grid_size = checked(pos_int, lambda v: 2 <= v <= 200, "must be an integer in [2, 200], got {value}")
_seed = checked(parse_int, lambda v: 0 <= v < 2**63, "must be in [0, 2^63), got {value}")


def _phases(text: str) -> tuple[float, ...]:
    return tuple(sorted(set(comma_list(text, float, "numbers", lambda v: 0.0 <= v < 1.0, "phases must lie in [0, 1)"))))


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` sub-command."""
    p = sub.add_parser("sweep", help="robustness sweeps in MuJoCo and the basin of attraction (JSON + PNG)")
    choices = (*sweep_kinds(), "basin")  # read now: the registered and installed MuJoCo sweeps, and the basin
    p.add_argument("kind", metavar="KIND", choices=choices, help=f"one of {', '.join(choices)}")
    add_gait_argument(p)
    p.add_argument("--n", type=_grid_size, help="levels per axis (default: 9; basin 11)")
    p.add_argument(
        "--steps",
        type=step_count,
        help="steps to walk (default: push 20 after the push, slope 50, basin 15, others 20)",
    )
    p.add_argument(
        "--jobs",
        type=job_count,
        help="local Dask worker processes (default: the CPU count; 1: this process)",
    )
    add_runner_args(p)
    p.add_argument("--out", default="out/sweeps", help="output folder (default out/sweeps)")
    p.add_argument("--seed", type=_seed, default=0, help="base seed of the noise and random-mismatch samples")
    p.add_argument(
        "--no-scuff-check",
        action="store_true",
        help="do not end a run when the unarmed swing foot dips > 5 mm into the floor (only falls count)",
    )
    p.add_argument(
        "--torque-limit",
        type=pos_float,
        metavar="L",
        help="motor torque limit of every run [N m] (default: 1.5 x the gait's design peak motor torque; "
        "a run that needs more saturates and is reported as 'saturated', not survived; "
        "not used by basin and torque_limit)",
    )
    p.add_argument(
        "--push-max",
        type=pos_float,
        metavar="P",
        help="push: the largest impulse [N s], the levels P/n .. P both ways (default 15)",
    )
    p.add_argument(
        "--push-phases",
        type=_phases,
        metavar="S,S,...",
        help="push: the gait phases s in [0, 1) of the push (default 0.1,0.3,0.5,0.7,0.9)",
    )
    p.add_argument(
        "--engines",
        metavar="E,E,...",
        help="basin: the engines computed, registered names whose runner takes a start state (installed plugins' "
        "included; default ideal,mujoco)",
    )
    add_controller_argument(p)
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_settings_args(p)
    p.set_defaults(func=run)


def push_range(args: argparse.Namespace) -> dict:
    """The SweepSpec fields of ``--push-max`` and ``--push-phases`` (given only with ``sweep push``)."""
    given = {k: v for k, v in (("push_max", args.push_max), ("push_phases", args.push_phases)) if v is not None}
    if given and args.kind != "push":
        raise WalkerError(f"--{next(iter(given)).replace('_', '-')}: only with 'sweep push'")
    return given


def _basin_engines(args: argparse.Namespace) -> tuple[str, ...]:
    """``--engines`` of ``sweep basin``: registered engines (read now), each once, each able to start off the
    designed state; refused with any other kind."""
    if args.engines is None:
        return ENGINES
    if args.kind != "basin":
        raise WalkerError(f"--engines: only with 'sweep basin' (sweep {args.kind} walks MuJoCo)")
    names = tuple(n.strip() for n in args.engines.split(",") if n.strip())
    if not names or len(set(names)) != len(names):
        raise WalkerError(f"--engines: one or more registered engines, each once, got '{args.engines}'")
    for name in names:
        check_engine(name)
    return names


def run(args: argparse.Namespace) -> int:
    """Execute ``sweep``: its options checked before any work, then the basin or a MuJoCo sweep."""
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise WalkerError(f"output folder '{out}' is a file")
    basin = args.kind == "basin"
    paths = (out / "basin.json", out / "basin.png") if basin else output_paths(args.kind, out, args.controller)
    push, engines = push_range(args), _basin_engines(args)
    for path in paths:
        check_output(path, args.force)
    if basin:
        refuse_unused_settings(args, "'sweep basin' (at the MJCF's own settings)")
    settings = settings_from_args(args)
    if basin and args.controller != "fl":
        raise WalkerError(
            "'sweep basin' runs feedback linearisation only; the CLF-QP's basin is in scripts/controller_study.py"
        )
    gait = resolve_robot_gait(args)
    runner = {"jobs": args.jobs or default_jobs(), "progress": not args.quiet, "scheduler": args.scheduler}
    t0 = time.perf_counter()
    if basin:
        spec = BasinSpec(n=args.n or 11, scuff_check=not args.no_scuff_check, engines=engines)
        spec.n_steps = args.steps or spec.n_steps
        run_basin(gait, spec, out=out, force=True, **runner)
    else:
        _run_mujoco_sweep(args, gait, sweep_spec(args, settings, push, gait), settings, out, runner)
    where = args.scheduler or f"{runner['jobs']} local job(s)"
    print(f"[sweep] {args.kind}: {time.perf_counter() - t0:.1f} s on {where}", file=sys.stderr)
    return 0


def sweep_spec(args: argparse.Namespace, settings, push: dict, gait) -> SweepSpec:
    """The :class:`SweepSpec` of a MuJoCo sweep's options (the gait's mismatch fields), refused before any work
    when its gait file's design peak is bad or its longest walk cannot finish."""
    spec = SweepSpec(
        n=args.n or 9,
        seed=args.seed,
        steps=args.steps,
        scuff_check=not args.no_scuff_check,
        mujoco=settings.to_dict(),
        torque_limit=args.torque_limit,
        controller=args.controller,
        **push,
    )
    spec = for_gait(spec, gait)
    design_peak(gait)  # a gait file's bad design peak is refused before the settings line
    check_sweep_work(spec, make_cases(args.kind, spec))
    return spec


def _run_mujoco_sweep(args: argparse.Namespace, gait, spec: SweepSpec, settings, out: Path, runner: dict) -> None:
    """A MuJoCo sweep: its settings line and MuJoCo's warnings on stderr, then the runs."""
    if not args.quiet:
        print(
            f"[sweep] MuJoCo settings ({settings.name}): {applied_text(args.kind, gait, spec, settings)}",
            file=sys.stderr,
        )
    for warning in mujoco_warnings(gait, settings):
        print(f"walker-mj: warning: {warning}", file=sys.stderr)
    doc = run_sweep(args.kind, gait, spec, out=out, force=True, **runner)
    runs = doc["runs"]  # none could start: the sweep measured nothing (the JSON holds every run's message)
    if runs and all(r["status"] == "error" for r in runs):
        path = output_paths(args.kind, out, args.controller)[0]
        raise WalkerError(f"every one of the {len(runs)} runs failed to start ({runs[0]['message']}); see {path}")


def applied_text(kind: str, gait, spec: SweepSpec, settings) -> str:
    """The settings line with the motor limit the runs actually get (:func:`~walker_mj.robust.sweeps.limit_record`:
    the sweep's own rule when the command line gave none; ``swept`` for the torque_limit sweep)."""
    lim = limit_record(kind, gait, spec)
    if lim["limit"] is None:
        return settings.text().replace("torque limit none", "torque limit swept (one per run)")
    rule = lim["rule"] if spec.torque_limit is not None else f"{lim['rule']} {lim['design_peak']:.1f} N m"
    return dataclasses.replace(settings, torque_limit=lim["limit"]).text() + f" ({rule})"
