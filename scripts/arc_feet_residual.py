#!/usr/bin/env python
"""Arc feet: where MuJoCo's residual period and dq1- error against the arc-foot ideal orbit comes from.

Usage::

    .venv/bin/python scripts/arc_feet_residual.py [--steps 80] [--tail 40] [--gaits 1,20,50]
        [--variants all] [--out reports/arc_feet/residual.json] [--figure PATH] [--force]
        [MuJoCo settings flags: the base, e.g. --solimp 0.9,0.999,0.001,0.5,2]

For each gait designed for foot radius rho (``reports/arc_feet/gaits/rho_<mm>mm.json``) and
each variant of the MuJoCo walk (one factor changed at a time from the base settings -- the
MJCF's, i.e. the matched preset, unless a settings flag changes them: the
foot's solimp dmin, the impact-aware correction, timestep and solref, damping ratio, control
period, torque during the impact) the walk's last ``--tail`` steps are split, step by step,
into

* the **impact**: first contact -> stance switch (its duration T_imp, torque-free by
  default) against the ideal impact map applied to MuJoCo's own pre-impact state;
* the **stance**: stance switch -> next first contact against the ideal engine (arc-foot
  plant, the same controller, the correction armed from the same state) started from
  MuJoCo's own post-switch state;

and the mechanical energy is booked: MuJoCo's energy change over each stance phase minus the
hip motors' work is the work of the contact forces (zero in the ideal model, where the stance
foot is pinned), and over the impact it is compared with the ideal map's kinetic-energy loss.
The per-step period and dq1- defects (MuJoCo minus the ideal from the same state) are the
mechanism; the steady-state error is what the stable step map accumulates from them.

Writes ``--out`` (JSON) and the figure (default ``docs/figures/arc_feet_residual.png``);
prints a table.  About 1 s per 10 MuJoCo steps and variant on 2 cores.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from walker_mj.gait.robot_gait import orbit_reference
from walker_mj.control.hzd import DEFAULT_CORRECTION_PHASE, HZDController
from walker_mj.cli.mujoco_args import add_settings_args, settings_from_args
from walker_mj.exceptions import SimulationError, WalkerError
from walker_mj.gait.gaitfile import Gait
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.sim.ideal import simulate_ideal
from walker_mj.sim.contact import Feet
from walker_mj.sim.mujoco_model import MujocoWalker
from walker_mj.sim.mujoco_settings import MujocoSettings, resolve
from walker_mj.sim.mujoco_sim import MujocoOptions, run_mujoco
from walker_mj.provenance import stamp
from walker_mj.util.atomic import atomic_write_json

DIP = (0.99, 0.999, 0.001, 0.5, 2.0)
"""The earlier foot solimp (dmin 0.99) [-, -, m, -, -]."""

VARIANTS = {
    "base": {},
    "dmin 0.99": {"solimp": DIP},
    "no correction": {"correction": None},
    "dmin 0.99 + no correction": {"solimp": DIP, "correction": None},
    "control 0.2 ms": {"control_dt": 2e-4},
    "torque held in impact": {"impact_torque": "hold"},
    "timestep 0.1 ms": {"timestep": 1e-4},
    "0.1 ms + solref 0.25 ms": {"timestep": 1e-4, "solref": (2.5e-4, 6.0)},
    "0.1 ms + solref 0.2 ms": {"timestep": 1e-4, "solref": (2e-4, 6.0)},
    "solimp width 1 mm": {"solimp": (0.9, 0.999, 1e-3, 0.5, 2.0)},
    "solimp width 0.5 mm": {"solimp": (0.9, 0.999, 5e-4, 0.5, 2.0)},
    "solimp width 0.2 mm": {"solimp": (0.9, 0.999, 2e-4, 0.5, 2.0)},
    "dampratio 3": {"solref": (5e-4, 3.0)},
    "dampratio 2": {"solref": (5e-4, 2.0)},
    "dampratio 1": {"solref": (5e-4, 1.0)},
}
"""One factor (or two) changed from the base settings: MujocoSettings fields, ``impact_torque``
(MujocoOptions) and ``correction`` (the correction phase of BOTH engines' controllers)."""


class _Recorder(HZDController):
    """The HZD controller, logging (time [s], q+, dq+) at every stance switch."""

    def __init__(self, *args, walker=None, **kw) -> None:
        super().__init__(*args, **kw)
        self.feet, self.data, self.log, self.foot = Feet(walker), walker.data, [], []

    def on_impact(self, q_plus, dq_plus) -> None:
        super().on_impact(q_plus, dq_plus)
        leg = len(self.log) % 2  # leg 0 stands at the start, the legs alternate
        self.log.append((float(self.data.time), np.array(q_plus, float), np.array(dq_plus, float)))
        self.foot.append((self.feet.normal_velocity(leg), self.feet.bottom(leg)))


class _EnergyBook:
    """Wraps ``mujoco.mj_step``: MuJoCo's total energy at every physics step's start and the hip
    motors' cumulative work [J], both by time (a rewound step is booked once).

    The walk's compiled quiet ticks (``walker_mj.sim.mujoco_ticks``) call MuJoCo's C ``mj_step`` directly,
    past this wrapper, so the book switches them off (``WALKER_MJ_NO_JIT``) while it is open: the Python loop
    gives the same records bit for bit (``tests/test_mujoco_ticks.py``) and steps through ``mujoco.mj_step``."""

    def __init__(self, model: mujoco.MjModel) -> None:
        model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_ENERGY)
        self.energy, self.work, self.w = {}, {0: 0.0}, 0.0
        self.orig = mujoco.mj_step

    def __enter__(self):
        def step(m, d, nstep=1):
            for _ in range(nstep):
                key = round(float(d.time) * 1e7)
                self.w = self.work.get(key, self.w)
                hip = d.qpos[3:5].copy()
                self.orig(m, d)
                self.energy[key] = float(d.energy[0] + d.energy[1])  # of the state the step started from
                self.w += float(d.ctrl[0] * (d.qpos[3] - hip[0]) + d.ctrl[1] * (d.qpos[4] - hip[1]))
                self.work[round(float(d.time) * 1e7)] = self.w

        mujoco.mj_step = step
        self.no_jit = os.environ.get("WALKER_MJ_NO_JIT")
        os.environ["WALKER_MJ_NO_JIT"] = "1"
        return self

    def __exit__(self, *exc) -> None:
        mujoco.mj_step = self.orig
        if self.no_jit is None:
            os.environ.pop("WALKER_MJ_NO_JIT", None)
        else:
            os.environ["WALKER_MJ_NO_JIT"] = self.no_jit

    def between(self, t0: float, t1: float) -> tuple[float, float]:
        """(energy change, motor work) from t0 to t1 [J] (times of physics-step starts)."""
        k0, k1 = round(t0 * 1e7), round(t1 * 1e7)
        return self.energy[k1] - self.energy[k0], self.work[k1] - self.work[k0]


