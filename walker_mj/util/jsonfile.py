"""JSON in and out: input files read with one clear error line, output that is always standard JSON.

Standard JSON has no ``NaN`` or ``Infinity``: :func:`dumps_json` writes a
non-finite number as ``null`` and says why in a top-level ``"non_finite"``
object mapping the value's JSON pointer to ``"nan"``, ``"+inf"`` or ``"-inf"``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from walker_mj.exceptions import WalkerError

MAX_INT_DIGITS = 400
"""Longest integer literal accepted in an input file (anything longer is not a physical number)."""

NON_FINITE_KEY = "non_finite"
"""Top-level key of :func:`dumps_json` output naming the values written as null."""


def _parse_int(text: str) -> int:
    if len(text.lstrip("-")) > MAX_INT_DIGITS:
        raise ValueError(f"an integer has {len(text.lstrip('-'))} digits (at most {MAX_INT_DIGITS})")
    return int(text)


def parse_json(text: str, name: str, error: type[WalkerError] = WalkerError) -> Any:
    """Parse JSON ``text``; ``name`` says in the message what it is (e.g. "gait file 'g.json'").

    Raises:
        error: "<name> is not valid JSON: ..." (also for absurdly long integers and nesting
            too deep to parse).
    """
    try:
        return json.loads(text, parse_int=_parse_int)
    except RecursionError:
        raise error(f"{name} is not valid JSON: nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError and over-long integers
        raise error(f"{name} is not valid JSON: {exc}") from None


def read_json(path: str | Path, what: str, error: type[WalkerError] = WalkerError) -> Any:
    """Parse the JSON file at ``path``.

    Args:
        path: The file.
        what: How the message names it (e.g. "gait file").
        error: The exception class to raise.

    Raises:
        error: "<what> '<path>' does not exist", "... cannot be read: ..." or "... is not valid JSON: ...".
    """
    path = Path(path)
    if path.is_dir():
        raise error(f"{what} '{path}' is a folder, not a file")
    if not path.is_file():
        raise error(f"{what} '{path}' does not exist")
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise error(f"{what} '{path}' cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise error(f"{what} '{path}' is not valid JSON: {exc}") from None
    return parse_json(text, f"{what} '{path}'", error)


def to_standard(obj: Any, pointer: str = "", non_finite: dict[str, str] | None = None) -> Any:
    """``obj`` with numpy scalars and arrays as plain Python values and non-finite floats as None.

    Each replaced value is recorded in ``non_finite`` under its JSON pointer (RFC 6901).
    """
    if non_finite is None:
        non_finite = {}
    if isinstance(obj, dict):
        return {str(k): to_standard(v, f"{pointer}/{_escape(str(k))}", non_finite) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        items = obj.tolist() if isinstance(obj, np.ndarray) else obj
        return [to_standard(v, f"{pointer}/{i}", non_finite) for i, v in enumerate(items)]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        value = float(obj)
        if math.isfinite(value):
            return value
        non_finite[pointer or "/"] = "nan" if math.isnan(value) else ("+inf" if value > 0 else "-inf")
        return None
    return obj


def _escape(key: str) -> str:
    return key.replace("~", "~0").replace("/", "~1")


def dumps_json(obj: Any, **kwargs: Any) -> str:
    """Standard JSON text of ``obj`` (``json.dumps`` keyword arguments pass through).

    Non-finite numbers become ``null``; when ``obj`` is a dict, a top-level
    ``"non_finite"`` object lists them (pointer -> ``"nan"`` / ``"+inf"`` / ``"-inf"``).
    """
    non_finite: dict[str, str] = {}
    clean = to_standard(obj, "", non_finite)
    if non_finite and isinstance(clean, dict):
        clean = {**clean, NON_FINITE_KEY: non_finite}
    return json.dumps(clean, allow_nan=False, **kwargs)
