"""Run the validation claims on the installed engines and compare each with its committed value.

:func:`select` picks claims (the fast subset, the whole suite, or by name); :func:`run_suite` runs each
measure once, fills one row per claim and returns the JSON-ready output (stamped); :func:`table` prints it.
"""

from __future__ import annotations

import math
import time

from walker_mj.exceptions import WalkerError
from walker_mj.robot.description import THREE_LINK
from walker_mj.provenance import stamp
from walker_mj.validate.claims import ANY_ROBOT, CLAIMS_OF, Claim
from walker_mj.validate.measures import MEASURES, Skip
from walker_mj.validate.references import References


def robot_claims(robot: str = THREE_LINK) -> tuple[Claim, ...]:
    """Every claim of ``robot`` by name (:data:`~walker_mj.validate.claims.CLAIMS_OF`); WalkerError naming the
    robots that have claims."""
    if robot not in CLAIMS_OF:
        raise WalkerError(
            f"--robot {robot}: no validation claims for this robot (claims exist for {', '.join(CLAIMS_OF)})"
        )
    return CLAIMS_OF[robot]


def select(names: list[str] | None = None, full: bool = False, robot: str = THREE_LINK) -> list[Claim]:
    """The claims of ``robot`` to run: ``names`` (each a claim or measure name, in the suite's order), else every
    claim (``full``) or the fast subset.  Raises WalkerError naming an unknown name."""
    claims = robot_claims(robot)
    if not names:
        return [c for c in claims if full or c.fast]
    known = {c.name for c in claims} | {c.measure for c in claims}
    unknown = [n for n in names if n not in known]
    if unknown:
        raise WalkerError(f"unknown claim '{unknown[0]}' (see 'walker-mj validate --list')")
    return [c for c in claims if c.name in names or c.measure in names]


def _row(claim: Claim, value, error: str | None, refs: References, spread: tuple | None = None) -> dict:
    """One claim's row; ``spread``: an ensemble claim's (min, max, starts) beside its median ``value``."""
    committed, source, same = refs.lookup(claim.name, claim.engine)
    row = {k: getattr(claim, k) for k in ("name", "title", "settings", "source", "engine", "unit")}
    row |= {"measured": value, "committed": committed, "committed_in": source, "committed_same_versions": same}
    row |= {"why_tolerance": claim.why, "target": list(claim.target) if claim.target else None}
    row |= {**dict.fromkeys(("tolerance", "meets_target", "within_tolerance")), "message": error or ""}
    if spread is not None:
        row["ensemble"] = {"median": value, "min": spread[0], "max": spread[1], "starts": spread[2]}
    if error is not None:
        row["result"] = "skip" if error.startswith("skipped: ") else "fail"
        return row
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        row.update(result="fail", message="the run gave no finite figure (fell short or diverged)")
        return row
    if claim.target is not None:
        op, bound = claim.target
        row["meets_target"] = bool(abs(value) <= bound if op == "abs<=" else value <= bound)
    if committed is None:
        row["result"] = "fail" if row["meets_target"] is False else "new"
        row["message"] = "no committed value for this claim"
        return row
    row["tolerance"] = claim.tolerance(committed, None if spread is None else spread[1] - spread[0])
    row["within_tolerance"] = abs(value - committed) <= row["tolerance"]
    if spread is not None and refs.ensemble(claim.name, source) is None:
        # an older file's one start is one member of the ensemble: it must lie in the measured range
        row["within_tolerance"] = spread[0] - row["tolerance"] <= committed <= spread[1] + row["tolerance"]
        row["message"] = "the committed value is one start (a file from before the ensemble): checked in the range"
    row["result"] = "pass" if row["within_tolerance"] and row["meets_target"] is not False else "fail"
    return row


def run_suite(claims: list[Claim], reference: str | None = None, progress=None) -> dict:
    """Run ``claims`` (each measure once) and compare; ``reference``: one suite output file to compare
    every claim with instead of the committed outputs.  Returns the suite output (JSON-ready)."""
    say = progress or (lambda msg: None)
    st = stamp()
    refs = References(st, only=reference)
    t0 = time.perf_counter()
    results, errors, seconds = {}, {}, {}
    for measure in dict.fromkeys(c.measure for c in claims):
        say(f"[validate] {measure}: {MEASURES[measure].__doc__.splitlines()[0]}")
        t = time.perf_counter()
        try:
            results[measure] = MEASURES[measure]()
        except Skip as exc:
            errors[measure] = f"skipped: {exc}"
        except Exception as exc:  # noqa: BLE001 - a run that crashes is a failed claim, reported in its row
            errors[measure] = f"the run failed: {type(exc).__name__}: {exc}"
        seconds[measure] = time.perf_counter() - t
    rows = []
    for c in claims:
        figures = results.get(c.measure, {})
        value = figures.get(c.key)
        spread = None
        if c.ensemble and f"{c.key}_min" in figures:
            spread = (float(figures[f"{c.key}_min"]), float(figures[f"{c.key}_max"]), int(figures["ensemble"]))
        rows.append(_row(c, None if value is None else float(value), errors.get(c.measure), refs, spread))
    counts = {k: sum(r["result"] == k for r in rows) for k in ("pass", "fail", "new", "skip")}
    return {
        "provenance": st,
        "reference": reference,
        "summary": counts,
        "claims": rows,
        "measure_seconds": seconds,
        "wall_time": time.perf_counter() - t0,
    }


def table(doc: dict) -> str:
    """The pass/fail table of a suite output (measured, committed with its versions, tolerance, target)."""
    head = ("claim", "measured", "committed", "tolerance", "target", "result")
    lines = []
    for r in doc["claims"]:
        c = ANY_ROBOT.get(r["name"])
        spec = ".3g" if c is None else c.fmt
        fmt = lambda v, spec=spec: "-" if v is None else format(v, spec)  # noqa: E731
        unit = f" {r['unit']}" if r["unit"] not in ("", "count") else ""
        where = "" if r["committed_same_versions"] or r["committed_in"] is None else " (other version)"
        tol = "-" if r["tolerance"] is None else f"+-{r['tolerance']:.2g}"
        target = "-" if not r["target"] else ("|x| " if r["target"][0] == "abs<=" else "") + f"<= {r['target'][1]:g}"
        note = r["message"].removeprefix("skipped: ")
        result = r["result"] + (f": {note}" if note and r["result"] != "pass" else "")
        ens = r.get("ensemble")
        spread = f" (median of {ens['starts']}: {fmt(ens['min'])}..{fmt(ens['max'])})" if ens else ""
        measured = fmt(r["measured"]) + (unit if r["measured"] is not None else "") + spread
        lines.append((r["name"], measured, fmt(r["committed"]) + where, tol, target, result))
    widths = [max(len(h), *(len(x[i]) for x in lines)) if lines else len(h) for i, h in enumerate(head)]
    st = doc["provenance"]
    sources = sorted({r["committed_in"] for r in doc["claims"] if r["committed_in"]}) or ["none"]
    out = [
        f"installed: MuJoCo {st.get('mujoco')}, Drake {st.get('drake') or '-'} ({st.get('cpu')}); committed "
        f"values from {', '.join(sources)}",
        "  ".join(h.ljust(w) for h, w in zip(head, widths)),
    ]
    out += ["  ".join(x.ljust(w) for x, w in zip(line, widths)).rstrip() for line in lines]
    s = doc["summary"]
    out.append(
        f"{s['pass']} passed, {s['fail']} failed, {s['new']} without a committed value, {s['skip']} skipped "
        f"({doc['wall_time']:.0f} s)"
    )
    return "\n".join(out)
