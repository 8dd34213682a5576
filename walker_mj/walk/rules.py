"""The walking loop's rules, one set for every contact engine: :class:`WalkOptions` (arming,
scuffs, the impact's end, falls, the orbit rule's fields).  What a status means, the designed
orbit and the judgement of a walk are engine-neutral and live in :mod:`walker_mj.walk.outcome`.
"""

from __future__ import annotations

import dataclasses
import math

from walker_mj.exceptions import SimulationError
from walker_mj.gait.orbit_reference import real
from walker_mj.walk.outcome import IMPACT_TORQUES, OrbitRule
from walker_mj.walk.outcome import OrbitReference  # noqa: F401  (re-export)


@dataclasses.dataclass
class WalkOptions:
    """The walking loop's rules, one set for every contact engine (the engine's own settings
    are elsewhere: :class:`~walker_mj.sim.mujoco_settings.MujocoSettings`, ``DrakeContact``).

    Attributes:
        impact_end: The impact ends once the new foot's normal velocity is below this
            fraction of its approach speed while it is on the floor [-].
        impact_max: Longest impact [s]; the switch happens then anyway (recorded).  A loss of
            the new stance foot's contact within this time after the switch is a bounce.
        impact_torque: Torque between first contact and the switch: "zero", "hold" or "old".
        release_at_contact: Switch the old stance foot's floor collision off at the swing
            foot's first contact (the ideal impact's assumption: it leaves without an
            impulse); False keeps it until the stance switch.
        t_max_step: Longest step before the run stops with ``no_impact`` [s].
        fall_height: The run ``fell`` when the hip is below this fraction of r.
        torso_limit: The run ``fell`` when |torso angle from upright| exceeds this [rad].
        scuff_depth: The run is ``scuffed`` when the unarmed swing foot's lowest point is
            more than this below the stance foot's own (the floor as the loaded stance
            foot has pressed it, so a soft floor's sinking is not a scuff) [m], or when it is
            below that level by more than ``walk.plant.LIFT`` (10 um) once it reaches the guard
            (a ground strike: the ideal engine's rule; its collision would switch on inside the
            floor) (None: both off).
        fine_zone: Armed swing foot height below which physics steps are taken one by one [m].
        impulse_window: Time from first contact over which the touchdown foot's contact
            force is integrated into the recorded impulse [s].
        orbit_tail, orbit_spread, orbit_period, orbit_dq1, slip_limit, airborne_limit: The
            rule that judges a walk of every step, in every engine (:class:`~walker_mj.walk.outcome.OrbitRule`):
            past ``slip_limit`` the walk is ``slipping``, past ``airborne_limit`` ``bouncing``; the period spread
            is allowed at least one of the plant's timesteps (its periods are whole timesteps).
        record_traj: Keep the sampled trajectory (one sample per control period, at its start:
            :meth:`~walker_mj.walk.layout.PlanarLayout.trajectory`).
    """

    impact_end: float = 0.05
    impact_max: float = 0.05
    impact_torque: str = "zero"
    release_at_contact: bool = True
    t_max_step: float = 2.0
    fall_height: float = 0.5
    torso_limit: float = 0.5 * math.pi
    scuff_depth: float | None = 5e-3
    fine_zone: float = 0.02
    impulse_window: float = 0.01
    orbit_tail: int = OrbitRule.orbit_tail
    orbit_spread: float = OrbitRule.orbit_spread
    orbit_period: float = OrbitRule.orbit_period
    orbit_dq1: float = OrbitRule.orbit_dq1
    slip_limit: float = OrbitRule.slip_limit
    airborne_limit: float = OrbitRule.airborne_limit
    record_traj: bool = True

    def validate(self) -> None:
        """Raise :class:`SimulationError` naming the first bad field (every ``float`` field must be > 0)."""
        positive = [f.name for f in dataclasses.fields(self) if f.type == "float" and f.name != "impulse_window"]
        rules = [(name, "positive", lambda v: real(v) and v > 0) for name in positive]
        rules += [
            ("impulse_window", ">= 0", lambda v: real(v) and v >= 0),
            ("scuff_depth", "positive or None", lambda v: v is None or (real(v) and v > 0)),
        ]
        for name, what, ok in rules:
            if not ok(getattr(self, name)):
                raise SimulationError(f"option '{name}' must be {what}, got {getattr(self, name)!r}")
        if isinstance(self.orbit_tail, bool) or not isinstance(self.orbit_tail, int) or self.orbit_tail < 1:
            raise SimulationError(f"option 'orbit_tail' must be a positive integer, got {self.orbit_tail!r}")
        if self.impact_torque not in IMPACT_TORQUES:
            raise SimulationError(
                f"option 'impact_torque' must be one of {', '.join(IMPACT_TORQUES)}, got {self.impact_torque!r}"
            )
