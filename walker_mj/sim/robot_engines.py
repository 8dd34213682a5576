"""A described robot's gait (:class:`~walker_mj.gait.robot_gait.RobotGait`) in each engine.

The registry's runners (:mod:`walker_mj.engines`) hand a described robot's gait here: MuJoCo
and Drake walk it through the one walking loop (:func:`walker_mj.walk.loop.walk`) on the
robot's generated MJCF, judged against the zero dynamics' orbit by the same rules as the
three-link walker; the ideal engine is :func:`~walker_mj.sim.planar_ideal.simulate_planar`,
one step at a time, its verdict mapped onto the shared statuses and records; a walk on the designed
orbit gets its trajectory from the orbit (:func:`orbit_trajectory`, for the video's ghost).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import cumulative_trapezoid

from walker_mj.exceptions import WalkerError
from walker_mj.sim.mujoco_plant import MujocoPlant
from walker_mj.sim.mujoco_robot import RobotWalker
from walker_mj.control.planar import PlanarHZDController
from walker_mj.sim.outcome import OrbitRule, Saturation, conclude
from walker_mj.sim.planar_ideal import simulate_planar
from walker_mj.sim.records import RunResult, StepRecord
from walker_mj.util.limits import check_mujoco_work
from walker_mj.walk.loop import check_steps, walk
from walker_mj.walk.rules import WalkOptions

IDEAL_STATUS = {
    "no touchdown": "no_impact",
    "early touchdown": "scuffed",
    "impulse outside the friction cone": "lost_contact",
}
"""The robot-generic ideal engine's verdicts as the shared statuses (:data:`walker_mj.sim.outcome.STATUSES`)."""


def run_ideal(gait, steps: int, ctrl, progress=None, start=None) -> RunResult:
    """Walk ``steps`` steps of the ideal hybrid model under ``ctrl`` on the gait's model: the gait's HZD law, unlimited
    (:class:`~walker_mj.control.planar.PlanarHZDController`: the compiled phase at its gains; the controller's own law,
    on solve_ivp, in a step whose impact-aware correction is armed: ``on_impact`` at each step), or any controller of
    the robot's coordinates (the CLF-QP with its motor box: integrated by solve_ivp, its bound's ticks a ``saturated``
    status); the robot :func:`~walker_mj.gait.robot_gait.robot_gait` checked to be the one given (or recomputed for
    it); the impact's friction cone is the gait's design ``mu``; ``start``: a state (q0, dq0) off the designed one
    (then no orbit is judged)."""
    hzd, model = gait.hzd, gait.model()
    plain = isinstance(ctrl, PlanarHZDController)
    if plain and ctrl.torque_limit is not None:
        raise WalkerError(
            "controller: the ideal engine of a described robot runs its HZD law unlimited (clf-qp: a box)"
        )
    saturation = Saturation(ctrl)
    q, dq = gait.post_impact_state() if start is None else (np.asarray(start[0], float), np.asarray(start[1], float))
    records, t, status, message = [], 0.0, "ok", ""
    fall = path_fall(gait, WalkOptions())
    for k in range(0 if fall else check_steps(steps)):
        ctrl.on_impact(q, dq)  # each step starts from a post-impact state, as in the walking loop
        # the HZD law's compiled phase; while its impact-aware correction is armed, the controller's law (solve_ivp)
        law = None if plain and ctrl.correction is None else ctrl
        w = simulate_planar(hzd, q, dq, steps=1, kp=ctrl.kp, kd=ctrl.kd, mu=gait.mu, controller=law)
        saturation.step_done()
        if w.status != "ok":
            status, message = IDEAL_STATUS.get(w.status, "diverged"), f"step {k}: {w.status}"
            break
        qm, dqm, period = w.q_minus[0], w.dq_minus[0], w.periods[0]
        t += period
        records.append(
            StepRecord(
                index=k,
                t_touchdown=t,
                period=period,
                step_length=float(model.step_advance(qm)),
                dq1_minus=float(dqm[0]),
                q_minus=qm.tolist(),
                dq_minus=dqm.tolist(),
                peak_torque=w.peak_torque,
                peak_normal_force=0.0,
            )
        )
        if progress is not None:
            progress(f"step {k}: t={t:.3f} s period {period:.4f} s dq1- {dqm[0]:.4f} rad/s")
        q, dq, _ = model.impact(qm, dqm)
    if fall:
        status, message = "fell", fall
    reference = gait.reference() if start is None else None
    status, message, info = conclude(status, message, records, reference, OrbitRule(), saturation)
    return RunResult(
        engine="ideal",
        status=status,
        message=message,
        steps=records,
        traj=orbit_trajectory(gait, records) if status == "ok" and start is None else {},
        info={**gait.identity(), "gait": gait.name, "kp": ctrl.kp, "kd": ctrl.kd, **info},
    )


def _orbit_times(gait) -> np.ndarray:
    """Time from the step's start at each point of the zero dynamics' phase grid on the designed orbit [s]."""
    return gait.hzd.dtheta * cumulative_trapezoid(1.0 / gait.orbit["w"], gait.zero_dynamics.s, initial=0.0)


