"""A described robot's gait as the engines take it: :class:`RobotGait`.

It wraps a robot-generic HZD gait file (:mod:`walker_mj.gait.planar_gaitfile`) with what every
engine asks of a gait -- the robot it was designed for, its post-impact state, its controller and
its designed orbit (the fixed point of its zero dynamics on a fine grid, :class:`~walker_mj.sim.outcome.OrbitReference`)
-- as the three-link :class:`~walker_mj.gait.gaitfile.Gait` does.  :func:`robot_gait` finds a
gait by name for a robot (``default`` is the robot's shipped gait).
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path

import numpy as np

from walker_mj.control.planar import PLANAR_GAINS, PlanarHZDController
from walker_mj.exceptions import GaitError
from walker_mj.gait.planar_gaitfile import GAIT_DIR, load_planar_gait
from walker_mj.gait.planar_hzd import PlanarZeroDynamics
from walker_mj.robot.description import RobotDescription
from walker_mj.sim.outcome import OrbitReference

DEFAULT_GAITS = {"rabbit": "rabbit_frost"}
"""Each shipped robot's default gait (a file stem in :data:`~walker_mj.gait.planar_gaitfile.GAIT_DIR`)."""

ORBIT_GRID = 401
"""Phase-grid points of the zero dynamics that give the designed orbit."""


class RobotGait:
    """A robot-generic HZD gait and the robot it was designed for.

    Args:
        path: The gait file.

    Attributes:
        name, path, hzd (:class:`~walker_mj.gait.planar_hzd.PlanarHZD`), zeta_minus, doc (the file),
        robot (the model's :class:`~walker_mj.robot.RobotDescription`: without rotors where the file says so),
        plant (the robot the engines walk: by default the model's; :func:`robot_gait` sets the one asked for).
    """

    default_gains = PLANAR_GAINS

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        try:
            self.hzd, self.zeta_minus, self.doc = load_planar_gait(self.path)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise GaitError(f"gait file '{self.path}': {type(exc).__name__}: {exc}") from None
        self.name = self.path.stem
        self.robot: RobotDescription = self.hzd.model.robot
        self.plant: RobotDescription = self.robot

    def __repr__(self) -> str:
        return f"RobotGait({self.name!r}, robot={self.robot.name!r}, period {self.orbit['period']:.4f} s)"

    @functools.cached_property
    def orbit(self) -> dict:
        """The designed step (:meth:`~walker_mj.gait.planar_hzd.PlanarZeroDynamics.orbit` at the fixed point of the
        :data:`ORBIT_GRID`-node zero dynamics, not the 41-node design's zeta-) plus ``q`` on its grid."""
        zd = self.zero_dynamics
        return {**zd.orbit(), "q": zd.q}

    @property
    def metrics(self) -> dict:
        """The designed orbit's figures under the three-link gait file's names (``step_period`` [s],
        ``step_length`` [m], ``speed`` [m/s], ``max_torque`` [N m]) and the zero dynamics' ``delta2``, ``zeta_minus``."""
        o, length = self.orbit, float(self.hzd.model.step_advance(self.q_minus))
        return {
            "step_period": float(o["period"]),
            "step_length": length,
            "speed": length / float(o["period"]),
            "max_torque": float(np.abs(o["tau"]).max()),
            "cost_per_step": float(o["cost"]),
            "delta2": float(self.zero_dynamics.delta2),
            "zeta_minus": float(self.zero_dynamics.zeta_star),
        }

    @functools.cached_property
    def zero_dynamics(self) -> PlanarZeroDynamics:
        """The zero dynamics on :data:`ORBIT_GRID` phase points."""
        return PlanarZeroDynamics.build(self.hzd, ORBIT_GRID)

    @property
    def q_minus(self) -> np.ndarray:
        return self.orbit["q"][-1]

    @property
    def dq_minus(self) -> np.ndarray:
        return self.orbit["dq"][-1]

    def model(self):
        """The analytic model the gait was designed on (the controller's and the ideal engine's)."""
        return self.hzd.model

    def post_impact_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q+, dq+) after the impact that starts a step of the designed orbit [rad, rad/s]."""
        q, dq, _ = self.hzd.model.impact(self.q_minus, self.dq_minus)
        return q, dq

    def controller(self, gains=None, torque_limit: float | None = None, kind: str = "fl"):
        """The feedback-linearising HZD controller of this gait (the only kind for a described robot yet)."""
        if kind not in ("fl", "hzd"):
            raise GaitError(
                f"controller: a described robot's gait takes the feedback-linearising law ('fl') only, got {kind!r}"
            )
        g = gains or PLANAR_GAINS
        return PlanarHZDController(self.hzd, g.kp, g.kd, torque_limit=torque_limit)

    def reference(self) -> OrbitReference:
        """The designed orbit the walks are judged against."""
        o = self.orbit
        force = o["force"]
        return OrbitReference(
            period=float(o["period"]),
            dq1_minus=float(self.dq_minus[0]),
            step_length=float(self.hzd.model.step_advance(self.q_minus)),
            friction_ratio=float(np.max(np.abs(force[:, 0] / force[:, 1]))),
            source="zero dynamics",
        )


def robot_gait(robot: RobotDescription, gait: str | Path | RobotGait = "default") -> RobotGait:
    """``robot``'s gait (walked on ``robot`` itself) by name (``default``: its shipped one; a stem of the shipped RABBIT gaits) or a gait file.

    Raises:
        GaitError: no default gait for the robot, an unknown name, or a gait designed for another robot.
    """
    if isinstance(gait, RobotGait):
        g = copy.copy(gait)
    else:
        spec = str(gait)
        if spec == "default":
            if robot.name not in DEFAULT_GAITS:
                raise GaitError(f"gait: robot '{robot.name}' has no shipped gait; give a gait file designed for it")
            spec = DEFAULT_GAITS[robot.name]
        shipped = sorted(p.stem for p in GAIT_DIR.glob("*.json"))
        path = GAIT_DIR / f"{spec}.json" if spec in shipped else Path(spec)
        if not path.is_file():
            raise GaitError(
                f"gait: unknown gait '{spec}' for robot '{robot.name}' (not a file, and not one of "
                f"default, {', '.join(shipped)})"
            )
        g = RobotGait(path)
    if g.robot.name != robot.name:
        raise GaitError(f"gait: '{g.name}' was designed for robot '{g.robot.name}', not '{robot.name}'")
    g.plant = robot
    return g
