"""The project's validation claims, one entry each: what is run, at which settings, the figure, its tolerance
and why the tolerance is what it is.

A claim passes when its measured figure is within ``tol`` of the value committed for the installed engine
version (``reports/versions/*.json``, see :mod:`walker_mj.validate.references`) and, where the claim
states a target (``target``: the bound the docs promise, e.g. dq+ within 5 %), also meets that target.
Figures are in the unit named (per cent as per-cent numbers, so a tolerance of 0.1 is 0.1 points).

Four kinds of tolerance appear, each stated per claim:

* **round-off**: analytic against MuJoCo where the two models are the same; a few hundred ulps;
* **modelling gap, deterministic**: the figure is set by a fixed difference between the models (the
  MJCF's 1e-9 kg m^2 point inertias, an integrator's truncation error, one isolated impact from a fixed
  start); a tolerance of a few per cent of the figure, orders of magnitude below what a change of the
  engine's contact or integration shows;
* **ensembles** (irregular figures: an isolated impact's errors jump by 0.1 point when its start moves by 1e-12
  rad): the figure is the median over an ensemble of starts, printed with its range, and the tolerance comes
  from the spread (:data:`ENSEMBLE_TOL` of the range, at least the claim's own ``tol``);
* **closed-loop walks**: a 10-step mean of MuJoCo's steps moves when the start moves by round-off
  (``scripts/walk_wander.py``); three of its standard deviations are the tolerance, and irregular
  (chaotic) walks are claimed only by their status, not their figures.
"""

from __future__ import annotations

import dataclasses

WALK_WANDER = 0.25
"""Points of per cent a regular walk's 10-step mean period may move: three standard deviations of that mean
over starts that differ by 1e-12 (``scripts/walk_wander.py``, MuJoCo 4.0.1, AMD EPYC: 0.040-0.089 points
over the default gait and the 1 / 20 / 50 mm arc-foot gaits, spread up to 0.22).  Another CPU, BLAS or
MuJoCo's own arithmetic moves a walk by as much (4.0.1 -> 4.1.0: up to 0.20 points), while a contact change
moves it by more (the former 1 mm solimp width: +0.35 to +0.5 points)."""

WALK_WANDER_DQ1 = 0.12
"""The same for the 10-step mean dq1-: three standard deviations (0.018-0.038 points, spread up to 0.10)."""

IMPACT_TOL = 0.05
"""Points of per cent an isolated impact's dq+ or impulse error may move: the impact runs from a fixed
state with zero torque, so it is deterministic for a given engine build; 0.05 points is 3 % of the matched
figure and 25x below the 1.2-point spread that moving the first contact within one timestep gives
(the impact ensemble's starts, ``validate.measures.IMPACT_ENSEMBLE``), which any change of the contact's timing or impedance shows."""

ENSEMBLE_TOL = 0.12
"""Fraction of an ensemble's range (max - min) that its median may move: over eight ensembles of 16 impacts whose
starts differ by 1e-12 rad or by a fraction of the ensemble's phase spacing, the median moved with a standard
deviation of 2.8 % of the range (matched dq+: 0.028 points of 0.99) to 3.4 % (MuJoCo's defaults: 0.32 of 9.3);
0.12 is 3.5 of them.  A contact change still fails: the former 1 mm solimp width moves the matched dq+ median by
1.4 points, 12x the 0.12 points this allows."""

ROUNDOFF_REL = 0.25
"""Relative tolerance of the round-off-sized modelling gaps (the MJCF's point inertias, the factorisations):
the figure is fixed by the model to its order of magnitude; a quarter of it absorbs another CPU's or BLAS's
arithmetic, while a modelling or solver change moves it by orders of magnitude."""


