"""Argument helpers shared by the sub-commands: validated numbers, gait, robot, gains, controller, outputs, the
Dask scheduler and the progress printer."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walker_mj.exceptions import ArgumentError
from walker_mj.util.atomic import check_writable, claim_output
from walker_mj.util.limits import JOBS_PER_CPU, MAX_STEPS, max_jobs
from walker_mj.api import load_gait
from walker_mj.control import CONTROLLERS, controller_names
from walker_mj.gait.gains import Gains
from walker_mj.robot.description import THREE_LINK, robot_names
from walker_mj.runner.cluster import check_address


def _parsed(convert, what: str):
    """argparse helper: ``convert``'s value of the text, or the standard usage error (expected ``what``)."""

    def parse(text: str):
        try:
            return convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None

    return parse


def checked(parse, ok, error: str):
    """argparse type: ``parse``'s value of the text, or the usage error ``error`` (formatted with the ``value`` and the
    ``text``) unless ``ok(value)``."""

    def check(text: str):
        value = parse(text)
        if not ok(value):
            raise argparse.ArgumentTypeError(error.format(value=value, text=text))
        return value

    return check


INF = float("inf")
parse_int = _parsed(int, "an integer")
parse_float = _parsed(float, "a number")
nonneg_int = checked(parse_int, lambda v: v >= 0, "must be >= 0, got {value}")
pos_int = checked(parse_int, lambda v: v >= 1, "must be >= 1, got {value}")
pos_float = checked(parse_float, lambda v: 0 < v < INF, "must be positive and finite, got {text}")
nonneg_float = checked(parse_float, lambda v: 0 <= v < INF, "must be >= 0 and finite, got {text}")
step_count = checked(pos_int, lambda v: v <= MAX_STEPS, f"at most {MAX_STEPS} steps, got {{value}}")
"""A number of steps: an integer in [1, MAX_STEPS] (:mod:`walker_mj.util.limits`)."""


def job_count(text: str) -> int:
    """argparse type: worker processes, an integer in [1, JOBS_PER_CPU x the CPU count]."""
    value = pos_int(text)
    if value > max_jobs():
        raise argparse.ArgumentTypeError(f"at most {max_jobs()} ({JOBS_PER_CPU} per CPU), got {value}")
    return value


