"""``walker-mj evaluate``: metrics of a gait (JSON on stdout), checked against what they assume.

The closed-form figures (orbit, period, torques) assume impact-invariant virtual
constraints.  ``evaluate`` first measures the gait's impact-invariance defect
(:mod:`walker_mj.gait.invariance`); above the tolerance it does not present the
closed-form figures as the gait's: it computes the full-order orbit (fixed point of
the full-order Poincare map under the controller) and reports its figures, with
``figures_from`` naming the source of each block.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from walker_mj.cli.common import nonneg_int, step_count
from walker_mj.exceptions import GaitError
from walker_mj.provenance import stamp
from walker_mj.control.gains import DEFAULT_GAINS
from walker_mj.exceptions import SimulationError
from walker_mj.control.hzd import DEFAULT_CORRECTION_PHASE
from walker_mj.engines import build_controller
from walker_mj.gait.gaitfile import Gait
from walker_mj.gait.virtual_constraints import from_seed_f
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.params import WalkerParams
from walker_mj.util.atomic import atomic_write_json
from walker_mj.cli.common import check_output, described, print_json, refuse_for_robot, resolve_gait


def _simulate_steps(text: str) -> int:
    """argparse type of ``--simulate``: 0 (off) or a number of steps (:func:`step_count`)."""
    return 0 if nonneg_int(text) == 0 else step_count(text)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``evaluate`` sub-command."""
    p = sub.add_parser("evaluate", help="print a gait's closed-form metrics as JSON (gait file or seed vector)")
    p.add_argument(
        "gait",
        nargs="?",
        default=None,
        help="gait JSON file, or 'default', 'seed' or a library gait 'speed-0.40' .. 'speed-1.00' (omit when "
        "giving --seed-f)",
    )
    p.add_argument(
        "--seed-f",
        type=float,
        nargs=8,
        default=None,
        metavar="F",
        help="the seed's 8-vector f = [q1-, dq1-, alpha_2..4, gamma_2..4] [rad, rad/s]",
    )
    p.add_argument(
        "--simulate",
        type=_simulate_steps,
        default=0,
        metavar="N",
        help="also walk N steps of the full-order closed-loop model from the fixed point and report the last step",
    )
    p.add_argument(
        "--poincare",
        action="store_true",
        help="also compute the full-order Poincare fixed point and eigenvalues (a few seconds; "
        "always done for a gait that is not impact invariant)",
    )
    p.add_argument(
        "--torque-basis",
        choices=("motor", "seed"),
        default="motor",
        help="basis of 'cost' and 'max_torque': the hip motors (default) or the seed's (u2, u3); "
        "both are reported as cost_<basis>, max_torque_<basis>",
    )
    p.add_argument("--out", default=None, metavar="FILE", help="write the JSON to this file (default: stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr (errors are still reported)")
    p.set_defaults(func=run)


