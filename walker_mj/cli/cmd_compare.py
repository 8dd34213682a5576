"""``walker-mj compare``: cross-check MuJoCo against the ideal hybrid model and write the report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.cli.common import (
    add_controller_argument,
    add_gait_argument,
    add_torque_limit_argument,
    notes,
    resolve_robot_gait,
    step_count,
)
from walker_mj.cli.mujoco_args import add_settings_args, refuse_unused_settings, settings_from_args
from walker_mj.engines import get as get_engine, names as engine_names
from walker_mj.exceptions import WalkerError
from walker_mj.util.report import MISSING, is_real, pct
from walker_mj.cli.common import check_output
from walker_mj.walk.outcome import worst_exit_code


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``compare`` sub-command."""
    p = sub.add_parser(
        "compare",
        help="compare the engines with the ideal hybrid model; write report.md, metrics.json, runs.json, periods.png",
    )
    add_gait_argument(p)
    p.add_argument("--steps", type=step_count, default=40, help="steps in each engine (default 40; at least 12)")
    p.add_argument("--out", default="out/compare", help="output folder (default out/compare)")
    p.add_argument(
        "--contact-study",
        action="store_true",
        help="also walk the settings slice: MuJoCo at its own defaults and at the settings given with one of "
        "MuJoCo's defaults at a time, --study-steps steps each (written to contact_study.json)",
    )
    p.add_argument(
        "--study-json",
        help="use a finished settings slice (contact_study.json of an earlier --contact-study) instead of walking it",
    )
    p.add_argument("--study-steps", type=step_count, default=100, help="steps per slice point (default 100)")
    p.add_argument(
        "--engines",
        default="ideal,mujoco",
        help=f"comma-separated registered engines, ideal and at least one of {', '.join(engine_names()[1:])} "
        "(default ideal,mujoco): every engine's walk against the ideal one and the designed orbit "
        "(walker_mj.compare.registry_report; drake needs the [drake] extra and adds Drake's own defaults as an "
        "unjudged reference); ideal,mujoco,compliant: rigid theory, compliant theory and MuJoCo side "
        "by side with MuJoCo's residual split (compliant.md, docs/theory.md)",
    )
    add_torque_limit_argument(p)
    add_controller_argument(p)
    p.add_argument("--force", action="store_true", help="overwrite an existing report")
    add_settings_args(p)
    p.add_argument("--quiet", action="store_true", help="no progress on stderr (errors are still reported)")
    p.set_defaults(func=run)


def report_outputs(study: bool = False) -> list[str]:
    """Every file the report may write, relative to its folder (checked before any work; ``study``: with the
    settings slice's file)."""
    from walker_mj.compare.registry_report import FILES, STUDY_FILE  # imports mujoco: not at the CLI's start

    return [*FILES, *([STUDY_FILE] if study else [])]


def run(args: argparse.Namespace) -> int:
    """Execute ``compare``: the registry's report for every gait and engine (the compliant attribution for
    ``--engines ideal,mujoco,compliant``)."""
    if args.steps < 12:
        raise WalkerError(f"--steps must be at least 12 (the steady state averages the last 10), got {args.steps}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise WalkerError(f"output '{out}' exists and is not a folder")
    from walker_mj.compare.registry_report import load_study  # imports mujoco: not at the CLI's start

    engines = parse_engines(args.engines)
    study = load_study(args.study_json) if args.study_json else None
    gait = resolve_robot_gait(args)
    if sorted(engines) == ["compliant", "ideal", "mujoco"]:  # the compliant attribution
        return run_compliant(args, gait, out)
    return run_registry(args, gait, engines, out, study)


def verdict(statuses: dict, out: Path, extras: dict | None = None) -> int:
    """Exit code of a comparison (:func:`walker_mj.walk.outcome.worst_exit_code` of the runs' statuses, label ->
    (status, message)), with one line on stderr naming each run that is not ``ok``; ``extras``, the report's
    reference configurations not asked for (Drake's defaults, MuJoCo's with the settings slice), are named on that
    line when not ``ok`` but never change the exit code."""
    bad = _not_ok(statuses)
    aside = _not_ok(extras or {})
    if not bad and not aside:
        return 0
    head = (
        f"not every engine walked the designed walk: {'; '.join(bad)}"
        if bad
        else "every engine asked for walked the designed walk"
    )
    tail = f"; not judged (a reference configuration, not asked for): {'; '.join(aside)}" if aside else ""
    print(f"walker-mj: {head}{tail} (the report in {out}/ has the figures)", file=sys.stderr)
    return worst_exit_code(status for status, _ in statuses.values())


def _not_ok(statuses: dict) -> list[str]:
    return [
        f"{label} {status}" + (f" ({msg})" if msg else "")
        for label, (status, msg) in statuses.items()
        if status != "ok"
    ]


def parse_engines(text: str) -> tuple[str, ...]:
    """The ``--engines`` list: registered names (installed plugins' included, read now), the ideal reference
    included, each once."""
    known = engine_names()
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in known]
    if bad:
        raise WalkerError(f"--engines: unknown engine '{bad[0]}' (choose from {', '.join(known)})")
    if "ideal" not in names or len(set(names)) < 2 or len(set(names)) != len(names):
        raise WalkerError(
            f"--engines must list ideal and at least one of {', '.join(known[1:])}, each once, got '{text}'"
        )
    return names