def mujoco_walk(gait: Gait, steps: int, variant: dict, base: MujocoSettings | None = None):
    """Walk ``gait`` in MuJoCo under ``variant`` of ``base`` (default: the MJCF's settings; the foot sphere
    gets the gait's rho): (RunResult, the recording controller, energy book)."""
    v = dict(variant)
    corr = v.pop("correction", DEFAULT_CORRECTION_PHASE)
    opt = MujocoOptions(record_traj=False, impact_torque=v.pop("impact_torque", "zero"))
    st = resolve(base, params=gait.params, **v)
    walker = MujocoWalker(gait.params, scene=True, settings=st)
    ctrl = _Recorder(
        ThreeLinkModel(gait.params), gait.vc, torque_limit=st.torque_limit, correction_phase=corr, walker=walker
    )
    q0, dq0 = gait.post_impact_state()
    with _EnergyBook(walker.model) as book:
        run = run_mujoco(walker, ctrl, q0, dq0, steps, opt, reference=orbit_reference(gait))
    return run, ctrl, book


def ideal_step(model: ThreeLinkModel, gait: Gait, q, dq, corr) -> tuple[float, float, float]:
    """One ideal step from (q, dq) under the gait's controller: (duration [s], dq1- [rad/s], motor work [J])."""
    run = simulate_ideal(model, HZDController(model, gait.vc, correction_phase=corr), q, dq, 1, sample_dt=2e-4)
    s = run.steps[0]
    e0, e1 = model.energy(q, dq), model.energy(np.array(s.q_minus), np.array(s.dq_minus))
    return s.period, s.dq1_minus, float(e1 - e0)


