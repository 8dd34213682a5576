"""A robot's layout as the walking loop sees it: from the engine's floating state to the analytic model and back.

Every contact engine gives the loop the planar walker in MJCF coordinates (``qpos = (x_hip,
z_hip - L, torso pitch, leg 0's joints, leg 1's joints)``, L the straight leg's length, the
joints' angles relative to their parent link, counter-clockwise seen from -y; ``qvel`` their
rates).  A :class:`PlanarLayout` is what the loop needs of the robot on top of that: the analytic state
(:meth:`~PlanarLayout.read`), the motor torques from the controller's ``u`` (:meth:`~PlanarLayout.motors`), the
swing foot's guard (:data:`~walker_mj.walk.records.ARM_DISTANCE`), the step length, the foot sphere's rolling
contact point ``x_centre + rho phi``, normal velocity and lowest point, and the seed state written back
(:meth:`~PlanarLayout.resting_state`).

It serves every robot (:class:`~walker_mj.model.planar.PlanarModel`) by the maps of :mod:`walker_mj.model.floating`,
precomputed as matrices; where numba is installed (and the feet are points) its state map, motor map, hip and
swing foot run on the compiled loops of :mod:`walker_mj.control.flat_law`, the arithmetic the compiled MuJoCo
ticks share (:mod:`walker_mj.sim.mujoco_ticks`: their records are the loop's bit for bit).
"""

from __future__ import annotations

import math

import numpy as np

from walker_mj.model.floating import _leg_rows, floating_qpos, floating_qvel
from walker_mj.control import flat_law
from walker_mj.walk.records import ARM_DISTANCE


