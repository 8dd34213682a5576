"""The compliant-contact reference engine: MuJoCo's documented soft-contact law on the analytic model.

A :class:`~walker_mj.walk.plant.ContactPlant` of the one walking loop, so the walk follows the loop's
own policies (the old stance foot released at first contact, the impact torque, arming, the stance
switch) and the soft contact stays on under the controller through the stance.  Its state is MuJoCo's
``(qpos, qvel)``; its dynamics are the analytic model's (the described robot's
:class:`~walker_mj.model.planar.PlanarModel`) mapped to those coordinates: with ``qpos = f(qe)`` of the
extended coordinates ``qe = (q, x_st, z_st)`` and ``J = df/dqe``, ``M = J^-T De J^-1`` and
``bias = J^-T He - M (dJ/dt) dqe``.  The feet are MuJoCo's spheres of radius rho; each contact's force
is :func:`walker_mj.sim.compliant_law.solve` (no MuJoCo solver is called).

From MuJoCo's compiled model it reads inputs only: the contact's solref (after ``refsafe``), solimp and
friction as MuJoCo combines them, the cone, impratio, noslip, the timestep and control period, the foot
radius and the foot bodies' ``body_invweight0`` (the regulariser's diagonal approximation at qpos0).

Two modes: ``discrete`` -- MuJoCo's semi-implicit Euler at MuJoCo's timestep (the contact evaluated at
each step's start state, as MuJoCo's Euler and implicit integrators do; classical RK4 at the timestep
under MuJoCo's ``rk4``), so the timestep's part is predicted too; continuous -- classical RK4 on a
fine step sized from the contact's fastest rate (at most ``RATE_STEP`` over it: ``fine_steps`` per timestep
in the ticks that watch for the first contact, and a control period whose feet are settled spanned by
``rk4_steps(substeps)`` equal steps, fewer than a timestep each where the contact is slow), the timestep's part removed; its feet report the force of the last RK4 stage (at the step's end state, to first order), so
a foot that entered the floor in a step is touching after it.
"""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np

from walker_mj.exceptions import WalkerError
from walker_mj.model.floating import floating_bias, floating_jacobian
from walker_mj.sim import compiled, compliant_law, compliant_ticks
from walker_mj.sim.compliant_law import ContactLaw
from walker_mj.sim.contact import LIFT
from walker_mj.walk import plant as plant_api
from walker_mj.walk.layout import PlanarLayout

RATE_STEP = 0.2
"""The continuous mode's RK4 step times the contact's fastest rate, at most, per timestep (``fine_steps``)."""
SPAN_RATE_STEP = 0.1
"""The same over a spanned control period (:meth:`CompliantPlant.rk4_steps`): at 0.2 RABBIT's 10 ms walk moves
0.2 % (its fifth step's period 1.0 % from MuJoCo's, at 0.1 0.78 % as stepping each timestep)."""
SETTLED_SPEED = 0.01
"""[m/s] A foot in the floor moving along its normal slower than this is settled: the continuous mode then spans a
control period with :meth:`CompliantPlant.rk4_steps` steps (an impact's compression is 0.1-1 m/s)."""


_kernel_module = None
_WHY = ""


def kernel():
    """The compiled physics steps (:mod:`walker_mj.sim.compliant_kernel`), or None: numba missing or
    ``WALKER_MJ_NO_JIT`` set (the plant then runs the numpy path, the same records to rounding, slower)."""
    global _kernel_module, _WHY
    if os.environ.get("WALKER_MJ_NO_JIT"):
        return None
    if _kernel_module is None and not _WHY:
        _kernel_module, _WHY = compiled.load("compliant_kernel")
    return _kernel_module


