"""One point of the settings map: walk a gait at a MuJoCo setting and measure it against the ideal model.

Any robot: the gait is a :class:`~walker_mj.gait.robot_gait.RobotGait` (the seed's walker's library gaits through
its description, ``three_link.json``), walked by the registered MuJoCo engine on the robot's generated MJCF from the
gait's post-impact state at its own gains and controller defaults (the seed's walker: 3200/320 with the impact-aware
outputs).  Errors are MuJoCo minus the designed orbit (:meth:`RobotGait.reference`), relative to the ideal value:

* ``period`` and ``dq1_minus``: means over the last ``tail`` steps of an ``n_steps`` walk;
* ``dq_plus``: the isolated impact from the designed pre-impact state (norm of the rate error over the norm of the
  ideal dq+ of the model's impact map), and its stance-leg component ``dq1_plus``
  (:func:`walker_mj.compare.robot_impact.isolated_impact`).

Mechanical diagnosis, per point:

* the impact: duration [s], rebound (release velocity over approach speed), bounce height [m], impulse error, and
  the angular momentum about the contact point after/before (ideal: exactly 1, the rigid impulse acts at that
  point) with the part gravity's moment explains over the impact's duration, ``1 - m g x_com T / L-``;
* the walk (the contact-aware loop's per-step records, averaged over the tail): per-step period spread (max - min
  over mean), impact duration [s], bounces, time with the stance foot off the floor [s], true slip [m], peak motor
  torque [N m]; and the loaded stance foot's sink into the floor [m] (the sphere's lowest point over the tail's
  single-support phases, from MuJoCo's kinematics of the sampled trajectory).  A walk of every step that is not the
  designed orbit (:func:`~walker_mj.walk.outcome.classify_orbit` against the gait's reference) is ``other_orbit``;
  ``regular`` says whether it repeats at all (period spread <= 0.5 %).
"""

from __future__ import annotations

from walker_mj.robot.description import THREE_LINK

import functools
import math
import time

import mujoco
import numpy as np

from walker_mj.gait.library import resolve_gait
from walker_mj.study import backend
from walker_mj.compare.robot_impact import isolated_impact
from walker_mj.walk.outcome import OrbitRule, classify_orbit, completed


def map_gait(spec: str, robot: str = THREE_LINK, other_robot: bool = False):
    """The :class:`~walker_mj.gait.robot_gait.RobotGait` of a map task, resolved once per process
    (:func:`~walker_mj.gait.library.resolve_gait`: a name of ``robot``'s, a file name of the shipped gaits or a file;
    ``other_robot``: a gait of other physics walked on the robot's)."""
    return _resolved(str(spec), str(robot), bool(other_robot))


@functools.lru_cache(maxsize=8)
def _resolved(spec: str, robot: str, other_robot: bool):
    return resolve_gait(robot, spec, allow_other_robot=other_robot)


PER_STEP = ("impact_duration", "bounces", "stance_off_time", "slip", "impact_slip", "peak_motor_torque")
"""Per-step fields of the contact-aware loop averaged over the tail (``<name>_mean``)."""


def walk_figures(gait, run, w, n_steps: int, tail: int) -> dict:
    """A walk's figures against the designed orbit (see the module docstring; ``w``: a
    :class:`~walker_mj.sim.mujoco_robot.RobotWalker` at the walk's settings, for the sink)."""
    ref, status = gait.reference(), run.status
    out = {
        "steps": run.n_steps,
        "walked": completed(status) and run.n_steps >= n_steps,
        "sim_time": float(run.info.get("sim_time", 0.0)),
        "message": run.message,
    }
    if run.n_steps < tail:
        return out | {"status": status, "regular": False}
    orbit = classify_orbit(run.steps, ref, OrbitRule(orbit_tail=tail), run.info.get("timestep"))
    if status == "ok" and orbit["on_orbit"] is False:  # the loop's own rule, applied with the reference
        status, out["message"] = "other_orbit", orbit["reason"]
    last = run.steps[-tail:]
    out.update(
        status=status,
        period=orbit["period"],
        period_spread=orbit["period_spread"],
        dq1_minus=orbit["dq1_minus"],
        period_rel_error=(orbit["period"] - ref.period) / ref.period,
        dq1_minus_rel_error=(orbit["dq1_minus"] - ref.dq1_minus) / abs(ref.dq1_minus),
        step_length_rel_error=float(np.mean([s.step_length for s in last]) / ref.step_length - 1.0),
        peak_torque=float(max(s.peak_torque for s in last)),
    )
    for key in PER_STEP:
        vals = [getattr(s, key) for s in last if getattr(s, key, None) is not None]
        if vals:
            out[f"{key}_mean"] = float(np.mean(vals))
    out["bounce_steps"] = float(np.mean([getattr(s, "bounces", 0) > 0 for s in last]))
    out["stance_sink"] = stance_sink(run, w, tail)
    out["regular"] = bool(out["walked"] and out["period_spread"] <= OrbitRule.orbit_spread)
    return out


