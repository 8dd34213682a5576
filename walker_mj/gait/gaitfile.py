"""Three-link gait files (JSON with a schema check on load), read as a described robot's gait.

File format::

    {"params": {...WalkerParams...}, "degree": 4,
     "alpha": [[5 coefficients for q2], [5 coefficients for q3]],
     "q1_plus": .., "q1_minus": ..,
     "fixed_point": {"q_minus": [3], "dq_minus": [3]},
     "metrics": {"step_length": .., "step_period": .., "speed": .., "cost": ..,
                 "delta2": .., "max_torque": .., "min_clearance": ..,
                 "max_friction_ratio": ..}}

The seed's virtual constraints ``(q2, q3) = b(s)``, ``s = (q1 - q1+) / (q1- - q1+)``, are the generic HZD's on
``three_link.json`` exactly: for legs of one link the generic coordinates are the seed's and the phase is
``theta = q[0]``.  :func:`seed_gait_doc` packs a file into the generic gait file's decision vector (q-,
alpha_2 .. alpha_{M-1}, zeta-); alpha_0, alpha_1 follow again from impact invariance on the generic model, and zeta-
is the fixed point of the generic zero dynamics (tests/test_one_stack.py).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from walker_mj.exceptions import GaitError, ParamsError
from walker_mj.gait.planar_design_check import decision_vector
from walker_mj.gait.planar_gaitfile import GAIT_DIR, planar_gait_doc
from walker_mj.gait.planar_hzd import PlanarHZD
from walker_mj.gait.planar_optimize import GaitProblem
from walker_mj.gait.robot_gait import ORBIT_GRID, RobotGait, check_walkable
from walker_mj.gait.virtual_constraints import VirtualConstraints
from walker_mj.model.planar import PlanarModel
from walker_mj.params import WalkerParams, short_repr
from walker_mj.robot.description import RobotDescription, three_link_description
from walker_mj.gait.orbit_reference import OrbitReference, ratio
from walker_mj.util.atomic import atomic_write_text
from walker_mj.util.jsonfile import dumps_json, is_finite_number, is_number as _is_number, read_json

_TOP_KEYS = {"params", "degree", "alpha", "q1_plus", "q1_minus", "fixed_point", "metrics"}
_OPTIONAL_KEYS = {"name", "description", "design", "non_finite"}

MAX_DEGREE = 12
"""Highest Bezier degree of a gait (the design limit; beyond it the Bernstein basis is ill-conditioned)."""


@dataclasses.dataclass(frozen=True)
class Gait:
    """A periodic HZD gait of the three-link file: the ``params`` it was designed for, its virtual constraints
    ``vc``, the periodic orbit's pre-impact state ``q_minus`` [rad], ``dq_minus`` [rad/s], its ``metrics``
    (step_length [m], step_period [s], speed [m/s], cost [N^2 m s], delta2, max_torque [N m], min_clearance [m],
    max_friction_ratio), a short ``name`` and any further JSON-able fields in ``extra`` (e.g. the design settings)."""

    params: WalkerParams
    vc: VirtualConstraints
    q_minus: np.ndarray
    dq_minus: np.ndarray
    metrics: dict = dataclasses.field(default_factory=dict)
    name: str = ""
    extra: dict = dataclasses.field(default_factory=dict)

    def model(self) -> PlanarModel:
        """The analytic model of the robot the gait was designed for (the generic model of its description)."""
        return PlanarModel(three_link_description(self.params))

    def post_impact_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q+, dq+) after the impact that starts a step of this orbit [rad, rad/s]."""
        q_p, dq_p, _ = self.model().impact(self.q_minus, self.dq_minus)
        return q_p, dq_p

    def robot_gait(self) -> RobotGait:
        """The file read as every engine walks a gait: packed as a generic gait on the description of its params
        (:func:`seed_gait_doc`), at the seed's gains and impact-aware correction, its
        walks started at the pre-impact state it records (``recorded``) and its own figures kept (``file_metrics``).

        Raises:
            RobotError: a robot the engines cannot walk (:func:`check_walkable`); GaitError: no periodic orbit.
        """
        robot = three_link_description(self.params)
        check_walkable(robot)
        g = RobotGait(Path(self.name), given=robot, doc=seed_gait_doc(self, robot))
        g.name = self.name  # not the path's stem: library names hold dots (speed-0.80)
        try:
            g.orbit  # noqa: B018  (computed here: a gait without a periodic orbit is refused in one line)
        except ValueError:
            raise GaitError(
                f"gait '{self.name or 'unnamed'}' is infeasible: its hybrid zero dynamics have no periodic orbit "
                "(see 'walker-mj evaluate')"
            ) from None
        metrics = self.metrics if isinstance(self.metrics, dict) else {}
        g.recorded = (np.array(self.q_minus, float), np.array(self.dq_minus, float), metrics.get("step_period"))
        g.file_metrics = dict(metrics)
        return g

    def orbit_reference(self) -> OrbitReference | None:
        """The file's figures checked against the fixed point of its generic zero dynamics (None when there is none
        and the file gives no usable period)."""
        try:
            g = self.robot_gait()
            o = g.orbit
            force = np.asarray(o["force"])
            need = float(np.max(np.abs(force[:, 0]) / np.maximum(force[:, 1], 1e-12)))
            fixed = (float(o["period"]), float(o["dq"][-1][0]), ratio(g.metrics["step_length"]), ratio(need))
        except Exception:  # noqa: BLE001  (a gait without an orbit on its robot: the file's figures, if any)
            fixed = None
        return OrbitReference.from_gait(self, fixed)

    def __repr__(self) -> str:
        m = self.metrics
        figs = ", ".join(
            f"{k}={float(m[k]):.4g}"
            for k in ("speed", "step_length", "step_period", "max_torque")
            if isinstance(m.get(k), (int, float))
        )
        return (
            f"Gait(name={self.name or 'unnamed'!r}, degree={self.vc.degree}, q1 {self.vc.q1_plus:.4f} -> "
            f"{self.vc.q1_minus:.4f} rad" + (f", {figs}" if figs else "") + f", {self.params!r})"
        )

    def to_dict(self) -> dict:
        """JSON-ready dict in the gait-file schema."""
        out = {
            "params": self.params.to_dict(),
            "degree": self.vc.degree,
            "alpha": self.vc.alpha.tolist(),
            "q1_plus": self.vc.q1_plus,
            "q1_minus": self.vc.q1_minus,
            "fixed_point": {
                "q_minus": np.asarray(self.q_minus).tolist(),
                "dq_minus": np.asarray(self.dq_minus).tolist(),
            },
            "metrics": {
                k: (float(v) if isinstance(v, (int, float, np.floating)) else v) for k, v in self.metrics.items()
            },
        }
        if self.name:
            out["name"] = self.name
        out.update(self.extra)
        return out

    def save(self, path: str | Path, force: bool = True) -> Path:
        """Write the gait file atomically."""
        return atomic_write_text(path, dumps_json(self.to_dict(), indent=2) + "\n", force=force)

    @classmethod
    def from_dict(cls, data: Any, source: str = "gait") -> "Gait":
        """Validate a gait-file dict and build the gait.

        Raises:
            GaitError: naming the first bad field.
        """
        if not isinstance(data, Mapping):
            raise GaitError(f"{source}: a gait must be a JSON object")
        missing = sorted(_TOP_KEYS - set(data))
        if missing:
            raise GaitError(f"{source}: missing field '{missing[0]}'")
        unknown = sorted(set(data) - _TOP_KEYS - _OPTIONAL_KEYS)
        if unknown:
            raise GaitError(f"{source}: unknown field '{unknown[0]}'")
        try:
            params = WalkerParams.from_dict(data["params"])
        except ParamsError as exc:
            raise GaitError(f"{source}: field 'params': {exc}") from None
        degree = data["degree"]
        if isinstance(degree, bool) or not isinstance(degree, int) or not 3 <= degree <= MAX_DEGREE:
            raise GaitError(
                f"{source}: field 'degree' must be an integer in [3, {MAX_DEGREE}], got {short_repr(degree)}"
            )
        alpha = _number_array(data["alpha"], "alpha", source, (2, degree + 1))
        q1p = _number(data["q1_plus"], "q1_plus", source)
        q1m = _number(data["q1_minus"], "q1_minus", source)
        fp = data["fixed_point"]
        if not isinstance(fp, Mapping) or set(fp) != {"q_minus", "dq_minus"}:
            raise GaitError(f"{source}: field 'fixed_point' must have exactly 'q_minus' and 'dq_minus'")
        q_minus = _number_array(fp["q_minus"], "fixed_point.q_minus", source, (3,))
        dq_minus = _number_array(fp["dq_minus"], "fixed_point.dq_minus", source, (3,))
        metrics = data["metrics"]
        if not isinstance(metrics, Mapping):
            raise GaitError(f"{source}: field 'metrics' must be an object")
        try:
            vc = VirtualConstraints(alpha, q1p, q1m)
        except GaitError as exc:
            raise GaitError(f"{source}: {exc}") from None
        extra = {k: data[k] for k in _OPTIONAL_KEYS - {"name", "non_finite"} if k in data}
        return cls(
            params=params,
            vc=vc,
            q_minus=q_minus,
            dq_minus=dq_minus,
            metrics=dict(metrics),
            name=str(data.get("name", "")),
            extra=extra,
        )

    @classmethod
    def load(cls, path: str | Path) -> "Gait":
        """Load and validate a gait file."""
        return cls.from_dict(read_json(path, "gait file", GaitError), source=str(path))


