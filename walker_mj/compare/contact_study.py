"""Contact study: which MuJoCo options bring it closest to the ideal hybrid model, at what cost.

Each point of the sweep is a set of changes to the MJCF's
:class:`~walker_mj.sim.mujoco_settings.MujocoSettings` (, one factor at a time plus a few combinations).  For each point:

* the impact measures of :func:`walker_mj.compare.impact.gait_impact` (dq+ and impulse
  errors, rebound, duration, slip);
* a 100-step MuJoCo walk of the gait from its post-impact state: whether it walks all
  steps, the steady-state period, step length and dq1- against the ideal orbit (the gait's
  fixed point: the ideal closed loop started on it repeats it exactly), the joints' RMS
  deviation from the ideal orbit over the phase s (the ideal orbit satisfies
  ``q_b = b(s)`` exactly, so this is the RMS of MuJoCo's output error), the stance slip;
* MuJoCo's stance ground force over one single-support phase against the analytic one
  (RMS difference relative to the RMS normal force, and the fraction of the phase in
  which the loaded stance foot loses its contact for a moment);
* the wall time of the walk (and the real-time factor).

Points run in parallel through :func:`walker_mj.robust.runner.run_tasks` (a progress bar
on stderr).  :func:`score` ranks the points: the worst ratio of a measure to its target
(the issue's six, plus the ground force's RMS difference, at most 5 %).
"""

from __future__ import annotations

import math
import time

import numpy as np

from walker_mj.compare.impact import gait_impact
from walker_mj.provenance import stamp
from walker_mj.sim.mujoco_settings import default_settings
from walker_mj.gait.gaitfile import Gait, default_gait
from walker_mj.sim.mujoco_model import MujocoWalker

DEFAULT_STEPS = 100


PREVIOUS_DEFAULTS = {"solref": (0.002, 3.0), "foot_radius": 0.005, "friction": 1.0}
"""The MJCF contact defaults before this study chose the present ones (solref 0.0005/6, foot 1 mm, friction 2)."""


def default_points() -> list[dict]:
    """The sweep: one factor at a time around the MJCF defaults, then the previous defaults and
    each of the three changes from them alone.

    Returns a list of ``{"group": str, "settings": dict}`` (settings: fields of
    :class:`~walker_mj.sim.mujoco_settings.MujocoSettings` changed from the MJCF's; an empty
    dict is the MJCF default).
    """
    pts: list[tuple[str, dict]] = [("default", {})]
    pts += [("timestep", {"timestep": dt}) for dt in (1e-3, 5e-4, 1e-4)]
    pts += [("integrator", {"integrator": name}) for name in ("euler", "rk4")]
    pts += [
        ("solref", {"solref": sr})
        for sr in (
            (0.004, 1.0),
            (0.002, 1.0),
            (0.001, 1.0),
            (0.002, 3.0),
            (0.002, 6.0),
            (0.001, 4.0),
            (0.0005, 2.0),
            (0.0005, 4.0),
            (0.0004, 6.0),
        )
    ]
    pts += [("solref direct", {"solref": sr}) for sr in ((-1e6, -3000.0), (-1e6, -5000.0), (-4e6, -1e4))]
    pts += [
        ("solimp", {"solimp": si})
        for si in ((0.9, 0.95, 0.001, 0.5, 2.0), (0.95, 0.99, 0.001, 0.5, 2.0), (0.99, 0.9999, 0.001, 0.5, 2.0))
    ]
    pts += [
        ("cone", {"cone": c, "impratio": ir}) for c, ir in (("pyramidal", 10.0), ("elliptic", 1.0), ("elliptic", 10.0))
    ]
    pts += [("noslip", {"noslip_iterations": n}) for n in (0, 20)]
    pts += [("friction", {"friction": mu}) for mu in (1.0, 1.5, 3.0)]
    pts += [("foot radius", {"foot_radius": rho}) for rho in (0.002, 0.005)]
    prev = PREVIOUS_DEFAULTS
    pts += [
        ("previous defaults", dict(prev)),
        ("previous + one change", {k: v for k, v in prev.items() if k != "foot_radius"}),
        ("previous + one change", {k: v for k, v in prev.items() if k != "solref"}),
        ("previous + one change", {k: v for k, v in prev.items() if k != "friction"}),
    ]
    return [{"group": g, "settings": s} for g, s in pts]


def quick_points() -> list[dict]:
    """A small sweep (defaults, the timestep extremes and two contact laws) for a fast look."""
    keep = [
        {"group": "default", "settings": {}},
        {"group": "timestep", "settings": {"timestep": 1e-3}},
        {"group": "solref", "settings": {"solref": (0.002, 1.0)}},
        {"group": "foot radius", "settings": {"foot_radius": 0.002}},
    ]
    return keep


