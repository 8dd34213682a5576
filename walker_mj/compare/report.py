"""The validation report: ``report.md``, PNG figures and ``metrics.json`` (all written atomically).

:func:`build_report` runs every comparison (:mod:`~walker_mj.compare.dynamics`,
:mod:`~walker_mj.compare.impact`, :mod:`~walker_mj.compare.closed_loop`, optionally the
:mod:`~walker_mj.compare.contact_study`) for one gait and writes the folder.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from walker_mj.model.actuation import to_motor
from walker_mj.plots import plot_phase, plt, save_figure, stance_segments, step_series  # Agg chosen there, once
from walker_mj.provenance import made_with, stamp
from walker_mj.util.atomic import atomic_write_json, atomic_write_text, staged_folder
from walker_mj.util.report import MISSING, clean, gains_text, is_real, md_table, pct, span
from walker_mj.exceptions import SimulationError, WalkerError
from walker_mj.util.jsonfile import read_json
from walker_mj.compare import dynamics, impact

FIGURES = (
    "phase_portrait.png",
    "joints_vs_phase.png",
    "step_series.png",
    "impact.png",
    "torques_grf.png",
    "poincare.png",
    "contact_study.png",
)
DPI = 80


def _save(fig, path: Path) -> Path:
    return save_figure(fig, path, dpi=DPI)


# ---------------------------------------------------------------------- figures
def fig_phase(cmp, path: Path) -> Path:
    """Phase portraits (q1, dq1) of both engines overlaid."""
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for run, style, lab, color in ((cmp.ideal, "-", "ideal", "C0"), (cmp.mujoco, "--", "MuJoCo", "C3")):
        plot_phase(ax, run, lab, color, style, lw=1.0)  # MuJoCo's impact transient drawn apart, labelled
    ax.set_xlabel("q1 [rad]")
    ax.set_ylabel("dq1 [rad/s]")
    ax.set_title("Phase portrait of the stance leg, all steps")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.08), ncol=2, fontsize=7, frameon=False)
    fig.tight_layout()
    return _save(fig, path)


def _last_block(run):
    from walker_mj.compare.closed_loop import step_blocks

    return step_blocks(run)[-1]


def fig_joints(cmp, vc, path: Path) -> Path:
    """Joint angles and rates over the phase s, last (steady-state) step of both engines."""
    fig, axes = plt.subplots(2, 1, figsize=(8.0, 5.4), sharex=True)
    for run, style, lab in ((cmp.ideal, "-", "ideal"), (cmp.mujoco, "--", "MuJoCo")):
        b = stance_segments(run)[run.n_steps - 1][0]  # continuous phase of the last step, no impact transient
        s = vc.phase(run.traj["q"][b, 0])
        for k, name in enumerate(("q1", "q2", "q3")):
            axes[0].plot(s, run.traj["q"][b, k], style, color=f"C{k}", lw=1.1, label=f"{name} {lab}")
            axes[1].plot(s, run.traj["dq"][b, k], style, color=f"C{k}", lw=1.1, label=f"d{name} {lab}")
    axes[0].set_ylabel("angle [rad]")
    axes[1].set_ylabel("rate [rad/s]")
    axes[1].set_xlabel("phase s")
    axes[0].set_title("Joints over the phase, steady-state step")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)  # off the curves
    fig.tight_layout()
    return _save(fig, path)


def fig_steps(cmp, path: Path) -> Path:
    """Per-step period, step length and dq1- against the step index."""
    return step_series(
        [cmp.ideal, cmp.mujoco], path, labels=["ideal", "MuJoCo"], colors=["C0", "C3"], figsize=(6.0, 5.6), dpi=DPI
    )


def fig_impact(imp, path: Path) -> Path:
    """Post-impact rates (ideal, ideal + passive transient, MuJoCo) and the impacting foot's force."""
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 3.4))
    x = np.arange(3)
    axes[0].bar(x - 0.27, imp.dq_plus_ideal, 0.27, label="ideal dq+")
    axes[0].bar(x, imp.dq_plus_passive, 0.27, label="ideal + passive T")
    axes[0].bar(x + 0.27, imp.dq_plus_mujoco, 0.27, label="MuJoCo")
    axes[0].set_xticks(x, ["dq1+", "dq2+", "dq3+"])
    axes[0].set_ylabel("[rad/s]")
    axes[0].set_title("Post-impact rates")
    axes[0].legend(fontsize=7)
    axes[0].grid(alpha=0.3, axis="y")
    tr = imp.trace
    t0 = tr["t_first"]
    t = (tr["t"] - t0) * 1e3
    keep = t <= max(3 * (tr["t_end"] - t0) * 1e3, 5.0)
    axes[1].plot(t[keep], tr["force"][keep, 1], label="normal (z)")
    axes[1].plot(t[keep], tr["force"][keep, 0], label="tangential (x)")
    axes[1].axvline((tr["t_end"] - t0) * 1e3, color="k", ls=":", lw=1, label="end of transient")
    axes[1].set_xlabel("time from first contact [ms]")
    axes[1].set_ylabel("force on the impacting foot [N]")
    axes[1].set_title("Contact transient")
    axes[1].legend(fontsize=7)
    axes[1].grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def fig_torques_grf(cmp, vc, path: Path) -> Path:
    """Torque profiles of both engines and the stance ground reaction force, over the phase."""
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.6))
    for run, style, lab in ((cmp.ideal, "-", "ideal"), (cmp.mujoco, "--", "MuJoCo")):
        b = _last_block(run)
        s = vc.phase(run.traj["q"][b, 0])
        tau = to_motor(run.traj["u"][b])
        for k, name in enumerate(("stance", "swing")):
            axes[0].plot(s, tau[:, k], style, color=f"C{k}", lw=1.1, label=f"tau_{name} {lab}")
    axes[0].set_xlabel("phase s")
    axes[0].set_ylabel("hip motor torque [N m]")
    axes[0].set_title("Controller torques, steady-state step")
    axes[0].legend(fontsize=7)
    axes[0].grid(alpha=0.3)
    g = cmp.grf
    if g is not None:
        axes[1].plot(g["s"], g["f_mujoco"][:, 1], color="C3", lw=0.8, label="MuJoCo normal")
        axes[1].plot(g["s"], g["f_analytic"][:, 1], "k--", lw=1.0, label="analytic normal")
        axes[1].plot(g["s"], g["f_mujoco"][:, 0], color="C1", lw=0.8, label="MuJoCo tangential")
        axes[1].plot(g["s"], g["f_analytic"][:, 0], "k:", lw=1.0, label="analytic tangential")
        axes[1].set_ylim(
            min(-50.0, float(np.min(g["f_analytic"][:, 0])) - 50), 1.6 * float(np.max(g["f_analytic"][:, 1]))
        )
    axes[1].set_xlabel("phase s")
    axes[1].set_ylabel("stance-foot force [N]")
    axes[1].set_title("Stance ground reaction force")
    axes[1].legend(fontsize=7)
    axes[1].grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def fig_poincare(pc: dict, path: Path) -> Path:
    """Full-order Poincare eigenvalues of both engines in the complex plane."""
    fig, ax = plt.subplots(figsize=(5.4, 4.0))
    th = np.linspace(0, 2 * np.pi, 200)
    ax.plot(np.cos(th), np.sin(th), "k:", lw=0.8)
    for key, mk, c in (("ideal", "o", "C0"), ("mujoco", "x", "C3")):
        if key in pc and "eigenvalues" in pc[key]:
            e = np.array(pc[key]["eigenvalues"])
            ax.plot(e[:, 0], e[:, 1], mk, color=c, ms=7, label=key)
    ax.set_aspect("equal")
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_title("Poincare eigenvalues")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)  # most eigenvalues sit at the origin
    fig.tight_layout()
    return _save(fig, path)