def comma_list(text: str, convert, what: str, ok, bad: str) -> tuple:
    """argparse helper: the comma-separated ``what`` in ``text`` (``convert`` each), every one ``ok``, or the
    standard usage error (``bad``: what they must be)."""
    try:
        values = tuple(convert(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated {what}, got {text!r}") from None
    if not values or not all(ok(v) for v in values):
        raise argparse.ArgumentTypeError(f"{bad}, got {text!r}")
    return values


def add_gait_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--gait`` (a gait JSON file or a library name)."""
    parser.add_argument(
        "--gait",
        default="default",
        help="gait JSON file, or 'default' (shipped optimised gait), 'seed' (seed eq. 36) or a "
        "library gait 'speed-0.40' .. 'speed-1.00'",
    )


ROBOT_COMMANDS = tuple("simulate evaluate render sweep compare view validate study optimize recommend".split())
"""The sub-commands that walk a described robot; the others refuse any robot but the three-link walker."""


def add_robot_argument(parser: argparse.ArgumentParser, command: str) -> None:
    """The ``--robot`` option (every sub-command has it: those outside :data:`ROBOT_COMMANDS` refuse it in
    :func:`check_robot`, with one line) and, on those that walk one, ``--other-robot``."""
    takes = command in ROBOT_COMMANDS
    parser.add_argument(
        "--robot",
        metavar="ROBOT",
        help=(
            f"{', '.join(robot_names())}, or a robot description JSON file (default: the robot the gait was "
            f"designed for; a gait name: {THREE_LINK}'s)"
            if takes
            else f"not taken (the robots walk in {', '.join(ROBOT_COMMANDS)})"
        ),
    )
    if takes:
        parser.add_argument(
            "--other-robot",
            action="store_true",
            help="walk a gait designed for another robot (another sha256 of its physics) on --robot's physics, its "
            "impact invariance and orbit recomputed for them (default: refused)",
        )
    parser.set_defaults(robot_command=command)


def check_robot(args: argparse.Namespace) -> None:
    """Refuse ``--robot`` on a sub-command that cannot take one, and ``--other-robot`` without ``--robot`` (one
    line)."""
    robot, command = getattr(args, "robot", None), getattr(args, "robot_command", None)
    if robot is not None and command not in ROBOT_COMMANDS:
        raise ArgumentError(f"--robot {robot}: 'walker-mj {command}' walks no robot; {', '.join(ROBOT_COMMANDS)} do")
    if robot is None and getattr(args, "other_robot", False):
        raise ArgumentError("--other-robot: only with --robot (the robot to walk the design on)")


def resolve_robot_gait(args: argparse.Namespace):
    """The :class:`~walker_mj.gait.robot_gait.RobotGait` of ``--gait`` for ``--robot`` (:func:`walker_mj.api.load_gait`;
    ``--other-robot``: a gait designed for other physics walked on the robot's)."""
    return load_gait(args.gait, args.robot, getattr(args, "other_robot", False))


def notes(quiet: bool, prefix: str = ""):
    """A command's progress printer: each line on stderr after ``prefix``; nothing with ``--quiet``."""
    return (lambda text: None) if quiet else (lambda text: print(f"{prefix}{text}", file=sys.stderr))


def check_output(path: str | Path | None, force: bool) -> None:
    """Before any work starts: refuse an output path no write could succeed on (a folder, a parent that is a file, a
    read-only folder), one named twice by one command (or one inside another) and, unless --force, an existing file
    (the path is then reserved: the final write will not replace a file that appears meanwhile)."""
    if path is not None:
        check_writable(path, force)
        claim_output(path)


GAIN_OPTIONS = (("--kp", "kp", "proportional gain [1/s^2]"), ("--kd", "kd", "derivative gain [1/s]"))
"""(flag, :class:`~walker_mj.gait.gains.Gains` field, help) of the HZD gain options."""


def add_gain_arguments(parser: argparse.ArgumentParser, default) -> None:
    """``--kp`` and ``--kd`` (default: the gait's gains; ``default(field)`` says which in the help)."""
    for flag, field, text in GAIN_OPTIONS:
        parser.add_argument(flag, type=pos_float, help=f"{text} (default: {default(field)})")


def gains_from(base: Gains, kp: float | None, kd: float | None) -> Gains:
    """``base`` (the gait's gains) with the ``--kp``, ``--kd`` given."""
    return Gains(base.kp if kp is None else kp, base.kd if kd is None else kd)


def add_torque_limit_argument(parser: argparse.ArgumentParser) -> None:
    """The ``--torque-limit`` option: saturation of both hip motors [N m] (default: none)."""
    parser.add_argument(
        "--torque-limit",
        type=pos_float,
        metavar="L",
        help="motor torque limit [N m]: both hip motors saturate at |tau| <= L, in every engine "
        "(MuJoCo: also the actuators' forcerange) (default: none)",
    )


def add_controller_argument(parser: argparse.ArgumentParser) -> None:
    """The ``--controller`` option: the output controller of the gait (:data:`walker_mj.control.CONTROLLERS`
    and the installed plugins', read when the parser is built)."""
    names = controller_names()
    extra = names[len(CONTROLLERS) :]
    parser.add_argument(
        "--controller",
        choices=names,
        default="fl",
        help="output controller: fl (feedback linearisation, motors clipped at the limit; default) "
        "or clf-qp (CLF-QP with the motor limit and the stance foot's contact as constraints)"
        + (f"; installed plugins: {', '.join(extra)}" if extra else ""),
    )


def _address(text: str) -> str:
    try:
        return check_address(text)
    except ValueError as exc:
        if "://" in text and text.split("://", 1)[0] in ("tls", "wss", "ucx", "inproc"):
            raise argparse.ArgumentTypeError(str(exc).removeprefix("scheduler ")) from None
        raise argparse.ArgumentTypeError(
            f"expected a Dask scheduler address such as tcp://host:8786, got {text!r}"
        ) from None


def add_runner_args(parser: argparse.ArgumentParser) -> None:
    """Add ``--scheduler ADDRESS``: where the runs of ``study`` and ``sweep`` go."""
    parser.add_argument(
        "--scheduler",
        type=_address,
        metavar="ADDRESS",
        help="run on the existing Dask cluster whose scheduler is at ADDRESS (tcp://host:8786; "
        "default: a local cluster of --jobs worker processes; see docs/dask.md)",
    )
