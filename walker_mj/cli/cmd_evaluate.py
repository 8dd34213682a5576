"""``walker-mj evaluate``: closed-form metrics of a gait (JSON on stdout)."""

from __future__ import annotations

import argparse
import json
import sys

from walker_mj.cli.common import nonneg_int
from walker_mj.exceptions import GaitError


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``evaluate`` sub-command."""
    p = sub.add_parser("evaluate", help="print a gait's closed-form metrics as JSON (gait file or seed vector)")
    p.add_argument("gait", nargs="?", default=None,
                   help="gait JSON file, or 'default', 'seed' or a library gait 'speed-0.40' .. 'speed-1.00' (omit when "
                        "giving --seed-f)")
    p.add_argument("--seed-f", type=float, nargs=8, default=None, metavar="F",
                   help="the seed's 8-vector f = [q1-, dq1-, alpha_2..4, gamma_2..4] [rad, rad/s]")
    p.add_argument("--simulate", type=nonneg_int, default=0, metavar="N",
                   help="also walk N steps of the full-order closed-loop model from the fixed point "
                        "and report the last step")
    p.add_argument("--poincare", action="store_true",
                   help="also compute the full-order Poincare fixed point and eigenvalues (slow: about 15 s of "
                        "CPU time, a minute or more of wall time on a busy machine)")
    p.add_argument("--out", default=None, metavar="FILE", help="write the JSON to this file (default: stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr (errors are still reported)")
    p.set_defaults(func=run)


def evaluate_to_dict(gait, stated_dq1=None, n_sim: int = 0, poincare: bool = False) -> dict:
    """Metrics (and optional full-order checks) of a gait as a JSON-ready dict."""
    import numpy as np

    from walker_mj.gait.constraints import DesignSettings, violations
    from walker_mj.gait.optimize import evaluate_gait

    design = gait.extra.get("design", {}) if isinstance(gait.extra, dict) else {}
    settings = None
    if isinstance(design, dict) and isinstance(design.get("settings"), dict):
        try:
            settings = DesignSettings.from_dict(design["settings"])
        except (GaitError, TypeError):
            settings = None
    if settings is None:
        settings = DesignSettings(degree=max(4, gait.vc.degree))
    zd, m = evaluate_gait(gait, settings)
    out = {"name": gait.name, "degree": gait.vc.degree, "metrics": m,
           "periodic_orbit_exists": bool(zd.exists),
           "violations": violations(zd, settings, gait.params.m_total * gait.params.g),
           "settings_checked": settings.to_dict()}
    stored = float(gait.dq_minus[0])
    ref = stated_dq1 if stated_dq1 is not None else stored
    out["stated_dq1_minus"] = ref
    out["fixed_point_dq1_minus"] = zd.dq1_minus
    out["periodic_as_stated"] = bool(abs(ref - zd.dq1_minus) <= 1e-6 * max(1.0, abs(zd.dq1_minus)))
    if n_sim:
        from walker_mj.control.hzd import HZDController
        from walker_mj.model.three_link import ThreeLinkModel
        from walker_mj.sim.ideal import simulate_ideal

        model = ThreeLinkModel(gait.params)
        ctrl = HZDController(model, gait.vc)
        # from the gait's own (stated or stored) pre-impact state, not from the closed-form fixed point
        q0, dq0, _ = model.impact(np.asarray(gait.q_minus), np.asarray(gait.dq_minus))
        run = simulate_ideal(model, ctrl, q0, dq0, n_sim)
        sim = {"status": run.status, "message": run.message, "n_steps": run.n_steps}
        if run.steps:
            st = run.steps[-1]
            sim.update({"step_length": st.step_length, "step_period": st.period,
                        "speed": st.step_length / st.period, "dq1_minus": st.dq1_minus,
                        "max_torque": st.peak_torque, "impulse": st.impulse})
        out["full_order_simulation"] = sim
    if poincare:
        from walker_mj.gait.poincare import full_order_analysis

        pr = full_order_analysis(gait, start=(zd.q_minus, zd.dq_minus))
        out["full_order_poincare"] = {"fixed_point_z": pr.z.tolist(), "dq1_minus": float(pr.z[2]),
                                      "eigenvalue_moduli": np.abs(pr.eigenvalues).tolist(),
                                      "spectral_radius": pr.spectral_radius, "residual": pr.residual}
    return out


def run(args: argparse.Namespace) -> int:
    """Execute ``evaluate``."""
    import numpy as np

    from walker_mj.cli.common import check_output, resolve_gait

    check_output(args.out, args.force)
    if (args.gait is None) == (args.seed_f is None):
        raise GaitError("give either a gait file (or 'default'/'seed') or --seed-f with 8 numbers")
    stated = None
    if args.seed_f is not None:
        from walker_mj.gait.gaitfile import Gait
        from walker_mj.gait.virtual_constraints import from_seed_f
        from walker_mj.model.three_link import ThreeLinkModel
        from walker_mj.params import WalkerParams

        if not np.all(np.isfinite(args.seed_f)):
            raise GaitError("--seed-f values must be finite")
        params = WalkerParams()
        vc, stated = from_seed_f(ThreeLinkModel(params), args.seed_f)
        gait = Gait(params=params, vc=vc, q_minus=vc.q_minus, dq_minus=vc.lam(np.array(1.0)) * stated,
                    name="seed-f")
    else:
        gait = resolve_gait(args.gait)
        if args.gait == "seed":
            stated = float(gait.dq_minus[0])
    if (args.simulate or args.poincare) and not getattr(args, "quiet", False):
        print("[evaluate] full-order checks running...", file=sys.stderr)
    out = evaluate_to_dict(gait, stated, args.simulate, args.poincare)
    if args.out:
        from walker_mj.util.atomic import atomic_write_json

        atomic_write_json(args.out, out, force=True)
        return 0
    json.dump(out, sys.stdout, indent=2)
    print()
    return 0
