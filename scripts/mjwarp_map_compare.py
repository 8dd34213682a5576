"""The settings map in MJWarp against MuJoCo C's at the same points: statuses and every number's difference.

Usage (from the repository root)::

    python scripts/mjwarp_map_compare.py C_MAP.json WARP_MAP.json [--out reports/mjwarp] [--force]
    python scripts/mjwarp_map_compare.py C_MAP.json out/map_mjwarp/points.jsonl ...   # a partial MJWarp map

``C_MAP.json`` is a ``settings_map.json`` of ``walker-mj study`` (MuJoCo C), ``WARP_MAP`` one of
``walker-mj study --engine mjwarp`` with the same ``--quick``/``--steps``/``--tail``, or the journal of an unfinished
MJWarp map (``points.jsonl``: its finished points only, labelled partial with their count).  Points are matched by
gait and settings (the point's MuJoCo settings), so every C row of a point shared by several axes has its row.
Writes ``map_compare.json`` (per row: both statuses, every walk number of both maps, its difference MJWarp - C
and relative difference, the mean speed's relative difference, MJWarp's isolated impact against C's) and
``map_compare.md`` (the counts, the table, the settings, both maps' CPU, load and versions).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

from walker_mj.provenance import made_with, stamp  # noqa: E402
from walker_mj.sim.mjwarp_world import versions  # noqa: E402
from walker_mj.walk.outcome import COMPLETED  # noqa: E402
from walker_mj.study.backend import settings  # noqa: E402
from walker_mj.util.atomic import atomic_write_text  # noqa: E402

RUN_KEYS = ("engine", "n_steps", "tail", "quick", "fine", "wall_time", "cpu_seconds", "load_average", "matched")
"""The map fields copied into the comparison's header (the settings and the run's cost and load)."""

IMPACT_KEYS = ("dq_plus_error", "duration")
"""The isolated impact's numbers both engines measure (MJWarp's are the map's ``impact_mjwarp``)."""


def load_map_dict(d: dict) -> dict:
    """A map read from its ``settings_map.json`` (not partial)."""
    return d | {"partial": None}


def load_map(path: Path) -> dict:
    """A map's results and run fields; a journal (``.jsonl``) gives its finished points, ``partial`` set."""
    if path.suffix != ".jsonl":
        return load_map_dict(json.loads(path.read_text()))
    lines = [json.loads(s) for s in path.read_text().splitlines() if s.strip()]
    head, rows = lines[0], [ln["result"] for ln in lines[1:] if "i" in ln]
    first = rows[0] if rows else {}
    run = {  # a journal records no run fields: its points' own cost, summed (a batch's is shared by its worlds)
        "engine": first.get("engine"),
        "wall_time": sum(r.get("wall_time", 0.0) for r in rows),
        "cpu_seconds": sum(r.get("cpu_time", 0.0) for r in rows),
    }
    part = {"done": len(rows), "n_tasks": head.get("n_tasks"), "journal": str(path), "folder": str(path.parent)}
    return run | {"results": rows, "partial": part}


def resume_command(c_map: dict, folder: str) -> str:
    """The command that continues the MJWarp map of ``folder`` (the C map's steps and tail: the same tasks)."""
    quick = " --quick" if c_map.get("quick") else ""
    return (
        f"nice -n 19 walker-mj study{quick} --steps {c_map.get('n_steps')} --tail {c_map.get('tail')} "
        f"--engine mjwarp --device cpu --jobs 1 --out {folder} --resume"
    )


def point_key(r: dict) -> tuple:
    """A map row's gait and effective MuJoCo settings (as the map dedupes them: a point shared by several axes is
    walked once, and a journal holds it under its first axis only)."""
    st = settings(r["point"]).to_dict()
    st.pop("name", None)
    return r["gait"], json.dumps(st, sort_keys=True)