@dataclasses.dataclass(frozen=True)
class Claim:
    """One validation claim.

    Attributes:
        name: Identifier (``walker-mj validate --claims NAME``).
        measure: The run it reads (:data:`walker_mj.validate.measures.MEASURES`).
        key: The figure in that run's dict.
        title: What is claimed, in words.
        settings: The settings it holds at.
        source: Where the docs state it.
        unit: Display unit ("%", "ms", "N m", "rad", "s", "count", "" for a ratio).
        tol: Allowed |measured - committed| (in ``unit``; relative to the committed value when ``relative``).
        why: Why the tolerance is what it is.
        engine: The engine the figure depends on: "mujoco", "drake" or "none" (numpy/scipy only).
        fast: Part of the fast subset (``walker-mj validate``, ``.ci/run``).
        relative: ``tol`` is relative to the committed value.
        target: The docs' own bound on the figure, as (``"<="`` or ``"abs<="``, value); None: no target.
        fmt: Format of the value in the table.
        ensemble: The figure is the median of an ensemble of perturbed starts (the measure gives ``key_min`` and
            ``key_max`` too); the tolerance is at least :data:`ENSEMBLE_TOL` of its range.
    """

    name: str
    measure: str
    key: str
    title: str
    settings: str
    source: str
    unit: str
    tol: float
    why: str
    engine: str = "mujoco"
    fast: bool = True
    relative: bool = False
    target: tuple | None = None
    fmt: str = "+.2f"
    ensemble: bool = False

    def tolerance(self, committed: float, spread: float | None = None) -> float:
        """The allowed |measured - committed| in the claim's unit (``spread``: an ensemble's max - min)."""
        base = self.tol * abs(committed) if self.relative else self.tol
        return max(base, ENSEMBLE_TOL * spread) if self.ensemble and spread is not None else base


MATCHED = (
    "matched (the shipped MJCF: 0.2 ms implicitfast, pyramidal, noslip 5, foot solref 0.5 ms / 6, "
    "solimp 0.9 / 0.999 / 0.2 mm, friction 2, 1 mm sphere), 1 kHz control, impact-aware outputs"
)
MJDEF = "mujoco-default (every option and contact parameter at MuJoCo's defaults, 1 mm sphere)"
WALK_WHY = (
    f"closed-loop walk: WALK_WANDER, 3 standard deviations ({WALK_WANDER:g} points) of its 10-step "
    "mean over starts 1e-12 apart (scripts/walk_wander.py)"
)
DQ1_WHY = f"closed-loop walk: WALK_WANDER_DQ1, 3 standard deviations ({WALK_WANDER_DQ1:g} points) of its 10-step mean"
VALIDATION = "docs/validation.md, docs/results.md"
ARC = "docs/arc_feet.md, docs/results.md"
DRAKE = "docs/drake.md, docs/results.md"


COUNT = {"unit": "count", "tol": 0.0, "why": "a count of statuses: exact", "fmt": ".0f"}
"""The fields of a claim on a count of statuses."""


def family(measure: str, settings: str, source: str, prefix: str = "", **common):
    """The builder of the claims that read one measure: ``make(name, title, key, **fields)`` gives a :class:`Claim` of
    ``measure`` at ``settings`` stated in ``source``, with ``common`` fields (default: per cent, the walks' wander
    :data:`WALK_WANDER` and its reason), any of them overridden by the claim's own ``fields``; its figure ``key``
    defaults to ``name`` without ``prefix``."""
    base = {"settings": settings, "source": source, "unit": "%", "tol": WALK_WANDER, "why": WALK_WHY} | common

    def make(name: str, title: str, key: str | None = None, **fields) -> Claim:
        return Claim(name, measure, key or name.removeprefix(prefix), title, **(base | fields))

    return make


def _median(why: str) -> str:
    """An ensemble claim's reason: its own, and the ensemble's rule (:data:`ENSEMBLE_TOL`)."""
    return f"{why}; the median of 16 starts: at least ENSEMBLE_TOL ({ENSEMBLE_TOL:g}) of their range"


