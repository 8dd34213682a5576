"""The report writers' toolkit: percentages, JSON-ready numbers and Markdown tables, written once.

Used by the settings map's report (:mod:`walker_mj.study.map_report`) and the scripts that write reports.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

MISSING = "—"
"""What a table shows for a missing or non-finite number."""


def is_real(v) -> bool:
    """Whether ``v`` is a finite real number (not a bool)."""
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) and math.isfinite(float(v))


def pct(v, digits: int = 2, sign: bool = False) -> str:
    """``v`` (a fraction) as a percentage: ``pct(0.01234) == "1.23 %"``, ``pct(-0.01, 1, sign=True) == "-1.0 %"``;
    :data:`MISSING` for None, a non-number or a non-finite value."""
    if not is_real(v):
        return MISSING
    return f"{100 * v:+.{digits}f} %" if sign else f"{100 * v:.{digits}f} %"


def span(values, digits: int = 0) -> str:
    """The range of some fractions as percentages, ``"13-16 %"`` (one value: ``"13 %"``; none: :data:`MISSING`)."""
    vals = sorted(100 * float(v) for v in values if is_real(v))
    if not vals:
        return MISSING
    lo, hi = f"{vals[0]:.{digits}f}", f"{vals[-1]:.{digits}f}"
    return f"{lo} %" if lo == hi else f"{lo}-{hi} %"


def gains_text(gains: dict | None, sep: str = " ") -> str:
    """The output gains a run recorded, ``"kp 3200, kd 320"`` (``sep=" = "``: ``"kp = 3200, kd = 320"``), else
    says they were not recorded."""
    if not gains or not all(is_real(gains.get(k)) for k in ("kp", "kd")):
        return "gains not recorded in this run"
    return f"kp{sep}{gains['kp']:g}, kd{sep}{gains['kd']:g}"


def clean(v, drop: tuple = ()):
    """A JSON-ready copy of ``v``: numpy scalars and arrays as Python numbers and lists, non-finite floats as
    None, dict keys as strings (keys in ``drop`` left out, e.g. raw run objects)."""
    if isinstance(v, dict):
        return {str(k): clean(x, drop) for k, x in v.items() if k not in drop}
    if isinstance(v, (list, tuple, np.ndarray)):
        return [clean(x, drop) for x in list(v)]
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(float(v)) else None
    if isinstance(v, np.integer):
        return int(v)
    return v


def md_table(rows: list[list]) -> str:
    """A Markdown table of ``rows`` (header first); a ``|`` inside a cell is escaped so it cannot split the cell."""
    esc = lambda c: str(c).replace("|", "\\|")  # noqa: E731
    out = ["| " + " | ".join(map(esc, rows[0])) + " |", "|" + "---|" * len(rows[0])]
    out += ["| " + " | ".join(map(esc, r)) + " |" for r in rows[1:]]
    return "\n".join(out)


def md_lines(rows: list[list]) -> list[str]:
    """:func:`md_table`'s lines (for reports built as lists of lines)."""
    return md_table(rows).split("\n")
