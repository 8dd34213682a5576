"""``walker-mj evaluate``: metrics of a gait (JSON on stdout), checked against what they assume, for any robot.

Every gait -- a described robot's (``--robot``), the seed's walker's three-link files, ``seed``, ``--seed-f`` -- is
judged by its own virtual constraints (:class:`~walker_mj.gait.planar_hzd.PlanarHZD`: a generic gait file's, or a
three-link file's Bezier coefficients as they are, :func:`~walker_mj.gait.gaitfile.seed_hzd`).  The zero dynamics'
figures (:class:`~walker_mj.gait.planar_hzd.PlanarZeroDynamics`) assume impact-invariant constraints: ``evaluate``
first measures the impact-invariance defect (:mod:`walker_mj.gait.planar_invariance`); above the tolerance it does
not present them as the gait's, but computes the full-order orbit (the fixed point of the full-order Poincare map
under the gait's controller in the generic ideal engine, :func:`~walker_mj.sim.planar_poincare.gait_fixed_point`) and
reports its figures, ``figures_from`` naming the source of each block.  The design constraints are checked by name
(:mod:`walker_mj.gait.planar_design_check`).
"""

from __future__ import annotations

import argparse
import copy
import sys
from dataclasses import asdict, dataclass

import numpy as np

from walker_mj.api import load_gait
from walker_mj.cli.common import check_output, nonneg_int, step_count
from walker_mj.control import controller_for
from walker_mj.exceptions import GaitError, SimulationError
from walker_mj.gait.gaitfile import seed_hzd
from walker_mj.gait.library import problem_of, seed_f_gait, three_link_file
from walker_mj.gait.planar_design_check import design_check
from walker_mj.gait.planar_gaitfile import gait_problem
from walker_mj.gait.planar_hzd import PlanarHZD, PlanarZeroDynamics
from walker_mj.gait.planar_invariance import INVARIANCE_TOL, invariance_defect
from walker_mj.gait.planar_metrics import orbit_metrics
from walker_mj.gait.planar_optimize import GaitProblem
from walker_mj.gait.robot_gait import ORBIT_GRID, RobotGait, as_robot_gait
from walker_mj.provenance import stamp
from walker_mj.sim.planar_poincare import gait_fixed_point, gait_step
from walker_mj.sim.robot_engines import run_ideal
from walker_mj.util.atomic import atomic_write_json
from walker_mj.util.jsonfile import dumps_json

AS_STATED = 1e-6
"""Relative agreement of a stated pre-impact rate dq1- with the orbit's for ``periodic_as_stated``."""


@dataclass
class Evaluation:
    """A gait to evaluate: its own constraints ``hzd``, its design ``problem``, the generic gait that walks it
    (``walker``: None where its zero dynamics have no orbit to start from), its name and the pre-impact rate it
    states (None: the orbit's)."""

    hzd: PlanarHZD
    problem: GaitProblem
    walker: RobotGait | None
    name: str
    stated_dq1: float | None = None


def _simulate_steps(text: str) -> int:
    """argparse type of ``--simulate``: 0 (off) or a number of steps (:func:`step_count`)."""
    return 0 if nonneg_int(text) == 0 else step_count(text)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``evaluate`` sub-command."""
    p = sub.add_parser("evaluate", help="print a gait's closed-form metrics as JSON (gait file or seed vector)")
    p.add_argument(
        "gait",
        nargs="?",
        help="gait JSON file, or 'default', 'seed' or a library gait 'speed-0.40' .. 'speed-1.00' (omit when "
        "giving --seed-f)",
    )
    p.add_argument(
        "--seed-f",
        type=float,
        nargs=8,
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
    p.add_argument("--out", metavar="FILE", help="write the JSON to this file (default: stdout)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr (errors are still reported)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Execute ``evaluate``: the JSON on stdout, or into ``--out``; then the one-line verdict on stderr (its exit
    code)."""
    check_output(args.out, args.force)
    ev = evaluation(args)
    defect = invariance_defect(ev.hzd)
    if not defect.holds():
        print(
            f"[evaluate] the gait is NOT impact invariant (defect {defect.worst:.3g}): its zero dynamics' figures do "
            "not hold; computing the full-order orbit...",
            file=sys.stderr,
        )
    elif (args.simulate or args.poincare) and not args.quiet:
        print("[evaluate] full-order checks running...", file=sys.stderr)
    out = evaluate_to_dict(ev, args.simulate, args.poincare, args.torque_basis)
    if args.out:
        atomic_write_json(args.out, out, force=True)
    else:
        print(dumps_json(out, indent=2))
    code, line = verdict(out)
    print(line, file=sys.stderr)
    return code