def resting_foot(q1: float, dq1: float, rho: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """(foot point (x, z) [m], its velocity [m/s]) of a stance foot sphere of radius rho [m] that rests on the
    floor at x = 0 and rolls without slip, at stance angle q1 [rad] and rate dq1 [rad/s].

    The point-foot model places the leg's end point; on a sphere centred rho above it that point sits
    rho (sin q1, 1 - cos q1) from the contact point, and rolling (the contact point's material point at
    rest) moves it at dq1 rho (-(1 - cos q1), sin q1).  The x of the contact point is put at -rho sin q1,
    so the leg's end point is at x = 0.  rho = 0: the pinned point foot.
    """
    c, s = math.cos(q1), math.sin(q1)
    return (0.0, rho * (1.0 - c)), (-rho * (1.0 - c) * dq1, rho * s * dq1)


class PlanarLayout:
    """A planar biped of the family (:class:`~walker_mj.model.planar.PlanarModel`) in its generated MJCF's
    coordinates: the loop's view of the robot (see the module docstring).

    Args:
        model: The analytic model.
        rho: The engine's foot sphere radius [m] (its lowest point at the foot point of a straight shin).

    Attributes:
        n: Analytic coordinates (q has n entries); ``n_u``: controller inputs (n - 1); ``nq``: engine coordinates;
            ``n_motors``: motors.
        leg_length: Hip to foot point with the leg straight, L [m] (the fall height's unit).
    """

    def __init__(self, model, rho: float) -> None:
        self.model = model
        N = model.robot.n_links
        self.N, self.n, self.n_u, self.nq, self.n_motors = N, model.n, model.n - 1, 3 + 2 * N, 2 * N
        self.leg_length = model.robot.leg_length
        self.rho = rho
        lengths = [ln.length for ln in model.robot.leg]
        self.centre = lengths[:-1] + [lengths[-1] - rho]  # to the foot sphere's centre
        self.rows = [_leg_rows(model, s) for s in (0, 1)]
        A = np.vstack([model.W[model.tree.torso], model.T])  # (torso angle, motor angles) = A q + offset
        self.Ainv = np.linalg.inv(A)
        self.offset = np.r_[math.pi, -model.motor_offset]  # (pitch + pi, psi - motor offset) = A q
        self.to_u = model.B_motor[1:]  # u = B_motor[1:] tau
        self.to_tau = np.linalg.inv(self.to_u)
        self.compiled = flat_law.available() and not model.rho
        """Whether the maps run on the compiled loops (the compiled MuJoCo ticks need it)."""
        self.row_table = np.array(self.rows, dtype=np.int64)  # (2, 2N): stance-first order of each stance
        self.hip_coef = np.ascontiguousarray(model.coef["hip"], dtype=float)
        self.swing_coef = np.ascontiguousarray(model.coef["swing_foot"], dtype=float)
        self.W = np.ascontiguousarray(model.W, dtype=float)

    @property
    def traj_columns(self) -> int:
        """Columns of one trajectory sample: t, q, dq, u, stance, foot_x, foot_z, s, qpos."""
        return 1 + 2 * self.n + self.n_u + 4 + self.nq

    def trajectory(self, samples: list) -> dict:
        """The sampled trajectory (one sample per control period) as named arrays; ``samples``: rows, or blocks of
        rows (a compiled tick's, in one array)."""
        n, nu, c = self.n, self.n_u, self.traj_columns
        a = np.concatenate([np.reshape(np.asarray(s, dtype=float), (-1, c)) for s in samples] or [np.empty((0, c))])
        k = 1 + 2 * n + nu
        return {
            "t": a[:, 0],
            "q": a[:, 1 : 1 + n],
            "dq": a[:, 1 + n : 1 + 2 * n],
            "u": a[:, 1 + 2 * n : k],
            "stance": a[:, k].astype(int),
            "foot_x": a[:, k + 1],
            "foot_z": a[:, k + 2],
            "s": a[:, k + 3],
            "qpos": a[:, k + 4 :],
        }

    def state(self, qpos, qvel, stance: int) -> tuple[np.ndarray, np.ndarray]:
        """Analytic (q, dq) arrays of the engine state."""
        x, v = np.asarray(qpos, dtype=float), np.asarray(qvel, dtype=float)
        if self.compiled:
            q, dq = np.empty(self.n), np.empty(self.n)
            flat_law.layout_state(x, v, self.row_table[stance], self.Ainv, self.offset, q, dq)
            return q, dq
        rows = self.rows[stance]  # leg-0-first <-> stance-first is a swap, its own inverse
        q = self.Ainv @ (np.r_[x[2], x[3:][rows]] + self.offset)
        dq = self.Ainv @ np.r_[v[2], v[3:][rows]]
        return q, dq

    def read(self, x, v, stance: int) -> tuple:
        q, dq = self.state(x, v, stance)
        return (*q.tolist(), *dq.tolist(), float(x[0]), float(x[1]), float(x[2]))

    def motors(self, u, stance: int) -> tuple:
        if self.compiled:
            out = np.empty(self.n_motors)
            flat_law.layout_motors(self.to_tau, np.asarray(u, dtype=float), self.row_table[stance], out)
            return tuple(out.tolist())
        tau = self.to_tau @ np.asarray(u, dtype=float)  # stance leg's joints, then the swing leg's
        return tuple(tau[self.rows[stance]].tolist())

    def u_from_stance_motors(self, motors) -> tuple:
        """u from the motor torques, stance leg's joints then the swing leg's [N m]."""
        return tuple((self.to_u @ np.asarray(motors, dtype=float)).tolist())

    def phase(self, controller, s) -> float:
        return controller.phase(s[: self.n])

    def _angles(self, qpos, leg: int) -> list[float]:
        """Absolute angles of ``leg``'s links, hip to foot [rad]."""
        phi, out = float(qpos[2]), []
        for k in range(self.N):
            phi += float(qpos[3 + leg * self.N + k])
            out.append(phi)
        return out

    def _reach(self, qpos, leg: int, lengths) -> tuple[float, float]:
        """(x, z) of a point ``lengths`` down ``leg``'s links, relative to the hip [m]."""
        ph = self._angles(qpos, leg)
        return (sum(a * math.sin(p) for a, p in zip(lengths, ph)), -sum(a * math.cos(p) for a, p in zip(lengths, ph)))

    def _point(self, coef, name: str, q) -> tuple[float, float]:
        if self.compiled:
            return flat_law.point_xz(coef, self.W, np.array(q, dtype=float))
        p = self.model.point(name, np.array(q))
        return float(p[0]), float(p[1])

    def stance_foot(self, s) -> tuple[float, float]:
        hx, hz = self._point(self.hip_coef, "hip", s[: self.n])
        return s[-3] - hx, s[-2] + self.leg_length - hz

    def guard_passed(self, s) -> bool:
        ahead = self._point(self.swing_coef, "swing_foot", s[: self.n])[0]
        if self.model.rho:  # ahead of the rolling contact point (-rho q[0], 0), as the ideal engine's guard
            ahead += self.model.rho * float(s[0])
        return ahead >= ARM_DISTANCE

    def step_length(self, q_minus, qpos, stance: int) -> float:
        return self.rolling_x(qpos, 1 - stance) - self.rolling_x(qpos, stance)

    def foot_angle(self, qpos, leg: int) -> float:
        return self._angles(qpos, leg)[-1]

    def rolling_x(self, qpos, leg: int) -> float:
        return float(qpos[0]) + self._reach(qpos, leg, self.centre)[0] + self.rho * self.foot_angle(qpos, leg)

    def foot_normal_velocity(self, qpos, qvel, leg: int) -> float:
        ph, w = self._angles(qpos, leg), self._angles(qvel, leg)
        return float(qvel[1]) + sum(a * math.sin(p) * dp for a, p, dp in zip(self.centre, ph, w))

    def foot_bottom(self, qpos, leg: int) -> float:
        return float(qpos[1]) + self.leg_length + self._reach(qpos, leg, self.centre)[1] - self.rho

    def resting_state(self, q, dq) -> tuple[np.ndarray, np.ndarray]:
        """(qpos, qvel) of (q, dq) on leg 0, its foot sphere resting on the floor at x = 0 and rolling.

        An arc-footed model's points already roll (:mod:`walker_mj.model.planar`: its frame's origin is the contact
        point at q[0] = 0 and stays put while the arc rolls), so its frame sits at (rho q[0], 0), at rest; a
        point-footed model's frame is the engine sphere's end point (:func:`resting_foot`)."""
        if self.model.rho:
            foot, foot_vel = (self.model.rho * float(q[0]), 0.0), (0.0, 0.0)
        else:
            foot, foot_vel = resting_foot(float(q[0]), float(dq[0]), self.rho)
        return (floating_qpos(self.model, q, foot, stance=0), floating_qvel(self.model, q, dq, foot_vel, stance=0))
