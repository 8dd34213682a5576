"""Impact-aware outputs against plain ones, for any robot: two MuJoCo walks of one gait, one whose outputs carry the
impact-aware correction (vanishing by the phase ``s_c``, :class:`~walker_mj.control.planar.PlanarHZDController`'s
``correction_phase``) and one without, at the same settings and gains, through the registry's MuJoCo engine.

The correction absorbs the impact's jump of the outputs' rates instead of driving it to zero at once, so the peak
motor torque after each touchdown drops; the steady period and dq1- show what it costs in orbit agreement.
"""

from __future__ import annotations

import math

from walker_mj.control import controller_for
from walker_mj import engines
from walker_mj.compare.closed_loop import steady_state
from walker_mj.util.report import md_lines

TAIL = 10
"""Steps of the steady state (fewer when the walk is shorter: half of it)."""

CORRECTION_PHASE = 0.2
"""The phase s_c by which the compared correction vanishes (the seed's walker walks it by default: its gaits'
``controller_defaults``)."""


def impact_aware_effect(gait, gains, settings=None, n_steps: int = 20, torque_limit: float | None = None) -> dict:
    """Peak motor torque [N m] (after the first step), steady period and dq1- of the MuJoCo walks of ``gait`` (a
    :class:`~walker_mj.gait.robot_gait.RobotGait`) with plain and with impact-aware outputs, beside the designed
    orbit's peak, period and dq1-."""
    ref = gait.reference()
    out = {
        "design_peak": float(gait.metrics["max_torque_motor"]),
        "ideal_period": ref.period,
        "ideal_dq1_minus": ref.dq1_minus,
        "n_steps": n_steps,
        "correction_phase": CORRECTION_PHASE,
    }
    for name, phase in (("plain", None), ("impact_aware", CORRECTION_PHASE)):
        ctrl = controller_for(gait, gains, torque_limit=torque_limit, correction_phase=phase)
        run = engines.get("mujoco").run(gait, n_steps, settings=settings, gains=gains, controller=ctrl)
        ss = steady_state(run, min(TAIL, max(1, run.n_steps // 2)))
        out[name] = {
            "status": run.status,
            "steps": run.n_steps,
            "peak_motor_torque": max((s.peak_torque for s in run.steps[1:] or run.steps), default=math.nan),
            "period": ss.get("period", math.nan),
            "dq1_minus": ss.get("dq1_minus", math.nan),
        }
    return out


def section(effect: dict | None) -> list[str]:
    """The report's lines: both walks' peak torque, period and dq1- against the design's (nothing when not run)."""
    if not effect:
        return []
    rel = lambda v, ref: "-" if not math.isfinite(v) else f"{100 * (v / ref - 1):+.2f} %"  # noqa: E731
    head = ["outputs", "status", "steps", "peak motor torque after step 0 [N m]", "period against the design"]
    rows = [
        [label, r["status"], r["steps"], f"{r['peak_motor_torque']:.1f}", rel(r["period"], effect["ideal_period"])]
        + [rel(r["dq1_minus"], effect["ideal_dq1_minus"])]
        for label, r in (("plain", effect["plain"]), ("impact-aware", effect["impact_aware"]))
    ]
    return [
        "",
        f"## Impact-aware outputs against plain ones (MuJoCo, {effect['n_steps']} steps each)",
        "",
        f"The correction vanishes by the phase s_c = {effect['correction_phase']:g} (walker_mj.compare.impact_aware); "
        f"the designed orbit's peak motor torque is {effect['design_peak']:.1f} N m.",
        "",
        *md_lines([[*head, "dq1- against the design"], *rows]),
    ]