def path_fall(gait, options) -> str:
    """The walking loop's fall rules (``options``: :class:`~walker_mj.walk.rules.WalkOptions`' ``torso_limit`` from
    upright and ``fall_height`` of the leg's length for the hip) on the gait's virtual-constraint path q(s), the
    path an ideal walk from the designed post-impact state follows: '' where it stands, else why it fell and when."""
    model, q = gait.hzd.model, gait.orbit["q"]
    pitch = np.angle(np.exp(1j * (model.phi(q)[:, model.tree.torso] - np.pi)))
    low = model.hip(q)[:, 1] < options.fall_height * gait.plant.leg_length
    over = np.abs(pitch) > options.torso_limit
    if not (low.any() or over.any()):
        return ""
    k = int(np.argmax(low | over))
    t = abs(float(_orbit_times(gait)[k]))
    if over[k]:
        return f"torso past {options.torso_limit:.2f} rad at t={t:.3f} s (on the gait's path, s = {gait.zero_dynamics.s[k]:.2f})"
    return f"hip below {options.fall_height * gait.plant.leg_length:.2f} m at t={t:.3f} s (on the gait's path)"


def orbit_trajectory(gait, records: list[StepRecord]) -> dict[str, np.ndarray]:
    """The trajectory of an ideal walk on the designed orbit: each walked step is the orbit's path q(s) on the zero
    dynamics' phase grid (the one path of the virtual constraints), timed by the orbit (t(s) = dtheta int ds / w,
    trapezoidal) scaled to the step's own period, from the step's start, the stance leg alternating and the stance
    foot advancing by the recorded step lengths: arrays ``t``, ``q``, ``dq``, ``stance``, ``foot_x``, ``s``."""
    zd, o = gait.zero_dynamics, gait.orbit
    t_grid = _orbit_times(gait)
    t, q, dq, stance, foot_x, s = [], [], [], [], [], []
    t0 = x0 = 0.0
    for k, rec in enumerate(records):
        scale = rec.period / t_grid[-1]
        t.append(t0 + t_grid * scale)
        q.append(o["q"])
        dq.append(o["dq"] / scale)
        stance.append(np.full(t_grid.size, k % 2))
        foot_x.append(np.full(t_grid.size, x0))
        s.append(zd.s)
        t0, x0 = rec.t_touchdown, x0 + rec.step_length
    if not records:
        return {}
    return {
        "t": np.concatenate(t),
        "q": np.concatenate(q),
        "dq": np.concatenate(dq),
        "stance": np.concatenate(stance),
        "foot_x": np.concatenate(foot_x),
        "s": np.concatenate(s),
    }


def run_mujoco(
    gait, steps: int, ctrl, settings, options, progress=None, hook=None, start=None, measure=None
) -> RunResult:
    """Walk ``steps`` steps of the robot's MJCF under ``settings`` (MuJoCo settings; a ``slope_deg`` tilts gravity, as
    for the three-link walker) and ``options`` (the loop's); ``hook`` and ``measure``: the loop's per-period hook and
    measurement model (:func:`walker_mj.walk.loop.walk`, e.g. a push, sensor noise); ``start``: a state (q0, dq0) off
    the designed one (then no orbit is judged, as for the three-link walker)."""
    check_mujoco_work(check_steps(steps), options.t_max_step, settings.timestep, settings.integrator)
    walker = RobotWalker(gait.plant, settings)
    tilt_gravity(walker.model, settings.slope_deg)
    plant = MujocoPlant(walker)
    if start is None:
        (q0, dq0), reference = gait.post_impact_state(), gait.reference()
    else:
        (q0, dq0), reference = start, None
    run = walk(plant, ctrl, q0, dq0, steps, options, progress=progress, hook=hook, measure=measure, reference=reference)
    run.info.update(**gait.identity(), gait=gait.name)
    return run


def tilt_gravity(model, slope_deg: float | None) -> None:
    """A ground slope [deg, positive uphill toward +x] as gravity tilted about y, its magnitude kept (the floor stays
    the z = 0 plane of the contact model), as the three-link MJCF does."""
    if slope_deg:
        g, a = float(np.linalg.norm(model.opt.gravity)), np.radians(float(slope_deg))
        model.opt.gravity[:] = (-g * np.sin(a), 0.0, -g * np.cos(a))


def run_drake(gait, steps: int, ctrl, progress=None, defaults: bool = False) -> RunResult:
    """Walk ``steps`` steps of the robot in Drake, its contact mapped from the MJCF at the gait's pre-impact state
    (``defaults``: Drake's own defaults, :meth:`~walker_mj.sim.drake_model.DrakeContact.defaults`)."""
    from walker_mj.sim.drake_model import DrakeContact, DrakeWalker  # Drake is an optional extra
    from walker_mj.sim.drake_sim import run_drake as run

    if defaults:
        contact = DrakeContact.defaults(robot=gait.plant)
    else:
        contact = DrakeContact.from_mujoco(None, gait.q_minus, robot=gait.plant)
    q0, dq0 = gait.post_impact_state()
    out = run(
        DrakeWalker(contact=contact, robot=gait.plant),
        ctrl,
        q0,
        dq0,
        steps,
        progress=progress,
        reference=gait.reference(),
    )
    out.info.update(**gait.identity(), gait=gait.name)
    return out


def refuse_settings(engine: str, settings) -> None:
    """The ideal and Drake engines of a described robot take no settings yet: refused, naming them."""
    if settings:
        raise WalkerError(f"settings: the {engine} engine of a described robot takes no settings yet, got {settings!r}")