def fig_study(study: dict, path: Path) -> Path:
    """Contact study: worst target ratio and impact / period errors against the wall time."""
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.8))
    groups = sorted({p["group"] for p in study["points"]})
    for gi, grp in enumerate(groups):
        pts = [
            p for p in study["points"] if p["group"] == grp and p.get("score") is not None and math.isfinite(p["score"])
        ]
        if not pts:
            continue
        w = [p["wall_time"] for p in pts]
        axes[0].plot(w, [p["score"] for p in pts], "o", color=f"C{gi % 10}", label=grp)
        axes[1].plot(
            [100 * abs(p["impact"]["velocity_error"]) for p in pts],
            [100 * abs(p["walk"]["period_rel_error"]) for p in pts],
            "o",
            color=f"C{gi % 10}",
            label=grp,
        )
    b = study.get("best")
    if b is not None:
        p = study["points"][b]
        axes[0].plot(p["wall_time"], p["score"], "k*", ms=14, label="chosen")
        axes[1].plot(100 * abs(p["impact"]["velocity_error"]), 100 * abs(p["walk"]["period_rel_error"]), "k*", ms=14)
    axes[0].axhline(1.0, color="k", ls=":", lw=0.8)
    axes[0].set_xlabel(f"wall time of {study['n_steps']} steps [s]")
    axes[0].set_ylabel("worst measure / target")
    axes[0].set_yscale("log")
    axes[0].set_title("Agreement against cost")
    axes[0].legend(fontsize=6, ncol=2)
    axes[1].axvline(5.0, color="k", ls=":", lw=0.8)
    axes[1].axhline(1.0, color="k", ls=":", lw=0.8)
    axes[1].set_xlabel("impact dq+ error [%]")
    axes[1].set_ylabel("|steady-state period error| [%]")
    axes[1].set_title("Impact against walk")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