def evaluation(args: argparse.Namespace) -> Evaluation:
    """The gait the command line names, as :class:`Evaluation`: ``--seed-f`` or a
    three-link gait file (a name of the seed's walker's, or a file) with its own Bezier coefficients on the
    description of its parameters, else the gait (:func:`walker_mj.api.load_gait`) on its own."""
    if (args.gait is None) == (args.seed_f is None) and args.robot is None:
        raise GaitError("give either a gait file (or 'default'/'seed') or --seed-f with 8 numbers")
    if args.seed_f is not None:
        if args.robot is not None:
            raise GaitError(f"--seed-f: the seed's 8-vector is a gait of the three-link walker, not of {args.robot}")
        if not np.all(np.isfinite(args.seed_f)):
            raise GaitError("--seed-f values must be finite")
        gait, stated = seed_f_gait(args.seed_f)
    else:
        gait = three_link_file(args.robot, args.gait or "default")
        if gait is None:
            g = load_gait(args.gait or "default", args.robot, args.other_robot)
            return Evaluation(g.hzd, gait_problem(g.doc), g, g.name)
        stated = float(gait.dq_minus[0])  # the file's stored pre-impact rate (the seed's: as it states it)
    try:
        walker = as_robot_gait(gait)
    except GaitError:  # no periodic orbit: the figures say so, no walk starts
        walker = None
    return Evaluation(seed_hzd(gait), problem_of(gait), walker, gait.name or "unnamed", stated)


def verdict(out: dict) -> tuple[int, str]:
    """(exit code, one line) of an evaluation: 0 when the gait has a periodic orbit and violates none of
    its design constraints, 3 when it has no periodic orbit or violates one (docs/cli.md)."""
    name = out.get("name") or out.get("gait") or "unnamed"
    problems = []
    if not out.get("periodic_orbit_exists"):
        problems.append("no periodic orbit")
    bad = out.get("violations") if out.get("impact_invariant") else None
    if bad:
        problems.append(f"violates its design constraints ({', '.join(map(str, bad))})")
    if out.get("full_order_poincare", {}).get("exists") is False:
        problems.append("no fixed point of the full-order map")
    orbit = out.get("full_order_poincare") or out.get("full_order_orbit") or {}  # at most one of the two is present
    if orbit.get("walks_on_its_floor") is False:
        problems.append(f"its full-order orbit does not walk on the design's floor ({orbit.get('floor_message')})")
    sim = out.get("full_order_simulation")
    if sim and sim.get("status") != "ok":
        problems.append(f"its full-order simulation is {sim.get('status')} after {sim.get('n_steps')} step(s)")
    if problems:
        return 3, f"walker-mj: verdict: gait '{name}' is not a walking gait: {'; '.join(problems)}"
    invariant = "impact invariant" if out.get("impact_invariant") else "full-order orbit (not impact invariant)"
    return 0, f"walker-mj: verdict: gait '{name}' ok: periodic orbit, {invariant}, no design constraint violated"


def _zero_dynamics(ev: Evaluation, basis: str) -> tuple[dict, float | None]:
    """(the zero dynamics' metrics or {"exists": 0.0, "reason"}, their fixed point's dq1- or None)."""
    zd = PlanarZeroDynamics.build(ev.hzd, ORBIT_GRID)
    try:
        m = orbit_metrics(zd, basis) if zd.delta2 < 1.0 and zd.zeta_star > 0.0 else None
    except (ValueError, FloatingPointError, ZeroDivisionError):
        m = None
    if m is None:
        return {"exists": 0.0, "reason": f"no fixed point of the zero dynamics (delta^2 = {zd.delta2:.4g})"}, None
    return m, m["dq1_minus"]


def evaluate_to_dict(ev: Evaluation, n_sim: int = 0, poincare: bool = False, basis: str = "motor") -> dict:
    """Metrics (and full-order checks where needed or asked) of a gait as a JSON-ready dict."""
    defect = invariance_defect(ev.hzd)
    invariant = defect.holds()
    metrics, dq1 = _zero_dynamics(ev, basis)
    check = design_check(ev.hzd, ev.problem)
    closed = {
        "metrics": metrics,
        "periodic_orbit_exists": dq1 is not None,
        "violations": check["violations"],
        "constraint_check": check,
        "settings_checked": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(ev.problem).items()},
    }
    out = {
        **(ev.walker.identity() if ev.walker is not None else {}),
        "name": ev.name,
        "degree": int(ev.hzd.alpha.shape[-1] - 1),
        "provenance": stamp(),
        "impact_invariant": invariant,
        "invariance_defect": defect.to_dict(),
        "invariance_tol": INVARIANCE_TOL,
    }
    if ev.walker is not None and ev.walker.recorded is None:  # a generic gait file: the metrics it was written with
        doc = ev.walker.doc
        out.update(file=str(ev.walker.path), rotor_inertia_modelled=doc.get("rotor_inertia_modelled"))
        out["design_metrics"] = doc.get("metrics")
    if invariant:
        out.update(closed)
        out["figures_from"] = {"metrics": "hybrid zero dynamics (the gait is impact invariant)"}
    else:
        out["closed_form_if_invariant"] = {
            **closed,
            "holds": False,
            "note": "the zero dynamics' figures assume impact invariance, which this gait lacks: they are not its orbit",
        }
        out["figures_from"] = {
            "closed_form_if_invariant": "hybrid zero dynamics: does NOT hold",
            "full_order_orbit": "fixed point of the full-order map under the HZD controller (generic ideal engine)",
        }
    ref = ev.stated_dq1 if ev.stated_dq1 is not None else dq1
    out["stated_dq1_minus"] = ref
    out["fixed_point_dq1_minus"] = dq1
    out["periodic_as_stated"] = _agrees(ref, dq1)
    if n_sim:
        out["full_order_simulation"] = simulation(ev, n_sim)
    if poincare or not invariant:
        orbit = full_order_orbit(ev)
        out["full_order_orbit" if not invariant else "full_order_poincare"] = orbit
        if not invariant:
            out["periodic_orbit_exists"] = orbit["exists"]
            out["closed_form_if_invariant"]["fixed_point_dq1_minus"] = out.pop("fixed_point_dq1_minus")
            out["periodic_as_stated"] = bool(orbit["exists"] and _agrees(ref, orbit["dq1_minus"]))
    return out


