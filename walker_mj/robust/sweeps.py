"""Robustness sweeps in MuJoCo, controller in the loop: push, slope, mismatch, noise, torque limit.

Every sweep is a list of independent *cases* (plain JSON-able dicts of inputs), built by its kind
(:class:`SweepKind`), each made one walk request (:func:`case_request`, an :class:`~walker_mj.engines.Request`) and
walked by :func:`run_case` in MuJoCo under the HZD controller of the gait (which always keeps the gait's nominal
analytic model); :func:`run_sweep` runs them and :mod:`walker_mj.robust.writer` writes the result.  Every gait, the
seed's walker's included, is walked on the generic stack (:func:`~walker_mj.gait.robot_gait.as_robot_gait`, the
registered ``mujoco`` engine on the robot's generated MJCF, the gait's own controller defaults: the seed's walker's
impact-aware outputs).  A case may hold:

* ``n_steps``: steps to walk (the run is a success when all are walked);
* ``push``: ``{"step": k, "phase": s, "impulse": P}``, a horizontal impulse P [N s] (positive: forward, +x) at the
  top of the torso, the point ``torso.length`` above the hip (``"at": "com"``: its centre of mass), during the one
  control period of step ``k`` in which the gait phase first reaches ``phase``
  (:class:`~walker_mj.robust.perturb.TorsoPush`);
* ``slope_deg``: a constant ground slope [deg], positive uphill (the walker walks toward +x), realised by tilting
  gravity, ``g (-sin a, 0, -cos a)``, so the floor stays the z = 0 plane of the contact model;
* ``plant``: scale factors of the plant's description (e.g. ``{"torso.mass": 1.2}``, the fields of
  :func:`~walker_mj.robust.perturb.plant_fields`): MuJoCo simulates the scaled robot while the controller computes
  with the nominal model;
* ``noise``: ``{"sigma_q": .., "sigma_dq": .., "seed": ..}``, white Gaussian noise [rad, rad/s] added to the (q, dq)
  the controller is given at every control period (the fall/arming logic sees the true state);
* ``torque_limit``: motor torque saturation L [N m]: the controller clips both hip motor torques to [-L, L] and the
  hip actuators' ``ctrlrange`` is [-L, L] too (MuJoCo clamps).  Every sweep runs under a stated motor limit,
  :data:`LIMIT_FACTOR` times the gait's design peak motor torque unless the spec names one
  (``SweepSpec.torque_limit``), and records it in each case;
* ``controller``: ``"fl"`` (default: feedback linearisation, motors clipped) or ``"clf-qp"`` (the torque-constrained
  CLF-QP, :mod:`walker_mj.control.planar_clf_qp`), with its constructor arguments in ``controller_options``; a
  CLF-QP run also reports its QP statistics (``controller_stats``: relaxation and active constraints);
* ``scuff_check``: False turns MuJoCo's scuff status off (the unarmed swing foot may then pass through the floor, as
  in the ideal model).  On by default: the shipped gaits pass mid-stance with zero nominal clearance, so a few
  millimetres of swing-foot tracking error already count as a scuff (the run's default 5 mm tolerance).

Outcomes: the run's status (:mod:`walker_mj.walk.outcome`, the same in every command): ``ok`` (walked every step
without ever needing more torque than the limit, and, where the case's physics are the design's -- a push, noise, a
motor limit --, its last steps on the designed orbit: :func:`judged`), ``saturated`` (walked every step, but the
motors saturated: not counted as survived), or the engine's failure status.  Every run reports its peak applied and
demanded motor torque.  The headline figures count ``ok`` runs; the ``walked_saturating`` ones count ``saturated``
runs as walking too (as the ``torque_limit`` sweep, whose point is saturation, does).

Runs go through :func:`walker_mj.runner.tasks.run_tasks` (a local Dask cluster by default, an existing one given its
scheduler, or any ``concurrent.futures.Executor``); the JSON of a sweep depends only on its inputs and seed, never on
the number of jobs.  Outputs are written atomically.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
from pathlib import Path
from typing import Any, Callable

import numpy as np

from walker_mj import engines, plugins
from walker_mj.control import build_controller
from walker_mj.exceptions import GaitError, WalkerError
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.robust.perturb import case_hooks, perturbed_robot, plant_fields
from walker_mj.runner.tasks import run_tasks, task_seeds
from walker_mj.robust import summaries
from walker_mj.robust.summaries import ok, walked
from walker_mj.robust.sweep_plots import plot_mismatch, plot_noise, plot_push, plot_steps_curve
from walker_mj.robust.writer import check_outputs, document, report, write_outputs
from walker_mj.sim.mujoco_settings import resolve
from walker_mj.util.jsonfile import is_finite_number
from walker_mj.util.limits import check_mujoco_work
from walker_mj.walk.rules import WalkOptions

# MuJoCo itself (mujoco, walker_mj.sim.mujoco_robot) is imported inside the functions that walk: the command
# line imports this module for its sweep kinds before the render command has chosen MuJoCo's GL backend.

PUSH_STEP = 2
"""Index of the step during which a push is applied (steps 0..1 settle the MuJoCo gait)."""

LIMIT_FACTOR = 1.5
"""Default motor torque limit of a sweep, as a multiple of the gait's design peak motor torque.