# ---------------------------------------------------------------------- markdown
def headline(metrics: dict) -> list[dict]:
    """The issue's targets with the measured values: list of {measure, target, measured, met, why}."""
    dyn, imp, cl = metrics["dynamics"], metrics["impact"]["walking"], metrics["closed_loop"]["steady_state"]
    rows = [
        (
            "mass matrix, max rel. error",
            1e-6,
            dyn["mass_matrix"]["max_rel_error"],
            "sci",
            "point masses get 1e-9 kg m^2 of rotational inertia in MuJoCo",
        ),
        ("free accelerations, max rel. error", 1e-6, dyn["free_acceleration"]["max_rel_error"], "sci", ""),
        (
            "impact: post-impact joint rates, |dq+ error|/|dq+|",
            0.05,
            imp["velocity_error"],
            "pct",
            "finite transient: for its {T:.1f} ms the passive robot falls under gravity (against the ideal impact "
            "followed by {T:.1f} ms of passive motion the error is {vp}, the soft contact's own share)",
        ),
        (
            "impact: impulse on the impacting foot, |J - F2|/|F2|",
            0.10,
            imp["impulse_error"],
            "pct",
            "the foot also carries the weight m g T = {wT:.2f} N s during the transient; the momentum change "
            "(impulse minus weight) differs from F2 by {me}",
        ),
        (
            "steady state: period, rel. error",
            0.01,
            abs(cl["period_rel_error"]),
            "pct",
            "shorter steps: the {rho:g} mm foot sphere rolls (contact point moves {rho:g} mm per radian, like a curved "
            "foot: give the gait that foot radius for the arc-foot ideal) and the post-impact rates differ (finite "
            "impact); at mid-stance the slow passage amplifies both",
        ),
        ("steady state: step length, rel. error", 0.01, abs(cl["step_length_rel_error"]), "pct", ""),
        ("steady state: dq1-, rel. error", 0.02, abs(cl["dq1_minus_rel_error"]), "pct", ""),
        ("steady state: joint RMS over a step [rad]", 0.02, cl["q_rms"], "sci", ""),
    ]
    T = 1e3 * imp["duration"]
    p = metrics.get("params", {})
    wT = p.get("m_total", 40.0) * p.get("g", 9.81) * imp["duration"]
    fmt = {
        "T": T,
        "vp": pct(imp.get("velocity_error_passive_ref")),
        "wT": wT,
        "me": pct(imp.get("momentum_error")),
        "rho": 1e3 * metrics.get("foot_radius", 0.005),
    }
    out = []
    for name, target, val, kind, why in rows:
        met = val is not None and math.isfinite(val) and val <= target
        out.append(
            {
                "measure": name,
                "target": target,
                "measured": val,
                "met": bool(met),
                "kind": kind,
                "by": (val / target if target else math.nan),
                "why": "" if met else why.format(**fmt),
            }
        )
    return out


def _fmt(v, kind):
    if v is None or not math.isfinite(v):
        return "—"
    return f"{v:.2e}" if kind == "sci" else pct(v)


def _point_line(p: dict) -> str:
    """One study point's headline figures."""
    w, i, g = p.get("walk", {}), p.get("impact", {}), p.get("grf", {})
    sc = p.get("score")
    score = f"{sc:.2f}" if is_real(sc) else f"none ({w.get('status', 'did not walk')})"
    return (
        f"dq+ {pct(i.get('velocity_error'), 1)}, impulse {pct(i.get('impulse_error'), 1)}, period "
        f"{pct(w.get('period_rel_error'), 2, True)}, dq1- {pct(w.get('dq1_minus_rel_error'), 2, True)}, "
        f"ground force {pct(g.get('rel_rms'), 2)} RMS, score {score}"
    )


def _settings_text(st: dict) -> str:
    """Settings fields as the report names them (``st``: MujocoSettings fields, any subset)."""
    parts = {
        "solref": lambda v: f"`solref {' '.join(f'{x:g}' for x in v)}`",
        "solimp": lambda v: f"`solimp {' '.join(f'{x:g}' for x in v)}`",
        "foot_radius": lambda v: f"foot radius {1e3 * v:g} mm",
        "friction": lambda v: f"friction {v:g}",
        "timestep": lambda v: f"timestep {1e3 * v:g} ms",
        "integrator": str,
        "cone": lambda v: f"{v} cone",
        "impratio": lambda v: f"impratio {v:g}",
        "noslip_iterations": lambda v: f"noslip {v}",
    }
    return ", ".join(f(st[k]) for k, f in parts.items() if k in st)


def _chosen_text(by: dict, cur: dict, prev: dict) -> list[str]:
    """The chosen defaults against the previous ones and each change alone, from the study's points."""
    mine = cur.get("effective", {}).get("settings")
    named = f"the MJCF contact options ({_settings_text(mine)})" if mine else "the MJCF's contact options"
    txt = [
        f"**Chosen defaults.** This sweep compares {named} with the previous defaults "
        f"({_settings_text(prev['settings'])}): the MJCF's give {_point_line(cur)}; the previous gave "
        f"{_point_line(prev)}.  Each change alone, starting from the previous defaults:"
    ]
    for p in by.get("previous + one change", []):
        changed = sorted(set(prev["settings"]) - set(p["settings"]))
        txt.append(f"* only the new {', '.join(changed)}: {_point_line(p)}")
    return txt


def _rows_where(points: list[dict], key: str, test) -> list[dict]:
    return [p for p in points if key in p["settings"] and test(p["settings"][key])]


