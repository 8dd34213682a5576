"""Matplotlib figures (PNG, Agg backend): phase portraits and joint trajectories, and the style
every figure of the package shares (set here once: every figure module imports this one)."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from walker_mj.walk.records import RunResult  # noqa: E402
from walker_mj.util.atomic import atomic_path  # noqa: E402
from walker_mj.model.actuation import to_motor

matplotlib.rcParams["axes.formatter.useoffset"] = False  # ticks read 0.50885, never "+5.088e-1" and 0.00005


def save_figure(fig, path: str | Path, dpi: float | None = 110) -> Path:
    """Write ``fig`` as a PNG atomically and close it (``dpi=None``: matplotlib's default)."""
    kwargs = {} if dpi is None else {"dpi": dpi}
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", **kwargs)
    plt.close(fig)
    return Path(path)


TRANSIENT_LABEL = "impact transient (contact, before the stance switch)"
"""Legend entry of the few-ms MuJoCo impact, drawn apart from the continuous phase."""


def stance_segments(run: RunResult) -> list[tuple[slice, slice]]:
    """Per stance period: (continuous phase, impact transient) sample ranges of ``run.traj``.

    The ideal model's impact is instantaneous, so its transient ranges are empty.  In MuJoCo the impact takes a few ms
    from the swing foot's first contact (``StepRecord.t_touchdown``) to the stance switch; those samples are still in
    the old stance leg's coordinates, and dq1 changes at almost constant q1 (a vertical line at q1- in the phase
    portrait).  The transient range starts at the last sample before contact, so the two pieces join."""
    t, st = run.traj["t"], run.traj["stance"]
    breaks = np.flatnonzero(np.diff(st) != 0) + 1
    out = []
    for k, (a, b) in enumerate(zip(np.r_[0, breaks], np.r_[breaks, len(st)])):
        a, b = int(a), int(b)
        cut = b
        if k < run.n_steps:
            cut = a + int(np.searchsorted(t[a:b], run.steps[k].t_touchdown, side="right"))
        out.append((slice(a, cut), slice(max(cut - 1, a), b) if cut < b else slice(b, b)))
    return out


def plot_phase(ax, run: RunResult, label: str, color: str, style: str = "-", lw: float = 1.2) -> None:
    """dq1 against q1 of one run on ``ax``: continuous phases solid, impact transients thin dotted grey."""
    q, dq = run.traj["q"], run.traj["dq"]
    shown = False
    for j, (cont, trans) in enumerate(stance_segments(run)):
        ax.plot(q[cont, 0], dq[cont, 0], style, color=color, lw=lw, label=label if j == 0 else None)
        if trans.stop > trans.start:
            name = None if shown else f"{TRANSIENT_LABEL}, {label}"
            ax.plot(q[trans, 0], dq[trans, 0], ":", color="0.55", lw=0.8, label=name)
            shown = True


def phase_portrait(
    runs: Sequence[RunResult],
    path: str | Path,
    title: str = "Phase portrait of q1 (seed Figs. 6-7)",
) -> Path:
    """Plot dq1 against q1 for one or more runs, each labelled by its engine (impacts appear as jumps; see
    :func:`stance_segments`)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for i, run in enumerate(runs):
        if run.traj.get("q") is None or len(run.traj["q"]) == 0:
            continue
        plot_phase(ax, run, run.engine, f"C{i}", ("-", "--", ":", "-.")[i % 4])
    ax.set_xlabel("q1 [rad]")
    ax.set_ylabel("dq1 [rad/s]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.08), ncol=2, fontsize=8, frameon=False)
    fig.tight_layout()
    return save_figure(fig, path)


def joint_trajectories(run: RunResult, path: str | Path, title: str = "Joint trajectories (seed Fig. 8)") -> Path:
    """Plot q, dq and u against time for one run."""
    t = run.traj["t"]
    fig, axes = plt.subplots(3, 1, figsize=(8.5, 7.0), sharex=True)
    for k in range(run.traj["q"].shape[1]):
        axes[0].plot(t, run.traj["q"][:, k], label=f"q{k + 1}")
        axes[1].plot(t, run.traj["dq"][:, k], label=f"dq{k + 1}")
    if "u" in run.traj:  # the motors, from the seed's basis
        tau = to_motor(run.traj["u"])
        names = ("stance", "swing") if tau.shape[1] == 2 else [f"motor {k + 1}" for k in range(tau.shape[1])]
        for k, name in enumerate(names):
            axes[2].plot(t, tau[:, k], label=f"tau_{name}")
    else:  # the generic ideal engine records no torques
        axes[2].text(
            0.5, 0.5, f"torques not recorded by the {run.engine} engine", ha="center", transform=axes[2].transAxes
        )
    axes[0].set_ylabel("angle [rad]")
    axes[1].set_ylabel("rate [rad/s]")
    axes[2].set_ylabel("hip motor torque [N m]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=9, frameon=False)  # off the curves
    axes[0].set_title(title)
    fig.tight_layout()
    return save_figure(fig, path)
