"""Figures of the settings map: log-log convergence of the errors with fitted slopes, the friction/cone grid, and the
mechanical diagnosis along each axis.

Every figure names the settings it holds at (its title); legends sit below the axes, off the data.  Markers: filled =
MuJoCo above the ideal value, open = below; a cross = the walk did not walk all steps on a regular orbit (per-step
period spread >= 0.5 %).
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from walker_mj.plots import plt, save_figure  # the Agg backend is chosen there, once
from walker_mj.study import grid
from walker_mj.study.settings_map import METRICS, figure, rows_of

DIAGNOSIS = (
    ("impact", "duration", "impact alone: duration [ms]", 1e3, "log"),
    ("impact", "L_dev", "impact alone: |1 - L+/L-| about the contact point", 1.0, "log"),
    ("impact", "restitution", "impact alone: rebound (release / approach speed)", 1.0, "linear"),
    ("walk", "impact_duration_mean", "walk: impact duration [ms]", 1e3, "log"),
    ("walk", "bounce_steps", "walk: fraction of steps with a bounce", 1.0, "linear"),
    ("walk", "stance_sink", "walk: loaded stance foot sink [mm]", 1e3, "linear"),
    ("walk", "stance_off_time_mean", "walk: stance foot off the floor per step [ms]", 1e3, "linear"),
    ("walk", "period_spread", "walk: per-step period spread (max - min) [%]", 100.0, "linear"),
)
"""(section, key, label, scale, y scale) of the diagnosis panels; L_dev is derived."""

MARKERS = "filled: MuJoCo above ideal, open: below, x: not a regular walk of every step"
"""The markers of the error panels, in words."""


def _get(r: dict, sec: str, key: str) -> float:
    if key == "L_dev":
        v = r.get("impact", {}).get("ratio_mujoco")
        return abs(1.0 - v) if isinstance(v, (int, float)) else math.nan
    return figure(r, sec, key)


def _plain_log(ax) -> None:
    """Plain-number labels on the log axes (0.5, 2, 20 rather than 5x10^-1), no minor labels."""
    fmt = FuncFormatter(lambda v, _: f"{v:g}")
    for axis, scale, limits in ((ax.xaxis, ax.get_xscale, ax.get_xlim), (ax.yaxis, ax.get_yscale, ax.get_ylim)):
        if scale() == "log":
            lo, hi = limits()
            wide = lo > 0 and hi / lo > 1e3
            axis.set_major_locator(LogLocator(subs=(1.0,) if wide else (1.0, 2.0, 5.0)))
            axis.set_major_formatter(fmt)
            axis.set_minor_formatter(NullFormatter())


def _finish(ax, axis: dict) -> None:
    """What every panel along ``axis`` shares: the x label, the grid, the tick size and plain log labels."""
    ax.set_xlabel(f"{axis['title'].split(' (')[0]}" + (f" [{axis['unit']}]" if axis["unit"] else ""), fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    ax.tick_params(labelsize=7)
    _plain_log(ax)


def _title(fig, axis: dict, extra: str = "") -> None:
    held = textwrap.fill(f"held: {axis['held']}", 180)
    fig.suptitle(f"{axis['title']}{extra}\n{held}", fontsize=9)


def _legend(fig, axes_list, ncol: int = 6, y: float = 0.03) -> None:
    first: dict = {}  # one handle per label, the first seen
    for ax in axes_list:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            first.setdefault(lab, h)
    handles, labels = list(first.values()), list(first)
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, y), ncol=ncol, fontsize=7, frameon=False)


def _error_panel(ax, mp: dict, axis: dict, sec: str, key: str, label: str, log_x: bool) -> None:
    for i, g in enumerate(mp["gaits"]):
        rows = rows_of(mp, axis["name"], g)
        x = np.array([r["value"] for r in rows], float) * axis["scale"]
        y = 100.0 * np.array([_get(r, sec, key) for r in rows])  # plotted in %
        ok = np.array([bool(r.get("walk", {}).get("regular")) or sec == "impact" for r in rows])
        c = f"C{i}"
        ax.plot(x[np.isfinite(y)], np.abs(y[np.isfinite(y)]), "-", color=c, lw=0.8, alpha=0.5)
        pos, neg = ok & (y > 0), ok & (y < 0)
        ax.plot(x[pos], y[pos], "o", color=c, ms=5, label=grid.gait_label(mp, g))
        ax.plot(x[neg], -y[neg], "o", mfc="none", color=c, ms=5)
        bad = ~ok & np.isfinite(y)
        ax.plot(x[bad], np.abs(y[bad]), "x", color=c, ms=7)
        fit = mp.get("fits", {}).get(axis["name"], {}).get(g, {}).get(key)
        if log_x and fit and fit.get("power_law"):  # a curve only where the excess is one power law
            lo, hi = fit["x_range"]
            xx = np.geomspace(lo, hi, 30)
            b, a = fit["coef"]
            yy = 100.0 * np.abs(fit["floor"] + fit["sign"] * 10 ** (a + b * np.log10(xx)))
            name = f"{grid.gait_label(mp, g)}: slope {fit['slope']:.2f}"
            ax.plot(xx * axis["scale"], yy, "--", color=c, lw=1.4, label=name)
    ax.set_yscale("log")
    if log_x:
        ax.set_xscale("log")
    ax.set_ylabel(f"|{label} error| [%]", fontsize=8)
    _finish(ax, axis)


def convergence_figure(mp: dict, axis: dict, path: Path) -> Path:
    """Log-log |error| of period, dq1- and impact dq+ along ``axis``, with fitted slopes."""
    fig, axs = plt.subplots(1, 3, figsize=(13, 5.2))
    for ax, (sec, key, label) in zip(axs, METRICS):
        _error_panel(ax, mp, axis, sec, key, label, axis["log"])
        ax.set_title(f"{label} error (MuJoCo - ideal)" + (", a norm" if sec == "impact" else ""), fontsize=9)
    _title(fig, axis)
    for ax in axs:  # one legend per panel below it: the fits differ between panels
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, fontsize=6.5, frameon=False)
    fig.subplots_adjust(left=0.07, right=0.99, top=0.82, bottom=0.33, wspace=0.25)
    fits = "e0 + c x^p, the slope p fitted to the excess over the error e0 at the most ideal setting (drawn where it is"
    fig.text(0.5, 0.01, f"{MARKERS}; dashed: {fits} one power law)", ha="center", fontsize=7)
    return save_figure(fig, path, dpi=90)


def diagnosis_figure(mp: dict, axis: dict, path: Path) -> Path:
    """The mechanical quantities behind the errors along ``axis`` (impact and walk)."""
    fig, axs = plt.subplots(2, 4, figsize=(15, 6.6))
    for ax, (sec, key, label, scale, ysc) in zip(axs.flat, DIAGNOSIS):
        for i, g in enumerate(mp["gaits"]):
            rows = rows_of(mp, axis["name"], g)
            x = np.array([r["value"] for r in rows], float) * axis["scale"]
            y = np.array([_get(r, sec, key) for r in rows]) * scale
            ax.plot(x, y, "o-", color=f"C{i}", ms=4, lw=1, label=grid.gait_label(mp, g))
            if key == "L_dev":
                yg = np.array([abs(1.0 - _get(r, "impact", "ratio_gravity")) for r in rows])
                ax.plot(x, yg, ":", color=f"C{i}", lw=1.2, label="gravity's moment over T alone" if i == 0 else None)
        if axis["log"]:
            ax.set_xscale("log")
        if ysc == "log":
            ax.set_yscale("log")
        ax.set_title(label, fontsize=8)
        _finish(ax, axis)
    _title(fig, axis, " — mechanical diagnosis")
    _legend(fig, axs.flat, ncol=5, y=0.0)
    fig.subplots_adjust(left=0.06, right=0.99, top=0.86, bottom=0.14, wspace=0.25, hspace=0.4)
    return save_figure(fig, path, dpi=90)


def friction_figure(mp: dict, axes_: list[dict], path: Path) -> Path:
    """Errors against friction for both cones (rows), linear friction axis."""
    fig, axs = plt.subplots(len(axes_), 3, figsize=(13, 3.6 * len(axes_) + 1.2), squeeze=False)
    for row, axis in zip(axs, axes_):
        for ax, (sec, key, label) in zip(row, METRICS):
            _error_panel(ax, mp, axis, sec, key, label, False)
            ax.set_title(f"{label} error, {axis['title'].split(', ')[-1]}", fontsize=9)
    fig.suptitle("friction coefficient and cone\n" + textwrap.fill(f"held: {axes_[0]['held']}", 150), fontsize=9)
    _legend(fig, axs.flat, ncol=4, y=0.02)
    fig.subplots_adjust(left=0.06, right=0.99, top=0.9, bottom=0.15, wspace=0.25, hspace=0.45)
    fig.text(0.5, 0.005, MARKERS, ha="center", fontsize=7)
    return save_figure(fig, path, dpi=90)


def write_figures(mp: dict, folder: Path) -> list[Path]:
    """Every figure of the map into ``folder`` (PNG); returns their paths."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    fr = [a for a in mp["axes"] if a["name"].startswith("friction")]
    for a in mp["axes"]:
        if a["log"]:
            out.append(convergence_figure(mp, a, folder / f"{a['name']}.png"))
        out.append(diagnosis_figure(mp, a, folder / f"{a['name']}_diagnosis.png"))
    if fr:
        out.append(friction_figure(mp, fr, folder / "friction.png"))
    return out
