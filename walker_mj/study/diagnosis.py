"""The map's diagnosis in mechanical terms: sentences built from the measured numbers of each axis.

Each function reads one axis of a finished map (see :func:`walker_mj.study.settings_map.run_map`)
and says which mechanism carries the error, quoting the measured figures: the impact's
duration and the angular momentum about the contact point (the rigid impact conserves it;
gravity's moment over a finite impact does not), the rebound, the loaded foot's sink, the
time the stance foot spends off the floor, the rolling of a round foot, the friction the
gait needs against the one it has.
"""

from __future__ import annotations

import math

import numpy as np

from walker_mj.study.grid import GAIT_LABELS


def _rows(mp, axis, gait=None):
    return sorted((r for r in mp["results"] if r["axis"] == axis and (gait is None or r["gait"] == gait)),
                  key=lambda r: (r["gait"], r["value"]))


def _v(r, sec, key):
    v = r.get(sec, {}).get(key)
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else math.nan


def _slope(xs, ys) -> float:
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    ok = np.isfinite(xs) & np.isfinite(ys) & (xs > 0) & (ys > 0)
    return float(np.polyfit(np.log10(xs[ok]), np.log10(ys[ok]), 1)[0]) if ok.sum() >= 2 else math.nan


def _irregular(mp, axis, scale=1.0, unit="") -> str:
    bad = [r for r in _rows(mp, axis) if not r.get("walk", {}).get("regular")]
    if not bad:
        return "Every walk on this axis is regular (per-step period spread < 0.5 %)."
    items = []
    for r in bad:
        w = r.get("walk", {})
        what = (f"{w.get('status')} at step {w.get('steps')}" if not w.get("walked")
                else f"irregular, spread {100 * _v(r, 'walk', 'period_spread'):.1f} %, "
                     f"stance foot off the floor {1e3 * _v(r, 'walk', 'flight_per_step'):.0f} ms/step")
        items.append(f"{GAIT_LABELS.get(r['gait'], r['gait'])} at {r['value'] * scale:g}{unit} ({what})")
    return "Not the designed orbit: " + "; ".join(items) + "."


def _gait0(mp):
    return mp["gaits"][0]


def timeconst(mp, name: str) -> str:
    """Contact time constant: impact duration, angular momentum, rebound, sink."""
    g = _gait0(mp)
    rows = [r for r in _rows(mp, name, g) if "duration" in r.get("impact", {})]
    if len(rows) < 2:
        return "Too few impacts measured."
    lo, hi = rows[0], rows[-1]
    tcs = [r["effective"]["timeconst_effective"] for r in rows]
    T = [_v(r, "impact", "duration") for r in rows]
    dr = lo["effective"]["dampratio"]
    out = [f"({GAIT_LABELS.get(g, g)}.) The impact lasts {1e3 * T[0]:.1f} ms at tc {1e3 * tcs[0]:g} ms and "
           f"{1e3 * T[-1]:.1f} ms at {1e3 * tcs[-1]:g} ms (duration ~ tc^{_slope(tcs, T):.2f}); the ideal impact "
           f"is instantaneous. The rigid impact conserves the angular momentum about the contact point "
           f"(L+/L- = {_v(lo, 'impact', 'ratio_ideal'):.6f} in the ideal model); MuJoCo gives "
           f"{_v(lo, 'impact', 'ratio_mujoco'):.4f} at {1e3 * tcs[0]:g} ms and {_v(hi, 'impact', 'ratio_mujoco'):.4f}"
           f" at {1e3 * tcs[-1]:g} ms, of which gravity's moment about the contact point over the impact's duration "
           f"alone, 1 - m g x_com T / L-, accounts for {_v(lo, 'impact', 'ratio_gravity'):.4f} and "
           f"{_v(hi, 'impact', 'ratio_gravity'):.4f}: the dq+ error ({100 * _v(lo, 'impact', 'dq_plus_error'):.1f} % "
           f"to {100 * _v(hi, 'impact', 'dq_plus_error'):.1f} %) is the passive robot falling during a finite "
           f"impact."]
    rest = [_v(r, "impact", "restitution") for r in rows]
    if dr <= 1.5:
        out.append(f"At dampratio {dr:g} the contact is a critically damped spring: the foot is released with "
                   f"{max(rest):.2f} of its approach speed at most (bounce up to "
                   f"{1e3 * max(_v(r, 'impact', 'bounce_height') for r in rows):.2f} mm).")
    else:
        out.append(f"At dampratio {dr:g} the over-damped contact never rebounds (restitution {max(rest):.3f}).")
    sinks = [_v(r, "walk", "stance_sink") for r in _rows(mp, name, g)]
    if any(math.isfinite(s) for s in sinks):
        out.append(f"MuJoCo's contact stiffness scales as 1/(tc dampratio)^2: the loaded stance foot sinks "
                   f"{1e3 * np.nanmin(sinks):.2f} to {1e3 * np.nanmax(sinks):.2f} mm, a shorter leg on a softer floor.")
    out.append(_irregular(mp, name, 1e3, " ms"))
    return " ".join(out)