IMPACTS = (
    "default gait, isolated impacts from its pre-impact state, the first contact at 16 phases of one timestep (median "
    "and range), {}"
)
ROUNDOFF_WHY = "ROUNDOFF_REL: the point inertias' gap"
_dyn = family(
    "dynamics",
    "the seed's walker's generated MJCF (three_link.json), 20 random states (seeded), both legs as stance",
    VALIDATION,
    unit="",
    tol=ROUNDOFF_REL,
    why=ROUNDOFF_WHY,
    relative=True,
    fmt=".2g",
)
_impact = family(
    "impact_matched",
    IMPACTS.format(MATCHED),
    VALIDATION,
    "impact_",
    tol=IMPACT_TOL,
    why=_median(f"IMPACT_TOL: {IMPACT_TOL:g} points"),
    fmt=".2f",
    ensemble=True,
)
_impact_default = family("impact_mujoco_default", IMPACTS.format(MJDEF), VALIDATION, tol=0.3, fmt=".1f", ensemble=True)
_walk = family("walk_matched", f"default gait, 40 steps per engine, last 10, {MATCHED}", VALIDATION, "walk_")
TORQUE_MD = "docs/results.md, docs/actuators.md"
_torque = family("impact_aware_matched", f"default gait, 20 MuJoCo steps, {MATCHED}", TORQUE_MD, unit="N m", tol=1.0)
_torque_default = family(
    "impact_aware_mujoco_default", f"default gait, 20 MuJoCo steps, {MJDEF}", TORQUE_MD, unit="N m", fast=False
)
_design = family(
    "design_default",
    "generic zero dynamics, 401-point phase grid",
    "docs/results.md (gait design)",
    "design_",
    tol=1e-6,
    engine="none",
    fmt=".6f",
)
_arc_sweep = family("arc_sweep_20mm", f"{MATCHED}; sphere 20 mm; 40 steps, last 10", ARC)
_lib = family(
    "library_matched", f"30 steps, last 10, {MATCHED}", "docs/results.md (friction grid, pyramidal 2)", "library_"
)
_lib_ok = family("library_matched", f"30 steps each, {MATCHED}", "docs/results.md (friction grid)", **COUNT)
_lib_default = family(
    "library_mujoco_default",
    f"30 steps each, {MJDEF}",
    "docs/results.md (at mujoco-default)",
    "library_mujoco_default_",
    **COUNT,
)
_drake = family(
    "drake_impact",
    "default gait, mapped contact, 0.02 ms",
    DRAKE,
    "drake_impact_",
    tol=IMPACT_TOL,
    why="IMPACT_TOL",
    engine="drake",
)
DRAKE_WALKS = (
    "30 steps, last 10; mapped: MuJoCo's solref as Drake point contact at 0.2 ms; defaults: MultibodyPlantConfig()"
)
_drake_walk = family("drake_walks", DRAKE_WALKS, DRAKE, engine="drake", fast=False)
_drake_ok = family("drake_walks", "30 steps", DRAKE, engine="drake", fast=False, **COUNT)


def _arc(mm, what):
    key = f"{'period' if what == 'period' else 'dq1'}_{mm}mm"
    period = what == "period"
    return family("arc_designed", f"{MATCHED}; sphere radius {mm} mm; 40 steps, last 10", ARC, "arc_")(
        f"arc_{key}",
        f"gait designed for {mm} mm arc feet: MuJoCo's {what} error against its arc-foot orbit",
        tol=WALK_WANDER if period else WALK_WANDER_DQ1,
        why=WALK_WHY if period else DQ1_WHY,
        target=("abs<=", 0.5 if period else 0.3),
    )


def _drake_period(label, gait):
    name = f"{label}_{gait}"
    return _drake_walk(name, f"{gait}: {label.replace('_', ' ')}'s steady period error against the ideal engine")


COMPLIANT = "docs/theory.md, reports/compliant/"
COMPLIANT_WHY = (
    f"two closed-loop walks: WALK_WANDER ({WALK_WANDER:g} points), the wander of one 10-step mean; the two engines "
    "wander independently, so the committed figure may move by about that much while the docs' target binds"
)
_compliant = family(
    "compliant_discrete_matched", f"default gait, 40 steps per engine, last 30, {MATCHED}", COMPLIANT, why=COMPLIANT_WHY
)
_compliant_soft = family(
    "compliant_soft",
    f"default gait, 40 steps per engine, last 30, {MATCHED} but solref 20 ms / 1",
    COMPLIANT,
    why=COMPLIANT_WHY,
    fast=False,
)

_compliant_defaults = family(
    "compliant_defaults_ensemble",
    "default gait, MuJoCo's defaults, 5 members per engine (time constant times 1 + k 1e-6), 120 steps, last 100",
    "docs/theory.md, reports/compliant/ensemble/",
    tol=0.3,
    why="about 1.5 standard errors (0.19-0.23 points measured): another CPU or version draws other members",
)