def _why_text(points: list[dict], cur: dict, prev: dict) -> str:
    """What the sweep's rows show about each change, every figure from them."""
    mine = cur.get("effective", {}).get("settings", {})
    dur = lambda p: p.get("impact", {}).get("duration")  # noqa: E731
    ms = lambda v: f"{1e3 * v:.1f} ms" if is_real(v) else MISSING  # noqa: E731
    out = [
        f"The impact's transient lasts {ms(dur(cur))} at the MJCF's settings against {ms(dur(prev))} at the "
        f"previous ones"
    ]
    critical = _rows_where(points, "solref", lambda v: v[0] > 0 and v[1] == 1.0)
    if critical:
        out.append(
            f"critically damped contacts (the `solref .../1` rows) rebound at "
            f"{span(p['impact'].get('restitution') for p in critical)} of the approach speed, against "
            f"{pct(cur.get('impact', {}).get('restitution'), 0)} at damping ratio "
            f"{mine.get('solref', [0, float('nan')])[1]:g}"
        )
    mu = prev["settings"].get("friction")
    low = _rows_where(points, "friction", lambda v: v == mu)
    if low:
        out.append(
            f"at friction {mu:g} the stance ground force is off by {span((p.get('grf', {}).get('rel_rms') for p in low), 2)} "
            f"RMS and the stance contact is lost {span((p.get('grf', {}).get('lost_contact_fraction') for p in low), 2)} "
            f"of the phase (the MJCF's: {pct(cur.get('grf', {}).get('rel_rms'))}, "
            f"{pct(cur.get('grf', {}).get('lost_contact_fraction'))})"
        )
    dear = [p for p in points if p["settings"].get("integrator") == "rk4" or p["settings"].get("timestep", 1) < 2e-4]
    if dear and is_real(cur.get("wall_time")):
        out.append(
            "; ".join(
                f"{p['label']} takes {p['wall_time'] / cur['wall_time']:.1f}x the MJCF's wall time at "
                f"score {p['score']:.2f}"
                if is_real(p.get("score"))
                else f"{p['label']} takes {p['wall_time'] / cur['wall_time']:.1f}x the MJCF's wall time and "
                f"scores none ({p.get('walk', {}).get('status', 'did not walk')})"
                for p in dear
            )
            + (f"; the MJCF's score: {cur['score']:.2f}" if is_real(cur.get("score")) else "")
        )
    return "; ".join(out) + "."


def study_summary(study: dict) -> str:
    """Text on the chosen defaults from a study that holds the "previous defaults" points (every figure from it)."""
    by: dict[str, list] = {}
    for p in study["points"]:
        by.setdefault(p["group"], []).append(p)
    cur = by.get("default", [None])[0]
    prev = by.get("previous defaults", [None])[0]
    if cur is None or prev is None:
        return ""
    return "\n".join(_chosen_text(by, cur, prev)) + "\n\n" + _why_text(study["points"], cur, prev)


def _impact_aware_md(ia: dict) -> str:
    """The plain-vs-impact-aware table of section 4."""
    rows = [["MuJoCo outputs", "status", "peak motor torque [N m] (x design)", "period error", "dq1- error"]]
    for name, label in (
        ("plain", "plain h = q_b - b(s)"),
        ("impact_aware", f"impact-aware (correction to s = {ia['correction_phase']:g}, the default)"),
    ):
        r = ia[name]
        rows.append(
            [
                label,
                r["status"],
                f"{r['peak_motor_torque']:.1f} ({r['peak_motor_torque'] / ia['design_peak']:.2f}x)",
                pct(r["period"] / ia["ideal_period"] - 1.0, sign=True),
                pct((r["dq1_minus"] - ia["ideal_dq1_minus"]) / abs(ia["ideal_dq1_minus"]), sign=True),
            ]
        )
    return (
        f"Impact-aware outputs (Morris and Grizzle 2009) against plain outputs, {ia['n_steps']} MuJoCo steps at "
        f"these settings; design peak motor torque {ia['design_peak']:.1f} N m; the peak skips the first step:\n\n"
        + md_table(rows)
        + "\n"
    )


def _md_head(m: dict) -> list[str]:
    """Title, settings line and the headline targets."""
    L = []
    L.append(f"# MuJoCo against the ideal hybrid model: validation report ({m['gait']['name'] or 'gait'})\n")
    L.append(
        f"Gait: `{m['gait']['name']}` (speed {m['gait'].get('speed', float('nan')):.3f} m/s, ideal period "
        f"{m['gait'].get('step_period', float('nan')):.4f} s); {m['closed_loop']['n_steps']} steps in each "
        f"engine; MuJoCo options: {m['mujoco_options_text']}.  Generated by `walker-mj compare` "
        f"in {m['wall_time']:.0f} s.  Every number is in `metrics.json`.\n"
    )
    L.append("## Headline: the targets\n")
    rows = [["measure", "target", "measured", "met", "by how much / why"]]
    for h in m["headline"]:
        rows.append(
            [
                h["measure"],
                _fmt(h["target"], h["kind"]),
                _fmt(h["measured"], h["kind"]),
                "yes" if h["met"] else "**no**",
                "" if h["met"] else f"{h['by']:.1f}x the target: {h['why']}",
            ]
        )
    L.append(md_table(rows) + "\n")
    return L