A motor sized for the designed gait with 50 % headroom, so that the unperturbed MuJoCo walk (with the impact-aware
outputs it needs little more than the design peak: docs/actuators.md states the measured peaks) does not saturate
while a perturbation that needs more than half again the design torque shows up as such.  Every sweep records its
limit and the design peak (``motor_torque_limit`` in its JSON)."""


# ------------------------------------------------------------------ one run
def judged(case: dict) -> bool:
    """Whether a case's walk is judged against the designed orbit: after a push, noise or under a motor limit (the
    design's physics: the walk must come back to it), not on a slope or with a plant mismatch (the orbit of the tilted
    or scaled plant under the nominal controller is not the design's: the run's ``orbit`` says ``on_orbit`` None)."""
    return not case.get("plant") and not case.get("slope_deg")


def case_request(gait, case: dict, start=None) -> tuple[engines.Request, Any]:
    """One case as the request the registered ``mujoco`` engine walks, and its controller: the plant the gait's
    description (perturbed by ``plant``: :func:`perturbed_robot`), the controller the gait's own model."""
    g = as_robot_gait(gait)
    if case.get("plant"):
        g = copy.copy(g)
        g.plant = perturbed_robot(g.plant, case["plant"])
    if start is None and not judged(case):
        start = g.post_impact_state()  # the plant's or the slope's orbit is not the design's: no orbit judged
    options = WalkOptions(record_traj=False)
    if case.get("scuff_check", True) is False:
        options.scuff_depth = None
    extra = dict(case.get("controller_options") or {}) | {k: case[k] for k in ("correction_phase",) if k in case}
    ctrl = build_controller(g, g.default_gains, case.get("controller", "fl"), case.get("torque_limit"), **extra)
    return engines.Request(
        g,
        int(case["n_steps"]),
        start=start,
        settings=resolve(case.get("mujoco") or {}),
        controller=ctrl,
        torque_limit=case.get("torque_limit"),
        options=options,
        changes={"slope_deg": float(case["slope_deg"])} if case.get("slope_deg") else None,
        **case_hooks(case, g.plant),
    ), ctrl


def walk_mujoco(gait, case: dict):
    """Walk one case (see the module docstring) of any gait (its model the controller's) in MuJoCo from the gait's
    post-impact state; the :class:`~walker_mj.walk.records.RunResult`, its ``info`` with what the sweep records
    (``push_time``, ``saturated_ticks``, ``demand_peak_motor_torque``, ``controller_stats``)."""
    request, ctrl = case_request(gait, case)
    run = engines.run(request)
    if request.hook is not None:
        run.info["push_time"] = request.hook.t_applied
    run.info.update(saturated_ticks=ctrl.n_saturated, demand_peak_motor_torque=ctrl.demand_peak)
    if hasattr(ctrl, "stats"):
        run.info["controller_stats"] = ctrl.stats()
    return run


def mujoco_warnings(gait, settings) -> list[str]:
    """The warnings of MuJoCo's compiled model of ``gait``'s robot under ``settings`` (an unperturbed case's plant:
    the generated MJCF)."""
    from walker_mj.sim.mujoco_robot import RobotWalker  # imports mujoco: see the note at the imports

    return RobotWalker(as_robot_gait(gait).plant, settings).effective["warnings"]


