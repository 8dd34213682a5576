"""The three-engine report: ideal, MuJoCo and Drake on the same gaits (``report.md``, figures, metrics).

Built by :func:`build_engines_report` (``walker-mj compare --engines ideal,mujoco,drake`` for
one gait, ``scripts/engines_report.py`` for the default, 0.4 and 1.0 m/s gaits).  Every
figure and table names the settings it holds at: MuJoCo at the MJCF's options, Drake
"mapped" (SAP at MuJoCo's time step, stiffness and time scale from the MJCF's solref, see
:mod:`walker_mj.sim.drake_model`) and Drake "defaults" (``MultibodyPlantConfig()``).
"""

from __future__ import annotations

import importlib.metadata
import math
import platform
import re
from pathlib import Path

import mujoco
import numpy as np

from walker_mj.compare import engines as E  # (imports mujoco too)
from matplotlib.ticker import MaxNLocator

from walker_mj.plots import fit_title, plt, save_figure
from walker_mj.util.atomic import atomic_write_json, atomic_write_text, staged_folder
from walker_mj.sim.mujoco_settings import SHIPPED
from walker_mj.sim.outcome import COMPLETED as WALKED  # statuses of a run that walked every step: figures shown
from walker_mj.provenance import made_with, stamp
from walker_mj.util.machine import cpu_model
from walker_mj.util.report import clean, gains_text, md_table, pct
from walker_mj.compare import dynamics
from walker_mj.sim.mujoco_settings import MujocoSettings

DPI = 80
LABELS = {"ideal": "ideal", "mujoco": "MuJoCo", "drake_mapped": "Drake mapped", "drake_defaults": "Drake defaults"}
COLORS = {"ideal": "k", "mujoco": "C0", "drake_mapped": "C1", "drake_defaults": "C2"}


def _ordered(d: dict) -> list:
    """(label, value) pairs of an engine-keyed dict in the report's order (JSON sorts keys)."""
    keys = [k for k in (*LABELS, "mapped", "defaults") if k in d]
    return [(k, d[k]) for k in keys]


def _gait_name(gait) -> str:
    return gait.name or "gait"


def steps_figure(gait_name: str) -> str:
    """File name of the per-step figure of the report's first gait: ``steps_<gait>.png``."""
    return f"steps_{re.sub(r'[^A-Za-z0-9._-]+', '_', gait_name)}.png"


def report_files(gait) -> list[str]:
    """Every file :func:`build_engines_report` writes for ``gait`` first, relative to its folder."""
    return [
        "report.md",
        "metrics.json",
        "figures/impact.png",
        "figures/orbit_errors.png",
        f"figures/{steps_figure(_gait_name(gait))}",
    ]


def mujoco_label(m: dict) -> str:
    """The MuJoCo engine's label in this report: its settings' name."""
    return f"MuJoCo ({m['mujoco_settings'].get('name') or SHIPPED})"