COMPLIANT_CLAIMS = (
    _compliant(
        "compliant_matched_period",
        "the discretised compliant theory (MuJoCo's documented contact law and semi-implicit Euler at its "
        "timestep, on the analytic model) predicts MuJoCo's steady period (issue 31 asks 0.1 %: below the walks' "
        "wander, measured +0.09 % / +0.13 % under MuJoCo 4.2.0 / 4.0.1; the target is that wander)",
        key="matched_theory_vs_mujoco",
        target=("abs<=", WALK_WANDER),
    ),
    _compliant(
        "compliant_matched_rigid",
        "the rigid theory's (designed orbit's) period against MuJoCo's there, for comparison",
        key="matched_rigid_vs_mujoco",
    ),
    _compliant_soft(
        "compliant_soft_period",
        "at a soft contact the continuous compliant theory (RK4 on a fine step) predicts MuJoCo's steady period",
        key="soft_theory_vs_mujoco",
        target=("abs<=", 0.5),
    ),
    _compliant_defaults(
        "compliant_defaults_period",
        "at MuJoCo's defaults the discretised theory's ensemble-mean period predicts MuJoCo's (issue 31: 0.5 %)",
        key="defaults_theory_vs_mujoco",
        target=("abs<=", 0.5),
    ),
    _compliant_defaults("compliant_defaults_se", "its standard error", key="defaults_theory_se", target=("<=", 0.25)),
    _compliant_defaults("compliant_defaults_rigid", "the rigid orbit's period there", key="defaults_rigid_vs_mujoco"),
    _compliant_soft(
        "compliant_soft_rigid",
        "the rigid theory's period against MuJoCo's there (the residual the compliant theory explains)",
        key="soft_rigid_vs_mujoco",
    ),
)
"""The compliant theory's claims (issue 31): the fast ones take about 2 s with numba, 20 s without; the soft
contact's continuous walks about 2 s with numba, 80 s without (not in the fast subset)."""


