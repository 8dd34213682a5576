"""``walker-mj``: the command line.

Each sub-command lives in its own module ``walker_mj.cli.cmd_<name>`` exposing ``register(subparsers)``; the parser it
adds sets ``func`` to a callable taking the parsed arguments and returning an exit code.  Errors the package raises on
purpose (:class:`~walker_mj.exceptions.WalkerError`) become one line on stderr and exit code 2, never a traceback.
SIGTERM and SIGHUP are handled like Ctrl-C (temporary files removed, exit 128 + the signal number); a closed standard
output (``walker-mj evaluate | head -1``) ends the command quietly with exit 141, a full one (``> /dev/full``) with one
error line."""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import warnings

from walker_mj.cli.common import add_robot_argument, check_robot
from walker_mj.exceptions import SimulationError, WalkerError
from walker_mj.robot.mjcf import models_dir
from walker_mj.util.atomic import reservation_scope
from walker_mj.util.signals import Terminated, terminate_as_exception
from walker_mj.util.stdio import StdoutClosed, guarded_stdout

COMMANDS = "simulate demo render optimize evaluate sweep view compare study validate recommend robot".split()
"""Sub-command modules, in the order ``--help`` lists them."""

NO_ROBOT = ("robot",)
"""Sub-commands without ``--robot`` (``robot import`` makes a robot; it walks none)."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line (no usage dump), exit code 2, and which reads a
    negative number in scientific notation (``--timestep -1e-3``) as a value, so its option's own
    check names what is wrong (argparse alone takes ``-1e-3`` for an option: "expected one argument")."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def error(self, message: str):  # noqa: D102
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    parser = _Parser(
        prog="walker-mj", description="HZD walking of the planar three-link biped: ideal hybrid model and MuJoCo."
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"walker_mj.cli.cmd_{name}").register(sub)
        if name not in NO_ROBOT:
            add_robot_argument(sub.choices[name], name)
    return parser


def check_configuration() -> None:
    """Refuse a broken configuration before any work: a ``WALKER_MJ_MODELS`` that does not name a
    folder of the MJCF files is one error line and exit 2, never a run whose claims or walks then
    fail one by one."""
    if os.environ.get("WALKER_MJ_MODELS") is None:
        return
    try:
        models_dir()
    except SimulationError as exc:
        raise WalkerError(f"configuration error: WALKER_MJ_MODELS={os.environ['WALKER_MJ_MODELS']!r}: {exc}") from None


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A Python warning as one line ``walker-mj: warning: ...`` on stderr (no source line)."""
    _fail(str(message), 0, "warning: ")


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    warnings.showwarning = _show_warning
    try:
        with terminate_as_exception(), guarded_stdout(), reservation_scope():
            args = build_parser().parse_args(argv)  # usage errors: SystemExit(2) with one line
            check_configuration()
            check_robot(args)
            return int(args.func(args) or 0)
    except StdoutClosed:
        return 141  # 128 + SIGPIPE, quietly, as a well-behaved filter does
    except WalkerError as exc:  # bad input or output: 2, unless the error names its own code (a walk that ended: 1)
        return _fail(str(exc), getattr(exc, "exit_code", 2))
    except KeyboardInterrupt:
        return _fail("interrupted", 130, "")
    except Terminated as exc:
        return _fail(str(exc), exc.exit_code, "")
    except OSError as exc:  # a file-system problem no check above foresaw: still one line
        where = f": '{exc.filename}'" if getattr(exc, "filename", None) else ""
        return _fail(f"{exc.strerror or exc}{where}", 2)


def _fail(message: str, code: int, kind: str = "error: ") -> int:
    """Print ``walker-mj: <kind><message>`` on stderr, as one line (a message of several lines, such as
    MuJoCo's XML errors, is joined with "; "); return ``code``."""
    message = "; ".join(part.strip() for part in str(message).splitlines() if part.strip())
    try:
        print(f"walker-mj: {kind}{message}", file=sys.stderr)
    except OSError:
        pass
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