def _number(value: Any, name: str, source: str) -> float:
    if not is_finite_number(value):
        raise GaitError(f"{source}: field '{name}' must be a finite number, got {short_repr(value)}")
    return float(value)


def _shape_of(value: Any) -> list[int] | str:
    """The nested-list shape of ``value`` (for the message), or a word when it has none."""
    shape: list[int] = []
    while isinstance(value, (list, tuple)):
        shape.append(len(value))
        if not value:
            break
        value = value[0]
    return shape


def _number_array(value: Any, name: str, source: str, shape: tuple[int, ...]) -> np.ndarray:
    """A nested list of exactly ``shape`` holding finite real numbers (no strings, no booleans)."""

    def flat(v: Any, dims: tuple[int, ...]) -> list:
        if not dims:
            if not _is_number(v):
                raise GaitError(f"{source}: field '{name}' must be an array of numbers, found {short_repr(v)}")
            return [v]
        if not isinstance(v, (list, tuple)) or len(v) != dims[0]:
            raise GaitError(f"{source}: field '{name}' must have shape {list(shape)}, got {_shape_of(value)}")
        return [x for item in v for x in flat(item, dims[1:])]

    items = flat(value, shape)
    if not all(is_finite_number(x) for x in items):
        raise GaitError(f"{source}: field '{name}' must be finite")
    return np.array([float(x) for x in items], dtype=float).reshape(shape)