CLAIMS: tuple[Claim, ...] = (
    _dyn(
        "mass_matrix",
        "MuJoCo's mass matrix M: J^T M J against the model's De (max error relative to the scale; the MJCF's 1e-9 "
        "kg m^2 floor inertias of the point-mass legs)",
        why="ROUNDOFF_REL: the point inertias' gap, fixed by the model",
        target=("<=", 1e-6),
    ),
    _dyn(
        "mass_matrix_rot",
        "the same with the MJCF's floor inertias in the analytic model",
        why="round-off: 1e-14 absolute (about 50 ulps of the entries)",
        target=("<=", 1e-12),
        relative=False,
        tol=1e-14,
    ),
    _dyn(
        "free_acceleration",
        "MuJoCo's contact-free accelerations under random motor commands against the analytic extended model (max "
        "error relative to the scale)",
        target=("<=", 1e-6),
    ),
    _dyn(
        "energy_pinned",
        "MuJoCo's data.energy against the analytic energy, stance end at rest (max error relative to the scale)",
    ),
    _dyn(
        "rk4_energy_drift",
        "RK4 at 0.1 ms: energy drift over a 0.5 s free swing (relative)",
        why="round-off: 1e-13 absolute; RK4's own drift at 0.1 ms is below it",
        relative=False,
        tol=1e-13,
    ),
    _dyn(
        "rk4_state",
        "RK4 at 0.1 ms follows the analytic ODE over 0.5 s [m/rad]",
        why="ROUNDOFF_REL: RK4's truncation error at a fixed timestep is deterministic",
    ),
    _dyn(
        "implicitfast_energy_drift",
        "implicitfast at 0.2 ms: energy drift over the 0.5 s swing (relative; first order in the timestep)",
        why="2 %: the integrator's truncation error at a fixed timestep, far above round-off, far below a change of "
        "scheme",
        tol=0.02,
    ),
    _impact(
        "impact_dq_plus",
        "impact: post-impact rates against the rigid map (|dq+ error| / |dq+|)",
        target=("<=", 5.0),
    ),
    _impact(
        "impact_dq_plus_passive",
        "impact: dq+ against the rigid map followed by passive motion over the impact's duration",
    ),
    _impact("impact_impulse", "impact: impulse on the impacting foot against F2", target=("<=", 10.0)),
    _impact(
        "impact_duration",
        "impact: first contact to the stance switch",
        tol=0.1,
        unit="ms",
        fmt=".1f",
        why=_median("a whole number of 0.2 ms timesteps: 0.1 ms fails on one step more or less"),
    ),
    _impact(
        "impact_penetration",
        "impact: peak penetration (the solimp width is 0.2 mm)",
        tol=0.01,
        unit="mm",
        fmt=".3f",
        why=_median(
            "deterministic per build; 0.01 mm is 5 % of the figure and of the solimp width it is compared with"
        ),
    ),
    _impact_default(
        "impact_dq_plus_mujoco_default",
        "impact at MuJoCo's defaults: dq+ against the rigid map",
        key="dq_plus",
        why=_median(
            "deterministic per build; 0.3 points is 1 % of the figure, which the printed precision (0.1) resolves"
        ),
    ),
    _impact_default(
        "impact_impulse_mujoco_default",
        "impact at MuJoCo's defaults: impulse against F2",
        key="impulse",
        why=_median("as the dq+ error at MuJoCo's defaults"),
    ),
    _walk(
        "walk_ok",
        "the 40-step walks are on the designed orbit in both engines (1 = ok)",
        key="status_ok",
        **COUNT | {"why": "a status: exact"},
    ),
    _walk("walk_period", "steady state: MuJoCo's period against the ideal engine's", target=("abs<=", 1.0)),
    _walk(
        "walk_step_length",
        "steady state: step length",
        target=("abs<=", 1.0),
        tol=0.05,
        why="the step length is set by the touchdown geometry: its per-step scatter is 0.003 %, 10x below "
        "the period's; 0.05 points",
    ),
    _walk("walk_dq1_minus", "steady state: dq1-", target=("abs<=", 2.0), tol=WALK_WANDER_DQ1, why=DQ1_WHY),
    _walk(
        "walk_q_rms",
        "joint RMS over a step (q2, q3 against s) [rad]",
        target=("<=", 0.02),
        tol=ROUNDOFF_REL,
        unit="rad",
        relative=True,
        fmt=".2g",
        why="ROUNDOFF_REL: tens of microradians, set by the contact's compliance; a quarter of it",
    ),
    _walk(
        "walk_eig_mujoco",
        "Poincare: MuJoCo's dominant eigenvalue (finite differences, h = 1e-2)",
        tol=0.005,
        unit="",
        fmt=".3f",
        why="the docs measure it stable to 0.002 across base points; 0.005",
    ),
    _walk(
        "walk_eig_ideal",
        "Poincare: the ideal full-order dominant eigenvalue (= delta^2 of the zero dynamics to 2e-7)",
        tol=1e-6,
        unit="",
        fmt=".5f",
        why="ideal engine at rtol 1e-9: 1e-6",
    ),
    _walk(
        "walk_grf",
        "stance ground force, RMS difference after the first 30 ms",
        target=("<=", 5.0),
        tol=0.05,
        why="a mean over a stance of 1 kHz samples; 0.05 points",
    ),
    _walk(
        "walk_peak_torque",
        "peak motor torque in MuJoCo's steady steps (ideal 38.8)",
        key="peak_torque_mujoco",
        tol=1.5,
        unit="N m",
        fmt=".1f",
        why="a maximum of 1 kHz samples over the 10 steps, which wander with "
        "round-off as the period does (39.9 / 40.8 N m at MuJoCo 4.0.1 / 4.1.0); 1.5 N m, 4 % of it",
    ),
    _torque(
        "torque_impact_aware",
        "peak motor torque after touchdown, impact-aware outputs (design 38.8 N m)",
        key="aware",
        why="a maximum over 19 touchdowns of 1 kHz samples; 1 N m, 2.5 % of the "
        "design peak (the 1 mm solimp width moved the plain figure by 15 N m)",
        fmt=".1f",
    ),
    _torque(
        "torque_plain",
        "the same with plain outputs",
        key="plain",
        settings=f"default gait, 20 MuJoCo steps, {MATCHED} but plain outputs",
        why="as the impact-aware figure",
        fmt=".1f",
    ),
    _torque_default(
        "torque_impact_aware_mujoco_default",
        "the impact-aware peak at MuJoCo's defaults",
        key="aware",
        tol=3.0,
        why="an irregular walk's maximum: 3 N m, 5 % of it",
        fmt=".1f",
    ),
    _torque_default(
        "torque_plain_mujoco_default",
        "the plain outputs' peak at MuJoCo's defaults",
        key="plain",
        tol=10.0,
        why="an irregular walk's maximum of a 3.8x spike: 10 N m, 7 % of it",
        fmt=".1f",
    ),
    _design(
        "design_period",
        "the default gait's designed period (the generic zero dynamics of three_link.json)",
        unit="s",
        why="zero dynamics and quadrature: 1e-6 s, far above round-off (the closed form's, committed: within 2e-14 s)",
    ),
    _design(
        "design_delta2",
        "the default gait's delta^2 (the restricted Poincare map's eigenvalue)",
        unit="",
        why="zero dynamics: 1e-6 (the closed form's, committed: within 4e-15)",
    ),
    *(_arc(mm, what) for what in ("period", "dq1-") for mm in (1, 20, 50)),
    _arc_sweep(
        "arc_20mm_vs_point", "default gait on a 20 mm sphere: period error against the point-foot ideal", key="vs_point"
    ),
    _arc_sweep(
        "arc_20mm_vs_arc",
        "the same against the 20 mm arc-foot ideal (full order, MuJoCo's controller, its steady state after 20 steps)",
        key="vs_arc_full",
        target=("abs<=", 0.5),
    ),
    _lib_ok(
        "library_matched_ok",
        "library gaits (0.4-1.0 m/s, 7) on the designed orbit at matched (0.4 m/s: other_orbit)",
        key="ok",
    ),
    *(
        _lib(f"library_period_{g}", f"{g}: MuJoCo's steady period error against its ideal orbit")
        for g in ("speed-0.50", "speed-0.60", "speed-0.70", "speed-0.80", "speed-0.90", "speed-1.00")
    ),
    _lib_default(
        "library_mujoco_default_walked",
        "library gaits that walk 30 steps at MuJoCo's defaults (no fall, scuff, divergence)",
    ),
    _lib_default("library_mujoco_default_ok", "of them on the designed orbit (they walk irregularly: none)"),
    _drake(
        "drake_mass_matrix",
        "Drake's CalcMassMatrix M: J^T M J against the model's De",
        key="mass_matrix",
        settings="the seed's walker's generated MJCF as Drake parses it, 20 random states, both legs as stance",
        unit="",
        tol=ROUNDOFF_REL,
        why=ROUNDOFF_WHY,
        relative=True,
        target=("<=", 1e-6),
        fmt=".2g",
    ),
    _drake(
        "drake_impact_mapped",
        "Drake's isolated impact, mapped contact at 0.2 ms: dq+ error",
        settings="default gait; MuJoCo's solref mapped through the foot's effective mass",
        why="IMPACT_TOL: an isolated impact is deterministic per build",
    ),
    _drake("drake_impact_mapped_fine", "the same at 0.02 ms"),
    _drake(
        "drake_impact_mapped_fine_passive",
        "the same against the rigid map followed by passive motion",
    ),
    _drake(
        "drake_impact_defaults",
        "Drake's defaults (1 ms, 5e5 N/m): dq+ error",
        settings="default gait, MultibodyPlantConfig()",
        tol=0.1,
        why="deterministic; 0.1 points, the printed precision",
        fmt=".1f",
    ),
    _drake_period("drake_mapped", "default"),
    _drake_period("drake_mapped", "speed-1.00"),
    _drake_period("drake_defaults", "speed-1.00"),
    _drake_ok(
        "drake_mapped_default_ok",
        "Drake mapped walks the default gait on the designed orbit",
    ),
    _drake_ok("drake_defaults_default_ok", "Drake's defaults do not (other_orbit)"),
    *COMPLIANT_CLAIMS,
)
"""Every claim, in the order the table prints them."""