def run_registry(args: argparse.Namespace, gait, engines: tuple[str, ...], out: Path, study: dict | None) -> int:
    """Every engine's walk against the ideal one and the designed orbit (:mod:`walker_mj.compare.registry_report`);
    ``--contact-study``: the settings slice (MuJoCo's defaults and one of them at a time, ``--study-steps`` each);
    ``study``: a finished slice (``--study-json``), not walked again."""
    from walker_mj.compare.registry_report import RegistryCompare, build_registry_report  # imports mujoco

    if (args.contact_study or study) and "mujoco" not in engines:
        raise WalkerError("--contact-study: the settings slice walks the mujoco engine; add it to --engines")
    if not any(get_engine(name).takes_settings for name in engines):
        refuse_unused_settings(args, f"a comparison of {', '.join(engines)}")
    for name in report_outputs(bool(args.contact_study or study)):
        check_output(out / name, args.force)
    if "drake" in engines:
        from walker_mj.sim.drake_model import require_drake

        require_drake()
    spec = RegistryCompare(
        engines=engines,
        steps=args.steps,
        settings=settings_from_args(args),
        slice_steps=args.study_steps if args.contact_study else None,
        torque_limit=args.torque_limit,
        controller=args.controller,
        command=command_line(args)
        + (f" --contact-study --study-steps {args.study_steps}" if args.contact_study and not study else "")
        + (f" --study-json {args.study_json}" if study else ""),
    )
    note = notes(args.quiet)
    note(f"[compare] gait '{gait.name or args.gait}', engines {', '.join(engines)}, {args.steps} steps -> {out}/")
    doc = build_registry_report(gait, out, spec, progress=note, study=study)
    print_headline(doc["headline"])
    print(f"{'walk':<28} {'status':<12} {'steps':>5} {'max period err':>15} {'period err':>11} {'dq1- err':>10}")
    for r in doc["rows"]:  # a walk without a steady state has no finite rel figures: pct shows MISSING
        errs = [pct(r["rel"][k], sign=True) for k in ("period", "dq1_minus")]
        print(
            f"{r['case']:<28} {r['status']:<12} {r['steps']:>5} {pct(r['max_period_error']):>15} "
            f"{errs[0]:>11} {errs[1]:>10}"
        )
    print_contact({r["case"]: r["contact"] for r in doc["rows"]})
    judged = {r["case"]: (r["status"], r["message"]) for r in doc["rows"] if r["judged"]}
    extras = {r["case"]: (r["status"], r["message"]) for r in doc["rows"] if not r["judged"]}
    return verdict(judged, out, extras)


def run_compliant(args: argparse.Namespace, gait, out: Path) -> int:
    """Rigid theory, compliant theory and MuJoCo side by side (``--engines ideal,mujoco,compliant``)."""
    from walker_mj.compare.compliant_attribution import LABELS, build_compliant_report  # the engines import mujoco

    if args.controller != "fl" or args.torque_limit is not None or args.contact_study or args.study_json:
        raise WalkerError("--engines ideal,mujoco,compliant takes the gait, steps and MuJoCo settings only")
    for name in ("compliant.md", "compliant.json"):
        check_output(out / name, args.force)
    settings = settings_from_args(args)
    note = notes(args.quiet)
    note(f"[compare] gait '{gait.name or args.gait}', rigid vs compliant vs MuJoCo, {args.steps} steps -> {out}/")
    m = build_compliant_report(gait, out, args.steps, settings, command_line(args), progress=note)
    for k, s in m["split"].items():
        print(
            f"{k:<12} residual {pct(s['residual'], sign=True):>9}  compliance {pct(s['compliance'], sign=True):>9}  "
            f"discretisation {pct(s['discretisation'], sign=True):>9}  unexplained {pct(s['unexplained'], sign=True):>9}"
        )
    return verdict({LABELS[e]: (m["status"][e], m["messages"][e]) for e in m["status"]}, out)


def command_line(args: argparse.Namespace) -> str:
    """The three-engine command as the report records it (the options that change its numbers)."""
    robot = [f"--robot {args.robot}"] if args.robot else []
    parts = ["walker-mj compare", *robot, f"--gait {args.gait}", f"--engines {args.engines}", f"--steps {args.steps}"]
    if args.controller != "fl":
        parts.append(f"--controller {args.controller}")
    for flag, value in (
        ("--torque-limit", args.torque_limit),
        ("--contact", args.contact),
        ("--settings", args.settings_file),
    ):
        if value is not None:
            parts.append(f"{flag} {value:g}" if isinstance(value, float) else f"{flag} {value}")
    return " ".join(parts)


def print_contact(lines: dict) -> None:
    """Each run's stance-foot bounces, time off the floor and slide (label -> summary line; nothing where
    they are all zero: :func:`walker_mj.sim.contact_figures.summary`)."""
    for label, text in lines.items():
        if text:
            print(f"{label}: {text}")


def print_headline(rows: list[dict]) -> None:
    """The report's targets with the measured values."""
    print(f"{'walk':<28} {'measure':<52} {'target':>10} {'measured':>10}  met")
    for h in rows:
        fmt = (lambda v: f"{v:.2e}" if is_real(v) else MISSING) if h["kind"] == "sci" else pct
        met = "yes" if h["met"] else "no"
        print(f"{h['walk']:<28} {h['measure']:<52} {fmt(h['target']):>10} {fmt(h['measured']):>10}  {met}")