class PlanarDynamics:
    """M(qpos) and bias(qpos, qvel) of a described robot from :class:`PlanarModel`'s extended model."""

    def __init__(self, layout: PlanarLayout) -> None:
        self.layout, self.model = layout, layout.model
        self.N, self.L = layout.N, layout.leg_length

    def mass_bias(self, x, v) -> tuple[np.ndarray, np.ndarray]:
        q, dq = self.layout.state(x, v, 0)
        J = floating_jacobian(self.model, q, 0)
        return _to_qpos(self.model.De(q), self.model.He(q, dq), J, floating_bias(self.model, q, dq))

    def closed_form(self) -> tuple:
        """The compiled kernel's model arrays and (g, total mass) on MuJoCo's joint angles qpos[2:] (leg 0 in
        stance): with q = Ainv qpos[2:] + c0 the angles phi = W q = (W Ainv) qpos[2:] + W c0, D_rot on qpos[2:]
        Ainv^T D_rot Ainv."""
        m, lay = self.model, self.layout
        rows = np.r_[0, 1 + np.asarray(lay.rows[0])]
        Ainv = lay.Ainv[:, np.argsort(rows)]  # on qpos[2:] in its own order
        c0 = lay.Ainv @ lay.offset
        return (m.W @ Ainv, m._P, m._p, Ainv.T @ m._Drot @ Ainv, m.coef["hip"], m.W @ c0), (m.g, m.m_total)


def _to_qpos(De, He, J, jdot) -> tuple[np.ndarray, np.ndarray]:
    """(M, bias) in qpos = f(qe): De = J^T M J, He = J^T (M jdot + bias)."""
    Jinv = np.linalg.inv(J)
    M = Jinv.T @ De @ Jinv
    return M, Jinv.T @ He - M @ jdot


class Legs:
    """The foot spheres' centres in MuJoCo's coordinates: each leg's links from the hip, the last one
    to its sphere's centre (``centre`` lengths [m]), angles cumulative from the torso's pitch."""

    def __init__(self, centre: list, N: int, L: float, rho: float) -> None:
        self.centre, self.N, self.L, self.rho = [float(a) for a in centre], N, L, rho

    def sphere(self, x, leg: int) -> tuple[float, float, np.ndarray, np.ndarray, float]:
        """(x_c, z_c, d(x_c)/dqpos, d(z_c)/dqpos, foot link angle) of ``leg``'s sphere centre."""
        nv = len(x)
        jx, jz, dphi = np.zeros(nv), np.zeros(nv), np.zeros(nv)
        jx[0], jz[1], dphi[2] = 1.0, 1.0, 1.0
        cx, cz, phi = float(x[0]), float(x[1]) + self.L, float(x[2])
        for j, a in enumerate(self.centre):
            phi += float(x[3 + leg * self.N + j])
            dphi[3 + leg * self.N + j] = 1.0
            sp, cp = math.sin(phi), math.cos(phi)
            cx, cz = cx + a * sp, cz - a * cp
            jx += a * cp * dphi
            jz += a * sp * dphi
        return cx, cz, jx, jz, phi

    def point(self, x, leg: int) -> tuple[float, float, float]:
        """(x_c, z_c, foot link angle) of :meth:`sphere` without its Jacobians (the feet's queries)."""
        cx, cz, phi = float(x[0]), float(x[1]) + self.L, float(x[2])
        for j, a in enumerate(self.centre):
            phi += float(x[3 + leg * self.N + j])
            cx, cz = cx + a * math.sin(phi), cz - a * math.cos(phi)
        return cx, cz, phi

    def phi_row(self, nv: int, leg: int) -> np.ndarray:
        """d(foot link angle)/dqpos."""
        row = np.zeros(nv)
        row[2] = 1.0
        row[3 + leg * self.N : 3 + (leg + 1) * self.N] = 1.0
        return row


class CompliantFeet(plant_api.Feet):
    """The compliant plant's contact queries: forces of its last evaluation (as MuJoCo's sensors after a step)."""

    def __init__(self, p: CompliantPlant) -> None:
        self.p = p

    @property
    def time(self) -> float:
        return self.p.t

    def normal_force(self, leg: int) -> float:
        return float(self.p.forces[leg, 1])

    def off_floor(self, leg: int) -> bool:
        return self.normal_force(leg) <= 0.0 and self.bottom(leg) > LIFT

    def force(self, leg: int):
        return self.p.forces[leg].copy()

    def rolling_x(self, leg: int) -> float:
        cx, _, phi = self.p.legs.point(self.p.x, leg)
        return cx + self.p.legs.rho * phi

    def bottom(self, leg: int) -> float:
        return self.p.legs.point(self.p.x, leg)[1] - self.p.legs.rho

    def normal_velocity(self, leg: int) -> float:
        return self.p.layout.foot_normal_velocity(self.p.x, self.p.v, leg)

    def enable(self, leg: int, on: bool) -> None:
        self.p.on[leg] = bool(on)


