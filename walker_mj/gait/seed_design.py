"""The seed's walker designed by the generic design, for the three-link library (``scripts/make_gait_library.py``).

The seed's three-link walker is the description of its parameters
(:func:`~walker_mj.robot.description.three_link_description`: ``three_link.json`` at the defaults, arc feet where
``foot_radius`` > 0); :func:`design_seed_walker` runs :func:`walker_mj.gait.planar_optimize.design` on it with the
seed's constraint set (:data:`SEED_PROBLEM`: the shipped gaits' settings, ``constraints="seed"``, the three-link
robot's default problem in ``data/gaits/index.json``), and :func:`as_three_link_gait` writes the optimum in the
three-link gait file's format (:class:`~walker_mj.gait.gaitfile.Gait`, read by every front end as a generic gait).  For legs of one link the generic coordinates and the
phase (theta = q[0]) are the seed's, so the file's Bezier coefficients are the generic HZD's exactly.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walker_mj.gait.gaitfile import Gait
from walker_mj.gait.planar_hzd import PlanarZeroDynamics, impact_invariant
from walker_mj.gait.planar_gaitfile import gait_index, gait_problem
from walker_mj.gait.planar_metrics import orbit_metrics
from walker_mj.gait.planar_optimize import GaitProblem, design, unpack
from walker_mj.gait.virtual_constraints import VirtualConstraints
from walker_mj.model.planar import PlanarModel
from walker_mj.params import WalkerParams
from walker_mj.robot.description import three_link_description

SEED_PROBLEM = gait_problem(gait_index()["three_link"])
"""The shipped three-link gaits' design settings (both hip motors <= 40 N m, friction ratio <= 0.45, 5 cm clearance,
touchdown |vx| <= 0.5 m/s and downward speed <= 0.8 m/s, at the default gait's 0.6 m/s) as the generic problem
states them: the seed's constraint set and cost (int |tau_motor|^2 dt per step
length), its 101-point grid and degree 8, no margins (the seed's design has none); FROST's step-time range widened
to 0.3-1.5 s (inactive), its torso lean kept (inactive); the three-link robot's default problem, read from
``data/gaits/index.json``."""

METRICS_GRID = 401
"""Phase-grid points of the written gait's metrics (the closed-form gait files' metrics grid)."""


def seed_model(params: WalkerParams | None = None) -> PlanarModel:
    """The generic model of the seed's walker with ``params`` (default: ``three_link.json``'s)."""
    return PlanarModel(three_link_description(params))


def design_seed_walker(
    params: WalkerParams | None = None, problem: GaitProblem = SEED_PROBLEM, maxiter: int = 300
) -> dict:
    """:func:`~walker_mj.gait.planar_optimize.design` on the seed's walker; its dict plus ``model``."""
    model = seed_model(params)
    r = design(model, problem, maxiter=maxiter)
    r["model"] = model
    return r


def as_three_link_gait(
    model: PlanarModel, problem: GaitProblem, x: np.ndarray, params: WalkerParams, name: str, extra: dict
) -> Gait:
    """The generic design ``x`` of the seed's walker as a three-link :class:`Gait`: the Bezier coefficients, the
    phase's ends (theta = q[0]), the orbit's pre-impact state and the metrics
    (:func:`~walker_mj.gait.planar_metrics.orbit_metrics`), all on :data:`METRICS_GRID` points.

    Raises:
        ValueError: the model's phase is not q[0] (legs of more than one link).
    """
    hzd, _ = unpack(model, problem, np.asarray(x, float))
    if hzd.leg is not None or not np.array_equal(hzd.c, np.eye(model.n)[0]):
        raise ValueError(f"robot '{model.robot.name}': a three-link gait file needs the phase q[0] (legs of one link)")
    zd = PlanarZeroDynamics.build(hzd, METRICS_GRID)
    orbit = zd.orbit()  # its fixed point (the design's zeta- is the fixed point on the design grid)
    vc = VirtualConstraints(alpha=np.array(hzd.alpha, float), q1_plus=hzd.theta_plus, q1_minus=hzd.theta_minus)
    metrics = orbit_metrics(
        zd, problem.torque_basis
    )  # at the fixed point of the METRICS_GRID zero dynamics, as the file's q-, dq-
    return Gait(params=params, vc=vc, q_minus=zd.q[-1].copy(), dq_minus=orbit["dq"][-1].copy(), metrics=metrics,
                name=name, extra=extra)  # fmt: skip