def _ideal_reference(gait) -> dict:
    from walker_mj.compare.closed_loop import designed_orbit

    ref = designed_orbit(gait)
    return {
        "period": ref.period,
        "step_length": math.nan if ref.step_length is None else ref.step_length,
        "dq1_minus": ref.dq1_minus,
    }


def _output_rms(run, vc, tail: int) -> float:
    """RMS of MuJoCo's output error q_b - b(s) over the last ``tail`` steps [rad]."""
    from walker_mj.compare.closed_loop import step_blocks

    blocks = step_blocks(run)[-tail:]
    if not blocks:
        return math.nan
    vals = []
    for b in blocks:
        q = run.traj["q"][b]
        s = vc.phase(q[:, 0])
        keep = (s >= 0.0) & (s <= 1.0)
        bq = vc.eval_s(s[keep])[0]
        vals.append(np.mean((q[keep, 1:] - bq) ** 2))
    return float(np.sqrt(np.mean(vals)))


def run_point(
    settings: dict, gait_json: str | None = None, n_steps: int = DEFAULT_STEPS, tail: int = 10, group: str = ""
) -> dict:
    """Measure one sweep point (a picklable task for :func:`run_tasks`).

    Args:
        settings: Fields of :class:`~walker_mj.sim.mujoco_settings.MujocoSettings` changed from the MJCF's.
        gait_json: A gait file (None: the default gait).
        n_steps: Steps to walk.
        tail: Steps averaged for the steady state.
        group: Label of the sweep group (copied into the result).

    Returns:
        JSON-ready dict: ``label``, ``settings``, ``impact`` figures, ``walk`` figures and
        ``wall_time`` [s]; failures are recorded (``error``), never raised.
    """
    from walker_mj.compare.closed_loop import run_mujoco_gait

    gait = Gait.load(gait_json) if gait_json else default_gait()
    base = default_settings()
    st = base.replace(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in settings.items()})
    out: dict = {"group": group, "label": st.label(base), "settings": st.changes(base)}

    out["effective"] = MujocoWalker(gait.params, settings=st).effective
    try:
        r = gait_impact(gait, st)
        out["impact"] = {
            "velocity_error": r.velocity_error,
            "impulse_error": r.impulse_error,
            "momentum_error": r.momentum_error,
            "restitution": r.restitution,
            "duration": r.duration,
            "slip": r.slip,
            "bounce_height": r.bounce_height,
            "peak_penetration": r.peak_penetration,
        }
    except Exception as exc:  # a setting may make the transient fail: record it
        out["impact"] = {"error": f"{type(exc).__name__}: {exc}"}
    try:
        from walker_mj.compare.closed_loop import stance_grf

        g = stance_grf(gait, st)
        # after the first 30 ms: the phase starts with an unloaded stance foot (one sample of 0 N)
        out["grf"] = {
            "rel_rms": g["rel_rms_settled"],
            "rel_rms_from_start": g["rel_rms"],
            "lost_contact_fraction": g["lost_contact_fraction"],
            "mean_normal_rel_error": g["mean_normal_mujoco"] / g["mean_normal_analytic"] - 1.0,
        }
    except Exception as exc:
        out["grf"] = {"error": f"{type(exc).__name__}: {exc}"}
    ref = _ideal_reference(gait)
    t0 = time.perf_counter()
    try:
        run = run_mujoco_gait(gait, n_steps, st)
    except Exception as exc:
        out["walk"] = {"error": f"{type(exc).__name__}: {exc}", "walked": False, "steps": 0}
        out["wall_time"] = time.perf_counter() - t0
        return out
    wall = time.perf_counter() - t0
    walk = {
        "status": run.status,
        "message": run.message,
        "steps": run.n_steps,
        "walked": run.status == "ok" and run.n_steps >= n_steps,
        "sim_time": float(run.info.get("sim_time", 0.0)),
    }
    if run.n_steps >= tail:
        last = run.steps[-tail:]
        mean = lambda k: float(np.mean([getattr(s, k) for s in last]))  # noqa: E731
        walk["period"] = mean("period")
        walk["step_length"] = mean("step_length")
        walk["dq1_minus"] = mean("dq1_minus")
        for k in ("period", "step_length", "dq1_minus"):
            walk[k + "_rel_error"] = (walk[k] - ref[k]) / abs(ref[k])
        walk["q_rms"] = _output_rms(run, gait.vc, tail)
        walk["slip_per_step"] = float(np.mean(np.abs([s.slip for s in last])))
        walk["peak_torque"] = float(np.max([s.peak_torque for s in last]))
    out["walk"] = walk
    out["wall_time"] = wall
    out["realtime_factor"] = walk["sim_time"] / wall if wall > 0 else math.nan
    return out