@dataclasses.dataclass(frozen=True)
class MujocoInputs:
    """What the compliant plant reads from MuJoCo's compiled model (see :func:`from_walker`).

    Attributes:
        law: The contact (:class:`~walker_mj.sim.compliant_law.ContactLaw`).
        tran: The foot bodies' translational ``body_invweight0`` (legs 0, 1).
        dt: MuJoCo's timestep [s]; substeps: physics steps per control period.
        torque_limit: The motors' force range [N m] (None: unlimited).
        rk4: MuJoCo's integrator is ``rk4`` (the discretised mode then takes RK4 steps).
        record: The same, JSON-ready, for ``info``.
    """

    law: ContactLaw
    tran: tuple
    dt: float
    substeps: int
    torque_limit: float | None = None
    rk4: bool = False
    record: dict = dataclasses.field(default_factory=dict)


class CompliantPlant(plant_api.ContactPlant):
    """The analytic walker on MuJoCo's documented soft contact (see the module docstring).

    Args:
        dynamics: :class:`PlanarDynamics`; legs: the spheres (:class:`Legs`).
        layout: The loop's layout; inputs: :class:`MujocoInputs`.
        discrete: MuJoCo's integrator at ``dt`` (else RK4 with ``fine_steps`` steps per ``dt``).
    """

    engine, label = "compliant", "compliant theory"
    failures = (FloatingPointError,)

    def __init__(self, dynamics, legs, layout, inputs: MujocoInputs, discrete: bool, use_kernel: bool = True) -> None:
        super().__init__(None, CompliantFeet(self), layout.leg_length, legs.rho, inputs.dt, inputs.substeps, layout)
        self.walker = self
        self.dyn, self.legs, self.law = dynamics, legs, inputs.law
        self.tran, self.torque_limit, self.inputs = inputs.tran, inputs.torque_limit, dict(inputs.record)
        self.discrete = bool(discrete)
        rate = compliant_law.max_rate(self.law)
        self.fine_steps = 1 if discrete else max(1, math.ceil(self.dt * rate / RATE_STEP))
        # RK4 steps per second of a spanned control period, at least (0: never spanned, MuJoCo's own steps)
        self.span_rate = 0.0 if discrete else rate / SPAN_RATE_STEP
        self.euler = self.discrete and not inputs.rk4  # MuJoCo's rk4 integrator: classical RK4 at its timestep
        if discrete:
            self.engine = "compliant_discrete"
        nv = layout.nq
        self.x, self.v, self.t = np.zeros(nv), np.zeros(nv), 0.0
        self.qfrc = np.zeros(nv)
        self.on = [True, False]
        self.forces = np.zeros((2, 2))  # per leg: world (x, z) floor force of the last evaluation
        self.warm: dict = {}  # the contact solver's last active sets (reset with the walk)
        self.kernel = kernel() if use_kernel else None
        if self.kernel is not None:
            self._pack()

    def _pack(self) -> None:
        """The compiled kernel's arrays (:mod:`walker_mj.sim.compliant_kernel`)."""
        k, law = self.kernel, self.law
        arrays, (g, mass) = self.dyn.closed_form()
        self.geo = tuple(np.ascontiguousarray(a, dtype=float) for a in arrays) + (np.array(self.legs.centre),)
        sc = np.zeros(k.S_SIZE)
        sc[[k.S_G, k.S_MASS, k.S_L, k.S_RHO, k.S_MU, k.S_IMPRATIO, k.S_NOSLIP, k.S_ELLIPTIC]] = (
            g,
            mass,
            self.legs.L,
            self.legs.rho,
            law.friction,
            law.impratio,
            law.noslip,
            1.0 if law.cone == "elliptic" else 0.0,
        )
        sc[k.S_SOLREF : k.S_SOLREF + 2], sc[k.S_SOLIMP : k.S_SOLIMP + 5] = law.solref, law.solimp
        sc[k.S_TRAN : k.S_TRAN + 2] = self.tran
        sc[[k.S_DT, k.S_FINE, k.S_EULER, k.S_RATE]] = (
            self.dt,
            self.fine_steps,
            1.0 if self.euler else 0.0,
            self.span_rate,
        )
        sc[k.S_QUIET] = SETTLED_SPEED
        self.sc = sc
        self.warm_sets = np.zeros((7, 6), dtype=np.bool_)  # the edge problem's last active set per size
        self.on_flags = np.zeros(2, dtype=np.bool_)
        self.tbuf = np.zeros(1)
        self.ws = k.workspace(len(self.x), self.geo)

    def start(self, q0, dq0) -> None:
        x, v = self.layout.resting_state(q0, dq0)
        self.x, self.v, self.t = np.array(x, dtype=float), np.array(v, dtype=float), 0.0
        self.on = [True, False]
        self.forces = np.zeros((2, 2))
        self.warm = {}
        self.qfrc[:] = 0.0
        if self.kernel is not None:
            self.warm_sets[:] = False

    def qpos(self) -> list:
        return self.x.tolist()

    def qvel(self) -> list:
        return self.v.tolist()

    def set_motors(self, *tau: float) -> None:
        t = np.asarray(tau, dtype=float)
        if self.torque_limit is not None:
            t = np.clip(t, -self.torque_limit, self.torque_limit)
        self.qfrc[3:] = t

    def accel(self, x, v) -> tuple[np.ndarray, np.ndarray]:
        """(qacc, per-leg world floor force (2, 2)) at state (x, v)."""
        M, bias = self.dyn.mass_bias(x, v)
        Minv = np.linalg.inv(M)
        a_u = Minv @ (self.qfrc - bias)
        forces, contacts, legs = np.zeros((2, 2)), [], []
        for leg in (0, 1):
            if not self.on[leg]:
                continue
            _, cz, jx, jz, _ = self.legs.sphere(x, leg)
            dist = cz - self.legs.rho
            if dist >= 0.0:
                continue
            jt = jx + (self.legs.rho + 0.5 * dist) * self.legs.phi_row(len(x), leg)
            contacts.append((jz, jt, dist, float(jz @ v), float(jt @ v), self.tran[leg]))
            legs.append(leg)
        if not contacts:
            return a_u, forces
        f, J = compliant_law.solve(self.law, contacts, Minv, a_u, self.warm)
        for i, leg in enumerate(legs):
            forces[leg] = (f[i, 1], f[i, 0])
        return a_u + Minv @ (J.T @ f.reshape(-1)), forces

    def _advance(self, n: int) -> None:
        """``n`` physics steps on the compiled kernel (the numpy path's :meth:`_one`, to rounding)."""
        k = self.kernel
        self.on_flags[:] = self.on
        self.tbuf[0] = self.t
        code, _ = k.advance(
            self.x,
            self.v,
            self.tbuf,
            self.qfrc,
            self.on_flags,
            n,
            self.geo,
            self.sc,
            self.warm_sets,
            self.forces,
            self.ws,
        )
        self.t = float(self.tbuf[0])
        if code == k.NO_LCP:
            raise FloatingPointError("compliant contact: the complementarity problem did not converge")
        if code == k.NOT_FINITE:
            raise FloatingPointError("non-finite state in the compliant engine")

    def rk4_steps(self, n: int) -> int:
        """The continuous mode's RK4 steps over ``n`` timesteps: ``fine_steps`` for one, else each at most
        ``SPAN_RATE_STEP`` over the contact's fastest rate (:func:`~walker_mj.sim.compliant_law.max_rate`)."""
        return self.fine_steps if n == 1 else max(1, math.ceil(n * self.dt * self.span_rate))

    def settled(self) -> bool:
        """No enabled foot in the floor moves along its normal faster than :data:`SETTLED_SPEED`."""
        for leg in (0, 1):
            if self.on[leg]:
                _, cz, _, jz, _ = self.legs.sphere(self.x, leg)
                if cz - self.legs.rho < 0.0 and abs(float(jz @ self.v)) > SETTLED_SPEED:
                    return False
        return True

    def _one(self, n: int = 1) -> None:
        """One timestep (semi-implicit Euler), or ``n`` spanned by RK4 (the continuous mode)."""
        if self.kernel is not None:
            self._advance(n)
            return
        h = self.dt
        if self.euler:
            a, self.forces = self.accel(self.x, self.v)
            self.v = self.v + h * a
            self.x = self.x + h * self.v
        else:
            fine = self.rk4_steps(n)
            h = n * h / fine
            for _ in range(fine):
                x, v = self.x, self.v
                k1, _ = self.accel(x, v)
                k2, _ = self.accel(x + 0.5 * h * v, v + 0.5 * h * k1)
                v2 = v + 0.5 * h * k1
                k3, _ = self.accel(x + 0.5 * h * v2, v + 0.5 * h * k2)
                v3 = v + 0.5 * h * k2
                k4, self.forces = self.accel(x + h * v3, v + h * k3)  # the last stage: near the step's end
                v4 = v + h * k3
                self.x = x + h / 6.0 * (v + 2 * v2 + 2 * v3 + v4)
                self.v = v + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        for _ in range(1 if self.euler else n):
            self.t += self.dt
        if not (np.all(np.isfinite(self.x)) and np.all(np.isfinite(self.v))):
            raise FloatingPointError("non-finite state in the compliant engine")

    def step(self, n: int = 1) -> None:
        if self.kernel is not None:
            self._advance(n)
        elif self.span_rate > 0.0 and self.settled():
            self._one(n)
        else:
            for _ in range(n):
                self._one()

    def step_watching(self, new_leg: int, old_leg: int, release: bool):
        before = (self.t, self.x.tolist(), self.v.tolist())
        saved = (self.x.copy(), self.v.copy(), self.t, self.forces.copy())
        self._one()
        touched = self.forces[new_leg, 1] > 0.0 or (not self.euler and self.feet.bottom(new_leg) < 0.0)
        if not touched:
            return None
        if release:
            self.x, self.v, self.t, self.forces = saved
            self.on[old_leg] = False
            self._one()
        return before

    def friction(self) -> float | None:
        return self.law.friction

    def accelerator(self, walk):
        return compliant_ticks.accelerator(walk)

    def info(self) -> dict:
        if self.discrete:
            mode = "discrete (" + ("semi-implicit Euler" if self.euler else "RK4") + " at the timestep)"
        else:
            mode = (
                f"continuous (RK4: {self.rk4_steps(self.substeps)} per control period, "
                f"{self.fine_steps} per timestep in the fine ticks)"
            )
        physics = "compiled (numba)" if self.kernel is not None else "numpy"
        return {"compliant": {"mode": mode, "physics_steps": physics, **self.inputs}}