def _agrees(stated: float | None, orbit: float | None) -> bool:
    return bool(stated is not None and orbit is not None and abs(stated - orbit) <= AS_STATED * max(1.0, abs(orbit)))


def _walker(ev: Evaluation) -> tuple[RobotGait, tuple | None]:
    """(the generic gait walking ``ev``'s own constraints, the start of its walks): ``ev.walker`` from its designed
    (or stored) start where the gait is impact invariant; else ``ev.walker`` with the gait's own HZD (a
    non-invariant three-link file's coefficients as they are; the orbit, for the path's fall rules, stays the
    packed gait's) from the gait's stored post-impact state, no designed orbit judged."""
    if invariance_defect(ev.hzd).holds():
        return ev.walker, None
    g = copy.copy(ev.walker)
    g.orbit  # noqa: B018  (computed on the packed gait before its HZD is replaced)
    g.hzd = ev.hzd
    return g, g.post_impact_state()


def simulation(ev: Evaluation, n_sim: int) -> dict:
    """``n_sim`` steps of the generic ideal engine under the gait's controller, from the gait's own (stated or
    stored) pre-impact state; its status and the last step's figures."""
    if ev.walker is None:
        return {"status": "not_run", "message": "no periodic orbit of its zero dynamics to walk", "n_steps": 0}
    g, start = _walker(ev)
    run = run_ideal(g, n_sim, controller_for(g, g.default_gains), start=start)
    sim = {"status": run.status, "message": run.message, "n_steps": len(run.steps)}
    if run.steps:
        st = run.steps[-1]
        q, dq = np.array(st.q_minus), np.array(st.dq_minus)
        sim.update(
            step_length=st.step_length,
            step_period=st.period,
            speed=st.step_length / st.period,
            dq1_minus=st.dq1_minus,
            max_torque=st.peak_torque,
            impulse=g.hzd.model.impact(q, dq)[2].tolist(),
        )
    return sim


def full_order_orbit(ev: Evaluation) -> dict:
    """Fixed point of the full-order map under the gait's controller, with its step figures."""
    if ev.walker is None:
        return {"exists": False, "message": "no periodic orbit of its zero dynamics to start Newton from"}
    g, start = _walker(ev)
    ctrl = controller_for(g, g.default_gains)
    about = {"kp": float(ctrl.kp), "kd": float(ctrl.kd), "correction_phase": getattr(ctrl, "correction_phase", None)}
    try:
        fp = gait_fixed_point(g, ctrl, np.concatenate(start or g.post_impact_state()))
    except SimulationError as exc:
        return {"exists": False, "message": str(exc), "controller": about}
    st = fp["record"]
    try:  # the map's step from the fixed point, on the floor of the gait's design mu (None: the gait's)
        gait_step(g, ctrl, fp["x"], {"mu": None})
        floor = ""
    except SimulationError as exc:
        floor = str(exc)
    return {
        "exists": True,
        "walks_on_its_floor": not floor,
        "floor_message": floor,
        "controller": about,
        "fixed_point_z": [*st.q_minus, *st.dq_minus],
        "fixed_point_state": "pre-impact (q-, dq-) [rad, rad/s]",
        "dq1_minus": float(st.dq1_minus),
        "step_period": st.period,
        "step_length": st.step_length,
        "speed": st.step_length / st.period,
        "max_torque_motor": st.peak_torque,
        "eigenvalue_moduli": np.abs(fp["eigenvalues"]).tolist(),
        "spectral_radius": float(np.abs(fp["eigenvalues"]).max()),
        "residual": fp["residual"],
        "iterations": fp["iterations"],
    }
