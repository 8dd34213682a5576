"""The figures of each sweep kind: survival maps and curves coloured by the runs' statuses."""

from __future__ import annotations

import math

import numpy as np

from walker_mj.robust.summaries import mismatch_axes, ok, walked
from walker_mj.walk.outcome import completed

# matplotlib is heavy: every function here loads it when it draws (the command line imports this module).


STATUS_COLOURS = {"ok": "C2", "saturated": "C1", "other_orbit": "C0"}
"""Map colours of the runs that walked every step (by status; ``slipping`` and ``bouncing`` as ``other_orbit``: not
the designed walk); failed runs are shaded red by the fraction of steps they walked."""


def _colour_key(status: str) -> str | None:
    """The :data:`STATUS_COLOURS` key of a status (None: a failed run)."""
    if status in STATUS_COLOURS:
        return status
    return "other_orbit" if completed(status) else None


def _status_map(ax, cells: dict, shape: tuple, extent: tuple):
    """Draw one sweep map cell per run, coloured by its status (see :data:`STATUS_COLOURS`).

    ``cells`` maps (row, column) to ``(status, fraction of steps walked)``; returns the image of the
    failed runs (for its colour bar)."""
    from matplotlib import colormaps  # matplotlib is heavy: loaded when a figure is drawn
    from matplotlib.colors import ListedColormap

    failed = np.full(shape, np.nan)
    walked = np.full(shape, np.nan)
    names = list(STATUS_COLOURS)
    for (i, j), (status, frac) in cells.items():
        if _colour_key(status):
            walked[i, j] = names.index(_colour_key(status))
        else:
            failed[i, j] = frac
    kw = dict(origin="lower", aspect="auto", extent=extent)
    reds = ListedColormap(colormaps["Reds_r"](np.linspace(0.0, 0.75, 256)))  # dark to light red, never white
    im = ax.imshow(failed, cmap=reds, vmin=0, vmax=1, **kw)
    cmap = ListedColormap([STATUS_COLOURS[n] for n in names])
    ax.imshow(walked, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5, **kw)
    return im


def _cell(r: dict, need: int) -> tuple[str, float]:
    """A run's map cell (:func:`_status_map`): its status and the fraction of the ``need`` steps it walked."""
    return r["status"], r["steps"] / need


def _legend_statuses(fig) -> None:
    from matplotlib.patches import Patch  # matplotlib is heavy: loaded when a figure is drawn

    handles = [Patch(color=STATUS_COLOURS["ok"], label="ok: walked within the motor limit")]
    handles.append(Patch(color=STATUS_COLOURS["saturated"], label="saturated: walked with saturating motors"))
    handles.append(Patch(color=STATUS_COLOURS["other_orbit"], label="walked, its last steps off the designed orbit"))
    fig.legend(handles=handles, fontsize=7, loc="outside lower center", ncol=3)


def plot_push(plt, runs: list[dict]):
    """Push phase x impulse maps, forward and backward, each cell coloured by its run's status."""
    phases = sorted({r["inputs"]["push"]["phase"] for r in runs})
    mags = sorted({abs(r["inputs"]["push"]["impulse"]) for r in runs})
    fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.8), sharey=True, layout="constrained")
    need = runs[0]["inputs"]["n_steps"] if runs else 1
    half = 0.5 * (mags[1] - mags[0]) if len(mags) > 1 else 0.5
    extent = (-0.5, len(phases) - 0.5, mags[0] - half, mags[-1] + half)
    for ax, (name, sgn) in zip(axes, (("forward", 1.0), ("backward", -1.0))):
        pushes = [(r["inputs"]["push"], r) for r in runs if math.copysign(1.0, r["inputs"]["push"]["impulse"]) == sgn]
        cells = {(mags.index(abs(p["impulse"])), phases.index(p["phase"])): _cell(r, need) for p, r in pushes}
        im = _status_map(ax, cells, (len(mags), len(phases)), extent)
        ax.set_xticks(range(len(phases)), [f"{p:g}" for p in phases])
        ax.set_xlabel("gait phase s of the push")
        ax.set_title(f"{name} push", fontsize=9)
    axes[0].set_ylabel("impulse on the torso [N s]")
    fig.colorbar(im, ax=axes, label="failed: fraction of steps walked")
    _legend_statuses(fig)
    return fig