# ---------------------------------------------------------------- RABBIT (``walker-mj validate --robot rabbit``)
# RABBIT's claims, read from the runs of the rabbit_* measures (walker_mj.validate.measures).  The closed-loop
# tolerances are the three-link walks' (WALK_WANDER, WALK_WANDER_DQ1): RABBIT's own wander over starts 1e-12 apart
# has not been measured; the targets are the loop's ``ok`` rule (period within 1 %, dq1- within 2 % of the designed
# orbit) and the motor box.

CLF_BOX = 24.0
"""The CLF-QP claim's motor box [N m]: below RABBIT's design peak (26.8 N m), so the box binds every step."""
RABBIT_MD = "docs/robots.md, reports/rabbit/report.md"
RABBIT_MATCHED = (
    "RABBIT's generated MJCF at the matched contact (0.2 ms implicitfast, pyramidal, noslip 5), 1 kHz control"
)
RABBIT_FL = "feedback linearisation, Kp 400, Kd 40"
RABBIT_WANDER_NOTE = "; the three-link walks' wander, not yet measured for RABBIT"
RABBIT_GAIT = "shipped gait rabbit_frost"
_rabbit = family(
    "rabbit_walks",
    f"{RABBIT_GAIT}, 30 steps, last 10, {RABBIT_MATCHED}; {RABBIT_FL}",
    RABBIT_MD,
    why=WALK_WHY + RABBIT_WANDER_NOTE,
)
_rabbit_clf = family("rabbit_clf_qp", f"{RABBIT_GAIT}, 12 steps, {RABBIT_MATCHED}", RABBIT_MD)
_rabbit_drake = family(
    "rabbit_drake",
    f"{RABBIT_GAIT}, 20 steps, last 10, Drake mapped; {RABBIT_FL}",
    RABBIT_MD,
    why=WALK_WHY + RABBIT_WANDER_NOTE,
    engine="drake",
    fast=False,
)