# ---------------------------------------------------------------------- figures
def fig_impact(impacts: dict, conv: list, path: Path, weight: float, note: str = "", gait: str = "gait") -> Path:
    """Impacting foot's normal force after the first contact, each engine; Drake's time-step convergence."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10.5, 4.6))
    for label, imp in impacts.items():
        t = 1e3 * np.asarray(imp["trace"]["t"])
        ax.semilogy(
            t,
            np.maximum(np.asarray(imp["trace"]["force"]), 1.0),
            color=COLORS[label],
            lw=1.2,
            label=f"{LABELS[label]} ({1e3 * imp['duration']:.1f} ms)",
        )
    ax.axhline(weight, color="k", ls=":", lw=1, label="m_tot g (end of the transient)")
    ax.set_xlim(0, 10)
    ax.set_ylim(50, None)
    ax.set_xlabel("time from first contact [ms]")
    ax.set_ylabel("normal force [N]")
    ax.set_title(f"Isolated impact, {gait} gait")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    dts = [1e3 * c["time_step"] for c in conv]
    bx.semilogx(dts, [100 * c["velocity_error"] for c in conv], "o-", color="C1", label="Drake mapped: dq+ error")
    bx.semilogx(
        dts,
        [100 * c["velocity_error_passive_ref"] for c in conv],
        "s--",
        color="C1",
        label="Drake mapped: vs passive ref",
    )
    mj = impacts.get("mujoco")
    if mj is not None:
        bx.axhline(100 * mj["velocity_error"], color="C0", lw=1, label="MuJoCo: dq+ error")
        bx.axhline(100 * mj["velocity_error_passive_ref"], color="C0", ls="--", lw=1, label="MuJoCo: vs passive ref")
    bx.set_xticks(dts, [f"{d:g}" for d in dts])
    bx.minorticks_off()
    bx.set_ylim(0, None)
    bx.set_xlabel("Drake time step [ms] (same K, tau)")
    bx.set_ylabel("relative dq+ error [%]")
    bx.set_title("Drake's impact against its time step")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    fig.suptitle(fit_title(note, fig, 8), fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path, dpi=DPI)


def fig_orbit(orbits: dict, path: Path, note: str = "") -> Path:
    """Relative steady-state error against the ideal orbit: period, step length, dq1-, per gait and engine."""
    gaits = list(orbits)
    labels = [k for k in LABELS if k != "ideal" and any(k in orbits[g] for g in gaits)]
    fig, axes = plt.subplots(1, 3, figsize=(11.5, 4.2))
    width = 0.8 / max(len(labels), 1)
    for ax, key, title in zip(axes, E.ORBIT_KEYS, ("period", "step length", "dq1-")):
        for j, lab in enumerate(labels):
            vals = [
                100 * orbits[g][lab]["rel"][key] if lab in orbits[g] and orbits[g][lab]["status"] in WALKED else np.nan
                for g in gaits
            ]
            ax.bar(
                np.arange(len(gaits)) + (j - (len(labels) - 1) / 2) * width,
                vals,
                width,
                color=COLORS[lab],
                label=LABELS[lab],
            )
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xticks(np.arange(len(gaits)), gaits, fontsize=8)
        ax.set_title(f"{title}: (engine - ideal) / ideal")
        ax.set_ylabel("[%]")
        ax.grid(alpha=0.3, axis="y")
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=len(labels), fontsize=8)
    fig.suptitle(fit_title(note, fig, 8), fontsize=8)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return save_figure(fig, path, dpi=DPI)


def fig_steps(row: dict, path: Path, title: str) -> Path:
    """Per-step period, step length and dq1- of one gait in every engine (from the metrics' ``per_step``)."""
    fig, axes = plt.subplots(3, 1, figsize=(6.6, 7.0), sharex=True)
    for label, r in _ordered(row):
        for ax, key in zip(axes, E.ORBIT_KEYS):
            v = r["per_step"][key]
            ax.plot(np.arange(len(v)), v, "o-", ms=3, lw=1, color=COLORS[label], label=LABELS[label])
    for ax, lab in zip(axes, ("period [s]", "step length [m]", "dq1- [rad/s]")):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("step")
    axes[-1].xaxis.set_major_locator(MaxNLocator(integer=True))
    axes[0].set_title(fit_title(title, fig, 8), fontsize=8)
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=4, fontsize=8)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return save_figure(fig, path, dpi=DPI)


def write_figures(m: dict, out: Path) -> list[Path]:
    """Every figure of the report, from the metrics alone (so they can be redrawn without simulating)."""
    figs = out / "figures"
    g0 = next(iter(m["orbit"]))
    p = m["params"]
    note = settings_line(m)
    return [
        fig_impact(m["impact"][g0], m["impact_convergence"], figs / "impact.png", p["m_total"] * p["g"], note, gait=g0),
        fig_orbit(
            m["orbit"], figs / "orbit_errors.png", f"{m['n_steps']} steps, mean of the last 10, HZD at 1 kHz. {note}"
        ),
        fig_steps(m["orbit"][g0], figs / steps_figure(g0), f"{g0} gait. {note}"),
    ]


