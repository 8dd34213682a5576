"""The runs behind the validation claims: each measure runs once and returns the figures several claims read.

A measure is a function of nothing (the settings it holds at are written in it and in the claims'
``settings`` text) returning a flat dict of figures in the claims' display units (per cent as per-cent
numbers, ms, N m).  :data:`MEASURES` names them; :mod:`walker_mj.validate.claims` points into them.
"""

from __future__ import annotations

import copy
import dataclasses
import importlib.util
import itertools
import math
from pathlib import Path

import numpy as np

from walker_mj import engines
from walker_mj.api import load_gait, simulate
from walker_mj.compare import drake_impact as DI
from walker_mj.compare import dynamics as D
from walker_mj.compare import free_dynamics, ground_force, impact_aware, mujoco_poincare, robot_impact
from walker_mj.compare.closed_loop import phase_rms, steady_state
from walker_mj.compare.compliant_attribution import ensemble, perturbed
from walker_mj.compare.registry_report import MODEL_STATES, ideal_poincare
from walker_mj.engines import build_controller
from walker_mj.gait.gaitfile import Gait, default_gait
from walker_mj.gait.library import resolve_gait
from walker_mj.gait.robot_gait import as_robot_gait, orbit_reference
from walker_mj.model.planar import PlanarModel
from walker_mj.robot import load_robot
from walker_mj.robot.description import Foot
from walker_mj.sim.mujoco_settings import preset, resolve
from walker_mj.validate.claims import CLF_BOX

ARC_GAITS = Path(__file__).resolve().parents[2] / "reports" / "arc_feet" / "gaits"
"""The gaits designed for 1 / 20 / 50 mm arc feet (``scripts/arc_feet.py``): in the checkout, not the wheel."""

MATCHED_LIBRARY = ("speed-0.40", "speed-0.50", "speed-0.60", "speed-0.70", "speed-0.80", "speed-0.90", "speed-1.00")
"""The library gaits of the friction grid (the default gait is ``speed-0.60``)."""

SWING_START = ((0.2, -0.4, math.pi + 0.1), (-1.5, 2.0, 1.0))
"""(q, dq) the free swing is thrown from (the stance end at (0, 0.5) m, moving at (0.3, 1.5) m/s)."""


class Skip(Exception):
    """A measure that cannot run here (a missing extra or file); its claims are skipped, not failed."""


def _pct(x: float) -> float:
    return 100.0 * float(x)


def _tail(run, key: str, tail: int = 10) -> float:
    """The mean of ``key`` over the last ``tail`` steps of ``run`` (nan for a walk too short)."""
    return float(np.mean(run.column(key)[-tail:])) if run.n_steps >= tail else math.nan


def _orbit_err(value: float, reference: float) -> float:
    """100 (value - reference) / |reference| (nan where either is)."""
    return _pct((value - reference) / abs(reference))


def _default():
    """The default gait on the generic stack (the description ``three_link.json``)."""
    return as_robot_gait(default_gait())


def dynamics() -> dict:
    """The seed's walker's analytic model against MuJoCo's (its generated MJCF): mass matrix, free accelerations,
    energy, a free swing."""
    robot = _default().plant
    model = PlanarModel(robot)
    states = D.model_states(model, MODEL_STATES)
    floors = PlanarModel(D.mjcf_inertias(robot))  # the model with the MJCF's floor inertias
    free = free_dynamics.free_residuals(robot, states, model)
    rk4 = free_dynamics.free_swing(robot, *SWING_START, timestep=1e-4, integrator="rk4")
    imp = free_dynamics.free_swing(robot, *SWING_START, timestep=2e-4, integrator="implicitfast")
    return {
        "mass_matrix": D.mujoco_residuals(robot, states, model)["mass_matrix"],
        "mass_matrix_rot": D.mujoco_residuals(robot, states, floors)["mass_matrix"],
        "free_acceleration": free["free_acceleration"],
        "energy_pinned": free["energy"],
        "rk4_energy_drift": rk4["energy_drift_rel"],
        "rk4_state": rk4["state_error"],
        "implicitfast_energy_drift": imp["energy_drift_rel"],
    }


