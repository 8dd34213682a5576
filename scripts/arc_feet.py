#!/usr/bin/env python
"""Arc feet: MuJoCo's foot sphere of radius rho against the point-foot and the arc-foot ideal models.

Usage::

    .venv/bin/python scripts/arc_feet.py [--steps 40] [--out reports/arc_feet] [--figure PATH] [--force]
        [--gait-dir DIR] [MuJoCo settings flags, e.g. --solimp 0.9,0.999,0.0002,0.5,2]

Two studies, both with MuJoCo's shipped contact defaults (``models/``: 0.2 ms implicitfast,
foot ``solref 0.0005 6``, ``solimp 0.9 0.999 0.0002``, friction 2) and the foot sphere's radius
equal to rho:

* **designed gaits**: for rho = 1, 20, 50 mm a gait is optimised with that rho
  (``optimize --robust --speed 0.6 --foot-radius rho``; stored in ``OUT/gaits/``, reused
  when present) and walked ``--steps`` steps in MuJoCo; its steady state (mean of the last
  10 steps) is compared with the gait's closed-form arc-foot orbit (period, dq1-).
* **radius sweep**: the shipped default gait (designed for point feet) walked in MuJoCo with
  spheres of 0.1 .. 50 mm, against the orbit (zero dynamics) of the same virtual constraints
  in the point-foot model and in the arc-foot model of the same rho, and against the
  full-order ideal engine with the arc-foot plant and MuJoCo's controller (the gait's
  point-foot model: its constraints are not exactly impact invariant for rho > 0, so the
  full-order orbit leaves the zero-dynamics manifold at each impact).

Writes ``OUT/arc_feet.json`` and the figure (default ``docs/figures/arc_feet_period_error.png``);
prints a table.  About 1-2 min on 2 cores.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from walker_mj.cli.mujoco_args import add_settings_args, settings_from_args
from walker_mj.exceptions import WalkerError
from walker_mj.gait.gaitfile import Gait, default_gait
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.gait.seed_design import SEED_PROBLEM, design_seed_walker, designed_gait
from walker_mj.control.hzd import HZDController
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.provenance import stamp
from walker_mj.sim.ideal import simulate_ideal
from walker_mj.sim.mujoco_settings import MujocoSettings
from walker_mj.sim.mujoco_sim import simulate_mujoco
from walker_mj.util.atomic import atomic_write_json

DESIGN_RADII = (0.001, 0.02, 0.05)
"""Foot radii of the designed gaits [m]."""

SWEEP_RADII = (0.0001, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05)
"""Foot radii of the sweep with the default gait [m] (MuJoCo needs 0 < rho < r/10)."""

TAIL = 10
"""Steady state: mean over the last TAIL steps."""


def orbit(params, vc) -> dict:
    """The orbit (period [s], dq1- [rad/s], post-impact state) of virtual constraints ``vc`` on the generic model of
    ``params`` (the fixed point of its zero dynamics, :attr:`~walker_mj.gait.robot_gait.RobotGait.orbit`)."""
    try:
        g = as_robot_gait(Gait(params=params, vc=vc, q_minus=vc.q_minus, dq_minus=vc.lam(np.array(1.0)), name="arc"))
    except WalkerError:
        return {"period": None, "dq1_minus": None, "exists": False}
    o = g.orbit
    q_plus, dq_plus, _ = g.hzd.model.impact(o["q"][-1], o["dq"][-1])
    return {"period": float(o["period"]), "dq1_minus": float(o["dq"][-1][0]), "exists": True, "q_plus": q_plus,
            "dq_plus": dq_plus}  # fmt: skip


def mujoco_steady(gait: Gait, rho: float, steps: int, settings: MujocoSettings | None = None) -> dict:
    """Walk ``gait`` in MuJoCo (``settings``, default the MJCF's) with a foot sphere of radius ``rho``;
    steady-state period and dq1-."""
    t0 = time.perf_counter()
    run = simulate_mujoco(gait, steps, foot_radius=rho, record_traj=False, settings=settings)
    out = {"status": run.status, "message": run.message, "n_steps": run.n_steps, "seconds": time.perf_counter() - t0}
    if run.n_steps >= TAIL:
        T = np.array([s.period for s in run.steps[-TAIL:]])
        d = np.array([s.dq1_minus for s in run.steps[-TAIL:]])
        out.update(period=float(T.mean()), period_std=float(T.std()), dq1_minus=float(d.mean()))
    return out


def full_order_steady(gait: Gait, rho: float, steps: int = 8) -> dict:
    """Ideal engine, arc-foot plant of ``rho``, the controller MuJoCo runs; steady state of the last 3 steps.

    Starts on the arc-foot orbit's post-impact state, where it is already
    close to its own periodic orbit.
    """
    plant = ThreeLinkModel(gait.params.replace(foot_radius=rho))
    start = orbit(plant.params, gait.vc)
    ctrl = HZDController(ThreeLinkModel(gait.params), gait.vc)
    run = simulate_ideal(plant, ctrl, start["q_plus"], start["dq_plus"], steps, rtol=1e-9, atol=1e-9)
    if run.n_steps < steps:
        return {"status": run.status, "period": None, "dq1_minus": None}
    return {
        "status": run.status,
        "period": float(np.mean([s.period for s in run.steps[-3:]])),
        "dq1_minus": float(np.mean([s.dq1_minus for s in run.steps[-3:]])),
        "last_step_change": abs(run.steps[-1].period / run.steps[-2].period - 1.0),
    }


def _err(mj: dict, ideal: dict, key: str) -> float | None:
    """Relative error (MuJoCo - ideal) / |ideal| [%]."""
    if mj.get(key) is None:
        return None
    return 100.0 * (mj[key] - ideal[key]) / abs(ideal[key])


def design_gait(rho: float, folder: Path) -> Gait:
    """The gait designed for foot radius ``rho`` (from ``folder`` when already there)."""
    path = folder / f"rho_{rho * 1000:g}mm.json"
    if path.is_file():
        return Gait.load(path)
    params = default_gait().params.replace(foot_radius=rho)
    r = design_seed_walker(params, SEED_PROBLEM)  # the shipped gaits' settings at 0.6 m/s, the generic design
    if not r["ok"]:
        raise WalkerError(f"gait design for rho = {rho} m failed: {r['result'].message}")
    gait = designed_gait(r["model"], SEED_PROBLEM, r, params, f"arc-foot rho={rho * 1000:g}mm")
    folder.mkdir(parents=True, exist_ok=True)
    gait.save(path, force=False)
    return gait


def designed_study(folder: Path, steps: int, settings: MujocoSettings | None = None) -> list[dict]:
    """MuJoCo against the arc-foot orbit for the gaits designed with each rho."""
    rows = []
    for rho in DESIGN_RADII:
        gait = design_gait(rho, folder)
        ideal = orbit(gait.params, gait.vc)
        mj = mujoco_steady(gait, rho, steps, settings)
        rows.append(
            {
                "rho": rho,
                "ideal_arc": ideal,
                "mujoco": mj,
                "period_err": _err(mj, ideal, "period"),
                "dq1_err": _err(mj, ideal, "dq1_minus"),
            }
        )
        print(
            f"designed rho {rho * 1000:5.1f} mm: {mj['status']} {mj['n_steps']} steps, period err "
            f"{rows[-1]['period_err']:+.3f} %, dq1- err {rows[-1]['dq1_err']:+.3f} % ({mj['seconds']:.1f} s)",
            file=sys.stderr,
        )
    return rows


def sweep_study(steps: int, settings: MujocoSettings | None = None) -> list[dict]:
    """The default gait in MuJoCo with each sphere radius, against both ideal models."""
    gait = default_gait()
    point = orbit(gait.params, gait.vc)
    rows = []
    for rho in SWEEP_RADII:
        arc = orbit(gait.params.replace(foot_radius=rho), gait.vc)
        full = full_order_steady(gait, rho)
        mj = mujoco_steady(gait, rho, steps, settings)
        row = {
            "rho": rho,
            "mujoco": mj,
            "ideal_point": point,
            "ideal_arc": arc,
            "ideal_arc_full_order": full,
            "period_err_point": _err(mj, point, "period"),
            "period_err_arc": _err(mj, arc, "period"),
            "period_err_arc_full_order": _err(mj, full, "period"),
            "dq1_err_point": _err(mj, point, "dq1_minus"),
            "dq1_err_arc": _err(mj, arc, "dq1_minus"),
            "dq1_err_arc_full_order": _err(mj, full, "dq1_minus"),
        }
        rows.append(row)
        print(
            f"sweep rho {rho * 1000:5.1f} mm: {mj['status']}, period err vs point {row['period_err_point']:+.3f} %, "
            f"vs arc {row['period_err_arc']:+.3f} % (full order {row['period_err_arc_full_order']:+.3f} %) "
            f"({mj['seconds']:.1f} s)",
            file=sys.stderr,
        )
    return rows


def figure(sweep: list[dict], designed: list[dict], path: Path, label: str = "mjcf") -> None:
    """Period error against foot radius for both ideal models (log radius axis)."""
    from walker_mj.plots import plt  # the Agg backend is chosen there, once
    import matplotlib.ticker

    from walker_mj.plots import save_figure

    mm = np.array([r["rho"] * 1000 for r in sweep])
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    ax.axhspan(-0.5, 0.5, color="0.9", label="target +-0.5 %")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.plot(mm, [r["period_err_point"] for r in sweep], "o-", color="C3", label="default gait vs point-foot ideal")
    ax.plot(
        mm,
        [r["period_err_arc_full_order"] for r in sweep],
        "s-",
        color="C0",
        label="default gait vs arc-foot ideal (same rho),\nfull-order engine, MuJoCo's controller",
    )
    ax.plot(
        mm,
        [r["period_err_arc"] for r in sweep],
        "x",
        ms=8,
        color="C9",
        label="default gait vs arc-foot orbit",
    )
    ax.plot(
        [r["rho"] * 1000 for r in designed],
        [r["period_err"] for r in designed],
        "D",
        ms=8,
        color="C2",
        label="gait designed for rho vs its arc-foot orbit",
    )
    ax.set_xscale("log")
    ax.set_xticks(mm)
    ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("foot radius rho [mm] (MuJoCo sphere = ideal model's arc)")
    ax.set_ylabel("MuJoCo steady-state period error [%]")
    what = "shipped contact defaults" if label == "mjcf" else f"shipped defaults with {label}"
    ax.set_title(f"MuJoCo ({what}) vs ideal hybrid model, 0.6 m/s", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    fig.tight_layout()
    save_figure(fig, path)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=40, help="MuJoCo steps per walk (default 40, >= 20)")
    p.add_argument("--out", default="reports/arc_feet", help="folder for arc_feet.json and gaits/")
    p.add_argument("--figure", default="docs/figures/arc_feet_period_error.png", help="figure path")
    p.add_argument("--force", action="store_true", help="overwrite arc_feet.json and the figure")
    p.add_argument("--gait-dir", default=None, help="folder of the designed gaits (default OUT/gaits)")
    add_settings_args(p)
    args = p.parse_args(argv)
    try:
        out = Path(args.out)
        if args.steps < 20:
            raise WalkerError("--steps must be >= 20")
        for path in (out / "arc_feet.json", Path(args.figure)):
            if path.exists() and not args.force:
                raise WalkerError(f"output '{path}' exists (use --force to overwrite)")
        st = settings_from_args(args)
        designed = designed_study(Path(args.gait_dir) if args.gait_dir else out / "gaits", args.steps, st)
        sweep = sweep_study(args.steps, st)
        settings = {
            "steps": args.steps,
            "steady_state": f"mean of the last {TAIL} steps",
            "mujoco": f"{st.name} ({st.text()}), foot sphere radius = rho, kp 3200 kd 320",
            "ideal": "closed-form HZD orbit of the gait's virtual constraints (401-point phase grid); "
            "full order: ideal engine, rtol 1e-9, mean of steps 6-8 from the zero dynamics' orbit",
        }
        atomic_write_json(
            out / "arc_feet.json",
            {"settings": settings, "designed": designed, "sweep": sweep, "provenance": stamp()},
            force=True,
        )
        figure(sweep, designed, Path(args.figure), st.label())
    except WalkerError as exc:
        print(f"arc_feet: error: {exc}", file=sys.stderr)
        return 2
    print("period error of MuJoCo's steady state [%], default gait")
    print(f"{'rho [mm]':>9} {'vs point':>9} {'vs arc':>9} {'vs arc full':>12}")
    for r in sweep:
        print(
            f"{r['rho'] * 1000:9.1f} {r['period_err_point']:+9.3f} {r['period_err_arc']:+9.3f} "
            f"{r['period_err_arc_full_order']:+12.3f}"
        )
    print("gaits designed for rho: period, dq1- error [%] vs their arc-foot orbit")
    for r in designed:
        print(f"{r['rho'] * 1000:9.1f} {r['period_err']:+9.3f} {r['dq1_err']:+9.3f}")
    print(f"wrote {out / 'arc_feet.json'} and {args.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
