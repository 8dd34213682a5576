"""``walker-mj compare``: a gait of any robot in the registered engines (:func:`walker_mj.engines.get`, a plugin's
included), one after the other in this process, against its ideal walk and its designed orbit.

The report: each walk's status as the loop judges it, its period against the designed orbit's, its steady state
(the last ``tail`` steps) and its last step's joints over the phase against the ideal walk's (the targets), the
stance foot's bounces, slide and friction, the knees' largest angle; the analytic model against the engines' own
(:mod:`walker_mj.compare.dynamics`, :mod:`walker_mj.compare.free_dynamics`) and, where MuJoCo walks, the sections of
:mod:`walker_mj.compare.report_sections`.  The settings slice walks MuJoCo at its own defaults and at the settings
given with one field at a time set to its default (rows scored).  Writes into the report folder

    report.md          the targets met, the table, the statuses as the loop words them and the slice, stamped
                       (engines, CPU, load)
    metrics.json       the document without the per-step records: the targets (``headline``), the rows, the slice,
                       the model cross-check
    runs.json          every run's per-step records, the rows and the measured wall times
    periods.png        step period per step against the designed orbit's
    joints.png         the last step's actuated joints over the phase in each walk that records its phase
    contact_study.json the settings slice alone (with ``--contact-study``), reusable: ``--study-json``

Wall times are this machine's (the CPU named in the stamp) with whatever else runs on it: the report gives the load.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from pathlib import Path

import numpy as np

from walker_mj import engines
from walker_mj.compare import drake_impact, dynamics, free_dynamics, ground_force, impact_aware, mujoco_poincare
from walker_mj.compare import report_sections, robot_impact, walk_impacts
from walker_mj.compare.closed_loop import block, last_step_rms, steady_state
from walker_mj.compare.report_sections import FIXED_POINT_TOL, FREE_TARGET, IMPACT_TARGETS, STANCE_FORCE_ERRORS
from walker_mj.compare.report_sections import measured
from walker_mj.exceptions import WalkerError
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.model.planar import PlanarModel
from walker_mj.provenance import made_with, stamp
from walker_mj.sim import contact_figures
from walker_mj.sim.mujoco_settings import MujocoSettings, default_settings, preset
from walker_mj.walk.outcome import COMPLETED
from walker_mj.sim.planar_poincare import poincare_jacobian
from walker_mj.util.atomic import atomic_write_json, atomic_write_text, staged_folder
from walker_mj.util.jsonfile import read_json
from walker_mj.util.report import md_lines

MODEL_STATES = 20
"""Random states (seeded) of the model cross-check, each with both legs as stance, and touchdown states of its
impact check."""

FILES = ("report.md", "metrics.json", "runs.json", "periods.png", "joints.png")
"""The files the report writes (relative to its folder)."""

STUDY_FILE = "contact_study.json"
"""The settings slice alone, written with it and read back by ``--study-json`` (:func:`load_study`)."""

ORBIT_KEYS = ("period", "step_length", "dq1_minus")
"""The steady-state figures compared with the ideal walk's."""

LAWS = {"fl": "feedback-linearising HZD", "clf-qp": "RES-CLF QP with the motor box (pd reference)"}
"""How the report names each built-in controller (a plugin's by its name)."""

DEFAULTS = "mujoco-default"
"""The preset of MuJoCo's own defaults (the slice's other end)."""

TARGETS = (
    ("period", "steady state: period, rel. error", 0.01),
    ("step_length", "steady state: step length, rel. error", 0.01),
    ("dq1_minus", "steady state: dq1-, rel. error", 0.02),
)
"""(key, measure, target) of each judged engine's steady state against the ideal walk's (the issue's targets)."""

Q_RMS_TARGET = 0.02
"""Target of the joints' RMS over the phase, an engine's last step against the ideal walk's [rad]
(:func:`~walker_mj.compare.closed_loop.last_step_rms`)."""

IMPACT_TARGET = 0.05
"""Target of the walk's impacts against the rigid map (:mod:`walker_mj.compare.walk_impacts`), |dq error|/|dq+|."""

IMPACT_AWARE_STEPS = 20
"""Steps of each MuJoCo walk of the impact-aware comparison (at most the report's)."""

MODEL_TARGET = 1e-6
"""Target of the analytic model against MuJoCo's (mass matrix and bias forces, relative to their scale)."""


