"""A gait as every front end and engine takes it, for any robot: :class:`RobotGait`.

A robot-generic HZD gait file (:mod:`walker_mj.gait.planar_gaitfile`) with what every engine asks of a gait: its
design robot, post-impact state, controller and designed orbit (:mod:`walker_mj.gait.orbit_reference`).
:func:`walker_mj.gait.library.resolve_gait` finds or reads one and checks the robot by the hash of its physics.
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path

import numpy as np

from walker_mj.exceptions import GaitError, RobotError
from walker_mj.gait.gains import CONTROLLER_PRESETS, Gains
from walker_mj.gait.planar_gaitfile import design_robot, gait_index, gait_problem, hzd_on, read_gait_doc
from walker_mj.gait.planar_hzd import PlanarZeroDynamics, phase_misfit
from walker_mj.robot.description import RobotDescription
from walker_mj.robot.identity import physics, robot_sha256, short
from walker_mj.gait.orbit_reference import OrbitReference, file_misfit

ORBIT_GRID = 401
"""Phase-grid points of the zero dynamics that give the designed orbit."""

MAX_GRAVITY = 1000.0
"""The largest gravity [m/s^2] the described robots' engines walk (100 g)."""

MAX_VALUE = 1e6
"""The largest magnitude of any other physical value (SI) the described robots' engines walk."""

MAX_LINKS = 3
"""The most links per leg the described robots' engines walk (the hip-line phase is exact for any; the tests cover
legs of 1, 2 and 3 links, and the model's cost grows as the cube of the coordinates)."""

OTHER_ROBOT_HINT = (
    "give the robot it was designed for, or --other-robot (allow_other_robot=True) to walk its design on these physics"
)
"""How a refusal of another robot's gait ends."""


def check_walkable(robot: RobotDescription) -> None:
    """Refuse (RobotError, one line) a robot the engines cannot walk: legs of more than :data:`MAX_LINKS` links,
    feet other than points or arcs (:func:`~walker_mj.gait.planar_hzd.phase_misfit`), gravity above
    :data:`MAX_GRAVITY` or a value above :data:`MAX_VALUE`."""
    misfit = phase_misfit(robot) or (f"legs of {robot.n_links} links" if robot.n_links > MAX_LINKS else "")
    if misfit:
        raise RobotError(
            f"robot '{robot.name}': the engines walk legs of 1 to {MAX_LINKS} links with point or arc feet (the "
            f"gait's hip-line phase), not {misfit}"
        )
    if robot.gravity > MAX_GRAVITY:
        raise RobotError(
            f"robot '{robot.name}': gravity {robot.gravity:g} m/s^2 is above the {MAX_GRAVITY:g} the engines walk"
        )
    for key, value in _values(physics(robot)):
        if value is not None and abs(value) > MAX_VALUE:
            raise RobotError(
                f"robot '{robot.name}': '{key}' = {value:g} is above the {MAX_VALUE:g} (SI) the engines walk"
            )


