"""The seam between the one walking loop and a contact engine: :class:`ContactPlant`.

An engine adapter gives the loop the planar walker's state in MuJoCo's layout (``qpos =
(x_hip, z_hip - L, torso angle, leg 0's joint angles, leg 1's)`` relative to their parent links,
``qvel`` its rates), the robot's :class:`~walker_mj.walk.layout.PlanarLayout`, per-foot contact queries
(:class:`Feet`), the motors and physics steps; on those queries one impact is followed from its first contact to
its end (:class:`Touchdown`), and the swing foot guarded (:func:`may_arm`, :func:`scuff_depth`).  Everything else
-- arming, scuffs, first contact, release of the old stance foot, the impact's end, the stance switch, records,
statuses and the orbit check -- is the loop's (:mod:`walker_mj.walk.loop`), so every engine is judged by one set of
rules.  To add an engine: subclass :class:`ContactPlant` (about a screen of code for MuJoCo,
:mod:`walker_mj.sim.mujoco_plant`) and register it in :mod:`walker_mj.engines`.
"""

from __future__ import annotations

import abc
import dataclasses
import math

import numpy as np

LIFT = 1e-5
"""A foot is off the floor when its sphere's lowest point is more than this above it [m]: a
stiff contact's force can drop out for a single physics step with the sphere at the
surface to within a micrometre (chatter), which is not flight."""


class Feet(abc.ABC):
    """Contact queries and switches of both feet (legs 0 and 1) of one plant."""

    @property
    @abc.abstractmethod
    def time(self) -> float:
        """The plant's simulated time [s]."""

    @abc.abstractmethod
    def normal_force(self, leg: int) -> float:
        """Normal floor force on the foot [N] (0: no contact)."""

    def touching(self, leg: int) -> bool:
        """Whether the foot is pressed on the floor."""
        return self.normal_force(leg) > 0.0

    def off_floor(self, leg: int) -> bool:
        """Whether the foot is off the floor: no normal force and its lowest point more than :data:`LIFT` above it."""
        return not self.touching(leg) and self.bottom(leg) > LIFT

    @abc.abstractmethod
    def force(self, leg: int):
        """World (x, z) floor force on the foot [N], a numpy array."""

    @abc.abstractmethod
    def rolling_x(self, leg: int) -> float:
        """Rolling-corrected contact point ``x_centre + rho * phi`` [m] (constant while rolling without slip)."""

    @abc.abstractmethod
    def bottom(self, leg: int) -> float:
        """Height of the foot's lowest point above the floor [m] (negative: penetration)."""

    @abc.abstractmethod
    def normal_velocity(self, leg: int) -> float:
        """Vertical velocity of the foot sphere's centre [m/s]."""

    @abc.abstractmethod
    def enable(self, leg: int, on: bool) -> None:
        """Switch the foot's floor collision on or off."""


class ContactPlant(abc.ABC):
    """One engine's walker, as the walking loop sees it.

    Attributes:
        engine: The engine's name in records and reports (``"mujoco"``, ``"drake"``, ...).
        label: Its name in messages (``"MuJoCo"``).
        walker: The engine's own walker object (handed to perturbation hooks).
        feet: The :class:`Feet` queries.
        r, foot_radius: Leg length and foot sphere radius [m].
        layout: The robot's :class:`~walker_mj.walk.layout.PlanarLayout`.
        dt: Physics time step [s]; ``substeps``: physics steps per control period.
        failures: Exception types the engine raises for a failed physics step (a ``diverged`` status).
    """

    engine: str = "?"
    label: str = "?"
    failures: tuple = ()

    def __init__(self, walker, feet: Feet, r: float, foot_radius: float, dt: float, substeps: int, layout) -> None:
        self.walker, self.feet = walker, feet
        self.r, self.foot_radius, self.dt, self.substeps = r, foot_radius, dt, substeps
        self.layout = layout

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.feet.time

    @property
    def control_dt(self) -> float:
        """Control period [s]."""
        return self.substeps * self.dt

    @abc.abstractmethod
    def start(self, q0, dq0) -> None:
        """Reset to the analytic state (q0, dq0), leg 0 in stance, its foot resting on the floor with its collision on
        (leg 1's off)."""

    @abc.abstractmethod
    def qpos(self) -> list:
        """Planar positions (``layout.nq`` floats, see the module docstring)."""

    @abc.abstractmethod
    def qvel(self) -> list:
        """Planar rates (``layout.nq`` floats)."""

    @abc.abstractmethod
    def set_motors(self, *tau: float) -> None:
        """Hold the motor torques [N m] until changed: leg 0's joints, then leg 1's."""

    @abc.abstractmethod
    def step(self, n: int = 1) -> None:
        """Take ``n`` physics steps."""

    @abc.abstractmethod
    def step_watching(self, new_leg: int, old_leg: int, release: bool):
        """One physics step watching for the first floor contact of ``new_leg``'s foot.

        Returns None when the foot did not touch in this step; else ``(t, qpos, qvel)`` of the
        state before the contact step (the pre-impact state), the step taken (with ``release``)
        without ``old_leg``'s floor collision."""

    def accelerator(self, walk):
        """An object whose ``advance()`` runs the walk's quiet control periods faster than the loop's Python
        ticks, with the same records (:mod:`walker_mj.sim.mujoco_ticks`); None: every tick is the loop's."""
        return None

    def warnings(self) -> list[str]:
        """Names of the engine's warnings raised so far (a run with any is ``diverged``)."""
        return []

    def friction(self) -> float | None:
        """The foot-floor friction coefficient in force (for the slip verdict; None: unknown)."""
        return None

    def was_reset(self) -> bool:
        """Whether the engine has reset its state on its own (MuJoCo does on a non-finite acceleration);
        the walk is then ``diverged``, also where the reset leaves the clock where it was."""
        return False

    def info(self) -> dict:
        """What the engine used (JSON-ready), for ``RunResult.info``."""
        return {}


