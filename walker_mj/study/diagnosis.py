"""The map's diagnosis in mechanical terms: sentences built from the measured numbers of each axis.

Each function reads one axis of a finished map (see :func:`walker_mj.study.settings_map.run_map`) and says which
mechanism carries the error, quoting the measured figures: the impact's duration and the angular momentum about the
contact point (the rigid impact conserves it; gravity's moment over a finite impact does not), the rebound, the loaded
foot's sink, the time the stance foot spends off the floor, the rolling of a round foot, the friction the gait needs
against the one it has.
"""

from __future__ import annotations

import math

import numpy as np

from walker_mj.study.grid import gait_label
from walker_mj.study.measure import THREE_LINK, map_gait
from walker_mj.study.settings_map import figure, rows_of


def _slope(xs, ys) -> float:
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    ok = np.isfinite(xs) & np.isfinite(ys) & (xs > 0) & (ys > 0)
    return float(np.polyfit(np.log10(xs[ok]), np.log10(ys[ok]), 1)[0]) if ok.sum() >= 2 else math.nan


def _irregular(mp, axis, scale=1.0, unit="") -> str:
    """One sentence per gait naming the values where the walk is not a regular repeating gait."""
    bad = [r for r in rows_of(mp, axis) if not r.get("walk", {}).get("regular")]
    if not bad:
        return "Every walk on this axis is regular (per-step period spread <= 0.5 %)."
    parts = []
    for g in mp["gaits"]:
        rs = [r for r in bad if r["gait"] == g]
        if not rs:
            continue
        ended = [
            f"{r['value'] * scale:g}{unit} ({r['walk'].get('status')} at step {r['walk'].get('steps')})"
            for r in rs
            if not r.get("walk", {}).get("walked")
        ]
        irr = [r for r in rs if r.get("walk", {}).get("walked")]
        txt = f"{gait_label(mp, g)}: "
        if irr:
            sp = [100 * figure(r, "walk", "period_spread") for r in irr]
            off = [1e3 * figure(r, "walk", "stance_off_time_mean") for r in irr]
            bn = [100 * figure(r, "walk", "bounce_steps") for r in irr]
            vals = ", ".join(f"{r['value'] * scale:g}" for r in irr)
            if np.nanmax(off) < 1.0 and np.nanmax(bn) == 0.0:
                how = "the stance foot stays on the floor and no impact bounces"
            else:
                how = (
                    f"stance foot off the floor {_span(off, '.0f')} ms per step, bounces on "
                    f"{_span(bn, '.0f')} % of steps"
                )
            txt += f"irregular at {vals}{unit} (spread {_span(sp)} %, {how})"
        if ended:
            txt += ("; " if irr else "") + "ended " + ", ".join(ended)
        parts.append(txt)
    return "Not a regular walk: " + "; ".join(parts) + "."


def _span(vals, fmt: str = ".1f") -> str:
    """'a-b' of finite values, or 'a' when they agree at the shown precision."""
    v = [x for x in vals if isinstance(x, (int, float)) and math.isfinite(x)]
    if not v:
        return "—"
    lo, hi = format(min(v), fmt), format(max(v), fmt)
    return lo if lo == hi else f"{lo}-{hi}"


def _fit_range(mp, axis, key) -> str:
    sl = [f.get(key, {}).get("slope") for f in mp["fits"].get(axis, {}).values()]
    sl = [x for x in sl if isinstance(x, (int, float)) and math.isfinite(x)]
    return f"{min(sl):.2f} to {max(sl):.2f}" if sl else "—"


def _gravity_verdict(r) -> str:
    """Whether gravity's moment over the impact explains MuJoCo's loss of angular momentum at ``r``."""
    dev, dev_g = 1.0 - figure(r, "impact", "ratio_mujoco"), 1.0 - figure(r, "impact", "ratio_gravity")
    if not (math.isfinite(dev) and math.isfinite(dev_g)) or abs(dev) < 1e-3:
        return ": the angular momentum is kept to 0.1 %"
    if abs(dev - dev_g) <= 0.3 * abs(dev):
        return (
            ": the angular momentum MuJoCo loses is gravity's moment acting on the passive robot during a finite impact"
        )
    return f": gravity's moment explains only {100 * dev_g / dev:.0f} % of the loss"