def _md_dynamics(m: dict) -> list[str]:
    """Section 1: dynamics without contact."""
    L = []
    d = m["dynamics"]
    L.append("## 1. Dynamics without contact\n")
    L.append(
        "MuJoCo's coordinates map exactly to the extended seed coordinates qe = (q1, q2, q3, x_st, z_st) "
        "(`extended_jacobian`): the mass matrix must be J^T De J, the contact-free accelerations "
        "De^-1 (Be u - He), and `data.energy` (flag `mjENBL_ENERGY`) the analytic K + V.\n"
    )
    rows = [
        ["quantity", "value"],
        [
            "mass matrix, max rel. error (20 random states, both stance legs)",
            f"{d['mass_matrix']['max_rel_error']:.1e}",
        ],
        [
            "  with the 1e-9 kg m^2 rotational inertias added",
            f"{d['mass_matrix']['max_rel_error_with_rot_inertia']:.1e}",
        ],
        ["free accelerations (random torques), max rel. error", f"{d['free_acceleration']['max_rel_error']:.1e}"],
        [
            "energy, stance foot at rest: data.energy vs ThreeLinkModel.energy + m g z_st, max rel. error",
            f"{d['energy_pinned']['max_rel_error']:.1e}",
        ],
        [
            "energy, flying robot: MuJoCo vs analytic at the same state along a free swing, max rel. error",
            f"{d['free_swing_rk4']['energy_map_max_rel_error']:.1e}",
        ],
        [
            "passive free swing 0.5 s, RK4 0.1 ms: energy drift (rel.)",
            f"{d['free_swing_rk4']['mujoco_energy_drift_rel']:.1e}",
        ],
        [
            "  trajectory vs analytic ODE (DOP853): max position error [m, rad]",
            f"{d['free_swing_rk4']['state_error']:.1e}",
        ],
        [
            "passive free swing, implicitfast 0.2 ms: energy drift (rel.)",
            f"{d['free_swing_implicitfast']['mujoco_energy_drift_rel']:.1e}",
        ],
        ["  trajectory error [m, rad]", f"{d['free_swing_implicitfast']['state_error']:.1e}"],
    ]
    L.append(md_table(rows) + "\n")
    return L


def _md_impact(m: dict) -> list[str]:
    """Section 2: the isolated impact and where its difference comes from."""
    L = []
    i = m["impact"]["walking"]
    L.append("## 2. The impact\n")
    L.append(
        "The robot is put in the gait's pre-impact state (old stance foot resting on the floor, the swing "
        "foot's sphere touching it) and MuJoCo is stepped with zero hip torque; at the first contact the old "
        "stance foot's collision is switched off (as in the walking loop: the ideal map's old stance foot "
        "leaves without an impulse).  The transient ends when the impacting foot's normal force falls back "
        "below the robot's weight.\n"
    )
    rows = [
        ["quantity", "ideal", "MuJoCo"],
        [
            "dq+ [rad/s]",
            np.array2string(np.array(i["dq_plus_ideal"]), precision=4),
            np.array2string(np.array(i["dq_plus_mujoco"]), precision=4),
        ],
        [
            "ideal dq+ then passive motion for the transient's duration [rad/s]",
            np.array2string(np.array(i["dq_plus_passive_ref"]), precision=4),
            "",
        ],
        ["|dq+ error| / |dq+|", "", pct(i["velocity_error"])],
        ["  against ideal + passive transient", "", pct(i["velocity_error_passive_ref"])],
        [
            "impulse on the impacting foot [N s]",
            np.array2string(np.array(i["impulse_ideal"]), precision=3),
            np.array2string(np.array(i["impulse_mujoco"]), precision=3),
        ],
        ["|J - F2| / |F2|", "", pct(i["impulse_error"])],
        [
            "momentum change (impulse minus weight) [N s], error",
            np.array2string(np.array(i["impulse_ideal"]), precision=3),
            np.array2string(np.array(i["momentum_change"]), precision=3) + f", {pct(i['momentum_error'])}",
        ],
        ["transient duration [ms]", "0", f"{1e3 * i['duration']:.1f}"],
        ["peak penetration [mm]", "0", f"{1e3 * i['peak_penetration']:.2f}"],
        ["slip of the impacting foot [mm]", "0", f"{1e3 * i['slip']:.3f}"],
        ["rebound (release speed / approach speed)", "0", f"{i['restitution']:.3f}"],
        ["bounce height [mm]", "0", f"{1e3 * i['bounce_height']:.3f}"],
        [
            "old stance foot velocity after impact [m/s]",
            np.array2string(np.array(i["old_foot_velocity_ideal"]), precision=3),
            np.array2string(np.array(i["old_foot_velocity_mujoco"]), precision=3),
        ],
    ]
    L.append(md_table(rows) + "\n")
    bd = m["impact"]["breakdown"]
    rows = [["conditions", "dq+ error", "vs ideal + passive T", "impulse error", "momentum error", "rebound", "T [ms]"]]
    names = {
        "walking": "walking (old foot released at contact)",
        "old_foot_kept": "old stance foot kept until it lifts",
        "no_stance_contact": "old stance foot never collides",
        "contact_law_only": "... and no gravity (contact law alone)",
    }
    for k, v in bd.items():
        rows.append(
            [
                names.get(k, k),
                pct(v["velocity_error"]),
                pct(v["velocity_error_passive_ref"]),
                pct(v["impulse_error"]),
                pct(v["momentum_error"]),
                f"{v['restitution']:.3f}",
                f"{1e3 * v['duration']:.1f}",
            ]
        )
    L.append("Where the difference comes from (same contact settings, non-ideal effects removed one at a time):\n")
    L.append(md_table(rows) + "\n")
    ph = m["impact"].get("phase_sensitivity")
    if ph:
        L.append(
            f"Phase of the first contact within a timestep (start 0 .. 4/5 of a step earlier): dq+ error "
            f"{pct(ph['velocity_error'][0])} .. {pct(ph['velocity_error'][1])}, impulse error "
            f"{pct(ph['impulse_error'][0])} .. {pct(ph['impulse_error'][1])}, largest spread of a post-impact "
            f"rate {ph['dq_plus_spread']:.3f} rad/s.  This is the roughness of MuJoCo's step map (section 3).\n"
        )
    L.append("![impact](figures/impact.png)\n")
    return L


