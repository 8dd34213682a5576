"""``walker-mj study``: the MuJoCo settings map (errors against the ideal model, one setting at a time).

Writes ``<out>/report.md``, ``<out>/settings_map.json`` and ``<out>/figures/*.png`` atomically; refuses existing outputs
without ``--force``; ``--replot`` rebuilds the report and figures from an existing ``settings_map.json`` without running
anything. The points run on Dask (``--jobs`` local workers or ``--scheduler``) and stream to ``<out>/points.jsonl`` as
they finish; an interrupted study continues with ``--resume`` (finished points are not run again) and the journal is
removed once the report is written."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
import subprocess

from walker_mj.api import load_gait
from walker_mj.cli.common import THREE_LINK, add_runner_args, job_count, pos_int, step_count
from walker_mj.robot import load_robot
from walker_mj.engines import names as engine_names
from walker_mj.exceptions import WalkerError
from walker_mj.gait.library import map_gaits
from walker_mj.util.machine import command_wall_time, cpu_text

# The map's own modules (study.measure, study.settings_map, study.map_report) import mujoco, and sim.mjwarp_world
# the [warp] extra: they load when the study runs, so that the command line starts without them (and the render
# command chooses MuJoCo's GL backend first).


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``study`` sub-command."""
    p = sub.add_parser(
        "study", help="map MuJoCo's errors against the ideal model over its settings (report.md, figures, JSON)"
    )
    p.add_argument(
        "--out",
        default="out/settings_map",
        help="output folder (default out/settings_map; the committed map is reports/settings_map)",
    )
    p.add_argument(
        "--gaits",
        help="comma-separated gaits of --robot: for the three-link walker 'default', library names such as "
        "speed-0.40 or files such as speed_0.40.json (default: default, speed_0.40, speed_0.80, speed_1.00); for a "
        "described robot 'default' (its shipped gait, the default), a shipped gait's name or gait files",
    )
    p.add_argument("--steps", type=step_count, help="steps per walk (default 24; --quick 12)")
    p.add_argument("--tail", type=pos_int, help="last steps averaged for the steady state (default 8; --quick 4)")
    p.add_argument("--jobs", type=job_count, default=2, help="local Dask worker processes (default 2; 1: this process)")
    add_runner_args(p)
    p.add_argument("--quick", action="store_true", help="a few points on the default gait only (about 20 s)")
    p.add_argument(
        "--fine",
        action="store_true",
        help="12 times as many points on every axis (the fine map, reports/settings_map_fine)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue the interrupted study in --out from its points.jsonl (same arguments)",
    )
    p.add_argument(
        "--keep-going",
        action="store_true",
        help="a point whose worker dies is recorded as an error and the study goes on (default: stop)",
    )
    p.add_argument(
        "--replot",
        action="store_true",
        help="rebuild report and figures from <out>/settings_map.json (with --force if they exist)",
    )
    p.add_argument(
        "--engine",
        default="mujoco",
        help="engine of the walks: mujoco, or mjwarp (the points as worlds of MuJoCo Warp batches; the isolated "
        "impact MuJoCo C's, MJWarp's beside it); "
        "another registered engine (an installed plugin's) is refused in one line, pointing to compare --engines",
    )
    p.add_argument("--device", help="Warp device of --engine mjwarp: cpu or cuda (default: Warp's)")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _gaits(text: str | None, quick: bool, robot: str, other_robot: bool = False) -> list[str]:
    """The map's gait names of ``robot`` (default: its map's, :func:`~walker_mj.gait.library.map_gaits`; checked: an
    unknown gait, or one not of ``robot``'s physics without ``other_robot``, is one line before any work)."""
    from walker_mj.study.measure import map_gait  # imports mujoco: see the note at the imports

    if text is None:
        text = "default" if quick else ",".join(map_gaits(load_robot(robot)))
    names = [t.strip() for t in text.split(",") if t.strip()]
    if not names:
        raise WalkerError("--gaits is empty")
    names = [f"speed_{n[6:]}.json" if n.startswith("speed-") else n for n in names]  # a library name: its file's
    for n in names:
        map_gait(n, robot, other_robot)
    return names