def _values(tree, prefix: str = ""):
    """(key, number) of every number in :func:`~walker_mj.robot.identity.physics`'s nested form."""
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _values(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _values(v, f"{prefix}[{i}]")
    elif not isinstance(tree, str):
        yield prefix, tree


class RobotGait:
    """A robot-generic HZD gait and the robot it was designed for.

    Args:
        path: The gait file.
        given: The robot to walk, if any: taken as the design robot where its physics have the file's sha256
            (else the design robot is looked up by the file's name and sha256, :func:`~walker_mj.gait.planar_gaitfile.design_robot`).
        doc: The gait file's document, if already made (``path`` then only names it).

    Attributes:
        name, path, hzd (:class:`~walker_mj.gait.planar_hzd.PlanarHZD`), zeta_minus, doc (the file),
        robot (the model's :class:`~walker_mj.robot.RobotDescription`: the design robot, without rotors where the file
        says so, or the robot of :meth:`on_robot`), design_robot, design_sha256 (its
        :func:`~walker_mj.robot.identity.robot_sha256`), robot_origin (where it was found), robot_file (its
        description file; None: the robot given),
        plant (the robot the engines walk: the model's physics; :func:`robot_gait` sets the description asked for).
    """

    default_gains: Gains
    controller_defaults: dict
    """The gains, and the options every controller of the gait gets unless given; both are set from the design robot's preset in the gait
    index (:data:`~walker_mj.gait.gains.CONTROLLER_PRESETS`; the seed's walker: its gains and impact-aware
    correction, whichever file format the gait is in)."""

    def __init__(self, path: str | Path, given: RobotDescription | None = None, doc: dict | None = None) -> None:
        self.path = Path(path)
        try:
            self.doc = read_gait_doc(self.path) if doc is None else doc
            design = design_robot(self.doc, self.path, given)
            self.robot, self.robot_origin, self.design_sha256, self.robot_file = design
            self.hzd, self.zeta_minus = hzd_on(self.robot, self.doc)
        except GaitError:
            raise
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise GaitError(f"gait file '{self.path}': {type(exc).__name__}: {exc}") from None
        self.name = str(self.doc.get("name") or self.path.stem)
        self.plant: RobotDescription = self.robot
        self.design_robot: RobotDescription = self.robot
        """The robot the gait was designed on (as modelled); :attr:`robot` differs after :meth:`on_robot`."""
        preset = gait_index().get(self.design_robot.name, {}).get("controller", "planar")
        gains, options = CONTROLLER_PRESETS[preset]  # the design robot's controller (its gait index's preset)
        self.default_gains, self.controller_defaults = gains, dict(options)

    def robot_gait(self) -> "RobotGait":
        """The gait itself (what :func:`as_robot_gait` asks of any gait)."""
        return self

    def identity(self) -> dict:
        """The robot walked and the gait's design robot, by name and sha256, and whether the orbit is the design's."""
        return {
            "robot": self.plant.name,
            "robot_sha256": robot_sha256(self.plant),
            "design_robot": self.design_robot.name,
            "design_sha256": self.design_sha256,
            "design_robot_found": self.robot_origin,
            "reference_orbit": "designed" if self.robot is self.design_robot else "recomputed for the robot walked",
        }

    def on_robot(self, robot: RobotDescription) -> "RobotGait":
        """This gait's design (its decision vector: the pre-impact pose and the free Bezier coefficients) on
        ``robot``'s physics: the impact-invariance coefficients, the controller's model, the ideal engine's model and
        the orbit the walks are judged against are all ``robot``'s.

        Raises:
            GaitError: the design has no periodic orbit on ``robot`` (the zero dynamics have no fixed point), or one
            that is not walkable (:func:`_orbit_misfit`: the stance foot pulling on the ground, a joint past a limit).
        """
        check_walkable(robot)
        if robot.n_links != self.robot.n_links:
            raise GaitError(
                f"gait '{self.name}' on robot '{robot.name}': its design has legs of {self.robot.n_links} links, the "
                f"robot legs of {robot.n_links} (design a gait for it: walker-mj optimize --robot)"
            )
        g = copy.copy(self)
        for cached in ("orbit", "zero_dynamics"):
            g.__dict__.pop(cached, None)
        g.hzd, g.zeta_minus = hzd_on(robot, self.doc)
        g.robot = g.plant = robot
        zd = g.zero_dynamics
        where = f"gait '{self.name}' on robot '{robot.name}' (sha256 {short(robot_sha256(robot))})"
        if not (np.isfinite(zd.zeta_star) and zd.zeta_star > 0.0):
            raise GaitError(
                f"{where}: no periodic orbit (the zero dynamics' delta^2 = {zd.delta2:.4g}, no fixed point)"
            )
        try:
            misfit = _orbit_misfit(g)
        except ValueError as exc:
            raise GaitError(f"{where}: no periodic orbit ({str(exc).removeprefix('zeta_minus: ')})") from None
        if misfit:
            raise GaitError(f"{where}: its periodic orbit is not walkable: {misfit}")
        return g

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
        ``step_length`` [m], ``speed`` [m/s], ``max_torque`` [N m], the same as ``max_torque_motor``: the orbit's inputs
        are motor torques) and the zero dynamics' ``delta2``, ``zeta_minus``."""
        o, length = self.orbit, float(self.hzd.model.step_advance(self.q_minus))
        return {
            "step_period": float(o["period"]),
            "step_length": length,
            "speed": length / float(o["period"]),
            "max_torque": float(np.abs(o["tau"]).max()),
            "max_torque_motor": float(np.abs(o["tau"]).max()),
            "cost_per_step": float(o["cost"]),
            "delta2": float(self.zero_dynamics.delta2),
            "zeta_minus": float(self.zero_dynamics.zeta_star),
        }

    def to_dict(self) -> dict:
        """The gait file's document (what a sweep fingerprints)."""
        return copy.deepcopy(self.doc)

    @functools.cached_property
    def zero_dynamics(self) -> PlanarZeroDynamics:
        """The zero dynamics on :data:`ORBIT_GRID` phase points."""
        return PlanarZeroDynamics.build(self.hzd, ORBIT_GRID)

    @property
    def mu(self) -> float:
        """The friction coefficient of the gait's design problem: the ideal engine's friction cone at impact."""
        return float(gait_problem(self.doc).mu)

    @property
    def q_minus(self) -> np.ndarray:
        return self.orbit["q"][-1]

    @property
    def dq_minus(self) -> np.ndarray:
        return self.orbit["dq"][-1]

    def model(self):
        """The analytic model the gait was designed on (the controller's and the ideal engine's)."""
        return self.hzd.model

    file_metrics: dict = {}
    """A three-link file's own ``metrics`` as it records them, unchecked (set by :meth:`~walker_mj.gait.gaitfile.Gait.robot_gait`; e.g. the design
    peak motor torque the sweeps size their motor limit by, :func:`walker_mj.robust.sweeps.design_peak`)."""

    recorded: tuple | None = None
    """A three-link file's own pre-impact state and figures (q-, dq-, step_period), set by :meth:`~walker_mj.gait.gaitfile.Gait.robot_gait`: its
    walks start there and its orbit is judged against what the file claims (None: the orbit recomputed)."""

    def post_impact_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q+, dq+) after the impact that starts a step of the designed orbit (a three-link file: of the pre-impact
        state it records) [rad, rad/s]."""
        qm, dqm = (self.q_minus, self.dq_minus) if self.recorded is None else self.recorded[:2]
        q, dq, _ = self.hzd.model.impact(np.asarray(qm, float), np.asarray(dqm, float))
        return q, dq

    def orbit_reference(self) -> OrbitReference | None:
        """The figures a walk of the gait is judged against: its zero dynamics' orbit."""
        return OrbitReference.from_gait(self)

    def reference(self) -> OrbitReference:
        """The designed orbit the walks are judged against."""
        o = self.orbit
        force = o["force"]
        period, dq1 = float(o["period"]), float(self.dq_minus[0])
        return OrbitReference(
            period=period,
            dq1_minus=dq1,
            step_length=float(self.hzd.model.step_advance(self.q_minus)),
            friction_ratio=float(np.max(np.abs(force[:, 0] / force[:, 1]))),
            source="zero dynamics",
            note=self._recorded_misfit(period, dq1),
        )

    def _recorded_misfit(self, period: float, dq1: float) -> str:
        """Why a three-link file's recorded step is not its parameters' fixed point ('' where it is, to
        :data:`~walker_mj.gait.orbit_reference.AGREE`)."""
        if self.recorded is None:
            return ""
        return file_misfit(self.recorded[2], float(self.recorded[1][0]), period, dq1)


