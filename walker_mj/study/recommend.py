"""The cheapest MuJoCo settings for a gait and a tolerance, predicted by the compliant theory and checked in MuJoCo.

Issue 31, item 3.  The candidates are the matched preset (its solimp, friction, cone, 1 kHz control) with each
``timestep`` (a divisor of the control period), solref time constant ``tc`` (at least twice the timestep, MuJoCo's
``refsafe`` floor), solref damping ratio and NoSlip sweep count.  Their cost is MuJoCo's physics steps per simulated
second (1 / timestep); among equal costs NoSlip off is cheaper and a stiffer contact is tried first.

:func:`recommend` walks every candidate in the discretised compliant theory (``compliant_discrete``: MuJoCo's
documented contact law and semi-implicit Euler at the candidate's timestep, on the analytic model, so the timestep's
part of the error is predicted too), and takes each one whose predicted steady walk (the mean of the last ``tail``
steps) is the designed walk (status ``ok``) within ``tolerance`` per cent of the rigid orbit in period, dq1- and step
length; then, cheapest first, walks those in MuJoCo until ``verify`` of them have been checked, and recommends the
cheapest one whose MuJoCo walk is within the tolerance too.  Nothing is claimed of a candidate MuJoCo did not walk.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from walker_mj import engines
from walker_mj.exceptions import ArgumentError
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.gait.orbit_reference import OrbitReference
from walker_mj.sim.mujoco_settings import resolve

QUANTITIES = ("period", "dq1_minus", "step_length")
"""The steady-state figures held within the tolerance of the rigid orbit's."""


@dataclasses.dataclass(frozen=True)
class Search:
    """What :func:`recommend` searches.

    Attributes:
        tolerance: Largest |error| [%] of each of :data:`QUANTITIES` against the rigid orbit.
        timesteps: Candidate timesteps [s] (each a divisor of the 1 ms control period).
        timeconsts: Candidate solref time constants [s].
        dampratios: Candidate solref damping ratios.
        noslip: Candidate NoSlip sweep counts.
        steps, tail: Steps of each walk and the steady state's last steps.
        verify: MuJoCo walks at most (the cheapest predicted candidates).
    """

    tolerance: float
    timesteps: tuple = (1e-3, 5e-4, 2.5e-4, 2e-4)
    timeconsts: tuple = (0.0005, 0.001, 0.002, 0.005)
    dampratios: tuple = (1.0, 6.0)
    noslip: tuple = (0, 5)
    steps: int = 16
    tail: int = 6
    verify: int = 3

    def check(self) -> None:
        """One line for a search that cannot run."""
        if not (math.isfinite(self.tolerance) and self.tolerance > 0):
            raise ArgumentError(f"--tolerance must be a positive number of per cent, got {self.tolerance:g}")
        for dt in self.timesteps:
            ratio = 1e-3 / dt if dt > 0 else math.nan
            if not (math.isfinite(ratio) and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1):
                raise ArgumentError(f"--timesteps: {dt * 1e3:g} ms does not divide the 1 ms control period")
        for name, values, unit in (("timeconsts", self.timeconsts, " of ms"), ("dampratios", self.dampratios, "")):
            if not values or min(values) <= 0 or not all(math.isfinite(t) for t in values):
                raise ArgumentError(f"--{name} must be positive numbers{unit}")
        if not self.noslip or min(self.noslip) < 0:
            raise ArgumentError("--noslip must be counts >= 0")
        if not (1 <= self.tail < self.steps) or self.verify < 1:
            raise ArgumentError("--steps must exceed the steady tail (6) and --verify be at least 1")

    def candidates(self) -> list[dict]:
        """The settings changes to try, cheapest first (largest timestep; NoSlip off; stiffer contact)."""
        out = [
            {"timestep": dt, "solref": (tc, dr), "noslip_iterations": int(ns)}
            for dt in sorted(self.timesteps, reverse=True)
            for ns in sorted(self.noslip)
            for tc in sorted(self.timeconsts)
            for dr in sorted(self.dampratios)
            if tc >= 2.0 * dt - 1e-15
        ]
        if not out:
            raise ArgumentError("no candidate: every --timeconsts is below twice its timestep (MuJoCo's refsafe)")
        return out


def _errors(run, reference: OrbitReference, tail: int) -> dict:
    """Steady errors [%] of :data:`QUANTITIES` against the rigid orbit (nan where the walk is shorter than tail)."""
    out = {}
    for key in QUANTITIES:
        values = run.column(key)
        ref = float(getattr(reference, key))
        out[key] = 100.0 * (float(np.mean(values[-tail:])) / ref - 1.0) if values.size >= tail else math.nan
    return out


