"""``walker-mj demo``: the main job (both engines on the default gait: metrics, plots, report, video)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.api import load_gait
from walker_mj.cli.cmd_compare import report_outputs
from walker_mj.cli.cmd_render import render_walk
from walker_mj.cli.cmd_simulate import print_table, simulate
from walker_mj.cli.common import add_torque_limit_argument, check_output, notes, step_count
from walker_mj.exceptions import RenderError
from walker_mj.util.atomic import atomic_write_json
from walker_mj.walk.outcome import verdict_line

COMPARE_STEPS = 20
"""Steps per engine of the demo's comparison report (``walker-mj compare`` walks any number)."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``demo`` sub-command."""
    p = sub.add_parser(
        "demo", help="run the default gait in both engines; write metrics, plots, the comparison report and the video"
    )
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.add_argument("--steps", type=step_count, default=10, help="number of steps (default 10)")
    p.add_argument("--no-video", action="store_true", help="skip the video (<out>/videos/demo.mp4)")
    add_torque_limit_argument(p)
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument(
        "--no-compare",
        action="store_true",
        help="skip the MuJoCo-vs-ideal report (<out>/compare/, at least 20 steps per engine)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress on stderr (errors are still reported)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute ``demo``."""
    from walker_mj.plots import joint_trajectories, phase_portrait  # matplotlib: loaded only when plotting

    out = Path(args.out)
    names = ["ideal_metrics.json", "phase_ideal.png", "joints_ideal.png"]
    names += [] if args.no_video else ["videos/demo.mp4"]
    if not args.no_compare:
        names += [f"compare/{name}" for name in report_outputs()] + ["mujoco_metrics.json"]
    for name in names:
        check_output(out / name, args.force)
    gait = load_gait("default")  # the seed's walker's default gait
    quiet = args.quiet
    note = notes(quiet)
    note(f"[demo] ideal hybrid model, gait '{gait.name}', {args.steps} steps")
    limit = args.torque_limit
    ideal = simulate("ideal", gait, args.steps, torque_limit=limit)
    print_table(ideal)
    atomic_write_json(out / "ideal_metrics.json", ideal.to_dict())
    phase_portrait([ideal], out / "phase_ideal.png")
    joint_trajectories(ideal, out / "joints_ideal.png")
    note(f"[demo] wrote {out}/ideal_metrics.json, phase_ideal.png, joints_ideal.png")
    ok = ideal.status == "ok"
    # ---- comparison report (issue 5, walker_mj.compare): keep this block separate
    if not args.no_compare:
        ok = demo_compare(gait, out, quiet=quiet, torque_limit=limit) and ok
    # ---- video (issue 6, walker_mj.render): keep this block last; pass runs already computed
    if not args.no_video:
        ok = demo_video(gait, out, args.steps, runs={"ideal": ideal}, quiet=quiet, torque_limit=limit) and ok
    return 0 if ok else 1


# ---------------------------------------------------------------------- comparison report (issue 5)
def demo_compare(gait, out: Path, quiet: bool = False, torque_limit: float | None = None) -> bool:
    """Write ``out/compare/`` (:mod:`walker_mj.compare.registry_report`: report.md, metrics.json, runs.json,
    periods.png) and ``out/mujoco_metrics.json`` (the MuJoCo walk's records); True when both engines walked the
    designed walk (``ok``).

    The comparison walks :data:`COMPARE_STEPS` steps in the ideal engine and MuJoCo at the matched contact, without
    the settings slice (``walker-mj compare --contact-study`` walks it)."""
    from walker_mj.compare.registry_report import RegistryCompare, build_registry_report  # imports mujoco

    folder = out / "compare"
    note = notes(quiet)
    n = COMPARE_STEPS
    note(f"[demo] comparison MuJoCo vs ideal model, {n} steps -> {folder}/")
    command = f"walker-mj demo --steps {n}" + ("" if torque_limit is None else f" --torque-limit {torque_limit:g}")
    spec = RegistryCompare(steps=n, torque_limit=torque_limit, command=command)
    doc = build_registry_report(gait, folder, spec, progress=note)
    mujoco = next(r["case"] for r in doc["rows"] if r["engine"] == "mujoco")
    atomic_write_json(out / "mujoco_metrics.json", doc["runs"][mujoco])
    for h in doc["headline"]:
        shown = "-" if h["measured"] is None else f"{h['measured']:.3g}"
        note(
            f"[demo]   {h['walk']}: {h['measure']}: {shown} (target {h['target']:.3g}) {'met' if h['met'] else 'NOT met'}"
        )
    note(f"[demo] wrote {folder}/report.md, {out}/mujoco_metrics.json")
    return all(r["status"] == "ok" for r in doc["rows"])


# ---------------------------------------------------------------------- video (issue 6)
def demo_video(
    gait, out: Path, steps: int, runs: dict | None = None, quiet: bool = False, torque_limit: float | None = None
) -> bool:
    """Render ``out/videos/demo.mp4``: the MuJoCo walk (``runs``, by engine, holds those already walked) with the
    ideal model's ghost; True when the video was written of a walk ``ok``, False when rendering failed (one line:
    the demo's other outputs stay valid)."""

    path = out / "videos" / "demo.mp4"
    try:
        _, drawn = render_walk(
            gait, steps, path, ghost=True, runs=runs, label="demo", quiet=quiet, torque_limit=torque_limit
        )
    except RenderError as exc:
        print(f"[demo] error: video not rendered: {exc}", file=sys.stderr)
        return False
    if drawn.status != "ok":
        print(verdict_line("mujoco", drawn.status, drawn.n_steps, steps, drawn.message), file=sys.stderr)
    return drawn.status == "ok"