TARGETS = {
    "velocity_error": 0.05,
    "impulse_error": 0.10,
    "period_rel_error": 0.01,
    "step_length_rel_error": 0.01,
    "dq1_minus_rel_error": 0.02,
    "q_rms": 0.02,
    "grf_rel_rms": 0.05,
}
"""The issue's six targets, plus our own for the stance ground force (RMS difference <= 5 % of the RMS normal force)."""


def score(point: dict) -> float:
    """Worst |measure| / target over the impact, steady-state and ground-force measures (inf if it did not walk)."""
    walk, imp, grf = point.get("walk", {}), point.get("impact", {}), point.get("grf", {})
    if not walk.get("walked") or "error" in imp or "error" in grf:
        return math.inf
    ratios = [abs(imp[k]) / TARGETS[k] for k in ("velocity_error", "impulse_error")]
    ratios += [abs(grf["rel_rms"]) / TARGETS["grf_rel_rms"]]
    ratios += [
        abs(walk[k]) / TARGETS[k] for k in ("period_rel_error", "step_length_rel_error", "dq1_minus_rel_error", "q_rms")
    ]
    return float(max(ratios))


def _margin_ok(point: dict, factor: float = 2.5) -> bool:
    """A solref time constant at least ``factor`` timesteps (MuJoCo's stability limit is 2).

    A point sitting on MuJoCo's limit would be clamped (and change) at a slightly larger
    timestep, so it is not eligible as "best" (it is still measured and listed).
    """
    st = point.get("settings", {})
    sr = st.get("solref")
    if sr is None or sr[0] <= 0:
        return True
    dt = st.get("timestep") or 2e-4
    return sr[0] >= factor * dt - 1e-12


def run_study(
    points: list[dict] | None = None,
    gait_json: str | None = None,
    n_steps: int = DEFAULT_STEPS,
    jobs: int = 2,
    progress: bool = True,
) -> dict:
    """Run the sweep in parallel; returns ``{"points": [...], "best": index, "n_steps": n}``.

    Each point gets its ``score`` (see :func:`score`); ``best`` is the lowest score among
    the points whose walk is at most 3x slower than the default's (acceptable speed) and
    whose solref time constant keeps a margin of 2.5 timesteps (:func:`_margin_ok`).
    """
    from walker_mj.robust.runner import run_tasks

    pts = points if points is not None else default_points()
    tasks = [{"settings": p["settings"], "gait_json": gait_json, "n_steps": n_steps, "group": p["group"]} for p in pts]
    results = run_tasks(run_point, tasks, jobs=jobs, label="contact study", progress=progress)
    for r in results:
        r["score"] = score(r)
    base = next((r["wall_time"] for r in results if not r["settings"]), None)
    ok = [
        i
        for i, r in enumerate(results)
        if math.isfinite(r["score"]) and (base is None or r["wall_time"] <= 3.0 * base) and _margin_ok(r)
    ]
    best = min(ok, key=lambda i: results[i]["score"]) if ok else None
    return {"points": results, "best": best, "n_steps": n_steps, "targets": TARGETS, "provenance": stamp()}


def table_rows(study: dict) -> list[list[str]]:
    """Markdown table rows (header first) of a study."""
    head = [
        "group",
        "setting",
        "dq+ err",
        "impulse err",
        "rebound",
        "T_imp [ms]",
        "walks",
        "period err",
        "length err",
        "dq1- err",
        "q RMS [rad]",
        "slip/step [mm]",
        "GRF RMS",
        "contact lost",
        "wall [s]",
        "score",
    ]
    rows = [head]
    f = lambda v, fmt: "—" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)  # noqa: E731
    for i, r in enumerate(study["points"]):
        imp, walk = r.get("impact", {}), r.get("walk", {})
        rows.append(
            [
                r["group"],
                ("**" if i == study.get("best") else "") + r["label"] + ("**" if i == study.get("best") else ""),
                f(imp.get("velocity_error"), ".1%"),
                f(imp.get("impulse_error"), ".1%"),
                f(imp.get("restitution"), ".3f"),
                f(1e3 * imp["duration"] if "duration" in imp else None, ".1f"),
                ("yes" if walk.get("walked") else f"no ({walk.get('status', 'error')}, {walk.get('steps', 0)})"),
                f(walk.get("period_rel_error"), "+.2%"),
                f(walk.get("step_length_rel_error"), "+.3%"),
                f(walk.get("dq1_minus_rel_error"), "+.2%"),
                f(walk.get("q_rms"), ".1e"),
                f(1e3 * walk["slip_per_step"] if "slip_per_step" in walk else None, ".2f"),
                f(r.get("grf", {}).get("rel_rms"), ".2%"),
                f(r.get("grf", {}).get("lost_contact_fraction"), ".1%"),
                f(r.get("wall_time"), ".1f"),
                f(r.get("score"), ".2f"),
            ]
        )
    return rows