IMPACT_ENSEMBLE = 16
"""Starts of an isolated impact's ensemble: the first contact falls at 16 phases of one timestep (the run starts
``lead = k dt / 16`` earlier, k = 0 .. 15: :func:`walker_mj.compare.robot_impact.transient`).  An impact's errors
are irregular in its start: moving the stance angle by 1e-12 rad moves the matched dq+ error from 1.659 to 1.751 %
(MuJoCo 4.2.0), and the phase of the first contact spreads it over 1.18 - 2.17 %."""


def ensemble_figures(samples: dict[str, list[float]]) -> dict:
    """Each figure's median over an ensemble (``name``) with its range (``name_min``, ``name_max``) and the
    ensemble's size (``ensemble``): the flat dict the claims read."""
    out = {}
    for name, values in samples.items():
        v = np.asarray(values, dtype=float)
        out |= {name: float(np.median(v)), f"{name}_min": float(v.min()), f"{name}_max": float(v.max())}
    return out | {"ensemble": float(len(next(iter(samples.values()))))}


def _impact(name: str) -> dict:
    """The default gait's isolated impact over :data:`IMPACT_ENSEMBLE` starts."""
    st, g = preset(name), _default()
    runs = [robot_impact.isolated_impact(g, st, lead=k * st.timestep / IMPACT_ENSEMBLE) for k in range(IMPACT_ENSEMBLE)]
    figures = {
        "dq_plus": ("dq_plus_error", 100.0),
        "dq_plus_passive": ("dq_plus_error_passive_ref", 100.0),
        "impulse": ("impulse_error", 100.0),
        "duration": ("duration", 1e3),
        "penetration": ("peak_penetration", 1e3),
    }
    return ensemble_figures({k: [scale * r[key] for r in runs] for k, (key, scale) in figures.items()})


def walk_matched() -> dict:
    """Default gait, 40 steps in the ideal engine and in MuJoCo (matched), steady state of the last 10,
    Poincare eigenvalues (ideal full order, MuJoCo finite differences) and the stance ground force."""
    g = _default()
    ideal, mj = (_registered(g, e, 40) for e in ("ideal", "mujoco"))
    si, sm = steady_state(ideal, 10), steady_state(mj, 10)
    rel = lambda k: _pct((sm[k] - si[k]) / abs(si[k])) if si and sm else math.nan  # noqa: E731
    return {
        "status_ok": float(mj.status == "ok" and ideal.status == "ok"),
        "period": rel("period"),
        "step_length": rel("step_length"),
        "dq1_minus": rel("dq1_minus"),
        "q_rms": float(np.mean(phase_rms(ideal, mj)["q_rms"][-10:])),
        "eig_ideal": ideal_poincare(g, g.default_gains)["dominant"],
        "eig_mujoco": mujoco_poincare.mujoco_poincare(g, g.default_gains)["dominant"],
        "grf": _pct(ground_force.stance_force(g, g.default_gains)["rel_rms_settled"]),
        "peak_torque_mujoco": sm.get("peak_torque", math.nan),
    }


def _impact_aware(name: str) -> dict:
    """Peak motor torque after touchdown, 20 MuJoCo steps, impact-aware and plain outputs."""
    g = _default()
    r = impact_aware.impact_aware_effect(g, g.default_gains, preset(name), 20)
    return {"aware": r["impact_aware"]["peak_motor_torque"], "plain": r["plain"]["peak_motor_torque"]}


def design_default() -> dict:
    """The default gait's designed orbit on the generic stack, recomputed (the zero dynamics of ``three_link.json`` on
    the 401-point phase grid; no engine: numpy and scipy)."""
    g = _default()
    return {"period": g.metrics["step_period"], "delta2": g.metrics["delta2"]}