def timeconst(mp, name: str) -> str:
    """Contact time constant: impact duration, angular momentum, rebound, sink."""
    g = mp["gaits"][0]
    rows = [r for r in rows_of(mp, name, g) if "duration" in r.get("impact", {})]
    if len(rows) < 2:
        return "Too few impacts measured."
    lo, hi = rows[0], rows[-1]
    tcs = [r["effective"]["timeconst_effective"] for r in rows]
    T = [figure(r, "impact", "duration") for r in rows]
    dr = lo["effective"]["dampratio"]
    out = [
        f"({gait_label(mp, g)} unless named.) The impact lasts {1e3 * T[0]:.1f} ms at tc {1e3 * tcs[0]:g} ms "
        f"and {1e3 * T[-1]:.1f} ms at {1e3 * tcs[-1]:g} ms (duration ~ tc^{_slope(tcs, T):.2f}); the ideal impact "
        f"is instantaneous. The rigid impact conserves the angular momentum about the contact point "
        f"(L+/L- = {figure(lo, 'impact', 'ratio_ideal'):.6f} in the ideal model). MuJoCo gives "
        f"{figure(lo, 'impact', 'ratio_mujoco'):.4f} at {1e3 * tcs[0]:g} ms and {figure(hi, 'impact', 'ratio_mujoco'):.4f} "
        f"at {1e3 * tcs[-1]:g} ms, while gravity's moment about the contact point over the impact's duration "
        f"alone, 1 - m g x_com T / L-, gives {figure(lo, 'impact', 'ratio_gravity'):.4f} and "
        f"{figure(hi, 'impact', 'ratio_gravity'):.4f}" + _gravity_verdict(hi) + "."
    ]
    rest = [figure(r, "impact", "restitution") for r in rows]
    dq = [figure(r, "impact", "dq_plus_error") for r in rows]
    if dr <= 1.5:
        out.append(
            f"At dampratio {dr:g} the contact is a critically damped spring that throws the foot back: it "
            f"leaves with {min(rest):.2f} to {max(rest):.2f} of its approach speed (bounce up to "
            f"{1e3 * max(figure(r, 'impact', 'bounce_height') for r in rows):.2f} mm), whatever the stiffness, so "
            f"the dq+ error does not vanish as tc shrinks ({100 * dq[0]:.1f} % at {1e3 * tcs[0]:g} ms, "
            f"{100 * min(dq):.1f} % at best): the rigid map is perfectly inelastic."
        )
    else:
        out.append(
            f"At dampratio {dr:g} the over-damped contact never rebounds (restitution {max(rest):.3f}) and "
            f"the dq+ error shrinks with tc, from {100 * dq[-1]:.1f} % to {100 * dq[0]:.1f} % (fitted slopes "
            f"{_fit_range(mp, name, 'dq_plus_error')} over the gaits: about proportional to the impact's "
            f"duration)."
        )
    sinks = [figure(r, "walk", "stance_sink") for r in rows_of(mp, name)]
    if any(math.isfinite(x) for x in sinks):
        out.append(
            f"MuJoCo's contact stiffness scales as 1/(tc dampratio)^2: the loaded stance foot sinks up to "
            f"{1e3 * np.nanmax(sinks):.2f} mm over the walks that ran, a shorter leg on a softer floor."
        )
    scuffs = sorted({r["value"] for r in rows_of(mp, name) if r.get("walk", {}).get("status") == "scuffed"})
    if scuffs:
        sc = ", ".join(f"{1e3 * x:g}" for x in scuffs)
        why = (
            ": with the stance foot sunk into the soft floor the unarmed swing foot passes more than 5 mm "
            "below the floor level"
            if dr > 1.5
            else " (the unarmed swing foot more than 5 mm below the floor)"
        )
        out.append(f"At tc {sc} ms some walks end `scuffed`{why}.")
    return " ".join(out + [_irregular(mp, name, 1e3, " ms")])


def timestep(mp, name: str) -> str:
    """Timestep: the clamp, touchdown quantisation and discretisation."""
    g = mp["gaits"][0]
    rows = rows_of(mp, name, g)
    cl = [r for r in rows if r.get("effective", {}).get("clamped")]
    out = [f"({gait_label(mp, g)} unless named.)"]
    if cl:
        tcs = ", ".join(f"{1e3 * r['effective']['timeconst_effective']:g}" for r in cl)
        out.append(
            f"From timestep {1e3 * cl[0]['value']:g} ms on, MuJoCo silently raises the contact's time constant "
            f"to 2 timesteps ({tcs} ms): the errors there are those of a softer contact (compare the "
            f"time-constant axis at dampratio 6), not of the integration; the impact dq+ error grows from "
            f"{100 * figure(rows[0], 'impact', 'dq_plus_error'):.1f} % to "
            f"{100 * figure(rows[-1], 'impact', 'dq_plus_error'):.1f} %."
        )
    free = [r for r in rows if not r.get("effective", {}).get("clamped")]
    if len(free) >= 2:
        pe = ", ".join(f"{100 * figure(r, 'walk', 'period_rel_error'):+.2f}" for r in free)
        dts = ", ".join(f"{1e3 * r['value']:g}" for r in free)
        tc = free[0]["effective"]["timeconst_effective"]
        out.append(
            f"Where the contact is not clamped the period error is {pe} % at {dts} ms: it converges to the "
            f"error of the {1e3 * tc:g} ms contact itself, not to zero (the floor is the contact, not the "
            f"integrator). The first contact is detected at the end of a step, with up to |v_z| dt of "
            f"penetration, and the {1e3 * tc:g} ms transient is resolved by {tc / free[-1]['value']:.0f} to "
            f"{tc / free[0]['value']:.0f} steps."
        )
    return " ".join(out + [_irregular(mp, name, 1e3, " ms")])