def evaluate_to_dict(gait, stated_dq1=None, n_sim: int = 0, poincare: bool = False, basis: str = "motor") -> dict:
    """Metrics (and full-order checks where needed or asked) of a gait as a JSON-ready dict."""
    from walker_mj.gait.constraints import DesignSettings
    from walker_mj.gait.invariance import INVARIANCE_TOL, invariance_defect
    from walker_mj.gait.optimize import design_check, evaluate_gait

    design = gait.extra.get("design", {}) if isinstance(gait.extra, dict) else {}
    settings = None
    if isinstance(design, dict) and isinstance(design.get("settings"), dict):
        try:
            settings = DesignSettings.from_dict(design["settings"])
        except (GaitError, TypeError):
            settings = None
    if settings is None:
        settings = DesignSettings(degree=max(4, gait.vc.degree))
    zd, m = evaluate_gait(gait, settings, basis)
    defect = invariance_defect(ThreeLinkModel(gait.params), gait.vc)
    invariant = defect.holds()
    out = {
        "name": gait.name,
        "degree": gait.vc.degree,
        "provenance": stamp(),
        "impact_invariant": invariant,
        "invariance_defect": defect.to_dict(),
        "invariance_tol": INVARIANCE_TOL,
    }
    check = design_check(gait, settings)  # on the design grid and the fine check grid
    closed = {
        "metrics": m,
        "periodic_orbit_exists": bool(zd.exists),
        "violations": check["violations"],
        "constraint_check": check,
        "settings_checked": settings.to_dict(),
    }
    if invariant:
        out.update(closed)
        out["figures_from"] = {"metrics": "closed-form hybrid zero dynamics (the gait is impact invariant)"}
    else:
        out["closed_form_if_invariant"] = {
            **closed,
            "holds": False,
            "note": "closed-form figures assume impact invariance, which this gait lacks: they are not its orbit",
        }
        out["figures_from"] = {
            "closed_form_if_invariant": "closed-form hybrid zero dynamics: does NOT hold",
            "full_order_orbit": "fixed point of the full-order map under the HZD controller",
        }
    stored = float(gait.dq_minus[0])
    ref = stated_dq1 if stated_dq1 is not None else stored
    out["stated_dq1_minus"] = ref
    out["fixed_point_dq1_minus"] = zd.dq1_minus
    out["periodic_as_stated"] = bool(abs(ref - zd.dq1_minus) <= 1e-6 * max(1.0, abs(zd.dq1_minus)))
    if n_sim:
        from walker_mj.sim.ideal import simulate_ideal
        from walker_mj.sim.outcome import OrbitReference

        model = ThreeLinkModel(gait.params)
        ctrl = build_controller(gait, DEFAULT_GAINS, "fl", None)
        # from the gait's own (stated or stored) pre-impact state, not from the closed-form fixed point
        q0, dq0, _ = model.impact(np.asarray(gait.q_minus), np.asarray(gait.dq_minus))
        run = simulate_ideal(model, ctrl, q0, dq0, n_sim, reference=OrbitReference.from_gait(gait))
        sim = {"status": run.status, "message": run.message, "n_steps": run.n_steps}
        if run.steps:
            st = run.steps[-1]
            sim.update(
                {
                    "step_length": st.step_length,
                    "step_period": st.period,
                    "speed": st.step_length / st.period,
                    "dq1_minus": st.dq1_minus,
                    "max_torque": st.peak_torque,
                    "impulse": st.impulse,
                }
            )
        out["full_order_simulation"] = sim
    if poincare or not invariant:
        orbit = full_order_orbit(gait, (zd.q_minus, zd.dq_minus) if zd.exists else None)
        out["full_order_orbit" if not invariant else "full_order_poincare"] = orbit
        if not invariant:
            out["periodic_orbit_exists"] = orbit["exists"]
            # the closed-form fixed point is not the gait's: compare the stated rate with the true orbit
            out["closed_form_if_invariant"]["fixed_point_dq1_minus"] = out.pop("fixed_point_dq1_minus")
            out["periodic_as_stated"] = bool(
                orbit["exists"] and abs(ref - orbit["dq1_minus"]) <= 1e-6 * max(1.0, abs(orbit["dq1_minus"]))
            )
    return out


def full_order_orbit(gait, start=None) -> dict:
    """Fixed point of the full-order map under the default HZD controller, with its step figures."""
    from walker_mj.gait.poincare import full_order_analysis

    ctrl = {"kp": DEFAULT_GAINS.kp, "kd": DEFAULT_GAINS.kd, "correction_phase": DEFAULT_CORRECTION_PHASE}
    try:
        pr = full_order_analysis(gait, start=start)
    except SimulationError as exc:
        return {"exists": False, "message": str(exc), "controller": ctrl}
    steps = _one_step(gait, pr.q_minus, pr.dq_minus)
    return {
        "exists": True,
        "controller": ctrl,
        "fixed_point_z": pr.z.tolist(),
        "dq1_minus": float(pr.z[2]),
        "step_period": pr.period,
        "step_length": pr.step_length,
        "speed": pr.step_length / pr.period,
        "max_torque_motor": steps.peak_torque if steps is not None else None,
        "eigenvalue_moduli": np.abs(pr.eigenvalues).tolist(),
        "spectral_radius": pr.spectral_radius,
        "residual": pr.residual,
    }


def _one_step(gait, q_minus, dq_minus):
    """The ideal step record from the post-impact state of (q-, dq-) (None if it fails)."""
    from walker_mj.sim.ideal import simulate_ideal

    model = ThreeLinkModel(gait.params)
    q0, dq0, _ = model.impact(q_minus, dq_minus)
    run = simulate_ideal(model, build_controller(gait, DEFAULT_GAINS, "fl", None), q0, dq0, 1, rtol=1e-10, atol=1e-10)
    return run.steps[0] if run.steps else None