RABBIT: tuple[Claim, ...] = (
    _rabbit(
        "rabbit_walks_ok",
        "RABBIT: the ideal engine's and MuJoCo's walks are both the designed walk (status ok)",
        key="status_ok",
        settings=f"{RABBIT_GAIT}; ideal 12 steps, MuJoCo 30 steps, {RABBIT_MATCHED}; {RABBIT_FL}",
        **COUNT,
    ),
    _rabbit(
        "rabbit_ideal_period",
        "RABBIT: the ideal walk's period against the gait file's design period (401- against 41-node zero dynamics)",
        key="ideal_period",
        settings=f"{RABBIT_GAIT}, 12 steps, last 10, {RABBIT_FL}",
        tol=ROUNDOFF_REL,
        why="ROUNDOFF_REL: the two grids' quadrature gap, fixed by the file",
        engine="none",
        relative=True,
        target=("abs<=", 1e-3),
        fmt=".2e",
    ),
    _rabbit(
        "rabbit_mujoco_period",
        "RABBIT: MuJoCo's steady period error against the designed orbit",
        key="period",
        target=("abs<=", 1.0),
    ),
    _rabbit(
        "rabbit_mujoco_dq1",
        "RABBIT: MuJoCo's steady dq1- error against the designed orbit",
        key="dq1_minus",
        tol=WALK_WANDER_DQ1,
        why=DQ1_WHY + RABBIT_WANDER_NOTE,
        target=("abs<=", 2.0),
    ),
    _rabbit_clf(
        "rabbit_clf_qp_box",
        f"RABBIT: the CLF-QP's largest applied motor torque in MuJoCo under a {CLF_BOX:g} N m box",
        key="box_peak",
        settings=f"{RABBIT_GAIT}, 12 steps, {RABBIT_MATCHED}; RES-CLF QP (eps 0.05, pd reference at Kp 400, Kd 40)",
        unit="N m",
        tol=1e-9,
        why="the box is a QP constraint: round-off of the exact active-set solution",
        target=("<=", CLF_BOX + 1e-9),
        fmt=".6f",
    ),
    _rabbit_clf(
        "rabbit_clf_qp_saturated",
        "RABBIT: under the binding box the CLF-QP walks every step and says saturated (not ok)",
        key="box_saturated",
        **COUNT,
    ),
    _rabbit_drake(
        "rabbit_drake_ok",
        "RABBIT: Drake's walk is the designed walk (status ok)",
        key="status_ok",
        settings=f"{RABBIT_GAIT}, 20 steps, Drake point contact mapped from the MJCF at 0.2 ms; {RABBIT_FL}",
        **COUNT,
    ),
    _rabbit_drake(
        "rabbit_drake_period",
        "RABBIT: Drake's steady period error against the designed orbit",
        key="period",
        target=("abs<=", 1.0),
    ),
)


CLAIMS_OF: dict[str, tuple[Claim, ...]] = {"three-link": CLAIMS, "rabbit": RABBIT}
"""Robot name -> its claims (``walker-mj validate --robot NAME``; ``three-link``: the default)."""

BY_NAME = {c.name: c for c in CLAIMS}
"""The three-link walker's claims by name (the docs' committed output covers them)."""

ANY_ROBOT = {c.name: c for claims in CLAIMS_OF.values() for c in claims}
"""Every robot's claims by name."""