def _registered(gait, engine: str, steps: int, **kw):
    """``steps`` steps of ``gait`` on its plant (the generated MJCF: an arc foot's sphere is its radius) in the
    registered ``engine`` at its defaults (MuJoCo's: the matched contact) and the gait's gains."""
    return engines.get(engine).run(gait, steps, gains=gait.default_gains, **kw)


def arc_designed() -> dict:
    """The gaits designed for 1 / 20 / 50 mm arc feet, 40 MuJoCo steps (matched, sphere = rho), on the generic stack,
    against their designed arc-foot orbit (the generic zero dynamics)."""
    out = {}
    for mm in (1, 20, 50):
        path = ARC_GAITS / f"rho_{mm}mm.json"
        if not path.is_file():
            raise Skip(f"the designed arc-foot gaits are in the checkout ({path} not found)")
        g = as_robot_gait(Gait.load(path))
        ref, run = g.reference(), _registered(g, "mujoco", 40, start=g.post_impact_state())
        out[f"period_{mm}mm"] = _orbit_err(_tail(run, "period"), ref.period)
        out[f"dq1_{mm}mm"] = _orbit_err(_tail(run, "dq1_minus"), ref.dq1_minus)
    return out


ARC_FULL_STEPS = 20
"""Steps of the full-order arc-foot ideal walk under the point-foot controller (its steady state: the last 3).  It
starts on the design's orbit on the arc-foot robot (:meth:`~walker_mj.gait.robot_gait.RobotGait.on_robot`, whose
impact invariance re-solves alpha_0, alpha_1), 1.7 % off in dq1+ from the point-foot law's orbit there, and approaches
it by a factor of about 0.72 a step: after 8 steps its period is still 0.35 % off (AMD EPYC, MuJoCo 4.2.0: 0.7975 s
against 0.79469 s at 30 steps), after 20 below 0.01 %."""


def arc_sweep_20mm() -> dict:
    """The default gait (point-foot design) on a 20 mm sphere, 40 MuJoCo steps, against the point-foot designed orbit
    and the full-order ideal engine on the 20 mm arc-foot model under the same point-foot controller
    (:data:`ARC_FULL_STEPS`)."""
    g, rho = _default(), 0.02
    arc = g.on_robot(dataclasses.replace(g.plant, foot=Foot("arc", rho)))
    ctrl = build_controller(g, g.default_gains, "fl", None)
    full = engines.get("ideal").run(
        arc, ARC_FULL_STEPS, gains=g.default_gains, controller=ctrl, start=arc.post_impact_state()
    )
    on_arc = copy.copy(g)  # the point-foot controller and model, walking arc feet
    on_arc.plant = dataclasses.replace(g.plant, foot=Foot("arc", rho))
    period = _tail(_registered(on_arc, "mujoco", 40, start=on_arc.post_impact_state()), "period")
    return {
        "vs_point": _orbit_err(period, g.reference().period),
        "vs_arc_full": _orbit_err(period, _tail(full, "period", 3)),
    }


def _library(preset: str) -> dict:
    """The seven library gaits, 30 MuJoCo steps each."""
    out, walked, ok = {}, 0, 0
    for name in MATCHED_LIBRARY:
        run = simulate(name, engine="mujoco", steps=30, settings=preset)
        walked += run.n_steps == 30 and run.status not in ("fell", "scuffed", "diverged", "no_impact")
        ok += run.status == "ok"
        out[f"period_{name}"] = _orbit_err(_tail(run, "period"), float(load_gait(name).file_metrics["step_period"]))
    return out | {"walked": float(walked), "ok": float(ok)}


def _need_drake() -> None:
    if importlib.util.find_spec("pydrake") is None:
        raise Skip("Drake is not installed (pip install -e '.[drake]')")