NO_BOUND = 1e12
"""The torque bound [N m] standing for none (a closed-form design without ``torque_limit``)."""

CLOSED_FORM_DEFAULTS = {"grid": 101, "mu": 0.6, "clearance": 0.05, "speed": None, "torque_limit": None,
                        "torque_basis": "motor", "touchdown_vx_max": None, "touchdown_vy_max": None}  # fmt: skip
"""The settings the former closed-form design checked a three-link gait file without ``design.settings`` under."""


def problem_of(gait: Gait) -> GaitProblem:
    """The generic problem a three-link gait file states its design under: a generic design's ``problem``
    (``walker-mj optimize``), else the closed form's ``settings`` (default: :data:`CLOSED_FORM_DEFAULTS`) on :data:`SEED_PROBLEM`: their speed (None: free, NaN, not checked),
    torque bound and its basis (None: :data:`NO_BOUND`), mu, clearance, touchdown bounds, grid and degree."""
    design = gait.extra.get("design") if isinstance(gait.extra, dict) else None
    design = design if isinstance(design, dict) else {}
    if isinstance(design.get("problem"), dict):
        doc = dict(design["problem"])
        doc["step_time"] = tuple(doc.get("step_time", SEED_PROBLEM.step_time))
        return GaitProblem(**{k: v for k, v in doc.items() if k in GaitProblem.__dataclass_fields__})
    st = design.get("settings") if isinstance(design.get("settings"), dict) else CLOSED_FORM_DEFAULTS
    speed, torque = st.get("speed"), st.get("torque_limit")
    changes = {
        "degree": gait.vc.degree,
        "torque_basis": st.get("torque_basis", "motor"),
        "speed": float("nan") if speed is None else float(speed),
        "torque_max": NO_BOUND if torque is None else float(torque),
        **{k: st[k] for k in ("mu", "clearance", "touchdown_vx_max", "touchdown_vy_max") if k in st},
    }
    if isinstance(st.get("grid"), int) and st["grid"] % 2 == 1:
        changes["n_grid"] = st["grid"]
    return dataclasses.replace(SEED_PROBLEM, **changes)


def seed_f_gait(f, params: WalkerParams | None = None) -> tuple[Gait, float]:
    """The seed's 8-vector f = [q1-, dq1-, alpha_2..4, gamma_2..4] (its eq. 36: the degree-4 Bezier coefficients of
    q2 and q3 past alpha_1, the pre-impact stance angle and rate) as a gait of the seed's walker: the generic decision
    vector's q- = (q1-, alpha_4, gamma_4) and interior coefficients, alpha_0 and alpha_1 from impact invariance on the
    generic model (:func:`~walker_mj.gait.planar_hzd.impact_invariant`), the pre-impact rates the surface's tangent
    at the stated dq1-.  Returns (gait, the stated dq1- [rad/s])."""
    f = np.asarray(f, dtype=float)
    params = params or WalkerParams()
    model = seed_model(params)
    hzd = impact_invariant(model, np.array([f[0], f[4], f[7]]), np.array([f[2:4], f[5:7]]), np.eye(model.n)[0])
    q_minus, tangent, _ = hzd.surface(np.array(hzd.theta_minus))
    vc = VirtualConstraints(alpha=np.array(hzd.alpha, float), q1_plus=hzd.theta_plus, q1_minus=hzd.theta_minus)
    return Gait(params=params, vc=vc, q_minus=q_minus, dq_minus=tangent * f[1] / tangent[0], name="seed-f"), float(f[1])