def plot_steps_curve(plt, runs: list[dict], key: str, xlabel: str):
    """Steps walked against one swept input (green: walked within the limit, orange: with saturating motors, blue:
    off the designed orbit, red: failed)."""
    from matplotlib.ticker import MaxNLocator  # matplotlib is heavy: loaded when a figure is drawn

    fig, ax = plt.subplots(figsize=(5.6, 3.4), layout="constrained")
    x, st = [r["inputs"][key] for r in runs], [r["steps"] for r in runs]
    ax.plot(x, st, "-", color="0.6", lw=0.8)
    ax.scatter(x, st, c=[STATUS_COLOURS.get(_colour_key(r["status"]), "C3") for r in runs], zorder=3, s=22)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("steps walked")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    return fig


def plot_mismatch(plt, runs: list[dict]):
    """Steps walked against one plant-parameter error at a time, and the torso-mass x leg-length map."""
    from matplotlib.ticker import MaxNLocator  # matplotlib is heavy: loaded when a figure is drawn

    fig, axes = plt.subplots(1, 2, figsize=(9.4, 3.5), layout="constrained")
    need = runs[0]["inputs"]["n_steps"] if runs else 1
    fields, pair = mismatch_axes(runs)
    for i, f in enumerate(fields):
        sel = [r for r in runs if r["inputs"].get("group") == "one" and f in r["inputs"]["plant"]]
        sc = [100 * (r["inputs"]["plant"][f] - 1) for r in sel]
        axes[0].plot(sc, [r["steps"] + 0.25 * (i - 2) for r in sel], "o-", ms=3, lw=1, label=f)
        sat = [(x, r["steps"] + 0.25 * (i - 2)) for x, r in zip(sc, sel) if r["status"] == "saturated"]
        if sat:
            axes[0].plot(*zip(*sat), "x", color="k", ms=5, mew=0.8)
    axes[0].set_xlabel("plant parameter error [%] (x: walked with saturating motors)")
    axes[0].set_ylabel("steps walked (curves offset by 0.25)")
    axes[0].yaxis.set_major_locator(MaxNLocator(integer=True))
    axes[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))  # off the data
    grid = [r for r in runs if r["inputs"].get("group") == "map"]
    if grid:
        fa, fb = pair
        a = sorted({r["inputs"]["plant"][fa] for r in grid})
        b = sorted({r["inputs"]["plant"][fb] for r in grid})
        cells = {(b.index(r["inputs"]["plant"][fb]), a.index(r["inputs"]["plant"][fa])): _cell(r, need) for r in grid}
        ha = 0.5 * (a[1] - a[0]) if len(a) > 1 else 0.05
        hb = 0.5 * (b[1] - b[0]) if len(b) > 1 else 0.05
        ext = (100 * (a[0] - ha - 1), 100 * (a[-1] + ha - 1), 100 * (b[0] - hb - 1), 100 * (b[-1] + hb - 1))
        im = _status_map(axes[1], cells, (len(b), len(a)), ext)
        fig.colorbar(im, ax=axes[1], label="failed: fraction of steps walked")
        _legend_statuses(fig)
        axes[1].set_xlabel(f"{MAP_LABELS.get(fa, fa)} error [%]")
        axes[1].set_ylabel(f"{MAP_LABELS.get(fb, fb)} error [%]")
    return fig


MAP_LABELS = {"torso.mass": "torso mass", "leg[0].length": "upper leg link's length"}
"""The mismatch map's axis names."""


def plot_noise(plt, runs: list[dict]):
    """Fraction of seeded runs walking (within the limit; at all) against the noise level, per channel."""
    from matplotlib.ticker import MaxNLocator  # matplotlib is heavy: loaded when a figure is drawn

    fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.6), layout="constrained")
    for ax, (channel, key, unit) in zip(axes, (("q", "sigma_q", "rad"), ("dq", "sigma_dq", "rad/s"))):
        ax.xaxis.set_major_locator(MaxNLocator(5))  # readable tick labels
        sel = [r for r in runs if r["inputs"]["channel"] == channel]
        lv = sorted({r["inputs"]["noise"][key] for r in sel})
        for pred, lab, c in ((ok, "within the limit", "C2"), (walked, "walked (saturating too)", "C1")):
            frac = [np.mean([pred(r) for r in sel if r["inputs"]["noise"][key] == s]) for s in lv]
            ax.plot([0] + lv, [1.0] + frac, "o-", ms=4, color=c, label=lab)
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel(f"noise std on {'angles' if channel == 'q' else 'rates'} [{unit}]")
        ax.set_ylabel("fraction of seeded runs walking")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="outside lower center", ncol=2)  # off the data
    return fig