def settings_line(m: dict) -> str:
    """One line naming the settings every figure holds at."""
    mj = m["mujoco_settings"]
    tl = "" if mj.get("torque_limit") is None else f"; motor limit {mj['torque_limit']:g} N m"
    return (
        f"{mujoco_label(m)}: {1e3 * mj['timestep']:g} ms, solref {'/'.join(f'{x:g}' for x in mj['solref'])}; "
        f"Drake mapped: SAP {1e3 * mj['timestep']:g} ms, K and tau from solref; Drake defaults: lagged 1 ms; "
        f"foot sphere {1e3 * mj['foot_radius']:g} mm, friction {mj['friction']:g}{tl}"
    )


# ---------------------------------------------------------------------- markdown
def _v(x, fmt="{:.4f}") -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else fmt.format(x)


def settings_section(m: dict) -> list[str]:
    """The settings every number below holds at."""
    mj = m["mujoco_settings"]
    rows = [["engine", "time step", "contact law", "stiffness K (static, measured)", "dissipation", "friction"]]
    rows.append(
        [
            mujoco_label(m),
            f"{1e3 * mj['timestep']:g} ms, {mj['integrator']}",
            f"soft constraint, {mj['cone']} cone, noslip {mj['noslip_iterations']}",
            f"solref {'/'.join(f'{x:g}' for x in mj['solref'])}, solimp {'/'.join(f'{x:g}' for x in mj['solimp'][:3])}",
            "(in solref)",
            f"{mj['friction']:g}",
        ]
    )
    for gname, d in m["drake_settings"].items():
        for label, c in _ordered(d):
            diss = (
                f"relaxation time {1e3 * c['relaxation_time']:.1f} ms"
                if c["relaxation_time"] is not None
                else "Drake default"
            )
            rows.append(
                [
                    f"Drake {label} ({gname})",
                    f"{1e3 * c['time_step']:g} ms, {c['approximation']}",
                    "point contact, exact Coulomb cone",
                    f"{_v(c['stiffness'], '{:.3g}')} N/m set ({c['static_stiffness']:.3g} N/m measured)",
                    diss,
                    f"{c['friction']:g}",
                ]
            )
    return [
        "## Settings\n",
        md_table(rows) + "\n",
        "Drake *mapped*: MuJoCo's solref is a mass-normalised spring-damper on the penetration "
        "(k = 1/(timeconst dampratio)^2, b = 2/timeconst); Drake's SAP point contact is f = K(-phi - tau v)+ in "
        "newtons, so K = m_eff k and tau = b/k with m_eff the sticking impacting foot's effective mass at the "
        "gait's pre-impact state (walker_mj/sim/drake_model.py says what has no mapping: solimp's variation, "
        "the pyramidal cone, impratio, noslip, the integrator). Drake *defaults*: MultibodyPlantConfig() "
        "(1 ms, lagged, stiffness from a 1 mm penetration allowance, stiction tolerance 1e-4 m/s); the foot "
        "sphere (1 mm) and friction are the MJCF's in both.\n",
    ]


def mass_section(m: dict) -> list[str]:
    d, mj = m["mass_matrix"]["drake"], m["mass_matrix"]["mujoco"]
    return [
        "## Mass matrix against J^T De J\n",
        f"Over {d['n_states']} random states, both stance legs: max|M - J^T De J| / max|J^T De J|.\n",
        md_table(
            [
                ["engine", "point-mass model", "with the MJCF's 1e-9 kg m^2 inertias"],
                ["Drake CalcMassMatrix", f"{d['max_rel_error']:.2e}", f"{d['max_rel_error_with_rot_inertia']:.2e}"],
                ["MuJoCo mj_fullM", f"{mj['max_rel_error']:.2e}", f"{mj['max_rel_error_with_rot_inertia']:.2e}"],
            ]
        )
        + "\n",
    ]