@contextlib.contextmanager
def quiet_mujoco_warnings():
    """Silence MuJoCo's warning printer inside the block (restores the previous handler)."""
    import mujoco  # on use: importing this module must not load mujoco before MUJOCO_GL is chosen

    old = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: None)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(old)


def run_case(gait, case: dict) -> dict:
    """Walk one case and summarise it: inputs, status, steps walked, message (JSON-ready).

    Never raises for a fall or a numerical failure: those are statuses.  MuJoCo's own warning printout (stdout and
    MUJOCO_LOG.TXT) is silenced during the run: the warnings still end the run as ``diverged``, named in its message.
    """
    with quiet_mujoco_warnings():
        try:
            run = walk_mujoco(gait, case)
        except WalkerError as exc:
            return {"inputs": case, "status": "error", "steps": 0, "message": str(exc)}
    out = {
        "inputs": case,
        "status": run.status,
        "steps": run.n_steps,
        "message": run.message,
        "mujoco_warnings": run.info.get("mujoco", {}).get("warnings", []),
    }
    if run.steps:
        out["last_dq1_minus"] = float(run.steps[-1].dq1_minus)
        out["last_period"] = float(run.steps[-1].period)
        out["peak_motor_torque"] = float(max(s.peak_torque for s in run.steps))
    if case.get("torque_limit") is not None:  # the run's status says 'saturated' for these (walker_mj.walk.outcome)
        out["demand_peak_motor_torque"] = float(run.info["demand_peak_motor_torque"])
        out["saturated_ticks"] = int(run.info["saturated_ticks"])
    out.update({k: run.info[k] for k in ("push_time", "controller_stats") if k in run.info})
    return out


# ------------------------------------------------------------------ sweep definitions
@dataclasses.dataclass
class SweepSpec:
    """Ranges of one sweep (``n`` sets the grid resolution).

    Attributes:
        n: Levels per axis.
        seed: Base seed (noise sweep, random mismatch samples).
        push_max: Largest push impulse tried [N s].
        push_phases: Gait phases s at which pushes are applied.
        slope_max: Largest (uphill) slope tried [deg]; the range is symmetric unless slope_min is set.
        mismatch: Largest relative parameter error of the 2-D map (torso mass x leg[0] length) and of the random
            all-field samples (0.2 = +-20 %).
        mismatch_wide: Span of the one-field-at-a-time scan (0.5 = +-50 %), where each field alone stops walking.
        map_n: Levels per axis of the 2-D mismatch map.
        slope_min: Most negative (downhill) slope tried [deg] (None: -slope_max).
        slopes: Explicit list of slopes [deg] (overrides the grid; must include 0).
        sigma_q_max: Largest angle noise [rad].
        sigma_dq_max: Largest rate noise [rad/s].
        noise_repeats: Seeded repetitions per noise level.
        torque_min, torque_max: Range of torque limits tried [N m].
        steps: Steps to walk (None: the kind's default: push 20 after the push, slope 50, others 20).
        scuff_check: Count a scuff of the unarmed swing foot as a failure.
        mujoco: MuJoCo settings of every case (``MujocoSettings.to_dict()``; None: the MJCF's).
        torque_limit: Motor torque limit of every run [N m] (None: :data:`LIMIT_FACTOR` times the gait's design peak
            motor torque); the ``torque_limit`` sweep sets its own per run.
        controller: The output controller of every run (``fl`` or ``clf-qp``).
        plant_fields: The plant's description fields the mismatch sweep scales (None: the gait's, :func:`for_gait`).
        plant_map: The two fields of the 2-D mismatch map (None: the gait's, ``torso.mass``, ``leg[0].length``).
    """

    n: int = 9
    seed: int = 0
    push_max: float = 15.0
    push_phases: tuple = (0.1, 0.3, 0.5, 0.7, 0.9)
    slope_max: float = 4.0
    mismatch: float = 0.2
    mismatch_wide: float = 0.5
    map_n: int = 5
    slope_min: float | None = None
    slopes: tuple | None = None
    sigma_q_max: float = 0.005
    sigma_dq_max: float = 0.1
    noise_repeats: int = 3
    torque_min: float = 16.0
    torque_max: float = 40.0
    steps: int | None = None
    scuff_check: bool = True
    mujoco: dict | None = None
    torque_limit: float | None = None
    controller: str = "fl"
    plant_fields: tuple | None = None
    plant_map: tuple | None = None