def numbers(d: dict) -> dict:
    return {k: v for k, v in d.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def rel(w: float, c: float) -> float | None:
    return w / c - 1.0 if c and math.isfinite(c) and math.isfinite(w) else None


def speed_rel(cw: dict, ww: dict) -> float | None:
    """The mean speed's relative difference: speed = step length / period, both step lengths as relative errors
    against the same designed step."""
    try:
        return (1 + ww["step_length_rel_error"]) / (1 + cw["step_length_rel_error"]) * cw["period"] / ww["period"] - 1
    except (KeyError, TypeError, ZeroDivisionError):
        return None


def row(c: dict, w: dict) -> dict:
    cw, ww = c.get("walk", {}), w.get("walk", {})
    nc, nw = numbers(cw), numbers(ww)
    diffs = {
        k: {"mujoco": nc[k], "mjwarp": nw[k], "diff": nw[k] - nc[k], "rel": rel(nw[k], nc[k])}
        for k in sorted(nc.keys() & nw.keys())
    }
    ci, wi = c.get("impact", {}), w.get("impact_mjwarp", {})
    impact = {k: {"mujoco": ci[k], "mjwarp": wi[k], "diff": wi[k] - ci[k]} for k in IMPACT_KEYS if k in ci and k in wi}
    sc, sw = cw.get("status", cw.get("error", "error")), ww.get("status", ww.get("error", "error"))
    return {
        "gait": c["gait"],
        "axis": c["axis"],
        "value": c["value"],
        "status_mujoco": sc,
        "status_mjwarp": sw,
        "same_status": sc == sw,
        "messages": {"mujoco": cw.get("message", ""), "mjwarp": ww.get("message", "")},
        "speed_rel": speed_rel(cw, ww),
        "walk": diffs,
        "impact": impact,
    }


def largest(rows: list[dict], key: str, field: str = "rel") -> float | None:
    """The largest |difference| of a walk number over the rows where both walks completed."""
    vals = [abs(r["walk"][key][field]) for r in rows if key in r["walk"] and r["walk"][key][field] is not None]
    return max(vals) if vals else None


def compare(c_map: dict, w_map: dict) -> dict:
    """Every C row whose point the MJWarp map holds: statuses and every number's difference."""
    w_rows = {point_key(r): r for r in w_map["results"]}
    matched = [c for c in c_map["results"] if point_key(c) in w_rows]
    rows = [row(c, w_rows[point_key(c)]) for c in matched]
    both = [r for r in rows if r["status_mujoco"] in COMPLETED and r["status_mjwarp"] in COMPLETED]
    return {
        "rows": len(rows),
        "c_rows": len(c_map["results"]),
        "distinct_points": len({point_key(c) for c in matched}),
        "same_status": sum(r["same_status"] for r in rows),
        "different_status": [
            f"{r['axis']} {r['value']}: {r['status_mujoco']} / {r['status_mjwarp']}"
            for r in rows
            if not r["same_status"]
        ],
        "largest": {
            "period_rel": largest(both, "period"),
            "speed_rel": max((abs(r["speed_rel"]) for r in both if r["speed_rel"] is not None), default=None),
            "dq1_minus_rel": largest(both, "dq1_minus"),
            "stance_off_time_mean_diff": largest(rows, "stance_off_time_mean", "diff"),
            "bounce_steps_diff": largest(rows, "bounce_steps", "diff"),
            "slip_mean_diff": largest(both, "slip_mean", "diff"),
            "impact_duration_mean_diff": largest(both, "impact_duration_mean", "diff"),
        },
        "partial": w_map.get("partial"),
        "resume": resume_command(c_map, w_map["partial"]["folder"]) if w_map.get("partial") else None,
        "mujoco_map": {k: c_map.get(k) for k in RUN_KEYS} | {"provenance": c_map.get("provenance")},
        "mjwarp_map": {k: w_map.get(k) for k in RUN_KEYS} | {"provenance": w_map.get("provenance")},
        "provenance": stamp() | versions(),
        "rows_detail": rows,
    }


def pct(v) -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{100 * v:+.3f} %"


def num(v, fmt: str = ".3g") -> str:
    return "n/a" if v is None or not math.isfinite(v) else format(v, fmt)


def run_line(name: str, m: dict) -> str:
    pv = m.get("provenance") or {}
    load = m.get("load_average") or [math.nan, math.nan]
    if m.get("n_steps") is None:  # a journal: the finished points, no run fields yet
        return (
            f"- {name}: engine {m.get('engine')}, an unfinished map's journal (its tasks: the C map's steps and tail); "
            f"its finished batches took {num(m.get('wall_time'), '.0f')} s wall, {num(m.get('cpu_seconds'), '.0f')} s "
            "CPU (the journal records no load or versions: this checkout's are in the header)"
        )
    return (
        f"- {name}: engine {m.get('engine')}, {m.get('n_steps')} steps, tail {m.get('tail')}, quick {m.get('quick')}; "
        f"wall {num(m.get('wall_time'), '.0f')} s, CPU {num(m.get('cpu_seconds'), '.0f')} s, load average "
        f"{num(load[0], '.1f')} at start, {num(load[1], '.1f')} at end (2 cores shared by other sessions); "
        f"{made_with(pv) if pv else 'no provenance recorded'}"
    )


def report(d: dict) -> str:
    part = d["partial"]
    title = "# The settings map in MJWarp against MuJoCo C's, point by point"
    scope = f"{d['rows']} of MuJoCo C's {d['c_rows']} rows ({d['distinct_points']} distinct points)"
    if part:
        title += f" (PARTIAL: {part['done']} of {part['n_tasks']} MJWarp points done)"
    lg = d["largest"]
    pv = d["provenance"]
    lines = [
        title,
        "",
        f"Generated by `scripts/mjwarp_map_compare.py` ({made_with(pv)} mujoco_warp {pv.get('mujoco_warp')}, warp "
        f"{pv.get('warp')}; MJWarp on the CPU, no GPU lent).",
        "",
        f"**Statuses: {d['same_status']} equal, {d['rows'] - d['same_status']} different** over {scope}"
        + (f": {'; '.join(d['different_status'])}." if d["different_status"] else "."),
        "",
        "Largest differences MJWarp - MuJoCo C over the rows where both walks completed: "
        f"period {pct(lg['period_rel'])}, mean speed {pct(lg['speed_rel'])}, dq1- {pct(lg['dq1_minus_rel'])} "
        f"(relative, absolute values); stance foot's air time per step {num(lg['stance_off_time_mean_diff'])} s and "
        f"bouncing steps {num(lg['bounce_steps_diff'])} (all rows); mean slip {num(lg['slip_mean_diff'])} m; impact "
        f"duration {num(lg['impact_duration_mean_diff'])} s.",
        "",
        *(
            [f"The MJWarp map is unfinished (its journal `{part['journal']}`): `{d['resume']}` continues it.", ""]
            if part
            else []
        ),
        "The maps (settings: the quick map's axes about the matched contact, the same in both engines):",
        "",
        run_line("MuJoCo C", d["mujoco_map"]),
        run_line("MJWarp", d["mjwarp_map"]),
        f"- matched: {d['mujoco_map'].get('matched')}",
        "",
        "| gait | axis | value | status C / MJWarp | period C [s] | period | speed | dq1- | air time [ms] | "
        "bouncing steps C / MJWarp | slip [mm] | impact dq+ error C / MJWarp |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in d["rows_detail"]:
        w, im = r["walk"], r["impact"]
        g = lambda k, f="rel": w[k][f] if k in w else None  # noqa: E731
        both = lambda k: f"{num(w[k]['mujoco'])} / {num(w[k]['mjwarp'])}" if k in w else "n/a"  # noqa: E731
        air, slip = g("stance_off_time_mean", "diff"), g("slip_mean", "diff")
        dqp = im.get("dq_plus_error")
        lines.append(
            f"| {r['gait']} | {r['axis']} | {r['value']} | {r['status_mujoco']} / {r['status_mjwarp']} | "
            f"{num(w['period']['mujoco'], '.4f') if 'period' in w else 'n/a'} | {pct(g('period'))} | "
            f"{pct(r['speed_rel'])} | {pct(g('dq1_minus'))} | {num(None if air is None else 1e3 * air, '+.3f')} | "
            f"{both('bounce_steps')} | {num(None if slip is None else 1e3 * slip, '+.3f')} | "
            f"{num(dqp['mujoco']) + ' / ' + num(dqp['mjwarp']) if dqp else 'n/a'} |"
        )
    lines += [
        "",
        "Columns: MJWarp - MuJoCo C, relative for the period, the mean speed (step length / period) and dq1- (the tail's"
        " means), absolute for the stance foot's air time per step and its mean slip; the isolated impact is each"
        " engine's own (MJWarp's is the map's `impact_mjwarp`). Every walk number of both maps, its difference and"
        " relative difference per row are in `map_compare.json`.",
        "",
    ]
    return "\n".join(lines)


def check_same_run(c_map: dict, w_map: dict) -> str:
    """'' when the two maps were walked at the same steps and tail (a journal records neither), else why not."""
    for k in ("n_steps", "tail", "quick", "fine"):
        if w_map.get(k) is not None and w_map.get(k) != c_map.get(k):
            return f"the maps differ in {k}: {c_map.get(k)} (C) and {w_map.get(k)} (MJWarp)"
    if c_map.get("engine", "mujoco") != "mujoco" or (w_map.get("engine") not in (None, "mjwarp")):
        return f"expected a MuJoCo C map and an MJWarp map, got {c_map.get('engine')} and {w_map.get('engine')}"
    return ""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("c_map", help="MuJoCo C's settings_map.json")
    ap.add_argument("warp_map", help="MJWarp's settings_map.json, or its journal points.jsonl (a partial map)")
    ap.add_argument("--out", default="reports/mjwarp", help="folder of map_compare.md and .json")
    ap.add_argument("--force", action="store_true", help="overwrite an existing map_compare.md / .json")
    args = ap.parse_args(argv)
    out = Path(args.out)
    try:
        c_map, w_map = load_map(Path(args.c_map)), load_map(Path(args.warp_map))
        why = check_same_run(c_map, w_map)
    except (OSError, ValueError, KeyError, IndexError) as exc:
        why = f"cannot read the maps: {type(exc).__name__}: {exc}"
    if why:
        print(f"mjwarp_map_compare: error: {why}", file=sys.stderr)
        return 2
    names = [out / "map_compare.json", out / "map_compare.md"]
    if not args.force and any(p.exists() for p in names):
        print(f"mjwarp_map_compare: error: '{out}/map_compare.*' exist (--force to overwrite)", file=sys.stderr)
        return 2
    d = compare(c_map, w_map)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(names[0], json.dumps(d, indent=1, allow_nan=True) + "\n", force=True)
    atomic_write_text(names[1], report(d), force=True)
    print(f"wrote {names[1]}: {d['same_status']} of {d['rows']} rows with the same status")
    return 0


if __name__ == "__main__":
    sys.exit(main())