def may_arm(feet: Feet, swing: int) -> bool:
    """Whether a swing foot past the guard may get its floor collision: once above the floor or
    descending (a rising foot under the surface -- the loaded stance foot has sunk into a soft
    floor -- is not switched on inside the floor)."""
    return feet.bottom(swing) > 0.0 or feet.normal_velocity(swing) < 0.0


def scuff_depth(feet: Feet, stance: int) -> float:
    """How far the swing foot's lowest point is below the stance foot's floor level [m]
    (against the stance foot's own sinking: a soft floor lowers the whole robot)."""
    return min(0.0, feet.bottom(stance)) - feet.bottom(1 - stance)


@dataclasses.dataclass
class Touchdown:
    """One impact of a foot, from its first contact (update it after every physics step).

    The impact (its compression phase: the ideal impact is perfectly plastic) ends on the
    contact itself, the first physics step in which the foot is on the floor and either

    * its normal velocity has reached zero (an elastic contact turns round: what follows
      is a rebound, counted as stance time off the floor if the foot leaves), or
    * its normal velocity is below ``end_fraction`` of the approach speed and its normal
      force has come down from the impact peak to at most ``max(settle_force,
      force_fraction * peak)`` (an over-damped contact: the impulse has been delivered
      and only the quasi-static sinking under the robot's weight is left);

    or after ``t_max`` (``timed_out``).

    Attributes:
        leg: The impacting foot.
        t_first: Time of the state before the first contact step [s].
        v_approach: Normal velocity at first contact [m/s] (negative).
        end_fraction: Fraction of |v_approach| below which the normal velocity counts as vanished.
        settle_force: Normal force the foot may still carry at the end [N] (the robot's weight).
        force_fraction: Fraction of the peak normal force the foot may still carry at the end.
        t_max: Longest impact [s]; past it the impact ends with ``timed_out``.
        impulse_window: Time from first contact over which the contact force is integrated [s].
        impulse: Integrated world (x, z) force on the foot [N s].
        bounces: Times the foot lost contact during the impact.
        peak_penetration: Deepest penetration of the sphere [m].
        t_end: Time the impact ended [s] (None while it lasts).
        timed_out: The impact did not end on the contact within ``t_max``.
    """

    leg: int
    t_first: float
    v_approach: float
    end_fraction: float = 0.05
    settle_force: float = 0.0
    force_fraction: float = 0.02
    t_max: float = 0.05
    impulse_window: float = 0.01
    impulse: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))
    bounces: int = 0
    peak_penetration: float = 0.0
    peak_force: float = 0.0
    t_end: float | None = None
    timed_out: bool = False
    _in_contact: bool = True

    @property
    def duration(self) -> float:
        """First contact to the end of the impact [s] (nan while it lasts)."""
        return math.nan if self.t_end is None else self.t_end - self.t_first

    def integrating(self, t: float) -> bool:
        """Whether the impulse window is still open at time ``t`` [s]."""
        return t - self.t_first < self.impulse_window

    def update(self, feet: Feet, dt: float) -> bool:
        """Account for the physics step just taken (length ``dt`` [s]); True the step the impact ends."""
        t = feet.time
        on = feet.touching(self.leg)
        if self.integrating(t - dt):
            self.impulse += feet.force(self.leg) * dt
        if self.t_end is not None:
            return False
        self.peak_penetration = max(self.peak_penetration, -feet.bottom(self.leg))
        if self._in_contact and not on:
            self.bounces += 1
        self._in_contact = on
        f = feet.normal_force(self.leg)
        self.peak_force = max(self.peak_force, f)
        vz = feet.normal_velocity(self.leg)
        limit = max(self.settle_force, self.force_fraction * self.peak_force)
        settled = vz >= -self.end_fraction * abs(self.v_approach) and f <= limit  # the over-damped end
        if on and (vz >= 0.0 or settled):
            self.t_end = t
            return True
        if t - self.t_first >= self.t_max:
            self.t_end, self.timed_out = t, True
            return True
        return False