def run(args: argparse.Namespace) -> int:
    """Execute ``evaluate``."""
    refuse_for_robot(
        args,
        **{
            "--seed-f": args.seed_f is not None,
            "--simulate": bool(args.simulate),
            "--poincare": args.poincare,
            "--torque-basis seed": args.torque_basis != "motor",
        },
    )
    check_output(args.out, args.force)
    # FALLBACK (issue 30): a three-link gait keeps the closed form's evaluation below (the impact-invariance defect,
    # the design check of its constraint set, the full-order Poincare map, --simulate, --seed-f, --torque-basis seed),
    # not yet in the generic modules; every described robot's gait (the seed's as three-link-described) gets the
    # generic stack's figures
    if described(args):
        return _write(args, robot_gait_to_dict(args.gait or "default", args.robot, args.other_robot))
    if (args.gait is None) == (args.seed_f is None):
        raise GaitError("give either a gait file (or 'default'/'seed') or --seed-f with 8 numbers")
    stated = None
    if args.seed_f is not None:
        if not np.all(np.isfinite(args.seed_f)):
            raise GaitError("--seed-f values must be finite")
        params = WalkerParams()
        vc, stated = from_seed_f(ThreeLinkModel(params), args.seed_f)
        gait = Gait(params=params, vc=vc, q_minus=vc.q_minus, dq_minus=vc.lam(np.array(1.0)) * stated, name="seed-f")
    else:
        gait = resolve_gait(args.gait)
        if args.gait == "seed":
            stated = float(gait.dq_minus[0])
    from walker_mj.gait.invariance import invariance_defect

    quiet = getattr(args, "quiet", False)
    defect = invariance_defect(ThreeLinkModel(gait.params), gait.vc)
    if not defect.holds():
        print(
            f"[evaluate] the gait is NOT impact invariant (defect {defect.worst:.3g}): its closed-form figures do "
            "not hold; computing the full-order orbit...",
            file=sys.stderr,
        )
    elif (args.simulate or args.poincare) and not quiet:
        print("[evaluate] full-order checks running...", file=sys.stderr)
    return _write(args, evaluate_to_dict(gait, stated, args.simulate, args.poincare, args.torque_basis))


def robot_gait_to_dict(gait: str, robot: str, other_robot: bool = False) -> dict:
    """A described robot's gait: the file's design metrics and the zero dynamics' figures recomputed from it (on the
    robot given: refused unless it is the design robot or ``other_robot``)."""
    from walker_mj.api import robot_gait_for

    g = robot_gait_for(gait, robot, allow_other_robot=other_robot)
    return {
        **g.identity(),
        "gait": g.name,
        "file": str(g.path),
        "rotor_inertia_modelled": g.doc.get("rotor_inertia_modelled"),
        "zero_dynamics": g.metrics,
        "design_metrics": g.doc.get("metrics"),
        "provenance": stamp(),
    }


def _write(args: argparse.Namespace, out: dict) -> int:
    """The JSON on stdout, or into ``--out``; then the one-line verdict on stderr (its exit code)."""
    if args.out:
        atomic_write_json(args.out, out, force=True)
    else:
        print_json(out)
    code, line = verdict(out)
    print(line, file=sys.stderr)
    return code


def verdict(out: dict) -> tuple[int, str]:
    """(exit code, one line) of an evaluation: 0 when the gait has a periodic orbit and violates none of
    its design constraints, 3 when it has no periodic orbit or violates one (docs/cli.md)."""
    name = out.get("name") or out.get("gait") or "unnamed"
    if "zero_dynamics" in out:  # a described robot's gait: the zero dynamics' figures recomputed
        zd = out["zero_dynamics"] or {}
        if zd.get("exists") is False or not zd.get("step_period"):
            return 3, f"walker-mj: verdict: gait '{name}' has no periodic orbit (its zero dynamics do not close)"
        return 0, f"walker-mj: verdict: gait '{name}' ok: periodic orbit, period {zd['step_period']:.4f} s"
    problems = []
    if not out.get("periodic_orbit_exists"):
        problems.append("no periodic orbit")
    bad = out.get("violations") if out.get("impact_invariant") else None
    if bad:
        problems.append(f"violates its design constraints ({', '.join(map(str, bad))})")
    if out.get("full_order_poincare", {}).get("exists") is False:
        problems.append("no fixed point of the full-order map")
    sim = out.get("full_order_simulation")
    if sim and sim.get("status") != "ok":
        problems.append(f"its full-order simulation is {sim.get('status')} after {sim.get('n_steps')} step(s)")
    if problems:
        return 3, f"walker-mj: verdict: gait '{name}' is not a walking gait: {'; '.join(problems)}"
    invariant = "impact invariant" if out.get("impact_invariant") else "full-order orbit (not impact invariant)"
    return 0, f"walker-mj: verdict: gait '{name}' ok: periodic orbit, {invariant}, no design constraint violated"