def stance_sink(run, w, tail: int) -> float:
    """Median sink of the loaded stance foot's sphere into the floor over each of the tail's single-support phases,
    averaged [m]: its lowest point from MuJoCo's kinematics (``w``'s model) of the sampled ``qpos``."""
    if not run.traj:
        return math.nan
    qpos, t, stance = run.traj["qpos"], run.traj["t"], run.traj["stance"]
    breaks = np.flatnonzero(np.diff(stance) != 0) + 1  # the sample range of each step (one per stance period)
    blocks = [slice(int(a), int(b)) for a, b in zip(np.r_[0, breaks], np.r_[breaks, len(stance)])][: run.n_steps]
    sink = []
    for b, step in zip(blocks[-tail:], run.steps[-tail:]):
        idx = np.arange(len(t))[b][t[b] < step.t_touchdown]  # single support: after the touchdown the old foot leaves
        z = []
        for i in idx:
            w.data.qpos[:] = qpos[i]
            mujoco.mj_kinematics(w.model, w.data)
            z.append(float(w.data.geom_xpos[w.foot_geom[int(stance[i])], 2]) - w.foot_radius)
        if z:
            sink.append(float(np.median(-np.asarray(z))))
    return float(np.mean(sink)) if sink else math.nan


def measure_point(
    gait_spec: str,
    point: dict,
    n_steps: int = 30,
    tail: int = 10,
    axis: str = "",
    value: float | str | None = None,
    robot: str = THREE_LINK,
    other_robot: bool = False,
    walk=backend.walk,
) -> dict:
    """Measure one map point of any robot (a picklable task for :func:`walker_mj.runner.tasks.run_tasks`;
    ``gait_spec``, ``robot``, ``other_robot``: :func:`map_gait`).  ``walk(gait, point, n_steps) -> RunResult`` is
    the engine of the walk (default MuJoCo C, :func:`walker_mj.study.backend.walk`; the MJWarp map's hands each
    point the walk of its world of a batch, :mod:`walker_mj.study.mjwarp_map`); the isolated impact is MuJoCo C's.

    Returns a JSON-ready dict: ``gait``, ``axis``, ``value``, ``point``, ``effective`` (settings after MuJoCo's
    clamp), ``walk``, ``impact``, ``wall_time`` and ``cpu_time`` [s].  Failures are recorded as ``error`` fields,
    never raised.
    """
    t0, c0 = time.perf_counter(), time.process_time()
    gait = map_gait(gait_spec, robot, other_robot)
    out = {"gait": gait_spec, "axis": axis, "value": value, "point": dict(point)}
    try:
        w = backend.robot_walker(point, gait.plant)
        out["effective"] = backend.effective_of(w)
    except Exception as exc:  # noqa: BLE001 - a setting MuJoCo cannot compile is a result of the map
        out["error"] = f"{type(exc).__name__}: {exc}"
    else:
        try:
            out["impact"] = isolated_impact(gait, backend.settings(point))
        except Exception as exc:  # noqa: BLE001 - a setting can make the transient fail: a result, not a crash
            out["impact"] = {"error": f"{type(exc).__name__}: {exc}"}
        try:
            out["walk"] = walk_figures(gait, walk(gait, point, n_steps), w, n_steps, tail)
        except Exception as exc:  # noqa: BLE001 - a walk that cannot run is a result of the map, not a crash
            out["walk"] = {"error": f"{type(exc).__name__}: {exc}", "walked": False, "steps": 0, "regular": False}
    out["wall_time"], out["cpu_time"] = time.perf_counter() - t0, time.process_time() - c0
    return out


def failed_point(task: dict, message: str) -> dict:
    """The result of a point whose worker died (``task``: :func:`measure_point`'s kwargs): errors only."""
    return {
        "gait": task["gait_spec"],
        "axis": task.get("axis", ""),
        "value": task.get("value"),
        "point": dict(task["point"]),
        "error": message,
        "impact": {"error": message},
        "walk": {"error": message, "walked": False, "steps": 0, "regular": False},
    }
