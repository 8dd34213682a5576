"""``walker-mj``: the command line.

Each sub-command lives in its own module ``walker_mj.cli.cmd_<name>`` exposing
``register(subparsers)``; the parser it adds sets ``func`` to a callable taking
the parsed arguments and returning an exit code.  Errors the package raises on
purpose (:class:`~walker_mj.exceptions.WalkerError`) become one line on stderr and
exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from walker_mj.exceptions import WalkerError

COMMANDS = ["simulate", "demo", "render", "optimize", "evaluate", "sweep", "view", "compare", "study"]
"""Sub-command modules, in the order ``--help`` lists them."""


class _Parser(argparse.ArgumentParser):
    """ArgumentParser whose usage errors are one line (no usage dump), exit code 2."""

    def error(self, message: str):  # noqa: D102
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    parser = _Parser(
        prog="walker-mj",
        description="HZD walking of the planar three-link biped: ideal hybrid model and MuJoCo.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"walker_mj.cli.cmd_{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except WalkerError as exc:
        print(f"walker-mj: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("walker-mj: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