def default_gait() -> Gait:
    """The package's default gait (``default.json``, the shipped optimised one)."""
    return Gait.load(GAIT_DIR.parent / "default.json")


def seed_hzd(gait, robot: RobotDescription | None = None) -> PlanarHZD:
    """The three-link gait's virtual constraints as a generic HZD on ``robot`` (default: its params' description)."""
    model = PlanarModel(robot or three_link_description(gait.params))
    if model.robot.n_links != 1:
        raise ValueError(f"robot '{model.robot.name}': a three-link gait needs legs of one link")
    c = np.eye(model.n)[0]
    return PlanarHZD(model, np.array(gait.vc.alpha, dtype=float), gait.vc.q1_plus, gait.vc.q1_minus, c)


def seed_gait_doc(gait, robot: RobotDescription | None = None, mu: float | None = None) -> dict:
    """The generic gait file's document of a three-link gait, designed for ``robot`` (its sha256 recorded;
    default: the description of the gait's params); ``mu``: the impact's friction cone (default: the design's)."""
    hzd = seed_hzd(gait, robot)
    design = gait.extra.get("design") or {}
    stated = design.get("problem") or design.get("settings") or {}  # a generic design's problem, a closed form's
    problem = GaitProblem(degree=gait.vc.degree, mu=float(mu or stated.get("mu", GaitProblem.mu)))
    x = decision_vector(hzd, ORBIT_GRID)  # zeta-: the fixed point on the designed orbit's grid
    source = f"three-link gait '{gait.name}' (walker_mj.gait.planar_seed.seed_gait_doc)"
    return planar_gait_doc(hzd.model.robot, True, problem, x, {}, {"source": source})