def _tail_rows(gait: Gait, run, log, book, tail: int, corr) -> list[dict]:
    """Per steady-state step: MuJoCo's impact and stance against the ideal from the same states."""
    model, rows = ThreeLinkModel(gait.params), []
    for k in range(len(run.steps) - tail, len(run.steps)):
        prev, cur = run.steps[k - 1], run.steps[k]
        t_sw, qp, dqp = log[k]  # log[0] is the start; log[k] follows step k-1's impact
        qm, dqm = np.array(prev.q_minus), np.array(prev.dq_minus)
        qpi, dqpi, _ = model.impact(qm, dqm)
        T_id, d_id, W_id = ideal_step(model, gait, qp, dqp, corr)
        T_map, d_map, _ = ideal_step(model, gait, qpi, dqpi, corr)
        dE_st, W_st = book.between(t_sw, cur.t_touchdown)
        dE_imp, _ = book.between(prev.t_touchdown, t_sw)
        ke_m = float(model.kinetic(qm, dqm))
        rows.append(
            {
                "period": cur.period,
                "t_imp": t_sw - prev.t_touchdown,
                "t_stance": cur.t_touchdown - t_sw,
                "T_ideal_from_switch": T_id,
                "T_ideal_from_map": T_map,
                "dq1": cur.dq1_minus,
                "dq1_ideal_from_switch": d_id,
                "dq1_ideal_from_map": d_map,
                "period_switch": t_sw - log[k - 1][0] if k > 1 else math.nan,
                "contact_work_stance": dE_st - W_st,
                "ke_minus": ke_m,
                "motor_work_stance": W_st,
                "motor_work_ideal": W_id,
                "impact_energy": dE_imp,
                "impact_energy_ideal": float(model.kinetic(qpi, dqpi)) - ke_m,
            }
        )
    return rows


def study_one(gait: Gait, name: str, steps: int, tail: int, base: MujocoSettings | None = None) -> dict:
    """One gait under one variant: steady-state errors and their per-step attribution (percent of the ideal)."""
    variant = VARIANTS[name]
    o = as_robot_gait(gait).orbit  # the fixed point of the gait's zero dynamics on the generic model
    T0, d0 = float(o["period"]), float(o["dq"][-1][0])
    t0 = time.perf_counter()
    run, ctrl, book = mujoco_walk(gait, steps, variant, base)
    log, foot = ctrl.log, np.array(ctrl.foot[-tail:])
    out = {
        "variant": name,
        "changes": {k: list(v) if isinstance(v, tuple) else v for k, v in variant.items()},
        "status": run.status,
        "n_steps": run.n_steps,
        "ideal": {"period": T0, "dq1_minus": d0},
    }
    if run.n_steps < steps:
        return out | {"message": run.message}
    tail_rows = _tail_rows(gait, run, log, book, tail, variant.get("correction", DEFAULT_CORRECTION_PHASE))
    r = {k: np.array([row[k] for row in tail_rows]) for k in tail_rows[0]}
    pT, pd = (lambda x: float(100 * np.nanmean(x) / T0)), (lambda x: float(100 * np.mean(x) / abs(d0)))
    last10 = run.steps[-10:]
    out |= {
        "period_err": pT(r["period"] - T0),
        "period_err_sem": float(100 * r["period"].std() / math.sqrt(tail) / T0),
        "dq1_err": pd(r["dq1"] - d0),
        "period_err_last10": 100 * (np.mean([s.period for s in last10]) - T0) / T0,
        "dq1_err_last10": 100 * (np.mean([s.dq1_minus for s in last10]) - d0) / abs(d0),
        "period_err_switch_to_switch": pT(r["period_switch"] - T0),
        "impact_ms": float(1e3 * r["t_imp"].mean()),
        "switch_foot_vz_mm_s": float(1e3 * foot[:, 0].mean()),
        "switch_foot_depth_um": float(-1e6 * foot[:, 1].mean()),
        "defect_period_impact": pT(r["t_imp"] + r["T_ideal_from_switch"] - r["T_ideal_from_map"]),
        "defect_period_stance": pT(r["t_stance"] - r["T_ideal_from_switch"]),
        "defect_dq1_impact": pd(r["dq1_ideal_from_switch"] - r["dq1_ideal_from_map"]),
        "defect_dq1_stance": pd(r["dq1"] - r["dq1_ideal_from_switch"]),
        "contact_work_stance_pct_ke": float(100 * np.mean(r["contact_work_stance"] / r["ke_minus"])),
        "motor_work_stance_pct_ke": float(100 * np.mean(r["motor_work_stance"] / r["ke_minus"])),
        "motor_work_ideal_pct_ke": float(100 * np.mean(r["motor_work_ideal"] / r["ke_minus"])),
        "impact_energy_excess_pct_ke": float(
            100 * np.mean((r["impact_energy"] - r["impact_energy_ideal"]) / r["ke_minus"])
        ),
        "seconds": time.perf_counter() - t0,
    }
    return out