def impact_section(m: dict) -> list[str]:
    rows = [
        [
            "gait",
            "engine",
            "dq+ [rad/s]",
            "dq+ error",
            "vs passive ref",
            "impulse [N s]",
            "impulse error",
            "duration [ms]",
            "peak pen. [mm]",
        ]
    ]
    for gname, d in m["impact"].items():
        ideal = _ordered(d)[0][1]
        rows.append(
            [
                gname,
                "ideal",
                " ".join(f"{x:.4f}" for x in ideal["dq_plus_ideal"]),
                "",
                "",
                " ".join(f"{x:.3f}" for x in ideal["impulse_ideal"]),
                "",
                "0",
                "0",
            ]
        )
        for label, r in _ordered(d):
            rows.append(
                [
                    gname,
                    LABELS[label],
                    " ".join(f"{x:.4f}" for x in r["dq_plus"]),
                    f"{100 * r['velocity_error']:.2f} %",
                    f"{100 * r['velocity_error_passive_ref']:.2f} %",
                    " ".join(f"{x:.3f}" for x in r["impulse"]),
                    f"{100 * r['impulse_error']:.2f} %",
                    f"{1e3 * r['duration']:.2f}",
                    f"{1e3 * r['peak_penetration']:.3f}",
                ]
            )
    conv = [
        [
            "Drake mapped time step [ms]",
            "dq+ error",
            "vs passive ref",
            "impulse error",
            "duration [ms]",
            "peak pen. [mm]",
        ]
    ]
    for c in m["impact_convergence"]:
        conv.append(
            [
                f"{1e3 * c['time_step']:g}",
                f"{100 * c['velocity_error']:.2f} %",
                f"{100 * c['velocity_error_passive_ref']:.2f} %",
                f"{100 * c['impulse_error']:.2f} %",
                f"{1e3 * c['duration']:.2f}",
                f"{1e3 * c['peak_penetration']:.3f}",
            ]
        )
    return [
        "## Isolated impact\n",
        "From each gait's pre-impact state, torques zero, old stance foot released at the first contact; the "
        "transient ends when the impacting foot's normal force falls below m_tot g after its peak. dq+ in the "
        "new stance leg's coordinates; 'vs passive ref': against the ideal dq+ followed by the transient's "
        "duration of zero-torque single support (removes gravity acting during a finite impact). The impulse is "
        "the impacting foot's, integrated over the transient (it carries the weight meanwhile).\n",
        md_table(rows) + "\n",
        f"\nDrake mapped at smaller time steps (same K and tau), {next(iter(m['orbit']))} gait:\n",
        md_table(conv) + "\n",
        "\n![impact](figures/impact.png)\n",
    ]


def orbit_section(m: dict) -> list[str]:
    rows = [
        [
            "gait",
            "engine",
            "status",
            "steps",
            "period [s]",
            "spread [ms]",
            "err",
            "step length [m]",
            "err",
            "dq1- [rad/s]",
            "err",
            "slip/step [mm]",
            "wall [s]",
        ]
    ]
    for gname, d in m["orbit"].items():
        for label, r in _ordered(d):
            st = r["steady"] or {}
            ok = r["status"] in WALKED
            rows.append(
                [
                    gname,
                    LABELS[label],
                    r["status"],
                    str(r["n_steps"]),
                    _v(st.get("period")),
                    _v(1e3 * st["period_spread"] if st else None, "{:.1f}"),
                    pct(r["rel"]["period"], sign=True) if ok else "—",
                    _v(st.get("step_length")),
                    pct(r["rel"]["step_length"], sign=True) if ok else "—",
                    _v(st.get("dq1_minus")),
                    pct(r["rel"]["dq1_minus"], sign=True) if ok else "—",
                    _v(1e3 * r["slip_to_touchdown"], "{:+.3f}"),
                    f"{r['wall_s']:.1f}",
                ]
            )
    ratio = [["gait", "Drake mapped / MuJoCo", "Drake defaults / MuJoCo"]]
    for gname, d in m["wall_ratio"].items():
        ratio.append([gname, _v(d.get("drake_mapped"), "{:.1f}"), _v(d.get("drake_defaults"), "{:.1f}")])
    return [
        "## Closed-loop orbit\n",
        f"{m['n_steps']} steps per engine from the gait's post-impact state, the same HZD controller "
        f"({gains_text(m.get('gains'))}, impact-aware outputs) at 1 kHz and the same arming, zero torque during the "
        f"impact, release of the old stance foot at first contact and the stance switch once the impact's "
        f"compression is over on the contact; steady state = mean of the last 10 steps; err = "
        f"(engine - ideal) / ideal; spread: max - min of the period over those 10 steps; slip/step: the stance "
        f"foot's rolling-corrected contact point from the stance "
        f"switch to the next first contact, from each run's 1 kHz trajectory (the same measure for both compliant "
        f"engines). Statuses are the engines' own. The command's exit code judges the configurations asked for "
        f"(the ideal engine, MuJoCo, Drake mapped); Drake defaults is a reference this report adds, shown but "
        f"not judged.\n",
        md_table(rows) + "\n",
        f"\n![orbit errors](figures/orbit_errors.png)\n\n![steps, {next(iter(m['orbit']))} gait]"
        f"(figures/{steps_figure(next(iter(m['orbit'])))})\n",
        f"Wall time of the {m['n_steps']}-step runs above, measured in this one run ({m['machine']}):\n",
        md_table(ratio) + "\n",
    ]


