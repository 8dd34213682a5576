"""The headline numbers of each sweep kind and their printed lines (a run counts as a success when ``ok(run)``:
``ok`` within the motor limit, ``walked`` every step at all)."""

from __future__ import annotations

import math

from walker_mj.walk.outcome import completed


def ok(r: dict) -> bool:
    """Survived: walked every step within the motor limit."""
    return r["status"] == "ok"


def walked(r: dict) -> bool:
    """Walked every step, possibly with saturating motors or off the designed orbit (any completed status)."""
    return completed(r["status"])


def largest_contiguous(pairs) -> float:
    """Largest value v such that every value <= v succeeded, of (value, success) pairs; 0 if the first fails."""
    best = 0.0
    for v, good in sorted(pairs):
        if not good:
            break
        best = v
    return best


def push_summary(runs: list[dict], success) -> dict:
    pushes = [(r["inputs"]["push"], success(r)) for r in runs]
    phases, out = sorted({p["phase"] for p, _ in pushes}), {}
    for direction, sgn in (("forward", 1.0), ("backward", -1.0)):
        side = [(p["phase"], abs(p["impulse"]), good) for p, good in pushes if math.copysign(1.0, p["impulse"]) == sgn]
        out[direction] = {f"{ph:g}": largest_contiguous((m, g) for f, m, g in side if f == ph) for ph in phases}
    return {"largest_push_survived": out, "unit": "N s"}


def slope_summary(runs: list[dict], success) -> dict:
    pairs = [(r["inputs"]["slope_deg"], success(r)) for r in runs]
    up = largest_contiguous((a, o) for a, o in pairs if a >= 0)
    down = largest_contiguous((-a, o) for a, o in pairs if a <= 0)
    return {
        "slope_range_deg": [-down, up] if any(o for a, o in pairs if a == 0) else None,
        "unit": "deg (positive uphill)",
        "n_steps": runs[0]["inputs"]["n_steps"] if runs else None,
    }


def mismatch_axes(runs: list[dict]) -> tuple[list[str], tuple[str, ...]]:
    """(the fields scaled one at a time, the map's two fields) of a mismatch sweep's runs, in the cases' order."""
    one = [r["inputs"]["plant"] for r in runs if r["inputs"].get("group") == "one"]
    grid = [r["inputs"]["plant"] for r in runs if r["inputs"].get("group") == "map"]
    return list(dict.fromkeys(k for p in one for k in p)), tuple(grid[0]) if grid else ()


def mismatch_summary(runs: list[dict], success) -> dict:
    one, alone = {}, [r for r in runs if r["inputs"].get("group") == "one"]
    fields, axes = mismatch_axes(runs)
    for f in fields:
        sel = [(r["inputs"]["plant"][f], success(r)) for r in alone if f in r["inputs"]["plant"]]
        lo = largest_contiguous((1 - s, o) for s, o in sel if s <= 1)
        hi = largest_contiguous((s - 1, o) for s, o in sel if s >= 1)
        one[f] = [round(-lo, 6), round(hi, 6)]
    grid = [r for r in runs if r["inputs"].get("group") == "map"]
    rand = [r for r in runs if r["inputs"].get("group") == "random"]
    return {
        "tolerated_relative_error": one,
        f"map_{'_'.join(axes) or 'm_torso_r'}_fraction_ok": (sum(map(success, grid)) / len(grid)) if grid else None,
        "random_all_fields_fraction_ok": (sum(map(success, rand)) / len(rand)) if rand else None,
    }


def noise_summary(runs: list[dict], success) -> dict:
    out = {}
    for channel in ("q", "dq"):
        key, sel = f"sigma_{channel}", [r for r in runs if r["inputs"]["channel"] == channel]
        levels = sorted({r["inputs"]["noise"][key] for r in sel})
        at = {s: [success(r) for r in sel if r["inputs"]["noise"][key] == s] for s in levels}
        out[f"largest_{key}_all_survived"] = largest_contiguous((s, all(v)) for s, v in at.items())
        out[f"survival_{key}"] = {f"{s:g}": sum(v) / max(1, len(v)) for s, v in at.items()}
    out["unit"] = "rad, rad/s (white, per 1 kHz control sample)"
    return out


def torque_limit_summary(runs: list[dict], success) -> dict:
    lowest = None
    for v, good in sorted(((r["inputs"]["torque_limit"], success(r)) for r in runs), reverse=True):
        if not good:
            break
        lowest = v
    return {"lowest_torque_limit_walking": lowest, "unit": "N m"}


def push_text(value: float) -> str:
    """A largest push [N s] as the table prints it: ``none`` when even the smallest push failed."""
    return "none" if value <= 0 else f"{value:.2f}"


def push_lines(summary: dict) -> list[str]:
    """Two figures per phase and direction: the largest push walked on without saturating (``ok`` runs)
    and the largest walked on at all (saturating motors too)."""
    lines = [
        "largest push walked on [N s] (none: not even the smallest), within the motor limit and at all:",
        f"{'phase':>6} {'unsaturated fwd':>16} {'bwd':>6} {'saturating too fwd':>19} {'bwd':>6}",
    ]
    sat = summary.get("walked_saturating")
    s = summary["largest_push_survived"]
    w = sat["largest_push_survived"] if sat else s
    return lines + [
        f"{ph:>6} {push_text(s['forward'][ph]):>16} {push_text(s['backward'][ph]):>6} "
        f"{push_text(w['forward'][ph]):>19} {push_text(w['backward'][ph]):>6}"
        for ph in s["forward"]
    ]


def slope_lines(summary: dict) -> list[str]:
    rng = summary["slope_range_deg"]
    text = "none" if rng is None else f"{rng[0]:+.2f} .. {rng[1]:+.2f} deg (+ uphill)"
    return [f"slope range walked for {summary['n_steps']} steps: {text}"]


def mismatch_lines(summary: dict) -> list[str]:
    lines = [f"{'field':>14} {'tolerated error':>18}"]
    for f, (lo, hi) in summary["tolerated_relative_error"].items():
        lines.append(f"{f:>14} {100 * lo:>+8.1f}% .. {100 * hi:+.1f}%")
    for key in [k for k in summary if k.startswith("map_")] + ["random_all_fields_fraction_ok"]:
        if summary[key] is not None:
            lines.append(f"{key}: {summary[key]:.2f}")
    return lines


def noise_lines(summary: dict) -> list[str]:
    return [
        f"largest angle noise with every run walking: {summary['largest_sigma_q_all_survived']:.4g} rad",
        f"largest rate noise with every run walking:  {summary['largest_sigma_dq_all_survived']:.4g} rad/s",
    ]


def torque_limit_lines(summary: dict) -> list[str]:
    v = summary["lowest_torque_limit_walking"]
    return ["lowest torque limit that walks: " + ("none in range" if v is None else f"{v:.2f} N m")]