def for_gait(spec: SweepSpec, gait) -> SweepSpec:
    """``spec`` with the gait's mismatch fields where it names none: its plant description's (:func:`plant_fields`),
    the map torso mass x the length of ``leg[0]``, the leg link at the hip."""
    if spec.plant_fields is not None:
        return spec
    fields = tuple(plant_fields(as_robot_gait(gait).plant))
    return dataclasses.replace(spec, plant_fields=fields, plant_map=("torso.mass", "leg[0].length"))


def grid(lo: float, hi: float, n: int) -> list[float]:
    """``n`` levels from ``lo`` to ``hi``, rounded to 10 decimals (the sweeps' and the basin's axes)."""
    return [float(round(v, 10)) for v in np.linspace(lo, hi, n)]


def make_cases(kind: str, spec: SweepSpec, torque_limit: float | None = None) -> list[dict]:
    """The list of cases of a sweep (deterministic in ``spec``), each under ``torque_limit`` [N m] (default
    ``spec.torque_limit``; the ``torque_limit`` sweep's cases keep their own)."""
    cases = sweep_kind(kind).cases(spec)
    limit = spec.torque_limit if torque_limit is None else torque_limit
    for c in cases:
        if not spec.scuff_check:
            c["scuff_check"] = False
        if spec.mujoco:
            c["mujoco"] = dict(spec.mujoco)
        if spec.controller != "fl":
            c["controller"] = spec.controller
        if limit is not None:
            c.setdefault("torque_limit", float(limit))
    return cases


def check_sweep_work(spec: SweepSpec, cases: list[dict]) -> None:
    """Refuse, before any worker starts, a sweep whose longest walk cannot finish in MuJoCo."""
    st = resolve(spec.mujoco or {})
    check_mujoco_work(max(int(c["n_steps"]) for c in cases), WalkOptions().t_max_step, st.timestep, st.integrator)


def design_peak(gait) -> float:
    """The gait's design peak motor torque [N m]: what its gait file records (``metrics.max_torque_motor``, a
    three-link file's: :attr:`~walker_mj.gait.robot_gait.RobotGait.file_metrics`), else its designed orbit's.

    Raises:
        GaitError: the gait file's ``metrics.max_torque_motor`` is not a positive finite number.
    """
    g = as_robot_gait(gait)
    recorded = getattr(g, "file_metrics", None) or {}
    if "max_torque_motor" in recorded:
        value = recorded["max_torque_motor"]
        if not is_finite_number(value) or value <= 0:
            raise GaitError(
                f"gait '{g.name or 'unnamed'}': metrics 'max_torque_motor' (the design peak motor "
                f"torque, N m) must be a positive number, got {value!r}"
            )
        return float(value)
    return float(g.metrics["max_torque_motor"])


def sweep_limit(gait, spec: SweepSpec) -> float:
    """The motor torque limit a sweep runs under [N m] (see :data:`LIMIT_FACTOR`)."""
    return float(spec.torque_limit) if spec.torque_limit is not None else LIMIT_FACTOR * design_peak(gait)


def _levels(n: int, odd: bool = False) -> int:
    """At least two levels; with ``odd`` an odd count (the nominal value among them: the flat floor, a scale of 1)."""
    n = max(int(n), 2)
    return n + 1 - n % 2 if odd else n


def _push_cases(spec: SweepSpec) -> list[dict]:
    n = _levels(spec.n)
    steps = PUSH_STEP + 1 + (spec.steps or 20)
    mags = grid(spec.push_max / n, spec.push_max, n)
    return [
        {"n_steps": steps, "push": {"step": PUSH_STEP, "phase": float(ph), "impulse": sgn * p}}
        for sgn in (1.0, -1.0)
        for ph in spec.push_phases
        for p in mags
    ]


def _slope_cases(spec: SweepSpec) -> list[dict]:
    lo = -spec.slope_max if spec.slope_min is None else spec.slope_min
    levels = sorted(float(a) for a in spec.slopes) if spec.slopes else grid(lo, spec.slope_max, _levels(spec.n, True))
    return [{"n_steps": spec.steps or 50, "slope_deg": a} for a in levels]