def contact_law(walker) -> ContactLaw:
    """The foot-floor contact as a compiled MuJoCo walker uses it (after priority, mixing and ``refsafe``)."""
    st, eff = walker.settings, walker.effective["contact"]
    solref = (eff["timeconst"], eff["solref"][1]) if eff.get("timeconst") is not None else tuple(eff["solref"])
    return ContactLaw(
        solref=tuple(float(v) for v in solref),
        solimp=tuple(float(v) for v in eff["solimp"]),
        friction=float(eff["friction"]),
        cone=st.cone,
        impratio=float(st.impratio),
        noslip=int(st.noslip_iterations),
    )


def robot_of(walker, rho: float) -> tuple:
    """(dynamics, legs, layout) of a compiled walker's robot (a described robot's
    :class:`~walker_mj.sim.mujoco_robot.RobotWalker`)."""
    layout = walker.layout
    _check_point_feet(layout.model.rho)
    return PlanarDynamics(layout), Legs(layout.centre, layout.N, layout.leg_length, rho), layout


def from_walker(walker, discrete: bool, use_kernel: bool = True) -> CompliantPlant:
    """The compliant plant with the inputs of a compiled MuJoCo walker
    (:class:`~walker_mj.sim.mujoco_robot.RobotWalker`)."""
    m, st = walker.model, walker.settings
    if st.slope_deg != 0.0:
        raise WalkerError("the compliant engine walks on level ground only (slope_deg must be 0)")
    law = contact_law(walker)
    tran = tuple(float(m.body_invweight0[int(m.geom_bodyid[g]), 0]) for g in walker.foot_geom)
    rho = float(walker.foot_radius)
    dyn, legs, layout = robot_of(walker, rho)
    record = {
        "solref": list(law.solref),
        "solimp": list(law.solimp),
        "friction": law.friction,
        "cone": law.cone,
        "impratio": law.impratio,
        "noslip": law.noslip,
        "timestep": float(m.opt.timestep),
        "foot_radius": rho,
        "invweight0": list(tran),
    }
    inputs = MujocoInputs(
        law, tran, float(m.opt.timestep), walker.substeps, st.torque_limit, st.integrator == "rk4", record
    )
    return CompliantPlant(dyn, legs, layout, inputs, discrete, use_kernel)


def _check_point_feet(rho_model: float) -> None:
    if rho_model:
        raise WalkerError("the compliant engine takes point-foot analytic models (the gait's foot radius must be 0)")