def _within(errors: dict, status: str, tolerance: float) -> bool:
    """Whether a walk is the designed one (status ``ok``: the loop's orbit rule) and within ``tolerance``."""
    return status == "ok" and all(math.isfinite(v) and abs(v) <= tolerance for v in errors.values())


def _judge(engine: str, gait, changes: dict, search: Search, reference: OrbitReference) -> tuple[dict, str, bool]:
    """A walk of ``engine`` at the matched preset with ``changes``: its steady errors, status and whether it is the
    designed walk within the tolerance (:func:`_within`)."""
    run = engines.run(engines.Request(gait, search.steps, engine, settings=resolve("matched", **changes)))
    err = _errors(run, reference, search.tail)
    return err, run.status, _within(err, run.status, search.tolerance)


def recommend(gait, search: Search, progress=None) -> dict:
    """Predict every candidate, verify the cheapest predicted ones in MuJoCo; the rows and the recommendation.
    ``gait``: any gait, walked on the generic stack (:func:`~walker_mj.gait.robot_gait.as_robot_gait`: a three-link
    library gait as ``walker-mj simulate`` walks it) at its own gains, judged against its designed orbit.  Returns
    ``{"rows": [...], "recommended": row or None, "search": ...}``; each row has the settings changes, the cost
    (physics steps per simulated second), the prediction's errors, status and verdict, and where MuJoCo walked it,
    MuJoCo's errors, status and verdict."""
    search.check()
    gait = as_robot_gait(gait)
    reference = gait.reference()
    rows = []
    for changes in search.candidates():
        err, status, within = _judge("compliant_discrete", gait, changes, search, reference)
        rows.append(
            {
                "settings": {**changes, "solref": list(changes["solref"])},
                "cost": round(1.0 / changes["timestep"]),
                "predicted": err,
                "predicted_status": status,
                "predicted_within": within,
            }
        )
        if progress:
            progress(f"predicted {_label(rows[-1])}: {_errs(err)}")
    recommended, checked = None, 0
    for row in rows:
        if not row["predicted_within"] or checked >= search.verify:
            continue
        changes = {**row["settings"], "solref": tuple(row["settings"]["solref"])}
        row["mujoco"], row["mujoco_status"], row["mujoco_within"] = _judge("mujoco", gait, changes, search, reference)
        checked += 1
        if progress:
            progress(f"MuJoCo {_label(row)}: {_errs(row['mujoco'])}")
        if row["mujoco_within"] and recommended is None:
            recommended = row
    return {"rows": rows, "recommended": recommended, "search": dataclasses.asdict(search)}


def _label(row: dict) -> str:
    s = row["settings"]
    return (
        f"timestep {s['timestep'] * 1e3:g} ms, solref {s['solref'][0] * 1e3:g} ms / {s['solref'][1]:g}, "
        f"noslip {s['noslip_iterations']}"
    )


def _errs(err: dict) -> str:
    return ", ".join(f"{k} {v:+.2f} %" for k, v in err.items())


def table(result: dict) -> str:
    """The rows as text: prediction and, where walked, MuJoCo; then the recommendation."""
    tol = result["search"]["tolerance"]
    lines = [
        f"candidates: the matched preset with these changes; errors of the steady walk (last {result['search']['tail']}"
        f" of {result['search']['steps']} steps) against the rigid orbit; tolerance {tol:g} %",
        f"{'timestep':>9} {'solref':>12} {'noslip':>6} {'steps/s':>7}  {'predicted (compliant_discrete)':<44}"
        f"  MuJoCo (period/dq1-/step length)",
    ]
    for r in result["rows"]:
        s = r["settings"]
        pred, mj = _verdict(r, "predicted"), _verdict(r, "mujoco") if "mujoco" in r else "-"
        lines.append(
            f"{s['timestep'] * 1e3:7.3g}ms {s['solref'][0] * 1e3:5.3g}ms/{s['solref'][1]:<4g} "
            f"{s['noslip_iterations']:>6} {r['cost']:>7}  {pred:<44}  {mj}"
        )
    rec = result["recommended"]
    if rec is None:
        lines.append(f"no candidate is within {tol:g} % in MuJoCo's walk (of those predicted within and walked)")
    else:
        lines.append(f"recommended (cheapest verified): {_label(rec)}, {rec['cost']} physics steps per second")
    return "\n".join(lines)


def _verdict(row: dict, who: str) -> str:
    """A row's ``who`` (``predicted`` or ``mujoco``) errors [%], verdict and status, as the table prints them."""
    errors = "/".join(f"{v:+.2f}" for v in row[who].values())
    return f"{errors} % {'within' if row[who + '_within'] else 'outside'} ({row[who + '_status']})"
