"""Bounds on the work one command or call may ask for: steps (:data:`MAX_STEPS`), worker processes
(:func:`max_jobs`), MuJoCo physics steps (:func:`check_mujoco_work`).

Every run is refused before it starts when it asks for more than these bounds, with one
message naming the argument, so that no parseable setting makes a run go on for hours or
fill the memory.
"""

from __future__ import annotations

import math
import numbers
import os

from walker_mj.exceptions import ArgumentError, StepCountError, StepCountTypeError

MAX_STEPS = 1000
"""Most steps of one walk (about 14 min of walking at the default gait's 0.85 s period; a
MuJoCo walk keeps one 18-number sample per control period, about 0.5 GB at this bound)."""

JOBS_PER_CPU = 4
"""Most worker processes per CPU (``os.cpu_count()``)."""

MAX_MUJOCO_SECONDS = 1800.0
"""Longest estimated wall time of one MuJoCo walk's worst case [s] (above it the walk is refused)."""

PHYSICS_STEP_SECONDS = {"euler": 4e-5, "implicitfast": 3.5e-5, "implicit": 5e-5, "rk4": 1.1e-4}
"""Wall time per MuJoCo physics step of a whole walk (``mj_step`` and the loop's per-step work near
touchdown) per integrator [s]: ``scripts/mujoco_step_cost.py`` (2 steps at a 2e-5 s timestep) on an
AMD EPYC (2 cores, shared and loaded), MuJoCo 4.2.0, measured 39, 32, 49 and 111 us; a 2-step walk at
a 1e-6 s timestep (implicitfast) took 69 s there (40 us per physics step)."""


def check_steps(steps, name: str = "steps") -> int:
    """``steps`` as an int in [1, MAX_STEPS]: the one step-count check of every engine, command and call
    (the messages name ``name``).

    Raises:
        StepCountTypeError: not an integer (a bool, a float such as 2.5, a string): an ArgumentTypeError
            (TypeError) and a SimulationError.
        StepCountError: below 1 or above :data:`MAX_STEPS`: an ArgumentError (ValueError) and a SimulationError.
    """
    if isinstance(steps, bool) or not isinstance(steps, numbers.Integral):
        raise StepCountTypeError(f"{name} must be an integer, got {steps!r} ({type(steps).__name__})")
    steps = int(steps)
    if not 1 <= steps <= MAX_STEPS:
        raise StepCountError(f"{name} must be in [1, {MAX_STEPS}], got {steps}")
    return steps


def max_jobs() -> int:
    """The most worker processes a command may start: :data:`JOBS_PER_CPU` x the CPU count."""
    return JOBS_PER_CPU * max(1, os.cpu_count() or 1)


def mujoco_work(n_steps: int, step_time: float, timestep: float, integrator: str) -> dict:
    """MuJoCo's work for ``n_steps`` steps of ``step_time`` simulated seconds each.

    Returns:
        ``physics_steps`` (mj_step calls) and ``seconds`` (the estimated wall time on the machine
        of :data:`PHYSICS_STEP_SECONDS`).
    """
    physics = n_steps * step_time / timestep
    per_step = PHYSICS_STEP_SECONDS.get(integrator, max(PHYSICS_STEP_SECONDS.values()))
    return {"physics_steps": physics, "seconds": physics * per_step}


def check_mujoco_work(n_steps: int, t_max_step: float, timestep: float, integrator: str) -> dict:
    """Refuse a MuJoCo walk whose worst case (every step lasting ``t_max_step``) cannot finish in a sane time.

    Returns:
        The worst case's :func:`mujoco_work`.

    Raises:
        ArgumentError: the worst case is estimated above :data:`MAX_MUJOCO_SECONDS`.
    """
    work = mujoco_work(n_steps, t_max_step, timestep, integrator)
    if not math.isfinite(work["seconds"]) or work["seconds"] > MAX_MUJOCO_SECONDS:
        raise ArgumentError(
            f"timestep {timestep:g} s with {n_steps} step(s) asks for up to {work['physics_steps']:.3g} MuJoCo "
            f"physics steps (each step may last {t_max_step:g} s), about {duration_text(work['seconds'])}: more than "
            f"the {duration_text(MAX_MUJOCO_SECONDS)} one walk may take; use a larger timestep or fewer steps"
        )
    return work


def duration_text(seconds: float) -> str:
    """``seconds`` as a short human duration ("40 s", "12 min", "3 h")."""
    if not math.isfinite(seconds):
        return "for ever"
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.0f} h"