def drake_impact() -> dict:
    """Drake's isolated impact of the default gait: mapped contact at 0.2 and 0.02 ms, Drake's defaults;
    Drake's mass matrix."""
    _need_drake()
    g = _default()
    c = DI.contacts(g)
    mapped, defaults = DI.drake_impact(g, c["mapped"]), DI.drake_impact(g, c["defaults"])
    fine = DI.drake_impact(g, DI.refined(c["mapped"], 2e-5))
    model = PlanarModel(g.plant)
    return {
        "mapped": _pct(mapped["velocity_error"]),
        "mapped_fine": _pct(fine["velocity_error"]),
        "mapped_fine_passive": _pct(fine["velocity_error_passive_ref"]),
        "defaults": _pct(defaults["velocity_error"]),
        "mass_matrix": D.drake_residuals(g.plant, D.model_states(model, MODEL_STATES), model)["mass_matrix"],
    }


def drake_walks() -> dict:
    """Default, 0.4 and 1.0 m/s gaits, 30 steps in the ideal engine and Drake (mapped, defaults):
    steady period error of the last 10 steps, and which runs are on the designed orbit."""
    _need_drake()
    out = {}
    for name in ("default", "speed-0.40", "speed-1.00"):
        g = as_robot_gait(load_gait(name))
        ideal = steady_state(_registered(g, "ideal", 30), 10)
        for label, engine in (("drake_mapped", "drake"), ("drake_defaults", "drake_defaults")):
            run = _registered(g, engine, 30)
            st = steady_state(run, 10)
            out[f"{label}_{name}"] = _pct(st["period"] / ideal["period"] - 1.0) if st and ideal else math.nan
            out[f"{label}_{name}_ok"] = float(run.status == "ok")
    return out


# ---------------------------------------------------------------- RABBIT, each walk through the engine registry

RABBIT_TAIL = 10
"""Steps of a walk's steady state (the loop's orbit rule judges the same last 10)."""


def _rabbit():
    return resolve_gait(load_robot("rabbit"))


def _tail_error(run, key: str, designed: float) -> float:
    """100 (mean of ``key`` over the last :data:`RABBIT_TAIL` steps / designed - 1); nan for a walk too short."""
    return 100.0 * (_tail(run, key, RABBIT_TAIL) / designed - 1.0)


def rabbit_walks() -> dict:
    """RABBIT's shipped gait: 12 steps in the ideal engine and 30 in MuJoCo (matched), feedback linearisation, last 10."""
    g = _rabbit()
    ref = g.reference()
    ideal, mj = _registered(g, "ideal", 12), _registered(g, "mujoco", 30)
    return {
        "status_ok": float(ideal.status == "ok" and mj.status == "ok"),
        "ideal_period": _tail_error(ideal, "period", float(g.doc["metrics"]["period"])),
        "period": _tail_error(mj, "period", ref.period),
        "dq1_minus": _tail_error(mj, "dq1_minus", ref.dq1_minus),
    }


def rabbit_clf_qp() -> dict:
    """RABBIT's shipped gait, 12 MuJoCo steps (matched) under the CLF-QP with a 24 N m motor box."""
    run = _registered(_rabbit(), "mujoco", 12, controller="clf-qp", torque_limit=CLF_BOX)
    return {
        "box_peak": float(max(s.peak_torque for s in run.steps)) if run.steps else float("nan"),
        "box_saturated": float(run.status == "saturated" and run.n_steps == 12),
    }


def rabbit_drake() -> dict:
    """RABBIT's shipped gait, 20 steps in Drake (contact mapped from the MJCF), feedback linearisation, last 10."""
    _need_drake()
    g = _rabbit()
    run = _registered(g, "drake", 20)
    return {"status_ok": float(run.status == "ok"), "period": _tail_error(run, "period", g.reference().period)}


def _at_presets(run) -> tuple:
    """``run`` (a measure at one preset) as two measures, at the shipped (matched) contact and at every MuJoCo
    default, named after it (``_impact``: ``impact_matched``, ``impact_mujoco_default``)."""

    def at(name: str, where: str):
        def measure() -> dict:
            return run(name)

        measure.__name__ = f"{run.__name__.lstrip('_')}_{name.replace('-', '_')}"
        measure.__doc__ = f"{run.__doc__.rstrip('.')}, at {where}."
        return measure

    return at("matched", "the shipped (matched) contact"), at("mujoco-default", "every MuJoCo default")


