"""The shipped gaits: the default gait and a library across walking speeds, and their design.

Files live in ``walker_mj/data/gaits/``: ``default.json`` (the gait ``demo`` and
MuJoCo use) and ``speed_0.40.json`` .. ``speed_1.00.json``, three-link gait files (read through
:func:`~walker_mj.gait.robot_gait.as_robot_gait` by the generic stack), designed with settings a physics engine with
soft contacts can walk (bounded motor torques, friction with margin, gentle touchdown, clearance) at an exact speed:
:data:`SEED_PROBLEM`.  :func:`design_library` (what ``scripts/make_gait_library.py`` runs) designs them with the
generic design: :func:`design_seed_walker` runs :func:`walker_mj.gait.planar_optimize.design` on the seed's walker
as a description (:func:`~walker_mj.robot.description.three_link_description`: ``three_link.json`` at the defaults,
arc feet where ``foot_radius`` > 0) with the seed's constraint set, and :func:`as_three_link_gait` writes the optimum
in the three-link file's format.  For legs of one link the generic coordinates and the phase (theta = q[0]) are the
seed's, so the file's Bezier coefficients are the generic HZD's exactly.  The committed files were written by the
former closed-form design under the same settings, their cost on the seed's (u2, u3) (``design.settings``, read by
:func:`problem_of`); the generic design reaches their optimum (tests/test_seed_design.py).
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from walker_mj.exceptions import GaitError
from walker_mj.gait.gaitfile import Gait
from walker_mj.gait.planar_gaitfile import GAIT_DIR, gait_index, gait_problem, read_gait_doc
from walker_mj.gait.planar_hzd import PlanarZeroDynamics, impact_invariant
from walker_mj.gait.planar_metrics import orbit_metrics
from walker_mj.gait.planar_optimize import GaitProblem, design, unpack
from walker_mj.gait.robot_gait import OTHER_ROBOT_HINT, RobotGait, check_walkable
from walker_mj.gait.virtual_constraints import VirtualConstraints
from walker_mj.model.planar import PlanarModel
from walker_mj.params import WalkerParams
from walker_mj.robot.description import THREE_LINK, RobotDescription, load_robot, three_link_description
from walker_mj.robot.identity import robot_sha256, short
from walker_mj.util.report import md_table

LIBRARY_SPEEDS = tuple(round(0.4 + 0.1 * k, 2) for k in range(7))
"""Speeds of the shipped library [m/s]: 0.4 .. 1.0 in 0.1 steps."""

DEFAULT_SPEED = 0.6
"""Speed of the default gait [m/s]."""

SEED_PROBLEM = gait_problem(gait_index()["three_link"])
"""The shipped three-link gaits' design settings (both hip motors <= 40 N m, friction ratio <= 0.45, 5 cm clearance,
touchdown |vx| <= 0.5 m/s and downward speed <= 0.8 m/s, at the default gait's 0.6 m/s) as the generic problem
states them: the seed's constraint set and cost (int |tau_motor|^2 dt per step
length), its 101-point grid and degree 8, no margins (the seed's design has none); FROST's step-time range widened
to 0.3-1.5 s (inactive), its torso lean kept (inactive); the three-link robot's default problem, read from
``data/gaits/index.json``."""

SHIPPED_DIR = GAIT_DIR.parent
"""Folder of the shipped gait files."""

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
    phase's ends (theta = q[0]; ValueError for legs of more than one link), the orbit's pre-impact state and the
    metrics (:func:`~walker_mj.gait.planar_metrics.orbit_metrics`), all on :data:`METRICS_GRID` points."""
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


def gait_names(robot: RobotDescription) -> dict[str, Path]:
    """``robot``'s shipped gaits by name (none for a robot the index does not list)."""
    entry = gait_index().get(robot.name, {})
    return {name: SHIPPED_DIR / file for name, file in entry.get("gaits", {}).items()}


def map_gaits(robot: RobotDescription) -> list[str]:
    """The gaits of ``robot``'s full settings map (the index's; else its default gait)."""
    return list(gait_index().get(robot.name, {}).get("map", ["default"]))


def design_problem(robot: RobotDescription) -> GaitProblem:
    """``robot``'s default design problem: the index's fields (the seed's walker: the seed's set) over FROST's."""
    return gait_problem({"problem": gait_index().get(robot.name, {}).get("problem", {})})


def three_link_file(robot, spec) -> Gait | None:
    """The three-link gait file ``spec`` names (one of ``robot``'s names, None: the seed's walker's, or a file) as
    it is written (:class:`~walker_mj.gait.gaitfile.Gait`: evaluated with its own coefficients, with or without an
    orbit); None for any other gait."""
    desc = load_robot(robot or THREE_LINK)
    path = gait_names(desc).get(str(spec), Path(spec))
    if robot is not None or not path.is_file() or "x" in read_gait_doc(path):
        return None
    return Gait.from_dict(read_gait_doc(path), source=str(path))


def read_gait(path: str | Path, given: RobotDescription | None = None) -> RobotGait:
    """The gait in the file ``path``, either format: a robot-generic gait file (``x``) or a three-link one."""
    doc = read_gait_doc(path)
    if "x" in doc:
        return RobotGait(path, given=given, doc=doc)
    return Gait.from_dict(doc, source=str(path)).robot_gait()


def resolve_gait(robot=None, spec="default", allow_other_robot: bool = False) -> RobotGait:
    """The one resolver of a gait: ``spec`` a gait (walked as it is), one of ``robot``'s gait names
    (:func:`gait_names`; ``robot`` None: the seed's walker's) or a gait file of either format; walked on ``robot``
    (a name, a description file or a :class:`~walker_mj.robot.RobotDescription`; None: the gait's design robot).
    ``robot`` must be the gait's design robot (the same sha256 of its physics); with ``allow_other_robot`` the
    design is walked on ``robot``'s physics, its orbit recomputed (:meth:`RobotGait.on_robot`).  Raises RobotError
    (an unknown robot, or one the engines cannot walk) or GaitError (an unknown name that is no file, an invalid file,
    a gait of another robot unless ``allow_other_robot``, or one without a periodic orbit)."""
    desc = None if robot is None else robot if isinstance(robot, RobotDescription) else load_robot(robot)
    if desc is not None:
        check_walkable(desc)
    if hasattr(spec, "robot_gait"):  # a gait: walked as it is, or on ``robot``
        return spec.robot_gait() if desc is None else _walked_on(spec.robot_gait(), desc, allow_other_robot)
    names = gait_names(desc or load_robot(THREE_LINK))
    path = names.get(str(spec), Path(str(spec)))
    if not path.exists() and (SHIPPED_DIR / str(spec)).is_file():
        path = SHIPPED_DIR / str(spec)  # a file name of the shipped gaits (a map's)
    if not path.exists() and path.suffix != ".json":
        whose = f" for robot '{desc.name}'" if desc is not None else ""
        raise GaitError(f"unknown gait '{spec}'{whose}: not a file, and not one of {', '.join(names) or 'its names'}")
    return _walked_on(read_gait(path, desc), desc, allow_other_robot)


def _walked_on(g: RobotGait, robot: RobotDescription | None, allow_other_robot: bool) -> RobotGait:
    """``g`` on ``robot`` (None: on its design robot's description file, if any): the same physics, else refused
    (or, ``allow_other_robot``, the design on ``robot``'s physics)."""
    if robot is None and g.robot_file is None:
        return g
    robot = robot or load_robot(str(g.robot_file))
    if robot_sha256(robot) == robot_sha256(g.robot):
        g = copy.copy(g)
        g.plant = robot
        return g
    if allow_other_robot:
        return g.on_robot(robot)
    raise GaitError(
        f"gait '{g.name}' was designed for robot '{g.design_robot.name}' (sha256 {short(g.design_sha256)}), not for "
        f"this description of '{robot.name}' (sha256 {short(robot_sha256(robot))}): {OTHER_ROBOT_HINT}"
    )


def library_filename(speed: float) -> str:
    """File name of the library gait at ``speed`` [m/s]."""
    return f"speed_{speed:.2f}.json"


def load_library(folder: str | Path | None = None) -> list[Gait]:
    """All library gaits in ``folder`` (default: the shipped ones), sorted by speed."""
    folder = Path(folder) if folder is not None else SHIPPED_DIR
    gaits = [Gait.load(p) for p in sorted(folder.glob("speed_*.json"))]
    return sorted(gaits, key=lambda g: float(g.metrics.get("speed", 0.0)))


def nearest_gait(speed: float, folder: str | Path | None = None) -> Gait:
    """The library gait whose speed is closest to ``speed`` [m/s]."""
    gaits = load_library(folder)
    if not gaits:
        raise GaitError("no gait library found")
    return min(gaits, key=lambda g: abs(float(g.metrics.get("speed", 0.0)) - speed))


def design_library(
    speeds: Iterable[float] = LIBRARY_SPEEDS,
    params: WalkerParams | None = None,
    problem: GaitProblem = SEED_PROBLEM,
    progress: Callable[[str], None] | None = None,
) -> dict[float, Gait]:
    """Design one three-link gait per speed with the generic design (``problem`` at each speed).

    Raises:
        GaitError: if some speed has no gait meeting every constraint.
    """
    params = params or WalkerParams()
    out: dict[float, Gait] = {}
    for v in speeds:
        p = dataclasses.replace(problem, speed=float(v))
        r = design_seed_walker(params, p)
        if not r["ok"]:
            raise GaitError(f"no feasible gait at {v:.2f} m/s: {r['result'].message}")
        extra = {"design": {"problem": dataclasses.asdict(p), "x": [float(e) for e in r["x"]]}}
        gait = as_three_link_gait(r["model"], p, r["x"], params, f"speed-{v:.2f}", extra)
        out[float(v)] = gait
        if progress is not None:
            m = gait.metrics
            progress(
                f"{v:.2f} m/s: cost {m['cost']:.1f}, |u| <= {m['max_torque']:.1f} N m, "
                f"delta2 {m['delta2']:.3f}, {r['wall_s']:.2f} s"
            )
    return out


def dump_table(gaits: Iterable[Gait]) -> str:
    """Markdown table of the gaits' headline metrics."""
    names = (
        "speed",
        "step_length",
        "step_period",
        "cost",
        "mechanical_cot",
        "max_torque",
        "delta2",
        "max_friction_ratio",
        "min_clearance",
        "touchdown_vx",
        "touchdown_vy",
    )
    rows = [{k: float(g.metrics[k]) for k in names if k in g.metrics} for g in gaits]
    if not rows:
        return ""
    keys = list(rows[0])
    return md_table([keys] + [[f"{r[k]:.3f}" for k in keys] for r in rows])