def _mismatch_cases(spec: SweepSpec) -> list[dict]:
    n = _levels(spec.n)
    wide = grid(1.0 - spec.mismatch_wide, 1.0 + spec.mismatch_wide, _levels(spec.n, True))
    scales = grid(1.0 - spec.mismatch, 1.0 + spec.mismatch, _levels(spec.map_n, True))
    steps = spec.steps or 20
    if not spec.plant_fields or not spec.plant_map:
        raise WalkerError("sweep mismatch: the spec names no plant fields (for_gait sets the gait's)")
    fields, (fa, fb) = spec.plant_fields, spec.plant_map
    cases = [{"n_steps": steps, "group": "one", "plant": {f: s}} for f in fields for s in wide]
    cases += [{"n_steps": steps, "group": "map", "plant": {fa: a, fb: b}} for a in scales for b in scales]
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed))
    draws = rng.uniform(1.0 - spec.mismatch, 1.0 + spec.mismatch, (2 * n, len(fields)))
    rows = [{f: float(round(v, 6)) for f, v in zip(fields, d)} for d in draws]
    return cases + [{"n_steps": steps, "group": "random", "plant": p} for p in rows]


def _noise_cases(spec: SweepSpec) -> list[dict]:
    n, steps, zero = _levels(spec.n), spec.steps or 20, {"sigma_q": 0.0, "sigma_dq": 0.0}
    cases = [
        {"n_steps": steps, "channel": ch, "repeat": rep, "noise": zero | {f"sigma_{ch}": s}}
        for ch, smax in (("q", spec.sigma_q_max), ("dq", spec.sigma_dq_max))
        for s in grid(smax / n, smax, n)
        for rep in range(spec.noise_repeats)
    ]
    for case, seed in zip(cases, task_seeds(spec.seed, len(cases))):
        case["noise"]["seed"] = seed
    return cases


def _torque_limit_cases(spec: SweepSpec) -> list[dict]:
    return [
        {"n_steps": spec.steps or 20, "torque_limit": v}
        for v in grid(spec.torque_min, spec.torque_max, _levels(spec.n))
    ]


# ------------------------------------------------------------------ summaries
def summarise(kind: str, runs: list[dict]) -> dict:
    """Headline numbers of a sweep from its runs (``ok`` runs), the same counting ``saturated`` ones as walking,
    and the peak motor torque over the runs."""
    sk = sweep_kind(kind)
    if sk.own_limit:
        out = sk.summarise(runs, walked)
    else:
        out = sk.summarise(runs, ok)
        out["walked_saturating"] = sk.summarise(runs, walked)
        out["figures"] = {  # the two figures of every sweep under a motor limit, named
            "headline": "walked on without saturating: every step walked, the motors within the limit (status ok)",
            "walked_saturating": (
                "walked on: every step walked, saturating motors or a tail off the designed orbit allowed (ok, "
                "saturated, other_orbit, slipping, bouncing)"
            ),
        }
    peaks = [r["peak_motor_torque"] for r in runs if "peak_motor_torque" in r]
    out["peak_motor_torque_max"] = max(peaks) if peaks else None
    out["n_saturated"] = sum(r["status"] == "saturated" for r in runs)
    out["n_off_orbit"] = sum(walked(r) and r["status"] not in ("ok", "saturated") for r in runs)
    limits = sorted({r["inputs"]["torque_limit"] for r in runs if r["inputs"].get("torque_limit") is not None})
    out["torque_limit"] = limits[0] if len(limits) == 1 else None
    return out


def summary_lines(kind: str, summary: dict) -> list[str]:
    """A short human-readable table of the headline numbers (within the motor limit, and walked saturating)."""
    sk = sweep_kind(kind)
    lines = sk.lines(summary)
    sat = summary.get("walked_saturating")
    if sat and sk.saturating_lines:
        lines += [f"walked saturating: {line.strip()}" for line in summary_lines(kind, sat)[-2:]]
    if summary.get("peak_motor_torque_max") is not None:
        lines.append(
            f"peak motor torque over the runs: {summary['peak_motor_torque_max']:.1f} N m; "
            f"{summary['n_saturated']} run(s) walked with saturating motors"
        )
    return lines