def timestep(mp, name: str) -> str:
    """Timestep: the clamp, touchdown quantisation and discretisation."""
    g = _gait0(mp)
    rows = _rows(mp, name, g)
    cl = [r for r in rows if r.get("effective", {}).get("clamped")]
    out = []
    if cl:
        tcs = ", ".join(f"{1e3 * r['effective']['timeconst_effective']:g}" for r in cl)
        out.append(f"From timestep {1e3 * cl[0]['value']:g} ms on, MuJoCo silently raises the contact's time constant "
                   f"to 2 timesteps ({tcs} ms): "
                   f"the errors there are those of a softer contact (see the time-constant axis), not of the "
                   f"integration.")
    free = [r for r in rows if not r.get("effective", {}).get("clamped")]
    if len(free) >= 2:
        pe = ", ".join(f"{100 * _v(r, 'walk', 'period_rel_error'):+.2f}" for r in free)
        dts = ", ".join(f"{1e3 * r['value']:g}" for r in free)
        out.append(f"Where the contact is not clamped, the period error runs {pe} % "
                   f"at {dts} ms; MuJoCo detects the touchdown at the end "
                   f"of a step, so the first contact starts with up to |v_z| dt of penetration, and the contact's "
                   f"{1e3 * free[0]['effective']['timeconst_effective']:g} ms transient is resolved by "
                   f"{free[0]['effective']['timeconst_effective'] / free[-1]['value']:.1f} to "
                   f"{free[0]['effective']['timeconst_effective'] / free[0]['value']:.0f} steps.")
    out.append(_irregular(mp, name, 1e3, " ms"))
    return " ".join(out)


def foot_radius(mp, name: str) -> str:
    """Foot radius: the rolling foot."""
    out = []
    for g in mp["gaits"]:
        f = mp["fits"].get(name, {}).get(g, {}).get("period_rel_error", {})
        rows = _rows(mp, name, g)
        if f.get("coef") and rows:
            per_mm = (_v(rows[-1], "walk", "period_rel_error") - f["floor"]) / (1e3 * rows[-1]["value"])
            out.append(f"{GAIT_LABELS.get(g, g)}: {100 * per_mm:+.2f} % of period per mm (slope {f['slope']:.2f})")
    g = _gait0(mp)
    rows = [r for r in _rows(mp, name, g) if "dq_plus_error" in r.get("impact", {})]
    text = ("A sphere rolls: its contact point moves forward by rho per radian of leg rotation and the hip rides "
            "on rho + (r - rho) cos(phi) instead of r cos(phi), a curved foot the point-foot model does not have. "
            "The period error grows linearly with the radius (" + "; ".join(out) + ").")
    if rows:
        sl = [_v(r, "walk", "step_length_rel_error") for r in rows]
        text += (f" The step length changes by {100 * sl[0]:+.2f} % to {100 * sl[-1]:+.2f} % and the impact is "
                 f"nearly unchanged (dq+ error {100 * _v(rows[0], 'impact', 'dq_plus_error'):.1f} % at "
                 f"{1e3 * rows[0]['value']:g} mm, {100 * _v(rows[-1], 'impact', 'dq_plus_error'):.1f} % at "
                 f"{1e3 * rows[-1]['value']:g} mm): the radius acts on the stance phase, not on the impact.")
    return text + " " + _irregular(mp, name, 1e3, " mm")


def friction(mp, name: str) -> str:
    """Friction and cone: required against available friction; loss of stance contact."""
    from walker_mj.study.measure import load_gait

    need = {g: float(load_gait(g).metrics.get("max_friction_ratio", math.nan)) for g in mp["gaits"]}
    text = ("The gaits need a friction ratio |F_t|/F_n of at most " +
            ", ".join(f"{need[g]:.2f} ({GAIT_LABELS.get(g, g)})" for g in mp["gaits"]) + " in single support.")
    rows = _rows(mp, name)
    flights = [(r, _v(r, "walk", "flight_per_step")) for r in rows]
    worst = max(flights, key=lambda t: t[1] if math.isfinite(t[1]) else -1.0)
    if math.isfinite(worst[1]) and worst[1] > 0.0015:
        r = worst[0]
        text += (f" The longest time per step with the stance foot off the floor is {1e3 * worst[1]:.0f} ms "
                 f"({GAIT_LABELS.get(r['gait'], r['gait'])}, friction {r['value']:g}): with the foot free the "
                 f"pinned-foot control law spins the robot about its hip instead of the stance foot.")
    return text + " " + _irregular(mp, name)


def diagnose(mp: dict) -> dict:
    """Diagnosis text per axis name."""
    out = {}
    for a in mp["axes"]:
        n = a["name"]
        try:
            if n.startswith("timeconst"):
                out[n] = timeconst(mp, n)
            elif n.startswith("timestep"):
                out[n] = timestep(mp, n)
            elif n == "foot_radius":
                out[n] = foot_radius(mp, n)
            elif n.startswith("friction"):
                out[n] = friction(mp, n)
        except (KeyError, ValueError, IndexError, StopIteration) as exc:  # a partial map: say so
            out[n] = f"(no diagnosis: {type(exc).__name__}: {exc})"
    return out