COMPLIANT_STEPS, COMPLIANT_TAIL = 40, 30
"""Steps of each compliant-theory walk and the steady state's last steps: a 10-step mean of the matched walk moved by
0.14 points under a rounding-level change of the theory's kernel (+0.04 -> +0.18 %), a 30-step mean by less
(+0.09 % both)."""

SOFT = (0.02, 1.0)
"""The soft contact of the continuous claim: solref time constant 20 ms, damping ratio 1 (issue 31's table)."""


def _compliant(prefix: str, settings, theory: str) -> dict:
    """The compliant theory's claims (issue 31): the steady periods of the default gait walked in MuJoCo and in the
    theory ``theory`` at ``settings``, the theory's and the rigid orbit's error against MuJoCo's."""
    mj, th = (simulate("default", engine=e, steps=COMPLIANT_STEPS, settings=settings) for e in ("mujoco", theory))
    mj, th = _tail(mj, "period", COMPLIANT_TAIL), _tail(th, "period", COMPLIANT_TAIL)
    rigid = float(orbit_reference(load_gait("default")).period)
    return {
        f"{prefix}_theory_vs_mujoco": 100.0 * (th / mj - 1.0),
        f"{prefix}_rigid_vs_mujoco": 100.0 * (rigid / mj - 1.0),
    }


def compliant_discrete_matched() -> dict:
    """The default gait, 40 steps in MuJoCo and in the discretised compliant theory at the matched preset; last 30."""
    return _compliant("matched", resolve("matched"), "compliant_discrete")


def compliant_soft() -> dict:
    """The same in the continuous compliant theory at the matched preset with solref (20 ms, 1)."""
    return _compliant("soft", resolve("matched", solref=SOFT), "compliant")


DEFAULTS_MEMBERS, DEFAULTS_STEPS, DEFAULTS_TAIL = 5, 120, 100
"""The defaults' ensemble: members (time constant times 1 + k 1e-6 on both sides), steps, the steps a mean is over."""


def compliant_defaults_ensemble() -> dict:
    """The default gait at MuJoCo's defaults (slipping irregularly), DEFAULTS_MEMBERS walks in MuJoCo and in the
    discretised theory: the theory's ensemble-mean period against MuJoCo's, its standard error, the rigid orbit's."""
    st, means = resolve("mujoco-default"), {"mujoco": [], "compliant_discrete": []}
    for k, (e, out) in itertools.product(range(DEFAULTS_MEMBERS), means.items()):
        run = simulate("default", engine=e, steps=DEFAULTS_STEPS, settings=perturbed(st, k))
        out.append(_tail(run, "period", DEFAULTS_TAIL))
    d = ensemble(means["mujoco"], means["compliant_discrete"])
    rigid = float(orbit_reference(load_gait("default")).period) / d["reference"] - 1.0
    return {
        "defaults_theory_vs_mujoco": 100 * d["diff"],
        "defaults_theory_se": 100 * d["se"],
        "defaults_rigid_vs_mujoco": 100 * rigid,
    }


impact_matched, impact_mujoco_default = _at_presets(_impact)
impact_aware_matched, impact_aware_mujoco_default = _at_presets(_impact_aware)
library_matched, library_mujoco_default = _at_presets(_library)


MEASURES = {
    f.__name__: f
    for f in (
        dynamics,
        impact_matched,
        impact_mujoco_default,
        walk_matched,
        impact_aware_matched,
        impact_aware_mujoco_default,
        design_default,
        arc_designed,
        arc_sweep_20mm,
        library_matched,
        library_mujoco_default,
        drake_impact,
        drake_walks,
        rabbit_walks,
        rabbit_clf_qp,
        rabbit_drake,
        compliant_discrete_matched,
        compliant_soft,
        compliant_defaults_ensemble,
    )
}
"""Measure name -> function."""
