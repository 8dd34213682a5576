"""Matplotlib figures (PNG, Agg backend): phase portraits and joint trajectories."""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from walker_mj.sim.records import RunResult  # noqa: E402
from walker_mj.util.atomic import atomic_path  # noqa: E402


def save_figure(fig, path: str | Path, dpi: float | None = 110) -> Path:
    """Write ``fig`` as a PNG atomically and close it (``dpi=None``: matplotlib's default)."""
    kwargs = {} if dpi is None else {"dpi": dpi}
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png", **kwargs)
    plt.close(fig)
    return Path(path)


def phase_portrait(runs: Sequence[RunResult], path: str | Path, labels: Sequence[str] | None = None,
                   title: str = "Phase portrait of q1 (seed Figs. 6-7)") -> Path:
    """Plot dq1 against q1 for one or more runs (impacts appear as jumps)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    labels = labels or [r.engine for r in runs]
    styles = ["-", "--", ":", "-."]
    for i, (run, lab) in enumerate(zip(runs, labels)):
        q, dq = run.traj.get("q"), run.traj.get("dq")
        if q is None or len(q) == 0:
            continue
        st = run.traj["stance"]
        breaks = np.flatnonzero(np.diff(st) != 0) + 1
        for j, (a, b) in enumerate(zip(np.r_[0, breaks], np.r_[breaks, len(st)])):
            ax.plot(q[a:b, 0], dq[a:b, 0], styles[i % 4], color=f"C{i}", lw=1.2, label=lab if j == 0 else None)
    ax.set_xlabel("q1 [rad]")
    ax.set_ylabel("dq1 [rad/s]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return save_figure(fig, path)


def joint_trajectories(run: RunResult, path: str | Path, title: str = "Joint trajectories (seed Fig. 8)") -> Path:
    """Plot q, dq and u against time for one run."""
    t = run.traj["t"]
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.0), sharex=True)
    names = ["q1", "q2", "q3"]
    for k in range(3):
        axes[0].plot(t, run.traj["q"][:, k], label=names[k])
        axes[1].plot(t, run.traj["dq"][:, k], label="d" + names[k])
    from walker_mj.model.actuation import to_motor

    tau = to_motor(run.traj["u"])
    for k, name in enumerate(("stance", "swing")):
        axes[2].plot(t, tau[:, k], label=f"tau_{name}")
    axes[0].set_ylabel("angle [rad]")
    axes[1].set_ylabel("rate [rad/s]")
    axes[2].set_ylabel("hip motor torque [N m]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_title(title)
    fig.tight_layout()
    return save_figure(fig, path)


def step_series(runs: Sequence[RunResult], path: str | Path, labels: Sequence[str] | None = None,
                colors: Sequence[str] | None = None, figsize: tuple[float, float] = (6.4, 6.4),
                dpi: float | None = 110) -> Path:
    """Per-step period, step length and dq1- against the step index."""
    labels = labels or [r.engine for r in runs]
    colors = colors or [f"C{i}" for i in range(len(runs))]
    fig, axes = plt.subplots(3, 1, figsize=figsize, sharex=True)
    for run, lab, c in zip(runs, labels, colors):
        idx = np.arange(run.n_steps)
        for ax, key in zip(axes, ("period", "step_length", "dq1_minus")):
            ax.plot(idx, run.column(key), "o-", ms=3, color=c, label=lab)
    for ax, lab in zip(axes, ("period [s]", "step length [m]", "dq1- [rad/s]")):
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend()
    axes[-1].set_xlabel("step")
    fig.tight_layout()
    return save_figure(fig, path, dpi=dpi)