def _md_closed_loop(m: dict) -> list[str]:
    """Section 3: the closed loop, steady state, per step, Poincare."""
    L = []
    c = m["closed_loop"]
    ss = c["steady_state"]
    L.append("## 3. Closed loop, step by step\n")
    gains = c.get("gains")
    L.append(
        f"Both engines start from the gait's post-impact state under the same HZD controller "
        f"({gains_text(gains, ' = ')}, the analytic model); status ideal: {c['status']['ideal']}, "
        f"MuJoCo: {c['status']['mujoco']}.  Steady state = mean of the last {ss['mujoco'].get('n', 0)} steps.\n"
    )
    rows = [["steady state", "ideal", "MuJoCo", "rel. difference"]]
    for key, unit in (("period", "s"), ("step_length", "m"), ("dq1_minus", "rad/s"), ("speed", "m/s")):
        a, b = ss["ideal"].get(key), ss["mujoco"].get(key)
        rel = (b - a) / abs(a) if a and b is not None else math.nan
        rows.append([f"{key} [{unit}]", f"{a:.5f}", f"{b:.5f}", pct(rel, 3, True)])
    rows.append(
        [
            "pre-impact state q- [rad]",
            np.array2string(np.array(ss["ideal"]["q_minus"]), precision=4),
            np.array2string(np.array(ss["mujoco"]["q_minus"]), precision=4),
            f"|diff| {ss['q_minus_err']:.1e}",
        ]
    )
    rows.append(
        [
            "pre-impact rates dq- [rad/s]",
            np.array2string(np.array(ss["ideal"]["dq_minus"]), precision=4),
            np.array2string(np.array(ss["mujoco"]["dq_minus"]), precision=4),
            f"|diff| {ss['dq_minus_err']:.1e}",
        ]
    )
    rows.append(["joint RMS over s (q2, q3) [rad]", "", f"{ss['q_rms']:.1e}", ""])
    rows.append(["rate RMS over s [rad/s]", "", f"{ss['dq_rms']:.1e}", ""])
    rows.append(["stance slip per step [mm]", "0", f"{1e3 * ss['mujoco'].get('slip', float('nan')):.2f}", ""])
    slide = c.get("stance_slide") or {}
    if slide.get("tail"):
        rows.append(["stance foot off the floor per step [ms]", "0", f"{1e3 * slide['airborne_per_step']:.2f}", ""])
        need, have = slide.get("friction_needed"), slide.get("friction")
        if need is not None and have is not None:
            rows.append(
                [
                    "friction ratio: the gait needs / the floor gives",
                    f"{need:.2f}",
                    f"{have:.2f}",
                    "short" if have < need else "",
                ]
            )
    L.append(md_table(rows) + "\n")
    for engine in ("ideal", "mujoco"):
        if c["status"][engine] != "ok":
            L.append(
                f"{'MuJoCo' if engine == 'mujoco' else 'Ideal'} status `{c['status'][engine]}`: "
                f"{c['messages'][engine]}\n"
            )
    ps, pr = c["per_step"], c["phase_rms"]
    rows = [["step", "period", "step length", "dq1-", "|q- diff| [rad]", "|dq- diff| [rad/s]", "joint RMS [rad]"]]
    for k in range(len(ps["period"])):
        rows.append(
            [
                str(k),
                pct(ps["period"][k], 2, True),
                pct(ps["step_length"][k], 3, True),
                pct(ps["dq1_minus"][k], 2, True),
                f"{ps['q_minus_err'][k]:.1e}",
                f"{ps['dq_minus_err'][k]:.1e}",
                f"{pr['q_rms'][k]:.1e}" if k < len(pr["q_rms"]) else "—",
            ]
        )
    L.append("Per step (MuJoCo minus ideal, relative):\n")
    L.append(md_table(rows) + "\n")
    L.append("![phase portrait](figures/phase_portrait.png) ![steps](figures/step_series.png)\n")
    L.append("![joints over s](figures/joints_vs_phase.png)\n")
    if "poincare" in c:
        pc = c["poincare"]
        L.append("### Poincare eigenvalues (full order, 5 x 5)\n")
        L.append(
            "Ideal: `walker_mj.gait.poincare` (Newton fixed point, finite differences of the exact map).  "
            "MuJoCo: central differences (h = 1e-2) of MuJoCo's own step map on the pre-impact state "
            "(MuJoCo starts each evaluation at the pre-impact state, goes through its own impact transient "
            "and one step; the next pre-impact sample is moved onto the impact surface by one Taylor step).  "
            "MuJoCo's map is rough on the 1e-3 scale (the contact starts at a random fraction of a "
            "timestep), so its small eigenvalues are noise; the dominant one is repeatable to ~0.002 across base "
            "points with the default contact (to ~0.05 with the softer 2 ms contacts of the study).\n"
        )
        rows = [["", "|lambda_1|", "|lambda_2|", "|lambda_3|", "|lambda_4|", "|lambda_5|", "spectral radius"]]
        for key in ("ideal", "mujoco"):
            a = pc[key]["abs"]
            rows.append([key] + [f"{x:.3g}" for x in a] + [f"{pc[key]['spectral_radius']:.3f}"])
        L.append(md_table(rows) + "\n")
        L.append("![poincare](figures/poincare.png)\n")
    return L