def write_markdown(m: dict, out: Path, discussion: str) -> Path:
    """``out/report.md`` from the metrics."""
    L = [
        "# Three engines: ideal hybrid model, MuJoCo, Drake\n",
        f"Gaits: {', '.join(m['orbit'])}. Generated by `{m['command']}`.\n",
    ]
    L += settings_section(m) + mass_section(m) + impact_section(m) + orbit_section(m)
    L += ["## Which residuals both compliant engines share\n", discussion]
    L.append(f"---\n{made_with(m['provenance'])}\n")
    return atomic_write_text(out / "report.md", "\n".join(L))


# ---------------------------------------------------------------------- the whole report
def _impacts(gait, engines, settings) -> dict:
    out = {}
    if "mujoco" in engines:
        out["mujoco"] = E.mujoco_impact(gait, settings)
    if "drake" in engines:
        for label, c in E.drake_settings(gait, settings).items():
            out[f"drake_{label}"] = E.drake_impact(gait, c)
    return out


def _wall_ratio(row: dict) -> dict:
    mj = row.get("mujoco")
    if mj is None:
        return {}
    return {k: row[k]["wall_s"] / mj["wall_s"] for k in ("drake_mapped", "drake_defaults") if k in row}


def build_engines_report(
    gaits,
    out: str | Path,
    n_steps: int = 30,
    engines=("ideal", "mujoco", "drake"),
    command: str = "walker-mj compare --engines ideal,mujoco,drake",
    radius_steps: int = 20,
    progress=None,
    settings=None,
) -> dict:
    """Run the three-engine comparison for ``gaits`` and write ``out/report.md``, figures, ``metrics.json``.

    Args:
        gaits: The gaits (the first one gets the per-step figure and the time-step study).
        out: Output folder.
        n_steps: Steps per engine and gait (>= 12: the steady state averages the last 10).
        engines: Engines besides the ideal reference ("mujoco", "drake").
        command: The command line recorded in the report.
        radius_steps: Steps per run of the foot-radius attribution (first gait).
        progress: Optional callable(str) for progress lines.
        settings: MuJoCo's :class:`~walker_mj.sim.mujoco_settings.MujocoSettings` (default: the MJCF's);
            Drake's are mapped from their contact, their ``torque_limit`` holds in every engine.

    Returns:
        The metrics dict (also written to ``metrics.json``).
    """
    say = progress or (lambda msg: None)
    settings = settings if settings is not None else MujocoSettings.from_mjcf()
    out = Path(out)
    g0 = gaits[0]
    m: dict = {
        "command": command,
        "n_steps": n_steps,
        "engines": list(engines),
        "machine": f"{platform.machine()}, {cpu_model()}",
        "versions": {"mujoco": mujoco.__version__, "drake": importlib.metadata.version("drake")},
        "provenance": stamp(),
        "params": g0.params.to_dict() | {"m_total": g0.params.m_total},
        "mujoco_settings": settings.to_dict(),
        "torque_limit": settings.torque_limit,
        "drake_settings": {},
        "impact": {},
        "orbit": {},
        "wall_ratio": {},
        "gains": {"kp": E.KP, "kd": E.KD},
    }
    say("[engines] mass matrices")
    m["mass_matrix"] = {"drake": E.drake_mass_matrix_error(g0.params), "mujoco": dynamics.mass_matrix_error(g0.params)}
    rows = {}
    for gait in gaits:
        name = _gait_name(gait)
        m["drake_settings"][name] = {
            k: c.to_dict() | {"static_stiffness": E.static_stiffness(c, gait.params)}
            for k, c in E.drake_settings(gait, settings).items()
        }
        say(f"[engines] {name}: isolated impacts")
        m["impact"][name] = _impacts(gait, engines, settings)
        rows[name] = E.orbit_row(gait, n_steps, engines, progress=say, settings=settings)
        m["orbit"][name] = rows[name]
        m["wall_ratio"][name] = _wall_ratio(rows[name])
    say("[engines] Drake impact against its time step")
    m["impact_convergence"] = E.drake_impact_convergence(g0, settings=settings)
    if "mujoco" in engines and "drake" in engines:
        say("[engines] foot-radius attribution (MuJoCo and Drake mapped)")
        m["foot_radius_steps"] = radius_steps
        m["foot_radius_study"] = E.foot_radius_study(g0, n_steps=radius_steps, settings=settings)
    m = clean(m, drop=("run",))
    with staged_folder(out) as stage:  # the report is published whole, or not at all
        atomic_write_json(stage / "metrics.json", m)
        write_figures(m, stage)
        write_markdown(m, stage, discussion(m))
    say(f"[engines] wrote {out}/report.md, metrics.json, figures/")
    return m