LIMIT_SLACK = 1e-6
"""How far [rad] an orbit recomputed for another robot may pass a joint limit (the design's own margin is 1e-3)."""


def _orbit_misfit(g: RobotGait) -> str:
    """What makes ``g``'s orbit unwalkable on its robot ('' if nothing): the stance foot pulling on the ground
    (normal force <= 0), the impact's impulse outside the friction cone of the gait's problem (``mu``, the ideal
    engine's cone) or a joint past its limit, on the orbit's grid."""
    o, model = g.orbit, g.hzd.model
    normal = np.asarray(o["force"])[:, 1]
    if normal.min() <= 0.0:
        return f"the stance foot would pull on the ground (normal force down to {normal.min():.1f} N)"
    mu = g.mu
    _, _, impulse = model.impact(o["q"][-1], o["dq"][-1])
    if impulse[1] <= 0.0 or abs(impulse[0]) > mu * impulse[1]:
        return f"the impact's impulse ({impulse[0]:.3g}, {impulse[1]:.3g}) N s leaves the friction cone of mu {mu:g}"
    psi = model.motor_angles(o["q"])
    for k, joint in enumerate(g.robot.joints * 2):
        side = "stance" if k < len(g.robot.joints) else "swing"
        if joint.upper is not None and psi[:, k].max() > joint.upper + LIMIT_SLACK:
            return f"the {side} {joint.name} passes its upper limit {joint.upper:g} rad by {psi[:, k].max() - joint.upper:.3g} rad"
        if joint.lower is not None and psi[:, k].min() < joint.lower - LIMIT_SLACK:
            return f"the {side} {joint.name} passes its lower limit {joint.lower:g} rad by {joint.lower - psi[:, k].min():.3g} rad"
    return ""


def as_robot_gait(gait) -> RobotGait:
    """Any gait as the engines walk it: :meth:`RobotGait.robot_gait` (a three-link
    :class:`~walker_mj.gait.gaitfile.Gait` read as one by its own :meth:`~walker_mj.gait.gaitfile.Gait.robot_gait`)."""
    return gait.robot_gait()


def orbit_reference(gait) -> OrbitReference | None:
    """The designed orbit a walk of ``gait`` is judged against (:meth:`RobotGait.orbit_reference`; a three-link
    file's, :meth:`~walker_mj.gait.gaitfile.Gait.orbit_reference`)."""
    return gait.orbit_reference()