# ------------------------------------------------------------------ plots
def plot_sweep(kind: str, runs: list[dict], path: str | Path, title: str = "", note: str = "") -> Path:
    """Survival map or curve of a sweep as a small PNG (``note`` is appended to the default title).

    Colours follow the runs' statuses: green ``ok``, orange ``saturated``, failed runs red (in the maps shaded by the
    fraction of steps walked); the noise curves show the fraction walking within the limit and at all."""
    from walker_mj.plots import plt, save_figure  # matplotlib is heavy: loaded when a figure is drawn

    sk = sweep_kind(kind)
    fig = sk.plot(plt, runs)
    fig.suptitle(title or sk.title + note, fontsize=9)
    return save_figure(fig, path)


# ------------------------------------------------------------------ the registry of sweep kinds
@dataclasses.dataclass(frozen=True)
class SweepKind:
    """One kind of sweep: its cases, its headline numbers, their lines and its figure.

    Attributes:
        name: ``walker-mj sweep NAME``.
        cases: ``cases(spec) -> list of case dicts`` (see the module docstring).
        summarise: ``summarise(runs, ok) -> dict``, a run counting as a success when ``ok(run)``.
        lines: ``lines(summary) -> list of str``, the table printed and kept.
        plot: ``plot(plt, runs) -> Figure``.
        title: The figure's default title.
        own_limit: The sweep sets each run's motor limit itself (success is walking, saturated or not).
        saturating_lines: Repeat the last two lines for the runs that walked with saturating motors.
    """

    name: str
    cases: Callable
    summarise: Callable
    lines: Callable
    plot: Callable
    title: str
    own_limit: bool = False
    saturating_lines: bool = False


SWEEPS: dict[str, SweepKind] = {
    k.name: k
    for k in (
        SweepKind(
            "push",
            _push_cases,
            summaries.push_summary,
            summaries.push_lines,
            plot_push,
            "MuJoCo: horizontal push on the torso during step %d" % PUSH_STEP,
        ),
        SweepKind(
            "slope",
            _slope_cases,
            summaries.slope_summary,
            summaries.slope_lines,
            lambda plt, runs: plot_steps_curve(plt, runs, "slope_deg", "ground slope [deg] (positive uphill)"),
            "MuJoCo: ground slope (green: walked, orange: saturated)",
            saturating_lines=True,
        ),
        SweepKind(
            "mismatch",
            _mismatch_cases,
            summaries.mismatch_summary,
            summaries.mismatch_lines,
            plot_mismatch,
            "MuJoCo: plant parameters differ from the controller's model",
            saturating_lines=True,
        ),
        SweepKind(
            "noise",
            _noise_cases,
            summaries.noise_summary,
            summaries.noise_lines,
            plot_noise,
            "MuJoCo: white measurement noise on (q, dq) given to the controller",
            saturating_lines=True,
        ),
        SweepKind(
            "torque_limit",
            _torque_limit_cases,
            summaries.torque_limit_summary,
            summaries.torque_limit_lines,
            lambda plt, runs: plot_steps_curve(plt, runs, "torque_limit", "motor torque limit [N m]"),
            "MuJoCo: motor torque limit (green/orange: walked, orange: saturating)",
            own_limit=True,
        ),
    )
}
"""The MuJoCo sweeps by name (the ideal/MuJoCo basin lives in :mod:`walker_mj.robust.basin`): a new kind is
its four functions and one entry here."""

KINDS = tuple(SWEEPS)
"""The built-in MuJoCo sweeps' names (:func:`kinds` adds the ones registered or installed since)."""

PLUGIN_GROUP = "walker_mj.sweeps"
"""The entry-point group of installed sweep kinds (each names a :class:`SweepKind`)."""


def _is_kind(obj) -> str:
    return "" if isinstance(obj, SweepKind) else f"expected a robust.sweeps.SweepKind, got {obj!r}"


def kinds() -> tuple[str, ...]:
    """Every MuJoCo sweep's name, read now: the built-ins, those added to :data:`SWEEPS` and the installed
    plugins' (:mod:`walker_mj.plugins`, loaded once per process)."""
    for name, kind in plugins.load(PLUGIN_GROUP, (*KINDS, "basin"), _is_kind).items():
        SWEEPS.setdefault(name, dataclasses.replace(kind, name=name))
    return tuple(SWEEPS)