def _md_torques(m: dict) -> list[str]:
    """Section 4: torques, impact-aware outputs and the stance ground force."""
    L = []
    c = m["closed_loop"]
    L.append("## 4. Torques and the stance ground reaction force\n")
    t = c["torque"]
    g = c.get("grf", {})
    rows = [
        ["quantity", "value"],
        ["peak |u| over the last steps, ideal / MuJoCo [N m]", f"{t['peak_ideal']:.1f} / {t['peak_mujoco']:.1f}"],
        ["torque RMS difference over s, steady state [N m]", f"{t['rms_difference']:.2f}"],
    ]
    if g:
        rows += [
            [
                "stance force: mean normal, MuJoCo / analytic [N]",
                f"{g['mean_normal_mujoco']:.1f} / {g['mean_normal_analytic']:.1f}",
            ],
            ["stance force: RMS difference / RMS normal force, whole phase", pct(g["rel_rms"])],
            ["  after the first 30 ms (the unloaded start)", pct(g["rel_rms_settled"], 3)],
            [
                "stance force: max |difference|, whole phase / after 30 ms [N]",
                f"{g['max_abs']:.0f} / {g['max_abs_settled']:.1f}",
            ],
            ["fraction of the stance phase with the stance foot off the floor", pct(g["lost_contact_fraction"])],
        ]
    L.append(md_table(rows) + "\n")
    if "impact_aware" in m:
        L.append(_impact_aware_md(m["impact_aware"]))
    L.append(
        "The analytic force is `ThreeLinkModel.stance_force(q, dq, accel(q, dq, u))` at MuJoCo's state and "
        "torque, each control period (1 kHz) of one single-support phase started at the gait's post-impact "
        "state.  The MuJoCo peak torque is set by the correction right after its finite impact (the ideal "
        "post-impact state is on the zero-dynamics manifold; MuJoCo's is not quite).  The largest force "
        "difference is at the start, where the stance foot starts unloaded and sinks to its static "
        "penetration within ~1 ms.\n"
    )
    if g and g.get("lost_contact_fraction", 0.0) > 0.01:
        L.append(
            "With these options the loaded stance foot loses its contact for single physics steps "
            f"({pct(g['lost_contact_fraction'])} of the phase: spikes in the right panel); see the contact "
            "study's `contact lost` column.\n"
        )
    L.append("![torques and ground reaction force](figures/torques_grf.png)\n")
    return L


def _md_study(m: dict, have_study: bool) -> list[str]:
    """Section 5: the contact study (or a pointer to it)."""
    L = []
    L.append("## 5. Contact study\n")
    if have_study:
        from walker_mj.compare.contact_study import table_rows

        st = m["contact_study"]
        L.append(
            f"One factor at a time around the MJCF defaults ({m['mujoco_options_text']}), plus combinations; "
            f"each point: the impact measures, a {st['n_steps']}-step walk (walks = all steps without fall, "
            f"scuff or divergence), steady-state errors against the ideal orbit, and the wall time of the walk "
            f"(2 shared cores: +-50 %).  Score = worst measure / target over the six targets and the "
            f"stance ground force (RMS difference <= 5 %, our own target; < 1: all met).  "
            f"Bold: the best score among points at most 3x slower than the default whose solref time "
            f"constant is at least 2.5 timesteps (MuJoCo's stability limit is 2: a point on the limit is "
            f"clamped, i.e. changes, at a slightly larger timestep).\n"
        )
        L.append(md_table(table_rows(st)) + "\n")
        L.append(study_summary(st) + "\n")
        if m.get("study_note"):
            L.append(m["study_note"] + "\n")
        L.append("![contact study](figures/contact_study.png)\n")
    else:
        L.append("Not run for this report (use `walker-mj compare --contact-study` or `scripts/contact_study.py`).\n")
    return L


def write_markdown(metrics: dict, out: Path, have_study: bool) -> Path:
    """Write ``report.md`` from ``metrics`` (figures are referenced relative to ``out``)."""
    m = metrics
    L = _md_head(m) + _md_dynamics(m) + _md_impact(m) + _md_closed_loop(m) + _md_torques(m) + _md_study(m, have_study)
    L.append(f"---\n{made_with(m['provenance'])}\n")
    return atomic_write_text(out / "report.md", "\n".join(L))


# ---------------------------------------------------------------------- the whole report
def _header(gait, settings) -> dict:
    """The report's opening metrics: the gait, its parameters, and the MuJoCo settings it runs at."""
    import mujoco  # on use: only building a report needs mujoco (importing this module must not load it)

    from walker_mj.sim.mujoco_model import MujocoWalker
    from walker_mj.sim.mujoco_settings import MujocoSettings

    mjcf = MujocoSettings.from_mjcf()
    st = settings if settings is not None else mjcf
    walker = MujocoWalker(gait.params, settings=st)
    return {
        "gait": {
            "name": gait.name,
            **{k: gait.metrics.get(k) for k in ("speed", "step_period", "step_length", "delta2")},
        },
        "params": gait.params.to_dict() | {"m_total": gait.params.m_total},
        "mujoco_version": mujoco.__version__,
        "provenance": stamp(),
        "mujoco_defaults": mjcf.to_dict(),
        "settings": st.changes(mjcf),
        "mujoco": walker.effective,
        "foot_radius": st.foot_radius,
        "mujoco_options_text": st.text() + "".join(f" ({w})" for w in walker.effective["warnings"]),
    }