def _commit() -> str | None:
    """The checkout's commit (``+dirty`` with uncommitted changes), read before the run: the MJCF is
    read from disk for every walker, so the commit at the start is the one the map holds at."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5)
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True, timeout=5
        )
        rev = head.stdout.strip()
        return (rev + ("+dirty" if dirty.stdout.strip() else "")) or None
    except (OSError, subprocess.SubprocessError):
        return None


MAP_ENGINES = ("mujoco", "mjwarp")
"""The engines the settings map walks its points in (its isolated impacts are MuJoCo C's, its batches MJWarp's)."""


def check_map_engine(name: str) -> None:
    """Refuse, before any work, an engine that is not registered (the registry read now, installed plugins
    included) or that the map cannot walk (one line, naming what can)."""
    known = engine_names()
    if name not in known:
        raise WalkerError(f"--engine: unknown engine '{name}' (choose from {', '.join(known)})")
    if name not in MAP_ENGINES:
        raise WalkerError(
            f"--engine {name}: the settings map walks its points in {' or '.join(MAP_ENGINES)} only; compare "
            f"{name} with the ideal walk by 'walker-mj compare --engines ideal,{name}'"
        )


def replot(out: Path, force: bool) -> int:
    """``--replot``: the report and figures rebuilt from ``<out>/settings_map.json``, nothing run."""
    from walker_mj.study.map_report import write_report  # imports mujoco: see the note at the imports
    from walker_mj.study.settings_map import summarize

    src = out / "settings_map.json"
    if not src.is_file():
        raise WalkerError(f"--replot needs '{src}'")
    try:
        mp = json.loads(src.read_text())
    except (OSError, ValueError) as exc:
        raise WalkerError(f"cannot read '{src}': {exc}") from None
    if not isinstance(mp, dict) or "results" not in mp:
        raise WalkerError(f"'{src}' is not a settings map (no 'results')")
    path = write_report(summarize(mp), out, force=force)
    print(f"[study] report rebuilt from {src}: {path}", file=sys.stderr)
    return 0


def _check_options(args: argparse.Namespace) -> tuple[int, int, str]:
    """(steps, tail, where the points run) of the options, refused in one line where they clash."""
    if args.quick and args.fine:
        raise WalkerError("--quick and --fine: choose one")
    if args.device is not None and args.engine != "mjwarp":
        raise WalkerError("--device is the mjwarp engine's (Warp's device): add --engine mjwarp")
    steps = args.steps or (12 if args.quick else 24)
    tail = args.tail or (4 if args.quick else 8)
    if tail >= steps:
        raise WalkerError(f"--tail ({tail}) must be below --steps ({steps})")
    if args.engine != "mjwarp":
        return steps, tail, args.scheduler or f"{args.jobs} local job(s)"
    if args.scheduler:  # one process: the points are worlds of MJWarp batches (no Dask workers)
        raise WalkerError("--scheduler: the mjwarp engine walks the map in MJWarp batches in this process")
    return steps, tail, "MJWarp batches in this process"


def _journal(journal: Path, resume: bool, force: bool) -> Path:
    """The points' journal: an interrupted study's is continued (``--resume``) or removed (``--force``)."""
    if journal.exists() and not resume:
        if not force:
            raise WalkerError(f"'{journal}' holds an interrupted study: --resume to continue it, --force to start over")
        journal.unlink()
    return journal


def run(args: argparse.Namespace) -> int:
    """Execute ``study``."""
    from walker_mj.study.map_report import check_outputs, write_report  # imports mujoco: see the imports' note
    from walker_mj.study.settings_map import JOURNAL, run_map

    check_map_engine(args.engine)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise WalkerError(f"output folder '{out}' is a file")
    if args.replot:
        if args.resume:
            raise WalkerError("--replot runs nothing: drop --resume")
        return replot(out, args.force)
    steps, tail, where = _check_options(args)
    if args.device is not None:
        from walker_mj.sim import mjwarp_world  # the [warp] extra: see the note at the imports

        mjwarp_world.set_device(args.device)
    if args.robot is None:  # the map records its robot: its first gait's design robot (a gait name: the seed's walker)
        robot_file = load_gait((args.gaits or "default").split(",")[0].strip() or "default").robot_file
        args.robot = str(robot_file) if robot_file else THREE_LINK
    robot = {"robot": args.robot, "other_robot": bool(getattr(args, "other_robot", False))}
    gaits = _gaits(args.gaits, args.quick, args.robot, robot["other_robot"])
    check_outputs(out, args.force)
    journal = _journal(out / JOURNAL, args.resume, args.force)
    if not args.quiet:
        print(
            f"[study] {'quick ' if args.quick else 'fine ' if args.fine else ''}map of robot '{args.robot}', "
            f"{len(gaits)} gait(s), {steps} steps, on {where} -> {out}/",
            file=sys.stderr,
        )
    commit = _commit()
    runner = {"jobs": args.jobs, "progress": not args.quiet, "scheduler": args.scheduler, "journal": journal}
    mp = run_map(
        gaits,
        quick=args.quick,
        n_steps=steps,
        tail=tail,
        fine=args.fine,
        resume=args.resume,
        keep_going=args.keep_going,
        engine=args.engine,
        robot=robot,
        **runner,
    )
    mp["cpu"], mp["commit"] = cpu_text(args.scheduler), commit
    path = write_report(mp, out, force=args.force, clock=command_wall_time)  # start-up and figures included
    journal.unlink(missing_ok=True)
    print(
        f"[study] {mp['n_points']} points in {command_wall_time():.1f} s wall on {where} "
        f"({mp['n_resumed']} measured points resumed) -> {path}",
        file=sys.stderr,
    )
    return 0