@dataclasses.dataclass(frozen=True)
class RegistryCompare:
    """What one comparison walks.

    Attributes:
        engines: The engines besides ``ideal`` (registered names).
        steps: Steps per walk (>= tail + 2: the steady state averages the last ``tail``).
        tail: Steps of the steady state.
        settings: MuJoCo settings, given to the engines that take them (``takes_settings``; None: the matched
            contact).
        slice_steps: Steps per walk of the settings slice (None: no slice and no MuJoCo-defaults row).
        torque_limit: Motor limit in every engine [N m] (None: none).
        controller: The output controller's name (``fl``, ``clf-qp`` or a plugin's).
        command: The command line the report records.
    """

    engines: tuple[str, ...] = ("mujoco",)
    steps: int = 40
    tail: int = 10
    settings: MujocoSettings | None = None
    slice_steps: int | None = None
    torque_limit: float | None = None
    controller: str = "fl"
    command: str = "walker-mj compare"


@dataclasses.dataclass(frozen=True)
class Case:
    """One walk of the table: its label, engine, MuJoCo settings (None: the engine takes none) and whether the
    comparison's verdict reads it (the slice's MuJoCo-defaults row is a reference, not judged)."""

    label: str
    engine: str
    settings: MujocoSettings | None = None
    judged: bool = True


def cases(spec: RegistryCompare) -> list[Case]:
    """The walks of the table: the ideal one first, then each engine asked for (MuJoCo at the settings given, and at
    its own defaults with the slice; Drake with its contact mapped from the MJCF, and at its own defaults as an
    unjudged reference; any other registered engine under its name, with MuJoCo's settings if it takes them)."""
    st = spec.settings or default_settings()
    out = [Case("ideal", "ideal")]
    for name in (e for e in spec.engines if e != "ideal"):
        if name == "mujoco":
            out.append(Case(f"mujoco ({st.name})", "mujoco", st))
            if spec.slice_steps and st.name != DEFAULTS:
                out.append(Case("mujoco (MuJoCo defaults)", "mujoco", preset(DEFAULTS), False))
        elif name == "drake":
            out.append(Case("drake (mapped)", "drake"))
            out.append(Case("drake (Drake defaults)", "drake_defaults", judged=False))
        else:
            out.append(Case(name, name, st if engines.get(name).takes_settings else None))
    return out


def slice_cases(settings: MujocoSettings | None) -> list[tuple[str, MujocoSettings]]:
    """(label, settings) of ``settings`` with each field that MuJoCo's defaults change set to its default."""
    base, defaults = settings or default_settings(), preset(DEFAULTS)
    changed = [
        f.name
        for f in dataclasses.fields(base)
        if f.name != "name" and getattr(base, f.name) != getattr(defaults, f.name)
    ]
    return [(f"{k} = {getattr(defaults, k)!r}", base.replace(**{k: getattr(defaults, k)})) for k in changed]


@dataclasses.dataclass
class Subject:
    """The gait compared and what the report reads of it: the gait on the generic stack
    (:func:`~walker_mj.gait.robot_gait.as_robot_gait`, every robot's, the seed's walker's included), its designed
    orbit, the gains every engine walks it at, the robot's identity and the MJCF's qpos names (the floating base's
    three, then each leg's joints), its model, the gait's and the robot's names."""

    gait: object
    reference: object
    gains: object
    identity: dict
    qpos_names: list[str]
    model: object = None
    name: str = "gait"
    robot: str = ""

    @classmethod
    def of(cls, gait) -> "Subject":
        g = as_robot_gait(gait)
        ident, qpos = g.identity(), ["x", "z", "pitch", *(j.name for j in g.plant.joints)]
        name = getattr(g, "name", "") or "gait"
        return cls(g, g.reference(), g.default_gains, ident, qpos + qpos[3:], g.model(), name, ident["robot"])


def walk(subject: Subject, case: Case, steps: int, spec: RegistryCompare):
    """(run, wall time [s]) of one walk of the gait in ``case``'s engine through the registry."""
    t0 = time.perf_counter()
    law = {"torque_limit": spec.torque_limit, "controller": spec.controller}
    run = engines.get(case.engine).run(subject.gait, steps, settings=case.settings, gains=subject.gains, **law)
    return run, time.perf_counter() - t0