def figure(rows: list[dict], base: MujocoSettings, path: Path) -> None:
    """Steady-state period and dq1- errors per variant, grouped by foot radius (targets shaded)."""
    from walker_mj.plots import plt  # the Agg backend is chosen there, once

    from walker_mj.plots import save_figure

    names = [n for n in VARIANTS if any(r["variant"] == n for r in rows)]
    radii = sorted({r["rho"] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(11, 0.42 * len(names) + 2.0), sharey=True)
    y = np.arange(len(names))
    h = 0.8 / len(radii)
    for ax, key, target, title in (
        (axes[0], "period_err", 0.5, "period error [%]"),
        (axes[1], "dq1_err", 0.3, "dq1- error [%]"),
    ):
        ax.axvspan(-target, target, color="0.9")
        ax.axvline(0.0, color="0.5", lw=0.8)
        for i, rho in enumerate(radii):
            vals = [
                next((r.get(key, np.nan) for r in rows if r["rho"] == rho and r["variant"] == n), np.nan) for n in names
            ]
            ax.barh(
                y + (i - (len(radii) - 1) / 2) * h,
                np.clip(vals, -1.5, 1.5),
                height=h,
                color=f"C{i}",
                label=f"gait designed for rho = {1e3 * rho:g} mm",
            )
        ax.set_xlim(-1.5, 1.5)
        ax.set_title(f"{title}, target +-{target:g} % (shaded)", fontsize=9)
        ax.grid(True, axis="x", alpha=0.3)
    axes[0].set_yticks(y, names)
    axes[0].invert_yaxis()
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    fig.supxlabel(
        "MuJoCo vs the arc-foot ideal orbit, mean of the analysed steps [%] (bars clipped at +-1.5)", fontsize=9
    )
    text = base.text()
    cut = text.index(", solimp") + 1
    fig.suptitle(f"One factor changed from the base: {text[:cut]}\n{text[cut:].strip()}; foot sphere = rho", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def same_as_base(variant: dict, base: MujocoSettings) -> bool:
    """Whether every MuJoCo setting ``variant`` changes already has that value in ``base``
    (controller and loop changes never are)."""
    fields = {k: v for k, v in variant.items() if k not in ("correction", "impact_torque")}
    if len(fields) < len(variant) or not fields:
        return False
    return base.replace(**fields) == base


def _print_row(r: dict) -> None:
    if "period_err" not in r:
        print(f"{1e3 * r['rho']:5g} mm {r['variant']:26s} {r['status']} ({r['n_steps']} steps) {r.get('message', '')}")
        return
    print(
        f"{1e3 * r['rho']:5g} mm {r['variant']:26s} {r['status']:11s} T {r['period_err']:+.3f}+-{r['period_err_sem']:.3f} "
        f"dq1 {r['dq1_err']:+.3f} | last10 {r['period_err_last10']:+.3f} {r['dq1_err_last10']:+.3f} | imp "
        f"{r['impact_ms']:.2f} ms (switch: foot vz {r['switch_foot_vz_mm_s']:+.1f} mm/s, depth "
        f"{r['switch_foot_depth_um']:.0f} um), defects T imp {r['defect_period_impact']:+.3f} st {r['defect_period_stance']:+.3f}"
        f", dq1 imp {r['defect_dq1_impact']:+.3f} st {r['defect_dq1_stance']:+.3f} | W_contact "
        f"{r['contact_work_stance_pct_ke']:+.3f} % KE, impact dE excess {r['impact_energy_excess_pct_ke']:+.3f} % KE",
        flush=True,
    )


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=80, help="MuJoCo steps per walk (default 80)")
    p.add_argument("--tail", type=int, default=40, help="steady-state steps analysed (default 40)")
    p.add_argument("--gaits", default="1,20,50", help="foot radii [mm] of the designed gaits (default 1,20,50)")
    p.add_argument("--variants", default="all", help="comma-separated variant names, or all")
    p.add_argument("--gait-dir", default="reports/arc_feet/gaits", help="folder of rho_<mm>mm.json")
    p.add_argument("--out", default="reports/arc_feet/residual.json", help="JSON output")
    p.add_argument("--figure", default="docs/figures/arc_feet_residual.png", help="figure path")
    p.add_argument("--force", action="store_true", help="overwrite the outputs")
    add_settings_args(p)
    args = p.parse_args(argv)
    try:
        base = settings_from_args(args)
        names = list(VARIANTS) if args.variants == "all" else [n.strip() for n in args.variants.split(",")]
        bad = [n for n in names if n not in VARIANTS]
        if bad:
            raise WalkerError(f"unknown variant {bad[0]!r} (known: {', '.join(VARIANTS)})")
        if not 10 <= args.tail < args.steps:
            raise WalkerError("--tail must be >= 10 and below --steps")
        for path in (Path(args.out), Path(args.figure)):
            if path.exists() and not args.force:
                raise WalkerError(f"output '{path}' exists (use --force to overwrite)")
        gaits = {
            float(mm) / 1e3: Gait.load(Path(args.gait_dir) / f"rho_{mm.strip()}mm.json") for mm in args.gaits.split(",")
        }
        rows = []
        for rho, gait in gaits.items():
            for name in names:
                if same_as_base(VARIANTS[name], base):
                    print(f"{1e3 * rho:5g} mm {name}: the base itself, skipped", file=sys.stderr)
                    continue
                rows.append({"rho": rho} | study_one(gait, name, args.steps, args.tail, base))
                _print_row(rows[-1])
        settings = {
            "steps": args.steps,
            "tail": args.tail,
            "base": f"{base.name} ({base.text()}; foot radius = rho); kp 3200 kd "
            "320, zero-order hold over the control period, impact-aware outputs s_c = 0.2, "
            "torque-free impact, stance switch at the end of the impact's compression",
            "ideal": "closed-form arc-foot HZD orbit of the gait (period, dq1-); per-step defects: ideal "
            "engine (arc plant, the same controller) from MuJoCo's own post-switch state and from "
            "the ideal impact map of MuJoCo's own pre-impact state",
            "units": "errors and defects in % of the ideal orbit's period / |dq1-|; energies in % of the "
            "pre-impact kinetic energy",
        }
        atomic_write_json(Path(args.out), {"settings": settings, "rows": rows, "provenance": stamp()}, force=True)
        figure(rows, base, Path(args.figure))
    except (WalkerError, SimulationError) as exc:
        print(f"arc_feet_residual: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out} and {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
