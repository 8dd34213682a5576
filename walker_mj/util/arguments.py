"""Checks of a Python API call's arguments: one message naming the argument, a ValueError or TypeError."""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from typing import Any, Callable

from walker_mj.exceptions import ArgumentError, ArgumentTypeError, SimulationError


def mapping(arg: str, value, known) -> dict:
    """``value`` (None or a mapping with string keys among ``known``) as a dict; errors name ``arg``
    and suggest the close name of a misspelt key."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ArgumentTypeError(f"{arg} must be a mapping of setting names to values, got {type(value).__name__}")
    for key in value:
        if key not in known:
            close = difflib.get_close_matches(str(key), list(known), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(known)})"
            raise ArgumentError(f"{arg}: unknown setting {key!r}{hint}")
    return dict(value)


def named(arg: str, build: Callable[[], Any]):
    """``build()``, with a SimulationError it raises re-raised as an ArgumentError naming ``arg``."""
    try:
        return build()
    except SimulationError as exc:
        raise ArgumentError(f"{arg}: {exc}") from None