class EndedEarly(SimulationError):
    """An engine's walk ended before the comparison had two steps to compare: a walk that ended early,
    exit code 1 as for every walk (docs/cli.md), not bad input."""

    exit_code = 1


def _require_walks(cmp, n_steps: int) -> None:
    """Raise :class:`EndedEarly` unless both engines walked at least 2 steps (nothing to compare otherwise)."""
    for run in (cmp.ideal, cmp.mujoco):
        if run.n_steps < 2:
            raise EndedEarly(
                f"the {run.engine} engine walked {run.n_steps} of {n_steps} steps ({run.status}: "
                f"{run.message}): nothing to compare (try 'walker-mj simulate --engine "
                f"{run.engine}')"
            )


def _figures(cmp, imp, study, gait, figs: Path) -> None:
    """The report's figures under ``figs``."""
    fig_phase(cmp, figs / "phase_portrait.png")
    fig_joints(cmp, gait.vc, figs / "joints_vs_phase.png")
    fig_steps(cmp, figs / "step_series.png")
    fig_impact(imp, figs / "impact.png")
    fig_torques_grf(cmp, gait.vc, figs / "torques_grf.png")
    if "poincare" in cmp.metrics:
        fig_poincare(cmp.metrics["poincare"], figs / "poincare.png")
    if study is not None:
        fig_study(study, figs / "contact_study.png")


def build_report(
    gait,
    out: str | Path,
    n_steps: int = 40,
    settings=None,
    contact_study: bool | dict = False,
    study_steps: int = 100,
    jobs: int = 2,
    study_note: str = "",
    progress=None,
    torque_limit: float | None = None,
    controller: str = "fl",
) -> dict:
    """Run every comparison for ``gait`` and write ``out/report.md``, ``out/figures/*.png``, ``out/metrics.json``.

    Args:
        gait: The gait.
        out: Output folder.
        n_steps: Steps in each engine for the closed-loop comparison.
        settings: MuJoCo settings (:class:`~walker_mj.sim.mujoco_settings.MujocoSettings`; default: the MJCF's).
        contact_study: False (skip), True (run the default sweep) or a finished study dict.
        study_steps: Steps per sweep point.
        jobs: Worker processes for the sweep.
        study_note: Extra text under the study table (e.g. the reasoning for the chosen defaults).
        progress: Optional callable(str) for progress lines.
        torque_limit: Motor torque limit of the closed-loop walks [N m] (None: none).
        controller: Output controller of the closed-loop walks (``fl`` or ``clf-qp``).

    Returns:
        The metrics dict (also written to ``metrics.json``).
    """
    from walker_mj.compare import closed_loop as cl

    say = progress or (lambda msg: None)
    out = Path(out)
    t0 = time.perf_counter()
    metrics = _header(gait, settings)
    say("[compare] dynamics: mass matrix, free accelerations, energy")
    metrics["dynamics"] = dynamics.compare_dynamics(gait.params)
    say("[compare] impact transient")
    imp = impact.gait_impact(gait, settings)
    metrics["impact"] = {
        "walking": imp.metrics(),
        "breakdown": impact.impact_breakdown(gait, settings),
        "phase_sensitivity": impact.phase_sensitivity(gait, settings),
    }
    say(f"[compare] closed loop: {n_steps} steps in each engine, Poincare maps, ground force")
    cmp = cl.compare_closed_loop(
        gait,
        n_steps,
        settings,
        progress=lambda s: say(f"[compare]   {s}"),
        torque_limit=torque_limit,
        controller=controller,
    )
    metrics["torque_limit"] = torque_limit
    metrics["controller"] = controller
    metrics["closed_loop"] = cmp.metrics
    say("[compare] impact-aware outputs against plain outputs (MuJoCo)")
    metrics["impact_aware"] = cl.impact_aware_effect(gait, settings, min(20, n_steps), torque_limit)
    mj_run = cmp.mujoco
    _require_walks(cmp, n_steps)
    study = None
    if isinstance(contact_study, dict):
        study = contact_study
    elif contact_study:
        from walker_mj.compare.contact_study import run_study

        say("[compare] contact study")
        study = run_study(n_steps=study_steps, jobs=jobs, progress=True)
    if study is not None:
        metrics["contact_study"] = study
        metrics["study_note"] = study_note
    metrics["headline"] = headline(metrics)
    metrics["wall_time"] = time.perf_counter() - t0
    say("[compare] figures")
    metrics = clean(metrics)
    with staged_folder(out) as stage:  # the report is published whole, or not at all
        _figures(cmp, imp, study, gait, stage / "figures")
        atomic_write_json(stage / "metrics.json", metrics)
        atomic_write_json(stage / "mujoco_run.json", clean(mj_run.to_dict()))
        if study is not None:  # reusable: walker-mj compare --study-json out/contact_study.json
            atomic_write_json(stage / "contact_study.json", clean(study))
        write_markdown(metrics, stage, study is not None)
    say(f"[compare] wrote {out}/report.md, metrics.json, mujoco_run.json, figures/")
    return metrics


def load_study(path: str | Path) -> dict:
    """Read a contact study written by ``scripts/contact_study.py``."""
    p = Path(path)
    data = read_json(p, "contact study file", WalkerError)
    if not isinstance(data, dict) or "points" not in data or "n_steps" not in data:
        raise WalkerError(f"contact study file '{p}' lacks 'points' / 'n_steps'")
    return data