def _pcts(vals) -> str:
    return ", ".join(pct(v, sign=True) for v in vals)


def discussion(m: dict) -> str:
    """The shared-residual discussion, every number from ``m`` (default gait first)."""
    g0 = next(iter(m["impact"]))
    imp, conv = m["impact"][g0], m["impact_convergence"]
    L = []
    mm_ = m["mass_matrix"]
    L.append(
        f"* **Multibody model: nothing.** Drake's and MuJoCo's mass matrices differ from J^T De J by "
        f"{mm_['drake']['max_rel_error']:.1e} and {mm_['mujoco']['max_rel_error']:.1e}, the MJCF's 1e-9 kg m^2 "
        f"rotational inertias (with them: {mm_['drake']['max_rel_error_with_rot_inertia']:.0e}, "
        f"{mm_['mujoco']['max_rel_error_with_rot_inertia']:.0e}). Every residual below is contact or geometry."
    )
    mj, dm, dd = imp.get("mujoco"), imp.get("drake_mapped"), imp.get("drake_defaults")
    if mj and dm:
        L.append(
            f"* **The finite impact: shared.** With the mapped contact law Drake's dq+ error is "
            f"{100 * dm['velocity_error']:.2f} % at 0.2 ms and {100 * conv[-1]['velocity_error']:.2f} % at "
            f"{1e3 * conv[-1]['time_step']:g} ms, MuJoCo's {100 * mj['velocity_error']:.2f} % at 0.2 ms: "
            f"{_agreement(conv[-1]['velocity_error'], mj['velocity_error'])}. Against the ideal dq+ followed by "
            f"passive single support over the transient, both fall to {100 * mj['velocity_error_passive_ref']:.2f} % "
            f"(MuJoCo) and {100 * conv[-1]['velocity_error_passive_ref']:.2f} % (Drake, "
            f"{1e3 * conv[-1]['time_step']:g} ms): the residual is the impact's duration "
            f"({1e3 * mj['duration']:.1f} ms, {1e3 * conv[-1]['duration']:.1f} ms) while gravity and the passive "
            f"dynamics act and the impacting foot carries the weight (impulse error "
            f"{100 * mj['impulse_error']:.1f} %, {100 * conv[-1]['impulse_error']:.1f} %). It belongs to compliant "
            f"contact at this stiffness, not to MuJoCo."
        )
        L.append(
            f"* **At equal time step: the discretisation differs.** The contact's velocity time scale "
            f"m_eff/(K tau) = timeconst/2 = {1e3 * m['mujoco_settings']['solref'][0] / 2:.2f} ms is about one step. "
            f"MuJoCo evaluates the reference acceleration at the step's starting velocity, Drake's SAP force at its "
            f"end velocity (implicit); at 0.2 ms Drake's impact is longer ({1e3 * dm['duration']:.1f} ms) and "
            f"deeper ({1e3 * dm['peak_penetration']:.2f} mm vs {1e3 * mj['peak_penetration']:.2f} mm), and its "
            f"error ({100 * dm['velocity_error']:.2f} %) shrinks only with the time step."
        )
    if dd:
        L.append(
            f"* **Drake's defaults** (1 ms, lagged, K from a 1 mm allowance) give a soft, long impact "
            f"({1e3 * dd['duration']:.1f} ms, {1e3 * dd['peak_penetration']:.2f} mm, dq+ error "
            f"{100 * dd['velocity_error']:.1f} %, {100 * dd['velocity_error_passive_ref']:.1f} % against the passive "
            f"reference): the same mechanism, larger."
        )
    L += _orbit_discussion(m)
    return "\n".join(L) + "\n"


