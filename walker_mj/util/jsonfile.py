"""JSON in and out: input files read with one clear error line, output that is always standard JSON.

Standard JSON has no ``NaN`` or ``Infinity``: :func:`dumps_json` writes a
non-finite number as ``null`` and says why in a top-level ``"non_finite"``
object mapping the value's JSON pointer to ``"nan"``, ``"+inf"`` or ``"-inf"``.
"""

from __future__ import annotations

import json
import math
import numbers
import stat
from pathlib import Path
from typing import Any

import numpy as np

from walker_mj.exceptions import WalkerError

MAX_INT_DIGITS = 400
"""Longest integer literal accepted in an input file (anything longer is not a physical number)."""

MAX_FILE_BYTES = 16 * 2**20
"""Largest input JSON file read (16 MiB; a gait file is about 3 kB, a contact study a few hundred kB)."""

MAX_DEPTH = 64
"""Deepest nesting of arrays and objects accepted in an input file (a gait file nests 3 deep)."""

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
    depth = nesting_depth(text)
    if depth > MAX_DEPTH:
        raise error(f"{name} is nested {depth} deep (at most {MAX_DEPTH}): not an input file of this package")
    try:
        return json.loads(text, parse_int=_parse_int)
    except RecursionError:
        raise error(f"{name} is not valid JSON: nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError and over-long integers
        raise error(f"{name} is not valid JSON: {exc}") from None


def read_json(path: str | Path, what: str, error: type[WalkerError] = WalkerError) -> Any:
    """Parse the JSON file at ``path``, named ``what`` in the ``error`` raised (e.g. "gait file").

    Only a regular file (or a link to one) is read, at most :data:`MAX_FILE_BYTES` of it, so a
    FIFO, a device such as ``/dev/zero`` or a huge file is refused before any read.

    Raises:
        error: "<what> '<path>' does not exist", "... is a folder / a FIFO / a device, not a regular
            file", "... is too large", "... cannot be read: ..." or "... is not valid JSON: ...".
    """
    path = Path(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise error(f"{what} '{path}' does not exist") from None
    except OSError as exc:
        raise error(f"{what} '{path}' cannot be read: {exc.strerror or exc}") from None
    if not stat.S_ISREG(info.st_mode):
        raise error(f"{what} '{path}' is {_kind(info.st_mode)}, not a regular file")
    if info.st_size > MAX_FILE_BYTES:
        raise error(f"{what} '{path}' is too large ({info.st_size} bytes; at most {MAX_FILE_BYTES})")
    try:
        with open(path, "rb") as fh:  # a regular file: this neither blocks nor reads without end
            data = fh.read(MAX_FILE_BYTES + 1)
        if len(data) > MAX_FILE_BYTES:
            raise error(f"{what} '{path}' is too large (more than {MAX_FILE_BYTES} bytes)")
        text = data.decode("utf-8")
    except OSError as exc:
        raise error(f"{what} '{path}' cannot be read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise error(f"{what} '{path}' is not valid JSON: {exc}") from None
    return parse_json(text, f"{what} '{path}'", error)


def _kind(mode: int) -> str:
    """What a file that is not a regular file is, in words."""
    for test, words in (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return words
    return "not a plain file"


def nesting_depth(text: str) -> int:
    """The deepest nesting of ``[`` and ``{`` in JSON ``text`` (brackets inside strings not counted);
    linear in the text, without recursion."""
    codes = np.frombuffer(text.encode("utf-8", "replace"), dtype=np.uint8)
    if codes.size == 0:
        return 0
    idx = np.arange(codes.size)
    slash = codes == ord("\\")
    run = idx - np.maximum.accumulate(np.where(slash, -1, idx))  # backslashes ending at each index
    before = np.concatenate(([0], run[:-1]))
    quote = (codes == ord('"')) & (before % 2 == 0)  # a quote not escaped by an odd run of backslashes
    outside = np.cumsum(quote) % 2 == 0  # after an even number of quotes (a closing quote is inside: no bracket)
    step = (
        np.isin(codes, (ord("["), ord("{"))).astype(np.int64) - np.isin(codes, (ord("]"), ord("}"))).astype(np.int64)
    ) * outside
    return int(np.cumsum(step).max(initial=0))


def is_number(value: Any) -> bool:
    """A real number (numpy's included), not a bool and not a string: the one type rule of input files."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def is_finite_number(value: Any) -> bool:
    """:func:`is_number` and finite as a float (an integer too large for a float is not)."""
    if not is_number(value):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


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
