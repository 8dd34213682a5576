"""Argument helpers shared by the sub-commands: validated gait, params and counts."""

from __future__ import annotations

import argparse
from pathlib import Path

from walker_mj.exceptions import GaitError
from walker_mj.gait.gaitfile import Gait, default_gait, seed_gait
from walker_mj.util.atomic import check_writable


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


def pos_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = parse_float(text)
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be positive and finite, got {text}")
    return value


def add_gait_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--gait`` (a gait JSON file, 'default' or 'seed')."""
    parser.add_argument("--gait", default="default",
                        help="gait JSON file, or 'default' (shipped optimised gait) or 'seed' (seed eq. 36)")


def resolve_gait(spec: str) -> Gait:
    """Load the gait named on the command line (validated)."""
    if spec == "default":
        return default_gait()
    if spec == "seed":
        return seed_gait()
    return Gait.load(Path(spec))


def check_output(path: str | Path | None, force: bool) -> None:
    """Refuse an existing output file unless --force (before any work starts)."""
    if path is not None:
        check_writable(path, force)


__all__ = ["GaitError", "add_gait_argument", "check_output", "nonneg_int", "parse_float", "parse_int", "pos_float", "pos_int", "resolve_gait"]


def add_torque_limit_argument(parser: argparse.ArgumentParser) -> None:
    """The ``--torque-limit`` option: saturation of both hip motors [N m] (default: none)."""
    parser.add_argument("--torque-limit", type=pos_float, default=None, metavar="L",
                        help="motor torque limit [N m]: both hip motors saturate at |tau| <= L, in every engine "
                             "(default: none)")
