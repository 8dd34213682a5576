"""What a sweep's case does to a walk: a push on the torso, noise on the measured state, a scaled plant.

The module docstring of :mod:`walker_mj.robust.sweeps` states each perturbation; :func:`case_hooks` gives the loop's
``hook`` and ``measure`` of a case, :func:`perturbed_robot` its plant.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from walker_mj.exceptions import SimulationError, WalkerError
from walker_mj.gait.robot_gait import check_walkable
from walker_mj.robot.description import RobotDescription

PUSH_AT = ("top", "com")
"""Where a push acts on the torso: ``top`` (the default), the point ``torso.length`` above the hip along the torso
(the seed's walker's torso point mass, RABBIT's head end); ``com``, the torso's centre of mass."""


def push_offset(robot: RobotDescription, at: str = "top") -> float | None:
    """The distance [m] from the hip along the torso of the point a push ``at`` acts on (None: the torso's centre of
    mass, where ``data.xfrc_applied`` acts unmoved)."""
    if at not in PUSH_AT:
        raise SimulationError(f"push: 'at' must be one of {', '.join(PUSH_AT)}, got {at!r}")
    return float(robot.torso.length) if at == "top" else None


class TorsoPush:
    """Per-control-period hook applying one horizontal impulse [N s] on the body ``body`` (by name), at the point
    ``offset`` [m] along the body's z axis from its frame's origin (the torso's: from the hip; None: its centre of
    mass).

    The impulse is the constant force ``impulse / control_dt`` through ``data.xfrc_applied`` (with its moment about
    the body's centre of mass) during the one control period of step ``step`` in which the gait phase first reaches
    ``phase`` (see the module docstring)."""

    def __init__(self, body: str, step: int, phase: float, impulse: float, offset: float | None = None) -> None:
        self.body, self.step, self.phase, self.impulse = str(body), int(step), float(phase), float(impulse)
        self.offset = None if offset is None else float(offset)
        self.state = 0  # 0 waiting, 1 force on during this period, 2 done
        self.t_applied: float | None = None
        self._id: int | None = None

    def __call__(self, walker, n_done: int, s: float) -> None:
        d = walker.data
        if self.state == 1:
            d.xfrc_applied[self._id, :] = 0.0
            self.state = 2
        elif self.state == 0 and n_done == self.step and s >= self.phase:
            import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

            self._id = mujoco.mj_name2id(walker.model, mujoco.mjtObj.mjOBJ_BODY, self.body)
            if self._id < 0:
                raise WalkerError(f"push: the robot's MJCF has no body '{self.body}'")
            force = np.array([self.impulse / float(walker.control_dt), 0.0, 0.0])
            d.xfrc_applied[self._id, :3] = force
            if self.offset is not None:
                point = d.xpos[self._id] + d.xmat[self._id].reshape(3, 3) @ np.array([0.0, 0.0, self.offset])
                d.xfrc_applied[self._id, 3:] = np.cross(point - d.xipos[self._id], force)
            self.t_applied = float(d.time)
            self.state = 1


class StateNoise:
    """Measurement model: the true (q, dq) plus seeded white Gaussian noise, ``sigma_q`` [rad] on the n angles and
    ``sigma_dq`` [rad/s] on the n rates (one draw of 2n normals per control period)."""

    def __init__(self, sigma_q: float, sigma_dq: float, seed: int) -> None:
        self.sq, self.sdq = float(sigma_q), float(sigma_dq)
        self.rng = np.random.default_rng(int(seed))

    def __call__(self, *state):
        n = len(state) // 2
        e = self.rng.standard_normal(2 * n)
        scale = np.r_[np.full(n, self.sq), np.full(n, self.sdq)]
        return tuple((np.asarray(state, float) + scale * e).tolist())


LINK_FIELDS = {"torso": ("mass", "com", "inertia"), "leg": ("mass", "length", "inertia")}
"""The description's fields a mismatch scales, per link (a length scales the link's centre-of-mass offset too: the
same mass distribution, stretched); the torso's length is drawn only."""


def plant_fields(robot: RobotDescription) -> tuple[str, ...]:
    """The mismatch fields of a description: ``torso.mass`` .. ``leg[i].inertia`` (:data:`LINK_FIELDS`), those that
    are not zero (a scale of a zero does nothing)."""
    fields = [f"torso.{f}" for f in LINK_FIELDS["torso"] if getattr(robot.torso, f)]
    for i, link in enumerate(robot.leg):
        fields += [f"leg[{i}].{f}" for f in LINK_FIELDS["leg"] if getattr(link, f)]
    return tuple(fields)


def perturbed_robot(robot: RobotDescription, scales: dict | None) -> RobotDescription:
    """``robot`` with some fields of :func:`plant_fields` multiplied by ``scales`` (both legs alike).

    Raises:
        SimulationError: a field that is not one of :func:`plant_fields`.
    """
    links = {"torso": robot.torso} | {f"leg[{i}]": link for i, link in enumerate(robot.leg)}
    for key, s in (scales or {}).items():
        if key not in plant_fields(robot):
            raise SimulationError(f"unknown plant parameter '{key}' (choose from {', '.join(plant_fields(robot))})")
        part, field = key.split(".")
        link = links[part]
        change = {field: getattr(link, field) * float(s)} | ({"com": link.com * float(s)} if field == "length" else {})
        links[part] = dataclasses.replace(link, **change)
    out = dataclasses.replace(robot, torso=links.pop("torso"), leg=tuple(links.values()))
    check_walkable(out)
    return out


def case_hooks(case: dict, robot: RobotDescription | None) -> dict:
    """The loop's ``hook`` (a push on ``robot``'s torso, :func:`push_offset`) and ``measure`` (noise) of a case,
    those it has."""
    hooks: dict[str, Any] = {}
    push = case.get("push")
    if push:
        offset = push_offset(robot, push.get("at", "top"))
        hooks["hook"] = TorsoPush(robot.torso.name, push["step"], push["phase"], push["impulse"], offset)
    noise = case.get("noise")
    if noise and (noise.get("sigma_q", 0.0) > 0 or noise.get("sigma_dq", 0.0) > 0):
        hooks["measure"] = StateNoise(noise.get("sigma_q", 0.0), noise.get("sigma_dq", 0.0), noise["seed"])
    return hooks