def row(case: Case, run, wall: float, subject: Subject, ideal: dict, tail: int) -> dict:
    """One line of the table: status, steps, period span and error against the designed orbit, steady figures and
    their error against the ideal walk's, contact summary, knee max, wall."""
    period = subject.reference.period
    per = run.column("period")
    err = np.abs(per / period - 1.0) if per.size else np.array([math.nan])
    knees = [i for i, j in enumerate(subject.qpos_names) if "knee" in j]
    knee = float(run.traj["qpos"][:, knees].max()) if "qpos" in run.traj and knees else None
    st = steady_state(run, tail) if run.status in COMPLETED else {}
    return {
        "case": case.label,
        "engine": case.engine,
        "judged": case.judged,
        "status": run.status,
        "message": run.message,
        "steps": run.n_steps,
        "period_min": float(per.min()) if per.size else None,
        "period_max": float(per.max()) if per.size else None,
        "max_period_error": float(err.max()),
        "last_period_error": float(per[-1] / period - 1.0) if per.size else None,
        "dq1_error": (run.steps[-1].dq1_minus / subject.reference.dq1_minus - 1.0) if run.steps else None,
        "steady": {k: st.get(k) for k in ORBIT_KEYS},
        "peak_torque": st.get("peak_torque"),
        "rel": {k: (st[k] - ideal[k]) / abs(ideal[k]) if st and ideal else math.nan for k in ORBIT_KEYS},
        "contact": contact_figures.summary(run.steps),
        "slide": run.info.get("stance_slide") or None,
        "max_knee": knee,
        "wall_s": wall,
        "wall_per_step_ms": 1e3 * wall / max(1, run.n_steps),
    }


