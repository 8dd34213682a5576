"""The seam between the one walking loop and a contact engine: :class:`ContactPlant`.

An engine adapter gives the loop the planar walker's state in MuJoCo's layout (``qpos =
(x_hip, z_hip - L, torso angle, leg 0's joint angles, leg 1's)`` relative to their parent links,
``qvel`` its rates), the robot's :class:`~walker_mj.walk.layout.PlanarLayout` (the analytic coordinates,
motors and foot geometry on top of that), per-foot contact queries (:class:`Feet`), the motors,
and physics steps.
Everything else -- arming, scuffs, first contact, release of the old stance foot, the
impact's end, the stance switch, records, statuses and the orbit check -- is the loop's
(:mod:`walker_mj.walk.loop`), so every engine is judged by one set of rules.

To add an engine: subclass :class:`ContactPlant`, implement the abstract methods (about a
screen of code for MuJoCo, :mod:`walker_mj.sim.mujoco_plant`), and register a builder in
:mod:`walker_mj.engines`.
"""

from __future__ import annotations

import abc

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
        """Reset to the analytic state (q0, dq0) (the layout's coordinates), leg 0 in stance with its foot resting on the floor,
        leg 0's floor collision on and leg 1's off."""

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
        ticks, with the same records (see :mod:`walker_mj.sim.mujoco_ticks`); None (the default): every tick is
        the loop's."""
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
