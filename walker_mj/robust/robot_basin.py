"""The basin of attraction of a described robot's gait (``walker-mj sweep basin --robot NAME``), ideal engine next to
MuJoCo, each walk through the engine registry from a perturbed start.

The grid is :mod:`walker_mj.robust.basin`'s for a robot of any layout (legs of N links, n = 2N + 1 coordinates,
:mod:`walker_mj.model.planar`): ``d_rate`` is added to the stance shin's absolute rate dq[0]+ [rad/s] and ``d_torso``
to the torso's angle q[2N]+ [rad] (relative to the stance thigh: the feet do not move), the other coordinates left as
they are; for N = 1 these are the three-link walker's dq1+ and q3+.  A point converges when the walk has every step
and its pre-impact state (q-, dq-, all 2n entries, max-norm) comes within ``tol`` of the engine's own orbit: the
zero dynamics' fixed point for the ideal engine, the last step of an unperturbed walk for MuJoCo (and any other
registered engine whose runner takes ``start=``, an installed plugin's, at its own settings).  Unlike the
three-link basin, the ideal walk is not stopped at a scuff of the unarmed swing foot or a stance force outside the
friction cone during the step (the robot-generic ideal engine checks the impact's impulse and early touchdowns only:
``contact_violation`` is None, not checked).
"""

from __future__ import annotations

import inspect

import numpy as np

from walker_mj import engines
from walker_mj.exceptions import WalkerError
from walker_mj.robust.sweeps import quiet_mujoco_warnings
from walker_mj.walk.rules import WalkOptions


def perturbed_state(gait, d_rate: float, d_torso: float) -> tuple[np.ndarray, np.ndarray]:
    """The gait's post-impact state with dq[0]+ += d_rate [rad/s] and the torso's q[-1]+ += d_torso [rad]."""
    q, dq = (np.array(v, dtype=float) for v in gait.post_impact_state())
    q[-1] += float(d_torso)
    dq[0] += float(d_rate)
    return q, dq


def section(q_minus, dq_minus) -> np.ndarray:
    """The pre-impact state as one vector (q-, dq-)."""
    return np.r_[np.asarray(q_minus, float), np.asarray(dq_minus, float)]


def takes_start(engine: str) -> bool:
    """Whether the registered ``engine``'s runner can walk from a perturbed state (takes ``start=``)."""
    params = inspect.signature(engines.get(engine).run).parameters
    return "start" in params or any(p.kind is p.VAR_KEYWORD for p in params.values())


def check_engine(engine: str) -> None:
    """Refuse, before work, an engine that is not registered (installed plugins included) or cannot start off
    the designed state."""
    engines.get(engine)  # an unknown name: WalkerError naming the registered ones
    if not takes_start(engine):
        raise WalkerError(f"engine '{engine}' cannot walk a basin: its runner takes no start= (a perturbed state)")


def walk_registered(gait, engine: str, n_steps: int, start=None, gains=None):
    """A walk of a registered engine other than the ideal and MuJoCo ones (an installed plugin's), through the
    registry at its own settings, from ``start`` (None: the designed post-impact state, the orbit judged)."""
    kw = {} if start is None else {"start": start}
    with quiet_mujoco_warnings():  # a MuJoCo-based plugin's printout; its warnings still end the walk, named
        return engines.get(engine).run(gait, n_steps, gains=gains or gait.default_gains, **kw)


def _walk(gait, engine: str, n_steps: int, start=None, scuff_depth: float | None = 5e-3):
    if engine == "ideal":
        return engines.get("ideal").run(gait, n_steps, gains=gait.default_gains, start=start)
    if engine != "mujoco":
        return walk_registered(gait, engine, n_steps, start)
    options = WalkOptions(record_traj=False)
    if scuff_depth is None:
        options.scuff_depth = None
    with quiet_mujoco_warnings():
        return engines.get("mujoco").run(gait, n_steps, gains=gait.default_gains, options=options, start=start)


def reference_orbit(gait, engine: str, n_ref: int = 20) -> list:
    """The engine's own orbit as a section vector (ideal: the zero dynamics' fixed point; MuJoCo: a settled walk)."""
    if engine == "ideal":
        return section(gait.q_minus, gait.dq_minus).tolist()
    run = _walk(gait, engine, n_ref)
    if run.status != "ok":
        raise WalkerError(f"the unperturbed {engine} walk does not walk {n_ref} steps ({run.status}: {run.message})")
    return section(run.steps[-1].q_minus, run.steps[-1].dq_minus).tolist()


def basin_point(
    gait, engine: str, d_rate: float, d_torso: float, n_steps: int, ref: list, tol: float, scuff_depth=5e-3, **_
) -> dict:
    """Walk one perturbed start of a described robot in ``engine``; inputs, status, steps, converged, errors (the
    fields of :func:`walker_mj.robust.basin.basin_point`)."""
    start = perturbed_state(gait, d_rate, d_torso)
    run = _walk(gait, engine, n_steps, start, scuff_depth)
    errors = [float(np.max(np.abs(section(s.q_minus, s.dq_minus) - np.asarray(ref)))) for s in run.steps]
    converged = run.status == "ok" and bool(errors) and errors[-1] <= tol
    return {
        "inputs": {"engine": engine, "d_rate": float(d_rate), "d_torso": float(d_torso)},
        "status": run.status,
        "message": run.message,
        "steps": len(errors),
        "converged": bool(converged),
        "final_error": errors[-1] if errors else None,
        "first_error": errors[0] if errors else None,
        "contact_violation": None,
    }
