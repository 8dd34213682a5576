"""MuJoCo's residual against the rigid orbit, split into what the compliant theory predicts and the rest.

Given the steady periods (or any per-step measure) of the rigid theory (the designed orbit), the compliant
theory in continuous time (``compliant``), the compliant theory at MuJoCo's timestep
(``compliant_discrete``) and MuJoCo, all under one set of MuJoCo settings, :func:`split` returns

* ``residual``: MuJoCo - rigid, the error a user sees;
* ``compliance``: continuous - rigid, the soft contact's own physics;
* ``discretisation``: discrete - continuous, the timestep's part;
* ``unexplained``: MuJoCo - discrete, what the documented law does not contain (an engine effect, or the
  walk's own scatter where it is irregular);

each relative to the rigid value, and ``explained`` = 1 - |unexplained| / |residual|.  :func:`from_runs`
splits the means over the last steps of the three engines' walks of one gait and settings point
(``scripts/compliant_report.py`` walks them); :func:`ensemble` compares two ensembles of long walks' means
(``scripts/compliant_ensemble.py``); :func:`build_compliant_report` is ``walker-mj compare
--engines ideal,mujoco,compliant``'s report.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from walker_mj import engines, provenance
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.util.atomic import atomic_write_json, atomic_write_text
from walker_mj.walk.outcome import OrbitRule, classify_orbit, over_spread
from walker_mj.util.report import md_lines


def split(rigid: float, mujoco: float, continuous: float | None, discrete: float) -> dict:
    """The attribution of ``mujoco - rigid`` (see the module docstring); ``continuous`` None: not walked
    (compliance then includes the discretisation)."""
    rel = lambda a, b: (a - b) / rigid  # noqa: E731
    residual = rel(mujoco, rigid)
    unexplained = rel(mujoco, discrete)
    return {
        "residual": residual,
        "compliance": rel(continuous, rigid) if continuous is not None else rel(discrete, rigid),
        "discretisation": rel(discrete, continuous) if continuous is not None else math.nan,
        "unexplained": unexplained,
        "explained": 1.0 - abs(unexplained) / abs(residual) if residual else math.nan,
    }


PERTURBATION = 1e-6
"""An ensemble's member k walks with the solref time constant scaled by 1 + k PERTURBATION (:func:`perturbed`)."""


def perturbed(settings, k: int):
    """``settings`` with the solref time constant scaled by 1 + k :data:`PERTURBATION` (k = 0: unchanged)."""
    return settings.replace(solref=(settings.solref[0] * (1 + k * PERTURBATION), settings.solref[1]))


def ensemble(reference: list[float], other: list[float]) -> dict:
    """Two ensembles of members' means (an irregular walk's one mean is one draw): ``diff`` = mean(other) /
    mean(reference) - 1, ``se`` its standard error (each side's std / sqrt(K) in quadrature, relative; 0 for one
    member), and both means."""
    a, b = np.asarray(reference, dtype=float), np.asarray(other, dtype=float)
    if a.size == 0 or b.size == 0:
        raise ValueError("ensemble: both sides need at least one member")
    se = lambda x: float(np.std(x, ddof=1) / math.sqrt(x.size)) if x.size > 1 else 0.0  # noqa: E731
    ma, mb = float(np.mean(a)), float(np.mean(b))
    return {"diff": mb / ma - 1.0, "se": math.hypot(se(a), se(b)) / abs(ma), "reference": ma, "other": mb}


def from_runs(reference, runs: dict, tail: int = 10, key: str = "period") -> dict:
    """:func:`split` of the mean of ``key`` over the last ``tail`` steps of ``runs`` (RunResults by engine
    name: ``mujoco``, ``compliant`` (optional), ``compliant_discrete``) against ``reference`` (the designed
    orbit: an :class:`~walker_mj.gait.orbit_reference.OrbitReference`); plus each engine's mean and status."""
    mean = {e: _tail_mean(r, tail, key) for e, r in runs.items()}
    out = split(float(getattr(reference, key)), mean["mujoco"], mean.get("compliant"), mean["compliant_discrete"])
    out.update({f"{e}_{key}": v for e, v in mean.items()})
    out["status"] = {e: r.status for e, r in runs.items()}
    return out


def _tail_mean(run, tail: int, key: str) -> float:
    last = run.steps[-tail:]
    return float(np.mean([getattr(s, key) for s in last])) if last else math.nan


QUANTITIES = ("period", "dq1_minus", "step_length")
"""The per-step records split against the rigid orbit (the designed orbit's values)."""