def _radius_split(big: dict, small: dict, ratio: float, spread: float) -> str:
    """Split the period error at the large radius into a part linear in the radius and the rest."""
    if any(d.get(k) is None for d in (big, small) for k in ("mujoco", "drake_mapped")):
        return "(a run did not finish: no split)"
    geo = {k: (big[k] - small[k]) / (1.0 - ratio) for k in ("mujoco", "drake_mapped")}
    both = all(abs(small[k]) < abs(big[k]) for k in geo)
    same = abs(geo["mujoco"] - geo["drake_mapped"]) < spread
    verb = "reduces the error in both engines" if both else "does not reduce the error in both engines"
    return (
        f"The smaller sphere {verb}. "
        f"Taken as linear in the radius (the sphere rolls: a curved foot), the geometric part is "
        f"{_pcts([geo['mujoco']])} (MuJoCo) and {_pcts([geo['drake_mapped']])} (Drake); the two differ by "
        f"{'less' if same else 'more'} than the step-to-step period spread ({100 * spread:.2f} %), so "
    ) + (
        "a sphere foot's geometry is a shared residual of a few tenths of a percent in the period."
        if both and same
        else "this experiment does not resolve a common geometric part."
    )


def _impact_loss(m: dict, gait: str, label: str):
    """Relative loss of |dq1+| of an engine's isolated impact against the ideal map."""
    r = m["impact"].get(gait, {}).get(label)
    return None if r is None else 1.0 - abs(r["dq_plus"][0]) / abs(r["dq_plus_ideal"][0])