def plot(runs: dict, period: float, path: Path, robot: str) -> None:
    """Step period per step in each engine, and the ok walks' error against the designed orbit [%]."""
    from walker_mj.plots import plt, save_figure  # matplotlib is heavy: loaded when a figure is drawn

    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for label, run in runs.items():
        per = run.column("period")
        ax.plot(np.arange(run.n_steps), per, ".-", ms=3, lw=0.8, label=f"{label}: {run.status}")
        if run.status == "ok":
            zoom.plot(np.arange(run.n_steps), 100 * (per / period - 1.0), ".-", ms=3, lw=0.8, label=label)
    ax.axhline(period, color="k", lw=0.8, ls="--", label=f"designed orbit {period:.4f} s")
    ax.set_ylabel("period [s]")
    ax.set_title(f"{robot}: step period in each engine")
    ax.legend(fontsize=7)
    zoom.axhline(0.0, color="k", lw=0.8, ls="--")
    zoom.set_xlabel("step")
    zoom.set_ylabel("period - designed [%]  (ok walks)")
    if zoom.lines[1:]:  # one ok walk at least besides the designed line
        zoom.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def plot_joints(runs: dict, subject: Subject, path: Path) -> None:
    """The last step's actuated coordinates q[1:] of the analytic model over the phase s in each walk that records its
    phase (one panel each)."""
    from walker_mj.plots import plt, save_figure  # matplotlib is heavy: loaded when a figure is drawn

    names = [f"q[{k}]" for k in range(1, subject.gait.hzd.model.n)]  # the model's actuated coordinates
    fig, axes = plt.subplots(len(names), 1, figsize=(7, 1.9 * len(names) + 0.6), sharex=True, squeeze=False)
    for i, (label, run) in enumerate(runs.items()):
        if not run.n_steps or "s" not in run.traj:
            continue
        last = block(run, run.n_steps - 1)
        for k, ax in enumerate(axes[:, 0]):
            ax.plot(last["s"], last["q"][:, k + 1], "-" if i == 0 else "--", color=f"C{i}", lw=1.0, label=label)
    for name, ax in zip(names, axes[:, 0]):
        ax.set_ylabel(f"{name} [rad]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_title(f"{subject.robot}: the last step's joints over the phase")
    if axes[0, 0].lines:
        axes[0, 0].legend(fontsize=7)
    axes[-1, 0].set_xlabel("phase s")
    fig.tight_layout()
    save_figure(fig, path)


def _span(r: dict) -> str:
    return "-" if r["period_min"] is None else f"{r['period_min']:.4f}-{r['period_max']:.4f}"


def _pct(v: float | None, digits: int = 3, sign: str = "+") -> str:
    return "-" if v is None or not math.isfinite(v) else f"{100 * v:{sign}.{digits}f} %"


def _num(v: float | None, fmt: str) -> str:
    return "-" if v is None else f"{v:{fmt}}"


TABLE_HEAD = (
    "walk|status|steps|period min-max [s]|max period error|steady period err|step length err|dq1- err|"
    "peak torque [N m]|knee max [rad]|wall per step [ms]"
).split("|")


def table(rows: list[dict]) -> list[str]:
    """The engines' table."""
    body = [
        [r["case"], r["status"], r["steps"], _span(r), _pct(r["max_period_error"], 2, "")]
        + [_pct(r["rel"][k]) for k in ("period", "step_length", "dq1_minus")]
        + [_num(r.get("peak_torque"), ".1f"), _num(r["max_knee"], ".4f"), f"{r['wall_per_step_ms']:.0f}"]
        for r in rows
    ]
    return md_lines([TABLE_HEAD, *body])


def slide_table(rows: list[dict]) -> list[str]:
    """The stance foot over each walk's last steps, as the loop judged it (:func:`walker_mj.walk.outcome.stance_slide`):
    slip, time off the floor, bounces, and the friction ratio the gait needs against the floor's."""
    judged = [r for r in rows if r.get("slide") and r["slide"].get("tail")]
    if not judged:
        return []
    lines = [
        "",
        "Stance foot over the last steps of each walk with contacts (per step; the ideal foot is pinned):",
        "",
        "| walk | steps | slip [mm] | off the floor [ms] | bounces | friction ratio the gait needs | the floor gives | |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in judged:
        sl = r["slide"]
        need, have = sl.get("friction_needed"), sl.get("friction")
        fr = [f"{v:.2f}" if v is not None else "-" for v in (need, have)]
        short = "short" if need is not None and have is not None and have < need else ""
        lines.append(
            f"| {r['case']} | {sl['tail']} | {1e3 * sl['slip_per_step']:.2f} | {1e3 * sl['airborne_per_step']:.2f} | "
            f"{sl['bounces_per_step']:.1f} | {fr[0]} | {fr[1]} | {short} |"
        )
    return lines


def slice_table(rows: list[dict], steps: int, base: str) -> list[str]:
    """The settings slice's table."""
    head = "MuJoCo setting changed|status|steps|period min-max [s]|max period error|dq1- / designed - 1 (last step)|"
    head += "isolated impact: dq+ error|score"
    body = [
        [r["case"], r["status"], r["steps"], _span(r), _pct(r["max_period_error"], 2, ""), _pct(r["dq1_error"], 2)]
        + [_pct((r.get("impact") or {}).get("dq_plus_error"), 2, ""), _num(r.get("score"), ".2f")]
        for r in rows
    ]
    title = f"## Settings slice: `{base}` with one of MuJoCo's defaults ({steps} steps each)"
    return ["", title, "", *md_lines([head.split("|"), *body]), *report_sections.best_line(rows)]


def _head(doc: dict) -> list[str]:
    ref, spec, ident = doc["reference"], doc["spec"], doc["identity"]
    robot = f"robot `{doc['robot']}`" + (f" (sha256 {ident['robot_sha256'][:12]})" if ident else "")
    law = LAWS.get(spec["controller"], f"`{spec['controller']}`")
    length = "unknown" if ref["step_length"] is None else f"{ref['step_length']:.4f} m"
    return [
        f"# {doc['robot']}: {', '.join(r['case'] for r in doc['rows'])} on gait `{doc['gait']}`",
        "",
        f"Gait `{doc['gait']}` of {robot}, designed orbit ({ref['source']}): period {ref['period']:.6f} s, "
        f"step length {length}, dq1- {ref['dq1_minus']:.4f} rad/s.  Controller: {law}, Kp "
        f"{doc['gains'][0]:g}, Kd {doc['gains'][1]:g}"
        + ("" if spec["torque_limit"] is None else f", motors limited to {spec['torque_limit']:g} N m")
        + f".  {spec['steps']} steps per walk from the gait's post-impact state; steady state: mean of the last "
        f"{spec['tail']} steps, error (engine - ideal) / ideal.  Generated by `{spec['command']}`.",
        "",
        f"MuJoCo settings `{doc['settings']}` (SI units): "
        + ", ".join(f"{k} {v}" for k, v in spec["settings"].items() if k not in ("name", "torque_limit"))
        + ".",
        "",
    ]


def markdown(doc: dict) -> str:
    """The report's text from its document (:func:`build_registry_report`)."""
    load, rows = doc["load_average"], doc["rows"]
    lines = [
        *_head(doc),
        *headline_table(doc["headline"]),
        *table(rows),
        "",
        "Statuses other than `ok`, as the loop words them:",
        "",
    ]
    lines += [f"* {r['case']}: {r['message']}" for r in rows if r["status"] != "ok"] or ["* none"]
    contact = [f"* {r['case']}: {r['contact']}" for r in rows if r["contact"]]
    lines += ["", "Stance-foot bounces, time off the floor and slide, where not zero:", "", *contact] if contact else []
    lines += slide_table(rows)
    impacts = [(r["case"], r["impacts"]) for r in rows if r.get("impacts")]
    lines += ["", "Impacts in the walk against the rigid map (walker_mj.compare.walk_impacts):", ""] if impacts else []
    lines += [
        f"* {case}: over the last {i['steps']} touchdowns, |dq at the stance switch - rigid dq+| / |dq+| "
        f"{100 * i['dq_plus_error']:.2f} % (mean), {100 * i['dq_plus_error_max']:.2f} % (max); impact "
        f"{1e3 * i['duration']:.2f} ms"
        for case, i in impacts
    ]
    lines += [
        "",
        "Wall time per step: the whole walk's wall time (start-up included) over its steps, the walks run one after "
        "the other in one process. Peak torque: the mean over the steady state's steps of each step's largest motor "
        "torque. Knee max: the largest knee angle in the sampled trajectory (upper limit 0: no hyperextension; '-': "
        "no knees, or no trajectory recorded). Load average (1 min) at the start and the end: "
        f"{load[0]:.1f}, {load[1]:.1f} on {doc['cpus']} CPUs. The MuJoCo period's resolution is its time step.",
        "",
        "![periods](periods.png)",
        "",
        "![joints over the phase, last step](joints.png)",
    ]
    if doc["slice"]:
        lines += slice_table(doc["slice"], doc["slice_steps"], doc["settings"])
    lines += report_sections.impact_section(doc.get("impact"), doc["settings"])
    lines += drake_impact.section(doc.get("drake_impact"))
    lines += impact_aware.section(doc.get("impact_aware"))
    lines += poincare_section(doc.get("poincare"))
    lines += report_sections.poincare_section(doc.get("mujoco_poincare"), doc.get("poincare"))
    lines += ground_force.section(doc.get("ground_force"))
    lines += model_section(doc.get("model_check"))
    lines += ["", made_with(doc["provenance"]), ""]
    return "\n".join(lines)


def model_check(subject: Subject, drake: bool = False, count: int = MODEL_STATES) -> dict:
    """The robot walked (its analytic model, :class:`~walker_mj.model.planar.PlanarModel`) against the engines' own
    models: MuJoCo on the generated MJCF, Pinocchio on the generated URDF (None where it is not installed), Drake's
    mass matrix (``drake``: Drake is walked; else None), and the impact map's physics
    (:mod:`walker_mj.compare.dynamics`)."""
    robot = subject.gait.plant
    model = PlanarModel(robot)
    states = dynamics.model_states(model, count)
    try:
        pin = dynamics.pinocchio_residuals(robot, states, model)
    except ImportError:  # Pinocchio is the [test] extra's
        pin = None
    impact = dynamics.impact_residuals(model, dynamics.touchdown_states(model, count))
    return {
        "states": count,
        "mujoco": dynamics.mujoco_residuals(robot, states, model),
        "pinocchio": pin,
        "drake": dynamics.drake_residuals(robot, states, model) if drake else None,
        "impact": impact,
        "free": free_dynamics.free_residuals(robot, states, model),
    }


def ideal_poincare(gait, gains) -> dict:
    """The full-order Poincare map of the ideal hybrid model at the designed orbit's post-impact state under the
    feedback-linearising HZD law at ``gains`` (:func:`~walker_mj.sim.planar_poincare.poincare_jacobian`,
    2 n coordinates): its eigenvalues, the largest modulus, and the zero dynamics' delta^2 it should equal (the
    transverse eigenvalues are small under feedback linearisation; Westervelt et al. 2007, ch. 6)."""
    q, dq = gait.post_impact_state()
    ev = mujoco_poincare.eigen(poincare_jacobian(gait.hzd, np.concatenate([q, dq]), gains.kp, gains.kd))
    return {
        "eigenvalues": ev,
        "dominant": float(np.abs(complex(*ev[0]))),
        "delta2": float(gait.zero_dynamics.delta2),
        "gains": [gains.kp, gains.kd],
    }


def poincare_section(pc: dict | None) -> list[str]:
    """The ideal Poincare map's lines (nothing when it was not computed)."""
    if not pc:
        return []
    rest = ", ".join(f"{math.hypot(*e):.1e}" for e in pc["eigenvalues"][1:4])
    return [
        "",
        "## The ideal hybrid model's full-order Poincare map",
        "",
        f"At the designed orbit, feedback linearisation at Kp {pc['gains'][0]:g}, Kd {pc['gains'][1]:g} "
        f"(walker_mj.sim.planar_poincare, central differences on {len(pc['eigenvalues'])} coordinates): largest "
        f"|eigenvalue| {pc['dominant']:.5f} (the zero dynamics' delta^2: {pc['delta2']:.5f}; below 1: the orbit is "
        f"stable), the next ones {rest}.",
    ]


def model_section(check: dict | None) -> list[str]:
    """The model cross-check's table and the free dynamics' sentence (nothing on the fallback)."""
    if check is None:
        return []
    keys = ("mass_matrix", "bias", "feet", "com")
    rows = [("MuJoCo (generated MJCF)", check["mujoco"]), ("Pinocchio (generated URDF)", check["pinocchio"])]
    lines = [
        "",
        "## The analytic model against the engines' own models",
        "",
        f"{check['states']} random states (seeded), both legs as stance: the largest residual of each check relative to "
        "the quantity's scale (max |a - b| / max(1, max |b|)); mass matrix: De = J^T M J, bias: He = J^T (M dJ/dt dqe + "
        "bias), feet and centre of mass (x, z) [m] (walker_mj.compare.dynamics).",
        "",
    ]
    cells = [
        [label, *(["not installed"] * 4 if res is None else [f"{res[k]:.1e}" for k in keys])] for label, res in rows
    ]
    if check.get("drake"):
        cells.append(["Drake (generated MJCF)", f"{check['drake']['mass_matrix']:.1e}", "-", "-", "-"])
    lines += md_lines([["engine", "mass matrix", "bias forces", "feet", "centre of mass"], *cells])
    imp = check["impact"]
    lines += [
        "",
        f"Impact map on {check['states']} touchdown states: swing foot velocity after the impact "
        f"{imp['foot_velocity']:.1e} (of max |dq-|), angular momentum about the impacting foot changed by "
        f"{imp['angular_momentum']:.1e} (relative), kinetic energy gained at most {imp['energy_gain']:+.3f} "
        "(relative; an impact loses energy: negative).",
    ]
    if check.get("free"):
        free = check["free"]
        lines += [
            "",
            f"Without contact (walker_mj.compare.free_dynamics): free accelerations under random motor commands "
            f"{free['free_acceleration']:.1e}, energy (data.energy, the stance end at rest) {free['energy']:.1e} "
            "(max rel. error against the model).",
        ]
    return lines


def headline(doc: dict) -> list[dict]:
    """The targets with the measured values (list of {walk, measure, target, measured, met, kind}): the analytic model
    against MuJoCo's (mass matrix, bias forces, free accelerations, energy), the ideal and MuJoCo's Poincare maps,
    MuJoCo's isolated impact and each judged engine's steady state, impacts and last step's joints over the phase
    against the ideal walk's."""
    check, imp, pc = doc.get("model_check") or {}, doc.get("impact") or {}, doc.get("mujoco_poincare") or {}
    mj, free = check.get("mujoco") or {}, check.get("free") or {}
    vs = " against MuJoCo's, max rel. error"
    model = [("mass_matrix", "mass matrix" + vs, MODEL_TARGET, mj), ("bias", "bias forces" + vs, MODEL_TARGET, mj)]
    model += [("dominant", "full-order Poincare map, largest eigenvalue modulus", 1.0, doc.get("poincare") or {})]
    model += [
        ("free_acceleration", "free accelerations" + vs, FREE_TARGET, free),
        ("energy", "energy" + vs, FREE_TARGET, free),
    ]
    out = [_target("ideal" if k == "dominant" else "model", m, t, d[k], "sci") for k, m, t, d in model if k in d]
    for key, name, tgt in IMPACT_TARGETS if "error" not in imp and imp else ():
        out.append(_target("mujoco (isolated impact)", f"impact: {name}", tgt, imp[key], "pct"))
    if "dominant" in pc:
        out.append(_target("mujoco", "MuJoCo's Poincare map, largest eigenvalue modulus", 1.0, pc["dominant"], "sci"))
        if pc["fixed_point_residual"] > FIXED_POINT_TOL:  # linearised off MuJoCo's own orbit: no verdict on it
            off = f"mujoco (off its fixed point by {100 * pc['fixed_point_residual']:.1f} %)"
            out[-1] |= {"met": False, "walk": off}
    for r in (r for r in doc["rows"][1:] if r["judged"]):
        for key, name, target in TARGETS:
            v = r["rel"][key]
            out.append(_target(r["case"], name, target, abs(v) if v is not None else None, "pct"))
        if r.get("impacts"):
            v, m = r["impacts"]["dq_plus_error"], "impacts: dq at the stance switch against rigid dq+"
            out.append(_target(r["case"], m, IMPACT_TARGET, v, "pct"))
        if r.get("q_rms") is not None:
            q = r["q_rms"]
            out.append(_target(r["case"], "joints over the phase, last step, RMS [rad]", Q_RMS_TARGET, q, "sci"))
    return out


def _target(walk: str, measure: str, target: float, value: float | None, kind: str) -> dict:
    met = value is not None and math.isfinite(value) and value <= target
    return {"walk": walk, "measure": measure, "target": target, "measured": value, "met": bool(met), "kind": kind}


def _figure(v: float | None, kind: str) -> str:
    return _pct(v, 2, "") if kind != "sci" or v is None or not math.isfinite(v) else f"{v:.1e}"


def headline_table(rows: list[dict]) -> list[str]:
    """The targets' table."""
    lines = ["## Targets", "", "| walk | measure | target | measured | met |", "|---|---|---|---|---|"]
    for h in rows:
        lines.append(
            f"| {h['walk']} | {h['measure']} | {_figure(h['target'], h['kind'])} | {_figure(h['measured'], h['kind'])} | "
            f"{'yes' if h['met'] else 'no'} |"
        )
    return [*lines, ""]


def load_study(path: str | Path) -> dict:
    """A finished settings slice (``contact_study.json`` of ``--contact-study``), checked: one error naming the file
    when it is not one."""
    p = Path(path)
    data = read_json(p, "contact study file", WalkerError)
    ok = isinstance(data, dict) and isinstance(data.get("slice"), list) and isinstance(data.get("slice_steps"), int)
    if not ok or not all(isinstance(r, dict) and {"case", "status", "steps"} <= set(r) for r in data["slice"]):
        raise WalkerError(f"contact study file '{p}' is not a settings slice (needs 'slice' rows and 'slice_steps')")
    return data


def _walk_all(subject: Subject, spec: RegistryCompare, say, study: dict | None = None) -> tuple[dict, list, list]:
    """(runs by label, rows, slice rows) of :func:`cases` and the settings slice (``study``: a finished one's rows,
    :func:`load_study`, not walked again)."""
    runs, rows, ideal = {}, [], None
    for case in cases(spec):
        run, wall = walk(subject, case, spec.steps, spec)
        runs[case.label] = run
        if ideal is None:  # the reference: the ideal walk's steady state (none when it did not walk)
            ideal = steady_state(run, spec.tail) if run.status in COMPLETED else {}
        rows.append(row(case, run, wall, subject, ideal, spec.tail))
        rows[-1]["q_rms"] = last_step_rms(runs["ideal"], run) if run.status in COMPLETED else None
        contact = case.engine != "ideal" and run.status in COMPLETED
        rows[-1]["impacts"] = walk_impacts.impact_errors(run, subject.model, spec.tail) if contact else None
        say(f"[compare] {case.label}: {run.status}, {run.n_steps} steps, {rows[-1]['wall_per_step_ms']:.0f} ms/step")
    sliced = list(study["slice"]) if study else []
    walked = spec.slice_steps and "mujoco" in spec.engines and not study
    for label, st in slice_cases(spec.settings) if walked else ():
        run, wall = walk(subject, Case(label, "mujoco", st, False), spec.slice_steps, spec)
        sliced.append(row(Case(label, "mujoco", st, False), run, wall, subject, ideal, spec.tail))
        sliced[-1]["impact"] = measured(robot_impact.isolated_impact, subject.gait, st)
        say(f"[compare] slice {label}: {run.status}")
    return runs, rows, sliced


def _impact_aware(subject: Subject, spec: RegistryCompare, say) -> dict | None:
    """:func:`~walker_mj.compare.impact_aware.impact_aware_effect` at the report's MuJoCo settings (up to
    :data:`IMPACT_AWARE_STEPS` steps), where MuJoCo is walked under the feedback-linearising law; else None."""
    if "mujoco" not in spec.engines or spec.controller != "fl":
        return None
    say("[compare] impact-aware outputs against plain ones (MuJoCo)")
    steps = min(IMPACT_AWARE_STEPS, spec.steps)
    return impact_aware.impact_aware_effect(subject.gait, subject.gains, spec.settings, steps, spec.torque_limit)


def _mujoco_sections(subject: Subject, spec: RegistryCompare, settings: MujocoSettings, say) -> dict:
    """The isolated impact, MuJoCo's Poincare map and the stance foot's ground force
    (:mod:`walker_mj.compare.report_sections`) at the report's settings, where MuJoCo is walked (the map under the
    feedback-linearising law without a motor limit only, as the ideal map's); else None each."""
    if "mujoco" not in spec.engines:
        return {"impact": None, "mujoco_poincare": None, "ground_force": None}
    say("[compare] the isolated impact (MuJoCo)")
    imp = measured(robot_impact.isolated_impact, subject.gait, settings)
    fl = spec.controller == "fl" and spec.torque_limit is None
    say("[compare] MuJoCo's Poincare map" if fl else "[compare] MuJoCo's Poincare map: skipped (not the plain fl law)")
    pc = measured(mujoco_poincare.mujoco_poincare, subject.gait, subject.gains, settings) if fl else None
    say("[compare] the stance foot's ground force (MuJoCo against the analytic model)")
    grf = measured(ground_force.stance_force, subject.gait, subject.gains, settings, errors=STANCE_FORCE_ERRORS)
    return {"impact": imp, "mujoco_poincare": pc, "ground_force": grf}


def build_registry_report(
    gait, out: str | Path, spec: RegistryCompare, progress=None, study: dict | None = None
) -> dict:
    """Walk :func:`cases` (and the slice, unless ``study`` gives a finished one: :func:`load_study`) for ``gait``;
    write :data:`FILES` (and :data:`STUDY_FILE` with a slice) into ``out`` (all or none); returns the document
    (``rows``: one per walk, the ideal first; ``headline``: the targets)."""
    say = progress or (lambda msg: None)
    load0 = os.getloadavg()[0]
    subject = Subject.of(gait)
    runs, rows, sliced = _walk_all(subject, spec, say, study)
    st = spec.settings or default_settings()
    doc = {
        "provenance": stamp(),
        "load_average": [load0, os.getloadavg()[0]],
        "cpus": os.cpu_count(),
        "identity": subject.identity,
        "robot": subject.robot,
        "gait": subject.name,
        "designed_period": subject.reference.period,
        "reference": dataclasses.asdict(subject.reference),
        "gains": [subject.gains.kp, subject.gains.kd],
        "settings": st.name,
        "spec": dataclasses.asdict(spec) | {"settings": st.to_dict()},
        "rows": rows,
        "slice": report_sections.scored(sliced),
        "slice_steps": study["slice_steps"] if study else spec.slice_steps,
        "model_check": model_check(subject, drake="drake" in spec.engines),
        "poincare": ideal_poincare(subject.gait, subject.gains),
        "impact_aware": _impact_aware(subject, spec, say),
        "drake_impact": drake_impact.measure(subject.gait, spec.settings) if "drake" in spec.engines else None,
        **_mujoco_sections(subject, spec, st, say),
    }
    doc["headline"] = headline(doc)
    doc["runs"] = {k: r.to_dict() for k, r in runs.items()}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with staged_folder(out) as stage:  # the report is published whole, or not at all
        atomic_write_json(stage / "runs.json", doc)
        atomic_write_json(stage / "metrics.json", {k: v for k, v in doc.items() if k != "runs"})
        if sliced:  # reusable: walker-mj compare --study-json out/contact_study.json
            keys = ("provenance", "robot", "gait", "settings", "slice_steps", "slice")
            atomic_write_json(stage / STUDY_FILE, {k: doc[k] for k in keys})
        plot(runs, doc["designed_period"], stage / "periods.png", subject.robot)
        plot_joints(runs, subject, stage / "joints.png")
        atomic_write_text(stage / "report.md", markdown(doc))
    return doc