def continuous_runs(settings) -> bool:
    """Whether the continuous mode is walked: not for contacts under 2 ms (20-30 RK4 evaluations per timestep;
    the discretised mode predicts those)."""
    tc = settings.solref[0]
    return tc <= 0 or max(tc, 2 * settings.timestep) >= 2e-3  # the time constant after MuJoCo's refsafe


def build_compliant_report(gait, out: Path, n_steps: int, settings, command: str, progress=None, tail: int = 10):
    """Rigid theory, compliant theory (both modes) and MuJoCo side by side for one gait under ``settings`` (on the
    generic stack, :func:`~walker_mj.gait.robot_gait.as_robot_gait`, at its default gains), with MuJoCo's residual
    split (:func:`split`); writes ``compliant.md`` and ``compliant.json`` under ``out`` and returns the metrics."""
    gait = as_robot_gait(gait)
    names = ENGINES if continuous_runs(settings) else ("mujoco", "compliant_discrete")
    runs = {}
    for e in names:
        if progress is not None:
            progress(f"[compare] {e}: {n_steps} steps")
        runs[e] = engines.get(e).run(gait, n_steps, settings=settings, gains=gait.default_gains)
    ref = gait.reference()
    m = {
        "command": command,
        "gait": gait.name,
        "settings": settings.to_dict(),
        "steps": n_steps,
        "tail": tail,
        "provenance": provenance.stamp(),
        "status": {e: r.status for e, r in runs.items()},
        "messages": {e: r.message for e, r in runs.items()},
        "split": {k: from_runs(ref, runs, tail, k) for k in QUANTITIES if getattr(ref, k) is not None},
        "impact_duration": {e: _tail_mean(r, tail, "impact_duration") for e, r in runs.items()},
        "bounces": {e: _tail_mean(r, tail, "bounces") for e, r in runs.items()},
    }
    rule = OrbitRule(orbit_tail=tail)  # the loop's own spread rule (at least one timestep on a time-stepping engine)
    orbits = {e: classify_orbit(r.steps, None, rule, r.info.get("timestep")) for e, r in runs.items()}
    m["period_spread"] = {e: o.get("period_spread", math.nan) for e, o in orbits.items()}
    m["irregular"] = [e for e, o in orbits.items() if "period_spread" in o and over_spread(o)]
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "compliant.json", m)
    atomic_write_text(out / "compliant.md", "\n".join(markdown(m, ref)) + "\n")
    return m


ENGINES = ("mujoco", "compliant", "compliant_discrete")
LABELS = {"mujoco": "MuJoCo", "compliant": "compliant (continuous)", "compliant_discrete": "compliant (discretised)"}


def markdown(m: dict, ref) -> list[str]:
    """The side-by-side tables of :func:`build_compliant_report`'s metrics."""
    f = lambda v: "-" if v is None or not math.isfinite(v) else f"{100 * v:+.3f} %"  # noqa: E731
    walks = [
        [k, f"{getattr(ref, k):.5f}", *(f"{m['split'][k][f'{e}_{k}']:.5f}" for e in m["status"])] for k in QUANTITIES
    ]
    walks += [[k, "0", *(f"{m[k][e]:.4g}" for e in m["status"])] for k in ("impact_duration", "bounces")]
    walks += [["status", "ok", *m["status"].values()]]
    split = []
    for k, s in m["split"].items():
        share = f"{100 * s['explained']:.1f} %" if abs(s["residual"]) >= 1e-3 else "- (residual under 0.1 %)"
        split.append([k, *(f(s[key]) for key in ("residual", "compliance", "discretisation", "unexplained")), share])
    return [
        "# Rigid theory, compliant theory and MuJoCo",
        "",
        f"`{m['command']}`: gait '{m['gait']}', {m['steps']} steps, means of the last {m['tail']}; MuJoCo settings "
        f"{m['settings']}. {provenance.made_with(m['provenance'])}",
        "",
        *md_lines([["quantity", "rigid theory", *(LABELS[e] for e in m["status"])], *walks]),
        "",
        "MuJoCo's residual against the rigid orbit, split (in % of the rigid value; docs/theory.md):",
        "",
        *md_lines([["quantity", "residual", "compliance", "discretisation", "unexplained", "explained"], *split]),
        *_irregular_note(m),
    ]


def _irregular_note(m: dict) -> list[str]:
    names = ", ".join(f"{LABELS[e]} {100 * m['period_spread'][e]:.2f} %" for e in m.get("irregular", []))
    note = (
        f"The last steps' periods spread {names} (more than the loop's orbit rule allows: a transient or an irregular "
        "walk), so a tail mean is one draw and the unexplained part may be that spread: walk more steps, or compare "
        "ensembles of long walks (`scripts/compliant_ensemble.py`, docs/theory.md section 6)."
    )
    return ["", note] if names else []
