#!/usr/bin/env python
"""Design the shipped gaits: the library across speeds and the default gait.

Writes walker_mj/data/gaits/speed_0.40.json .. speed_1.00.json and default.json
(the library gait at walker_mj.gait.library.DEFAULT_SPEED), and the plot
docs/figures/gait_library_cost.png (cost and mechanical cost of transport
against speed).  Progress goes to stderr, one line per speed.

Also draws docs/figures/gait_default.png (the default gait along its step) and
docs/figures/gait_seed.png (the seed's published gait: swing foot under the
ground, and the full-order run converging away from its stated dq1-).

The gaits are designed by the generic design of the seed's walker
(walker_mj.gait.library.design_library: walker_mj.gait.library.SEED_PROBLEM at each speed, the shipped
gaits' settings) and written as three-link gait files.

Usage: .venv/bin/python scripts/make_gait_library.py [--out DIR] [--figure PNG] [--force] [--figures-only]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    from walker_mj.gait.library import DEFAULT_SPEED, LIBRARY_SPEEDS, design_library, dump_table, library_filename
    from walker_mj.gait.library import SEED_PROBLEM
    from walker_mj.util.atomic import check_writable

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "walker_mj" / "data" / "gaits"), help="output folder")
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "gait_library_cost.png"))
    ap.add_argument("--force", action="store_true", help="overwrite existing files")
    ap.add_argument("--figures-only", action="store_true", help="only redraw gait_default.png and gait_seed.png")
    args = ap.parse_args()
    fig_dir = Path(args.figure).parent
    if args.figures_only:
        from walker_mj.gait.library import load_library

        draw_library_figure(load_library(), Path(args.figure))
        draw_gait_figures(fig_dir)
        return 0
    out = Path(args.out)
    names = [library_filename(v) for v in LIBRARY_SPEEDS] + ["default.json"]
    for n in names:
        check_writable(out / n, args.force)
    print(f"designing {len(LIBRARY_SPEEDS)} gaits with {SEED_PROBLEM}", file=sys.stderr)
    lib = design_library(LIBRARY_SPEEDS, progress=lambda line: print(f"  {line}", file=sys.stderr))
    for v, g in lib.items():
        g.save(out / library_filename(v), force=True)
    default = dataclasses.replace(lib[DEFAULT_SPEED], name="default")
    default.extra["description"] = (
        f"default gait: library gait at {DEFAULT_SPEED} m/s (walker_mj.gait.library.SEED_PROBLEM)"
    )
    default.save(out / "default.json", force=True)
    print(dump_table(lib.values()))

    draw_library_figure(list(lib.values()), Path(args.figure))
    print(f"wrote {len(names)} gait files to {out}", file=sys.stderr)
    draw_gait_figures(fig_dir)
    return 0


def draw_library_figure(gaits: list, path: Path) -> None:
    """gait_library_cost.png: motor-basis cost and mechanical CoT against speed."""
    from walker_mj.plots import plt  # the Agg backend is chosen there, once

    gaits = sorted(gaits, key=lambda g: g.metrics["speed"])
    v = [g.metrics["speed"] for g in gaits]
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=110)
    ax.plot(v, [g.metrics["cost_motor"] for g in gaits], "o-", label="cost: int tau.tau dt / L (motor torques)")
    ax.set_xlabel("average speed [m/s]")
    ax.set_ylabel("cost [N$^2$ m s]")
    ax2 = ax.twinx()
    ax2.plot(v, [g.metrics["mechanical_cot"] for g in gaits], "s--", color="C1", label="mechanical CoT")
    ax2.set_ylabel("mechanical CoT int|tau.w| dt / (m g L) [-]")
    ax.set_title("Gait library (M=8, |tau| <= 40 N m on the motors, mu <= 0.45, 5 cm clearance)", fontsize=9)
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    fig.legend(h1 + h2, l1 + l2, fontsize=8, loc="lower center", ncol=2, frameon=False)
    ax.grid(alpha=0.3)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    _save(fig, path)


def _save(fig, path: Path) -> None:
    from walker_mj.plots import save_figure

    save_figure(fig, path, dpi=None)
    print(f"wrote {path}", file=sys.stderr)


def draw_gait_figures(fig_dir: Path) -> None:
    """gait_default.png and gait_seed.png."""
    from walker_mj.plots import plt  # the Agg backend is chosen there, once
    from matplotlib.ticker import MaxNLocator
    import numpy as np

    import walker_mj
    from walker_mj.gait.gaitfile import default_gait
    from walker_mj.gait.library import three_link_file
    from walker_mj.gait.planar_optimize import clearance_profile
    from walker_mj.gait.library import problem_of

    # ---- default gait
    g = default_gait()
    zd = _zero_dynamics(g)
    st = problem_of(g)
    fig, ax = plt.subplots(2, 2, figsize=(9, 6), dpi=100)
    a = ax[0, 0]
    a.plot(zd.s, zd.q[:, 0], label="q1 stance")
    a.plot(zd.s, zd.q[:, 1], label="q2 swing (rel.)")
    a.plot(zd.s, zd.q[:, 2] - np.pi, label="q3 - pi torso (rel.)")
    a.set_xlabel("phase s")
    a.set_ylabel("[rad]")
    a.legend(fontsize=7)
    a.set_title(f"default gait: {zd.speed:.2f} m/s, L={zd.step_length:.3f} m, T={zd.step_period:.3f} s", fontsize=9)
    a = ax[0, 1]
    tau = zd.tau
    a.plot(zd.t, tau[:, 0], label="stance motor (torso-stance)")
    a.plot(zd.t, tau[:, 1], label="swing motor (torso-swing)")
    a.axhline(40, color="k", lw=0.6, ls=":")
    a.axhline(-40, color="k", lw=0.6, ls=":")
    a.set_xlabel("t [s]")
    a.set_ylabel("motor torque [N m]")
    a.legend(fontsize=7, loc="lower left")
    a.set_title(f"motor cost {zd.cost_motor:.1f} N^2 m s, delta^2 {zd.delta2:.3f}", fontsize=9)
    a = ax[1, 0]
    a.plot(zd.foot[:, 0], 100 * zd.foot[:, 1], label="swing foot")
    a.plot(zd.foot[:, 0], 100 * clearance_profile(zd.s, st.clearance), "k--", lw=0.8, label="clearance profile")
    a.axhline(0, color="k", lw=0.6)
    a.set_xlabel("swing foot x rel. stance foot [m]")
    a.set_ylabel("height [cm]")
    a.legend(fontsize=7)
    a = ax[1, 1]
    a.plot(zd.t, zd.grf[:, 0] / zd.grf[:, 1], label="Fx/Fy stance")
    a.axhline(st.mu, color="k", lw=0.6, ls=":")
    a.axhline(-st.mu, color="k", lw=0.6, ls=":")
    a.set_xlabel("t [s]")
    a.set_ylabel("friction ratio")
    a2 = a.twinx()
    a2.plot(zd.t, zd.grf[:, 1], "C1", label="Fy")
    a2.set_ylabel("Fy [N]")
    h1, l1 = a.get_legend_handles_labels()
    h2, l2 = a2.get_legend_handles_labels()
    a2.legend(
        h1 + h2, l1 + l2, fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.12), ncol=2, frameon=False
    )  # one legend for both axes, above the panel (off the data)
    a.set_title(
        f"|Fx/Fy| <= {np.max(np.abs(zd.grf[:, 0] / zd.grf[:, 1])):.3f}; impulse ratio "
        f"{abs(zd.impulse[0] / zd.impulse[1]):.3f}",
        fontsize=9,
    )
    fig.tight_layout()
    _save(fig, fig_dir / "gait_default.png")

    # ---- seed gait
    zs = _zero_dynamics(three_link_file(None, "seed"))
    run = walker_mj.simulate("seed", engine="ideal", steps=12, settings={"rtol": 1e-9, "atol": 1e-9})
    fig, ax = plt.subplots(1, 3, figsize=(11, 3.4), dpi=100)
    a = ax[0]
    a.plot(zs.s, 100 * zs.foot[:, 1])
    a.axhline(0, color="k", lw=0.6)
    i = int(np.argmin(zs.foot[:, 1]))
    a.plot(zs.s[i], 100 * zs.foot[i, 1], "rv")
    a.annotate(
        f"{100 * zs.foot[i, 1]:.2f} cm at s={zs.s[i]:.2f}",
        (zs.s[i], 100 * zs.foot[i, 1]),
        fontsize=8,
        xytext=(0.35, -1.2),
    )
    a.set_xlabel("phase s")
    a.set_ylabel("swing-foot height [cm]")
    a.set_title("seed eq. 36: swing foot under the ground", fontsize=9)
    a = ax[1]
    k = np.arange(1, run.n_steps + 1)
    a.plot(k, run.column("dq1_minus"), "o-", label="full-order sim, from stated state")
    a.axhline(-2.2689, color="C3", ls="--", label="seed's stated dq1- = -2.2689")
    a.axhline(zs.dq1_minus, color="k", ls=":", label=f"zero dynamics' fixed point {zs.dq1_minus:.4f}")
    a.set_xlabel("step")
    a.xaxis.set_major_locator(MaxNLocator(integer=True))  # steps are counts
    a.set_ylabel("dq1- [rad/s]")
    a.legend(fontsize=7)
    a.set_title("not periodic as published", fontsize=9)
    a = ax[2]
    tr = run.traj
    cut = np.flatnonzero(np.diff(tr["stance"]) != 0) + 1  # no lines across the impact jumps
    q1s = np.insert(tr["q"][:, 0], cut, np.nan)
    dq1s = np.insert(tr["dq"][:, 0], cut, np.nan)
    a.plot(q1s, dq1s, lw=0.7, label="full-order sim")
    a.plot(zs.q[:, 0], zs.dq1, "k--", lw=1.2, label="zero dynamics' orbit")
    a.set_xlabel("q1 [rad]")
    a.set_ylabel("dq1 [rad/s]")
    a.legend(fontsize=7)
    a.set_title("phase portrait", fontsize=9)
    fig.tight_layout()
    _save(fig, fig_dir / "gait_seed.png")


def _zero_dynamics(gait):
    """The figures' view of a three-link gait's step: its generic zero dynamics at the fixed point (401 nodes):
    s, q, dq1, t, motor torques tau, stance force grf, swing foot, impulse, speed, period, step, delta^2, cost."""
    from types import SimpleNamespace

    from scipy.integrate import cumulative_simpson

    from walker_mj.gait.planar_hzd import PlanarZeroDynamics
    from walker_mj.gait.planar_metrics import orbit_metrics
    from walker_mj.gait.gaitfile import seed_hzd

    zd = PlanarZeroDynamics.build(seed_hzd(gait), 401)
    o, m, model = zd.orbit(), orbit_metrics(zd), zd.hzd.model
    return SimpleNamespace(
        s=zd.s, q=zd.q, dq1=o["dq"][:, 0], t=zd.hzd.dtheta * cumulative_simpson(1.0 / o["w"], x=zd.s, initial=0.0),
        tau=o["tau"], grf=o["force"], foot=model.swing_foot(zd.q), impulse=(m["impulse_x"], m["impulse_y"]),
        speed=m["speed"], step_period=m["step_period"], step_length=m["step_length"], delta2=m["delta2"],
        cost_motor=m["cost_motor"], dq1_minus=m["dq1_minus"],
    )  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