def sweep_kind(name: str) -> SweepKind:
    """The sweep kind called ``name``, else a :class:`WalkerError` naming the known ones."""
    if name not in kinds():
        raise WalkerError(f"unknown sweep kind '{name}' (choose from {', '.join(kinds())}, basin)")
    return SWEEPS[name]


# ------------------------------------------------------------------ the sweep driver
def output_paths(kind: str, out: str | Path, controller: str = "fl") -> tuple[Path, Path]:
    """(JSON, PNG) paths of a sweep in folder ``out``: ``sweep_<kind>.json`` for feedback linearisation,
    ``sweep_<kind>_<controller>.json`` for another controller (``sweep push`` and ``sweep push --controller clf-qp``
    never write one file)."""
    out = Path(out)
    stem = f"sweep_{kind}" if controller == "fl" else f"sweep_{kind}_{controller}"
    return out / f"{stem}.json", out / f"{stem}.png"


def limit_record(kind: str, gait, spec: SweepSpec) -> dict:
    """The ``motor_torque_limit`` of a sweep's document: the limit every run gets, the design peak, the rule."""
    own = sweep_kind(kind).own_limit
    rule = "as given" if spec.torque_limit is not None else f"{LIMIT_FACTOR:g} x the gait's design peak"
    return {
        "limit": None if own else sweep_limit(gait, spec),
        "design_peak": design_peak(gait),
        "rule": "swept" if own else rule,
        "unit": "N m (each hip motor)",
    }


def report_lines(kind: str, doc: dict) -> list[str]:
    """The table a sweep prints: its counts under the motor limit, then :func:`summary_lines`."""
    runs, lim, sm = doc["runs"], doc["motor_torque_limit"], doc["summary"]
    within = "" if lim["limit"] is None else f" under a {lim['limit']:.1f} N m motor limit ({_ratio(lim)})"
    head = (
        f"sweep {kind}: {len(runs)} runs{within}, {sum(map(ok, runs))} walked all their steps within it, "
        f"{sm['n_saturated']} walked with saturating motors, {sm['n_off_orbit']} walked off the designed orbit"
    )
    return [head, *summary_lines(kind, doc["summary"])]


def _ratio(lim: dict) -> str:
    return f"{lim['limit'] / lim['design_peak']:.2f}x design peak"


def run_sweep(
    kind: str,
    gait,
    spec: SweepSpec | None = None,
    jobs: int = 1,
    executor=None,
    out: str | Path | None = None,
    force: bool = True,
    progress: bool = True,
    stream="stdout",
    scheduler=None,
) -> dict:
    """Run the sweep ``kind`` (:func:`kinds`) of ``gait`` (walked, and the controller's model) over ``spec``'s ranges;
    write ``sweep_<kind>.json`` and ``.png`` in ``out`` (None: nothing; ``force``: overwrite); print its table to
    ``stream`` (:func:`walker_mj.robust.writer.report`).  The cases run on :func:`walker_mj.runner.tasks.run_tasks`
    (``jobs`` local Dask workers, the cluster at ``scheduler``, or ``executor``; ``progress`` on stderr).  Returns the
    sweep document (what the JSON holds)."""
    sweep_kind(kind)
    spec = spec or SweepSpec()
    paths = output_paths(kind, out, spec.controller) if out is not None else None
    check_outputs(paths, force)
    spec = for_gait(spec, gait)
    lim = limit_record(kind, gait, spec)
    cases = make_cases(kind, spec, sweep_limit(gait, spec))
    check_sweep_work(spec, cases)
    tasks = [{"gait": gait, "case": c} for c in cases]
    runner = {"jobs": jobs, "executor": executor, "progress": progress, "scheduler": scheduler}
    runs = run_tasks(run_case, tasks, label=f"sweep {kind}", **runner)
    doc = document(kind, gait, spec, runs, summarise(kind, runs), engine="mujoco", motor_torque_limit=lim)
    note = "" if lim["limit"] is None else f", motor limit {lim['limit']:.1f} N m ({_ratio(lim)})"
    write_outputs(paths, doc, lambda path: plot_sweep(kind, runs, path, note=note), force)
    report(stream, report_lines(kind, doc), paths)
    return doc
