"""The report writers' toolkit: percentages and Markdown tables, written once (JSON-ready numbers:
:func:`walker_mj.util.jsonfile.to_standard`).

Used by the settings map's report (:mod:`walker_mj.study.map_report`) and the scripts that write reports.
"""

from __future__ import annotations

from walker_mj.util.jsonfile import is_finite_number as is_real  # a finite real number, not a bool

MISSING = "—"
"""What a table shows for a missing or non-finite number."""


def pct(v, digits: int = 2, sign: bool = False) -> str:
    """``v`` (a fraction) as a percentage: ``pct(0.01234) == "1.23 %"``, ``pct(-0.01, 1, sign=True) == "-1.0 %"``;
    :data:`MISSING` for None, a non-number or a non-finite value."""
    if not is_real(v):
        return MISSING
    return f"{100 * v:+.{digits}f} %" if sign else f"{100 * v:.{digits}f} %"


def gains_text(gains: dict | None, sep: str = " ") -> str:
    """The output gains a run recorded, ``"kp 3200, kd 320"`` (``sep=" = "``: ``"kp = 3200, kd = 320"``), else
    says they were not recorded."""
    if not gains or not all(is_real(gains.get(k)) for k in ("kp", "kd")):
        return "gains not recorded in this run"
    return f"kp{sep}{gains['kp']:g}, kd{sep}{gains['kd']:g}"


def md_table(rows: list[list]) -> str:
    """A Markdown table of ``rows`` (header first); a ``|`` inside a cell is escaped so it cannot split the cell."""
    esc = lambda c: str(c).replace("|", "\\|")  # noqa: E731
    out = ["| " + " | ".join(map(esc, rows[0])) + " |", "|" + "---|" * len(rows[0])]
    out += ["| " + " | ".join(map(esc, r)) + " |" for r in rows[1:]]
    return "\n".join(out)


def md_lines(rows: list[list]) -> list[str]:
    """:func:`md_table`'s lines (for reports built as lists of lines)."""
    return md_table(rows).split("\n")