def foot_radius(mp, name: str) -> str:
    """Foot radius: the rolling foot."""
    out = []
    for g in mp["gaits"]:
        f = mp["fits"].get(name, {}).get(g, {}).get("period_rel_error", {})
        rows = rows_of(mp, name, g)
        if f.get("coef") and rows:
            per_mm = (figure(rows[-1], "walk", "period_rel_error") - f["floor"]) / (1e3 * rows[-1]["value"])
            out.append(f"{gait_label(mp, g)}: {100 * per_mm:+.2f} % of period per mm (slope {f['slope']:.2f})")
    g = mp["gaits"][0]
    rows = [r for r in rows_of(mp, name, g) if "dq_plus_error" in r.get("impact", {})]
    text = (
        "A sphere rolls: its contact point moves forward by rho per radian of leg rotation and the hip rides "
        "on rho + (r - rho) cos(phi) instead of r cos(phi), a curved foot the point-foot model does not have. "
        "The period error grows linearly with the radius (" + "; ".join(out) + ")."
    )
    if rows:
        sl = [figure(r, "walk", "step_length_rel_error") for r in rows]
        text += (
            f" The step length changes by {100 * sl[0]:+.2f} % to {100 * sl[-1]:+.2f} % and the impact is "
            f"nearly unchanged (dq+ error {100 * figure(rows[0], 'impact', 'dq_plus_error'):.1f} % at "
            f"{1e3 * rows[0]['value']:g} mm, {100 * figure(rows[-1], 'impact', 'dq_plus_error'):.1f} % at "
            f"{1e3 * rows[-1]['value']:g} mm): the radius acts on the stance phase, not on the impact."
        )
    return text + " " + _irregular(mp, name, 1e3, " mm")


def friction(mp, name: str) -> str:
    """Friction and cone: required against available friction; loss of stance contact."""
    robot = mp.get("robot") or {"robot": THREE_LINK}  # maps written before the robot was recorded: the seed's
    ratios = {g: map_gait(g, **robot).reference().friction_ratio for g in mp["gaits"]}
    need = {g: math.nan if r is None else float(r) for g, r in ratios.items()}
    needs = ", ".join(f"{need[g]:.2f} ({gait_label(mp, g)})" for g in mp["gaits"])
    text = [f"The gaits need a friction ratio |F_t|/F_n of at most {needs} in single support."]
    for g in mp["gaits"]:
        bad = [r for r in rows_of(mp, name, g) if not r.get("walk", {}).get("regular")]
        if not bad:
            text.append(f"{gait_label(mp, g)}: regular at every friction of the axis.")
            continue
        mus = ", ".join(f"{r['value']:g}" for r in bad)
        fl = [figure(r, "walk", "stance_off_time_mean") for r in bad]
        enough = [r for r in bad if r["value"] >= 2.0 * need[g]]
        en = ", ".join(f"{r['value']:g}" for r in enough)
        why = f"not a shortage of friction (at {en} the floor offers at least twice the need): " if enough else ""
        sp = [100 * figure(r, "walk", "period_spread") for r in bad]
        if np.nanmax(fl) < 1e-3:
            how = (
                f"the stance foot stays on the floor (period spread {_span(sp)} %): the walk wanders without "
                f"losing contact"
            )
        else:
            how = (
                f"the stance foot is off the floor {_span([1e3 * x for x in fl], '.0f')} ms per step, and while "
                f"it is free the pinned-foot control law acts on the wrong model"
            )
        text.append(f"{gait_label(mp, g)}: not a regular walk at friction {mus}; {why}{how}.")
    return " ".join(text)


DIAGNOSES = (("timeconst", timeconst), ("timestep", timestep), ("foot_radius", foot_radius), ("friction", friction))
"""(axis name prefix, its diagnosis) of each kind of axis of the map."""


def diagnose(mp: dict) -> dict:
    """Diagnosis text per axis name."""
    out = {}
    for n in (a["name"] for a in mp["axes"]):
        text = next((f for prefix, f in DIAGNOSES if n.startswith(prefix)), None)
        try:
            if text is not None:
                out[n] = text(mp, n)
        except (KeyError, ValueError, IndexError, StopIteration) as exc:  # a partial map: say so
            out[n] = f"(no diagnosis: {type(exc).__name__}: {exc})"
    return out
