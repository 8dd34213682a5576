"""MuJoCo's warnings routed to Python logging, so no ``MUJOCO_LOG.TXT`` appears in the working folder.

MuJoCo's default warning handler appends to ``MUJOCO_LOG.TXT`` in the current folder and prints to stdout (where it
would corrupt JSON output).  After :func:`route_mujoco_warnings` a warning (e.g. "Nan, Inf or huge value in QACC", which
every unstable run raises once) goes to the ``walker_mj.mujoco`` logger instead: on stderr by default, configurable like
any Python logging.  Errors need nothing: the bindings already turn them into ``mujoco.FatalError``."""

from __future__ import annotations

import logging

LOGGER = logging.getLogger("walker_mj.mujoco")

_installed = False


def _warn(message: str) -> None:
    LOGGER.warning("MuJoCo warning: %s", str(message).strip())


def route_mujoco_warnings() -> None:
    """Install the handler (idempotent; call after ``import mujoco``)."""
    global _installed
    if _installed:
        return
    import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

    mujoco.set_mju_user_warning(_warn)
    _installed = True
