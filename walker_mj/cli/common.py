"""Argument helpers shared by the sub-commands: validated gait, params and counts."""

from __future__ import annotations

import argparse
from pathlib import Path

from walker_mj.exceptions import ArgumentError
from walker_mj.util.atomic import check_writable, claim_output
from walker_mj.util.limits import JOBS_PER_CPU, MAX_STEPS, max_jobs
from walker_mj.api import load_gait
from walker_mj.control import CONTROLLERS, controller_names
from walker_mj.gait.gains import Gains
from walker_mj.robot.description import THREE_LINK, robot_names


def parse_int(text: str) -> int:
    """argparse helper: the integer in ``text``, or the standard usage error."""
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def parse_float(text: str) -> float:
    """argparse helper: the number in ``text``, or the standard usage error."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def nonneg_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    value = parse_int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def pos_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    value = parse_int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def step_count(text: str) -> int:
    """argparse type: a number of steps, an integer in [1, MAX_STEPS] (:mod:`walker_mj.util.limits`)."""
    value = pos_int(text)
    if value > MAX_STEPS:
        raise argparse.ArgumentTypeError(f"at most {MAX_STEPS} steps, got {value}")
    return value


def job_count(text: str) -> int:
    """argparse type: worker processes, an integer in [1, JOBS_PER_CPU x the CPU count]."""
    value = pos_int(text)
    if value > max_jobs():
        raise argparse.ArgumentTypeError(f"at most {max_jobs()} ({JOBS_PER_CPU} per CPU), got {value}")
    return value


def pos_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = parse_float(text)
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be positive and finite, got {text}")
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


ROBOT_COMMANDS = (
    "simulate",
    "evaluate",
    "render",
    "sweep",
    "compare",
    "view",
    "validate",
    "study",
    "optimize",
    "recommend",
)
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


def check_output(path: str | Path | None, force: bool) -> None:
    """Before any work starts: refuse an output path no write could succeed on (a folder, a parent
    that is a file, a read-only folder) and, unless --force, an existing file (the path is then
    reserved: the final write will not replace a file that appears meanwhile); an output named twice
    by one command (or one inside another) is refused too."""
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