def _orbit_discussion(m: dict) -> list[str]:
    L = []
    labs = [k for k in ("mujoco", "drake_mapped", "drake_defaults") if any(k in d for d in m["orbit"].values())]
    per, follows = {}, []
    for g, d in m["orbit"].items():
        per[g] = [d[k]["rel"]["period"] if k in d and d[k]["status"] in WALKED else None for k in labs]
        loss = [_impact_loss(m, g, k) for k in labs]
        pairs = sorted((lo, pe) for lo, pe in zip(loss, per[g]) if lo is not None and pe is not None)
        if len(pairs) > 1 and all(b[1] > a[1] for a, b in zip(pairs, pairs[1:])):
            follows.append(g)
    txt = "; ".join(f"{g}: " + _pcts(v) for g, v in per.items())
    loss_txt = "; ".join(
        f"{g}: " + ", ".join(f"{100 * _impact_loss(m, g, k):.1f} %" for k in labs if _impact_loss(m, g, k) is not None)
        for g in m["orbit"]
    )
    others = [g for g in m["orbit"] if g not in follows]
    flips = [
        g
        for g, v in per.items()
        if "mujoco" in labs
        and "drake_mapped" in labs
        and None not in (v[labs.index("mujoco")], v[labs.index("drake_mapped")])
        and v[labs.index("mujoco")] * v[labs.index("drake_mapped")] < 0
    ]
    L.append(
        f"* **Orbit period** ({', '.join(LABELS[k] for k in labs)}): {txt}. The isolated impacts' loss of "
        f"|dq1+| is, in the same order, {loss_txt}. "
        + (
            f"The period error is ordered like that loss on {', '.join(follows)}"
            + (f", not on {', '.join(others)}" if others else "")
            if follows
            else "The period error is ordered like that loss on no gait"
        )
        + "; the ordering alone does not prove the cause. "
        + (
            f"MuJoCo and Drake mapped disagree in sign on {', '.join(flips)}: there the orbit residual is not "
            f"shared and is not attributed here."
            if flips
            else "MuJoCo and Drake mapped agree in sign on every gait."
        )
    )
    fr = m.get("foot_radius_study")
    if fr:
        (r_big, big), (r_small, small) = sorted(fr.items(), key=lambda kv: -float(kv[0]))[:2]
        g0 = next(iter(m["orbit"]))
        spread = max(
            m["orbit"][g0][k]["steady"]["period_spread"] / m["orbit"][g0][k]["steady"]["period"]
            for k in ("mujoco", "drake_mapped")
        )
        L.append(
            f"* **Foot sphere** ({g0} gait, {m['foot_radius_steps']} steps): with the radius "
            f"{1e3 * float(r_big):g} mm -> {1e3 * float(r_small):g} mm the period error goes "
            f"{_pcts([big['mujoco']])} -> {_pcts([small['mujoco']])} (MuJoCo) and "
            f"{_pcts([big['drake_mapped']])} -> {_pcts([small['drake_mapped']])} (Drake mapped). "
            + _radius_split(big, small, float(r_small) / float(r_big), spread)
        )
    peaks = "; ".join(
        f"{g}: " + ", ".join(f"{LABELS[k]} {r['steady']['peak_torque']:.1f}" for k, r in _ordered(d) if r["steady"])
        for g, d in m["orbit"].items()
    )
    ratios = [
        r["steady"]["peak_torque"] / d["ideal"]["steady"]["peak_torque"]
        for d in m["orbit"].values()
        for k, r in d.items()
        if k != "ideal" and r["steady"] and d["ideal"]["steady"]
    ]
    if ratios:
        L.append(
            f"* **Peak torque per step** [N m]: {peaks}. Every compliant run needs {min(ratios):.2f}-"
            f"{max(ratios):.2f} times the ideal model's peak, in both engines and both Drake settings alike: shared, "
            f"not one engine's -- it belongs to the finite impact or to the loop rules both engines run (zero "
            f"torque through the impact), which this report does not separate."
        )
    slips = {
        g: {k: r.get("slip_to_touchdown") for k, r in _ordered(d) if k != "ideal" and r["status"] in WALKED}
        for g, d in m["orbit"].items()
    }
    txt = "; ".join(
        f"{g}: " + ", ".join(f"{LABELS[k]} {1e3 * v:+.3f} mm" for k, v in d.items() if v is not None)
        for g, d in slips.items()
    )
    L.append(
        f"* **Stance-foot travel per step** (switch to next first contact): {txt}. Soft friction is engine "
        f"specific: MuJoCo's noslip post-processing against Drake's regularised friction (SAP's own, lagged's "
        f"1e-4 m/s stiction tolerance). This table uses each run's trajectory, the same measure for both "
        f"engines (MuJoCo's StepRecord.slip measures the rolling contact point itself)."
    )
    return L


def _agreement(drake_err: float, mujoco_err: float) -> str:
    """How Drake's converged impact error compares with MuJoCo's, in words with the gap in points."""
    gap = 100 * (drake_err - mujoco_err)
    if abs(gap) < 0.5:
        return f"the same spring-damper converges to MuJoCo's figure in a second engine ({gap:+.2f} points)"
    return (
        f"the mapped spring-damper stays {abs(gap):.1f} points {'above' if gap > 0 else 'below'} MuJoCo's figure "
        "(the mapping takes solref only; MuJoCo's impact also passes through solimp's impedance)"
    )
