"""The command-line flags saying where the runs of ``study`` and ``sweep`` go (``--scheduler``)."""

from __future__ import annotations

import argparse

from walker_mj.runner.cluster import check_address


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
    """Add ``--scheduler ADDRESS``."""
    parser.add_argument(
        "--scheduler",
        type=_address,
        metavar="ADDRESS",
        help="run on the existing Dask cluster whose scheduler is at ADDRESS (tcp://host:8786; "
        "default: a local cluster of --jobs worker processes; see docs/dask.md)",
    )
