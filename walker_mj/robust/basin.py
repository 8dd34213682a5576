"""Basin of attraction of a gait's periodic orbit, ideal hybrid model next to MuJoCo.

Initial states are the gait's post-impact state (q+, dq+) perturbed on a grid of

* ``d_rate``: an offset added to the stance shin's rate dq[0]+ [rad/s] (dq1+ for the seed's walker; dq1 < 0 when
  walking forward, so a positive offset slows the robot down), and
* ``d_torso``: an offset added to the torso's angle q[-1]+ [rad] (q3+; the feet do not move; positive leans the
  torso backward, counter-clockwise);

the other coordinates are left as they are. A point *converges* when the run walks without falling and its whole
pre-impact state (q-, dq-) comes within ``tol`` (max-norm, rad and rad/s) of the engine's own periodic orbit within
``n_steps`` steps: the gait's fixed point for the ideal model, and the last step of an unperturbed MuJoCo walk for
MuJoCo (MuJoCo's limit cycle sits slightly off the ideal one: soft contacts, 1 kHz control). For the seed's walker
that is the closed form's z = (q1, q3, dq1, dq2, dq3) plus q2-, which the impact surface ties to q1- (|dq2-| is
about 2 |dq1-| near the orbit). Both orbits are locally exponentially stable, so a run that reaches ``tol`` stays
there.

Every gait, the seed's walker's included, is walked on the generic stack
(:func:`~walker_mj.gait.robot_gait.as_robot_gait`, every engine through the registry), for a robot of any layout.
The ideal walk is sampled every 5 ms (:data:`IDEAL_SAMPLE_DT`) and judged as MuJoCo's is: a run whose unarmed swing
foot goes more than ``scuff_depth`` below the floor ends ``scuffed`` there (the ideal model lets it pass through),
one whose pinned stance foot's normal force reaches zero ends ``lost_contact`` there, and ``contact_violation``
names the first sample where the pinned stance foot's force would lift it or leave the friction cone of ``mu``
(1.0; MuJoCo's matched floor has friction 2).  The ideal engine itself walks on a floor of friction ``mu`` (its ``mu`` setting) and
checks the stance force at every integrator step: a lift-off between two samples ends it ``lost_contact``, a foot
that needs more friction than ``mu`` reads ``slipping``. Other registered engines (an installed plugin's, one whose
runner takes ``start=``) walk at their own settings, their orbit a settled unperturbed walk's.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
from pathlib import Path

import numpy as np

from walker_mj import engines
from walker_mj.exceptions import WalkerError
from walker_mj.gait.robot_gait import as_robot_gait
from walker_mj.runner.tasks import run_tasks
from walker_mj.robust.sweeps import case_request, grid, quiet_mujoco_warnings
from walker_mj.robust.writer import check_outputs, document, report, write_outputs
from walker_mj.walk.records import ARM_DISTANCE

ENGINES = ("ideal", "mujoco")
"""The engines of a basin by default (``sweep basin --engines`` takes any registered one that takes ``start=``)."""


IDEAL_SAMPLE_DT = 0.005
"""Spacing [s] of the ideal walk's samples on which its scuff and contact checks run."""

IDEAL_SETTINGS = {"rtol": 1e-7, "atol": 1e-8, "sample_dt": IDEAL_SAMPLE_DT}
"""The ideal engine's settings of a basin point (the closed form's basin tolerances)."""


def section(q_minus, dq_minus) -> np.ndarray:
    """The pre-impact state the basin measures: all of (q-, dq-) (any layout)."""
    return np.r_[np.asarray(q_minus, dtype=float), np.asarray(dq_minus, dtype=float)]


def perturbed_state(gait, d_rate: float, d_torso: float) -> tuple[np.ndarray, np.ndarray]:
    """The gait's post-impact state with dq[0]+ += d_rate [rad/s] (the stance shin) and the torso's q[-1]+ +=
    d_torso [rad] (q3+ for the three-link walker)."""
    q, dq = (np.array(v, dtype=float) for v in gait.post_impact_state())
    q[-1] += float(d_torso)
    dq[0] += float(d_rate)
    return q, dq


def check_engine(engine: str) -> None:
    """Refuse, before work, an engine that is not registered (installed plugins included: a WalkerError naming the
    registered ones) or whose runner cannot walk from a perturbed state (takes no ``start=``)."""
    params = inspect.signature(engines.get(engine).run).parameters
    if "start" not in params and not any(p.kind is p.VAR_KEYWORD for p in params.values()):
        raise WalkerError(f"engine '{engine}' cannot walk a basin: its runner takes no start= (a perturbed state)")


def _walk(gait, engine: str, n_steps: int, start=None, scuff_depth: float | None = 5e-3, mu: float | None = None):
    """A walk of ``engine`` from ``start`` (None: the designed post-impact state): MuJoCo as a sweep case
    (:func:`~walker_mj.robust.sweeps.case_request`), the ideal engine sampled (:data:`IDEAL_SETTINGS`) on a floor of
    friction ``mu`` (None: the gait's design mu), any other registered engine (an installed plugin's) at its own
    settings.  MuJoCo's printout is silenced: its warnings still end the walk, named."""
    with quiet_mujoco_warnings():
        if engine == "mujoco":
            request = case_request(gait, {"n_steps": n_steps, "scuff_check": scuff_depth is not None}, start)[0]
        else:
            ideal = IDEAL_SETTINGS | {"mu": mu} if engine == "ideal" else None
            request = engines.Request(as_robot_gait(gait), n_steps, engine, start, ideal)
        return engines.run(request)


def ideal_scuff_time(model, traj: dict, depth: float) -> float:
    """Time [s] of the first sample where the unarmed swing foot (less than ARM_DISTANCE ahead of the stance
    contact) is more than ``depth`` below the floor; inf if none."""
    q = traj.get("q")
    if q is None or len(q) == 0:
        return math.inf
    foot, contact = model.swing_foot(q), model.contact_point(q)
    bad = np.flatnonzero((foot[:, 1] < -depth) & (foot[:, 0] - contact[:, 0] < ARM_DISTANCE))
    return float(traj["t"][bad[0]]) if bad.size else math.inf


def ideal_contact_violation(F: np.ndarray, t, mu: float) -> str:
    """First violation of the unilateral, Coulomb stance contact among the stance forces ``F`` sampled at ``t`` (''
    if none): the ideal model pins the stance foot; a contact engine's foot would lift (normal force <= 0) or slip
    (|F_x| > mu F_y)."""
    bad = np.flatnonzero((F[:, 1] <= 0) | (np.abs(F[:, 0]) > mu * F[:, 1]))
    if not bad.size:
        return ""
    i = bad[0]
    kind = "lift-off" if F[i, 1] <= 0 else "slip"
    return f"{kind} at t={t[i]:.3f} s (F = {F[i, 0]:.0f}, {F[i, 1]:.0f} N)"


def ideal_verdict(gait, run, scuff_depth: float | None, mu: float) -> tuple[list, str, str, str]:
    """A sampled ideal walk judged as MuJoCo's is (the module docstring): (the steps it keeps, status, message,
    contact violation).  It ends ``lost_contact`` at the first sample whose pinned stance foot's normal force is <= 0
    (the closed form's ideal engine's rule), ``scuffed`` at the first scuff deeper than ``scuff_depth`` (None: not
    checked), whichever comes first."""
    model, traj = as_robot_gait(gait).model(), run.traj
    q, dq, u = (traj.get(k) for k in ("q", "dq", "u"))  # the pinned stance foot's force at each sample [N], (k, 2):
    F = np.zeros((0, 2)) if q is None or len(q) == 0 else model.stance_force(q, dq, model.accel(q, dq, u))
    contact = ideal_contact_violation(F, traj.get("t"), mu)
    t_scuff = math.inf if scuff_depth is None else ideal_scuff_time(model, traj, scuff_depth)
    lift = np.flatnonzero(F[:, 1] <= 0)
    t_lift = float(traj["t"][lift[0]]) if lift.size else math.inf
    if math.isinf(min(t_lift, t_scuff)):
        return run.steps, run.status, run.message, contact
    steps = [s for s in run.steps if s.t_touchdown <= min(t_lift, t_scuff)]
    if t_lift < t_scuff:
        return steps, "lost_contact", f"step {len(steps)}: stance foot lifts off at t={t_lift:.4f} s", contact
    depth = f"{scuff_depth * 1000:.0f} mm"
    message = f"swing foot more than {depth} below the floor before the guard is armed (step {len(steps)})"
    return steps, "scuffed", message, contact


def basin_point(
    gait,
    engine: str,
    d_rate: float,
    d_torso: float,
    n_steps: int,
    ref: list,
    tol: float,
    scuff_depth: float | None = 5e-3,
    mu: float = 1.0,
) -> dict:
    """Walk one perturbed start of ``gait`` in ``engine``; returns inputs, status, message, steps, converged,
    final_error, first_error, contact_violation ('' none; None: not checked, an engine with contacts of its own).

    The ideal walk is checked on its samples (:func:`ideal_verdict`): a scuff deeper than ``scuff_depth`` [m]
    ends it there (None: not checked), a stance force outside the cone of ``mu`` is named."""
    run = _walk(gait, engine, n_steps, perturbed_state(gait, d_rate, d_torso), scuff_depth, mu)
    steps, status, message, contact = run.steps, run.status, run.message, None
    if engine == "ideal":
        steps, status, message, contact = ideal_verdict(gait, run, scuff_depth, mu)
    errors = [float(np.max(np.abs(section(s.q_minus, s.dq_minus) - np.asarray(ref)))) for s in steps]
    return {
        "inputs": {"engine": engine, "d_rate": float(d_rate), "d_torso": float(d_torso)},
        "status": status,
        "message": message,
        "steps": len(errors),
        "converged": bool(status == "ok" and bool(errors) and errors[-1] <= tol),
        "final_error": errors[-1] if errors else None,
        "first_error": errors[0] if errors else None,
        "contact_violation": contact,
    }


def reference_orbit(gait, engine: str, n_ref: int = 20) -> list:
    """The section of the engine's own periodic orbit (ideal: the gait's designed fixed point; others: a settled
    unperturbed walk's last step)."""
    if engine == "ideal":
        g = as_robot_gait(gait)
        return section(g.q_minus, g.dq_minus).tolist()
    run = _walk(gait, engine, n_ref)
    if run.status != "ok":
        raise WalkerError(f"the unperturbed {engine} walk does not walk {n_ref} steps ({run.status}: {run.message})")
    return section(run.steps[-1].q_minus, run.steps[-1].dq_minus).tolist()


@dataclasses.dataclass
class BasinSpec:
    """Grid of a basin computation.

    Attributes:
        n: Grid points per axis.
        rate_span: d_rate in [-rate_span, +rate_span] [rad/s].
        torso_span: d_torso in [-torso_span, +torso_span] [rad].
        n_steps: Steps within which the run must reach the orbit.
        tol: Convergence tolerance on z (max-norm) [rad, rad/s].
        engines: Engines computed: ``ideal``, ``mujoco`` or any other registered engine whose runner takes
            ``start=`` (an installed plugin's, walked at its own settings, its orbit a settled unperturbed walk's).
        scuff_check: End a run when the unarmed swing foot dips more than 5 mm into the floor (both engines).
        n_ref: Steps of the unperturbed walks that settle onto each engine's orbit.
    """

    n: int = 11
    rate_span: float = 0.6
    torso_span: float = 0.3
    n_steps: int = 15
    tol: float = 0.02
    engines: tuple = ENGINES
    scuff_check: bool = True
    n_ref: int = 20


def run_basin(
    gait,
    spec: BasinSpec | None = None,
    jobs: int = 1,
    executor=None,
    out: str | Path | None = None,
    force: bool = True,
    progress: bool = True,
    stream="stdout",
    scheduler=None,
) -> dict:
    """Compute the basin on the grid for each engine; write ``basin.json`` / ``basin.png`` in ``out``.

    The points run on :func:`walker_mj.runner.tasks.run_tasks` (``jobs`` local Dask workers, the cluster at
    ``scheduler``, or ``executor``).  Returns the basin document (what the JSON holds)."""
    spec = spec or BasinSpec()
    for e in spec.engines:  # registered engines, installed plugins' included (read now)
        check_engine(e)
    paths = None if out is None else (Path(out) / "basin.json", Path(out) / "basin.png")
    check_outputs(paths, force)
    refs = {e: reference_orbit(gait, e, spec.n_ref) for e in spec.engines}
    runner = {"jobs": jobs, "executor": executor, "progress": progress, "scheduler": scheduler}
    runs = run_tasks(basin_point, basin_tasks(gait, spec, refs), label="basin", **runner)
    summary = {e: engine_summary([r for r in runs if r["inputs"]["engine"] == e]) for e in spec.engines}
    doc = document("basin", gait, spec, runs, summary, reference_orbit=refs)
    write_outputs(paths, doc, lambda path: plot_basin(doc, path), force)
    report(stream, basin_lines(doc), paths)
    return doc


def basin_tasks(gait, spec: BasinSpec, refs: dict) -> list[dict]:
    """The keyword arguments of :func:`basin_point` for every engine and grid point."""
    scuff = 5e-3 if spec.scuff_check else None
    n = max(int(spec.n), 2)
    rates, torsos = grid(-spec.rate_span, spec.rate_span, n), grid(-spec.torso_span, spec.torso_span, n)
    return [
        dict(
            gait=gait, engine=e, d_rate=a, d_torso=b, n_steps=spec.n_steps, ref=refs[e], tol=spec.tol, scuff_depth=scuff
        )
        for e in spec.engines
        for a in rates
        for b in torsos
    ]


def engine_summary(sel: list[dict]) -> dict:
    """One engine's headline fractions and converged ranges along each axis."""
    n = len(sel)
    return {
        "fraction_converged": sum(r["converged"] for r in sel) / n,
        "fraction_walked": sum(r["status"] == "ok" for r in sel) / n,
        "fraction_converged_contact_feasible": sum(r["converged"] and not r.get("contact_violation") for r in sel) / n,
        "largest_rate_offset_converged": _axis_extent(sel, "d_rate", "d_torso"),
        "largest_torso_offset_converged": _axis_extent(sel, "d_torso", "d_rate"),
    }


def basin_lines(doc: dict) -> list[str]:
    """The table the basin prints: per engine the fractions converged and walked, the converged ranges."""
    spec, n = doc["spec"], max(int(doc["spec"]["n"]), 2)
    lines = [
        f"basin: {doc['n_runs']} runs ({n} x {n} grid per engine, tol {spec['tol']:g}, {spec['n_steps']} steps)",
        f"{'engine':>7} {'converged':>9} {'walked':>7} {'d_rate range[rad/s]':>22} {'d_torso range[rad]':>20}",
    ]
    for e, s in doc["summary"].items():
        a, b = s["largest_rate_offset_converged"], s["largest_torso_offset_converged"]
        lines.append(
            f"{e:>7} {s['fraction_converged']:>9.2f} {s['fraction_walked']:>7.2f} "
            f"{a[0]:>+10.3f} .. {a[1]:+.3f} {b[0]:>+9.3f} .. {b[1]:+.3f}"
        )
    return lines


def _axis_extent(runs: list[dict], axis: str, other: str) -> list[float]:
    """Contiguous range of ``axis`` around 0 that converges with ``other`` = 0 (its grid value nearest 0)."""
    others = sorted({r["inputs"][other] for r in runs}, key=abs)
    sel = sorted((r for r in runs if r["inputs"][other] == others[0]), key=lambda r: r["inputs"][axis])
    vals, ok = [r["inputs"][axis] for r in sel], [r["converged"] for r in sel]
    i0 = int(np.argmin(np.abs(vals)))
    if not ok[i0]:
        return [0.0, 0.0]
    lo = hi = i0
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(ok) - 1 and ok[hi + 1]:
        hi += 1
    return [vals[lo], vals[hi]]


def plot_basin(doc: dict, path: str | Path) -> Path:
    """Side-by-side basin maps (converged / walked but not converged / fell) per engine."""
    from matplotlib.colors import ListedColormap  # matplotlib is heavy: loaded when a figure is drawn

    from walker_mj.plots import plt, save_figure  # imports matplotlib: as above

    engines = list(doc["spec"]["engines"])
    size = (4.2 * len(engines) + 0.6, 3.8)
    fig, axes = plt.subplots(1, len(engines), figsize=size, sharey=True, squeeze=False, layout="constrained")
    cmap = ListedColormap(["#d73027", "#fee08b", "#1a9850"])
    for ax, e in zip(axes[0], engines):
        sel = [r for r in doc["runs"] if r["inputs"]["engine"] == e]
        a = sorted({r["inputs"]["d_rate"] for r in sel})
        b = sorted({r["inputs"]["d_torso"] for r in sel})
        z = np.full((len(b), len(a)), np.nan)
        for r in sel:
            cell = b.index(r["inputs"]["d_torso"]), a.index(r["inputs"]["d_rate"])
            z[cell] = 2 if r["converged"] else int(r["status"] == "ok")
        da = (a[1] - a[0]) / 2 if len(a) > 1 else 0.5
        db = (b[1] - b[0]) / 2 if len(b) > 1 else 0.5
        extent = (a[0] - da, a[-1] + da, b[0] - db, b[-1] + db)
        ax.imshow(z, origin="lower", aspect="auto", cmap=cmap, vmin=-0.5, vmax=2.5, extent=extent)
        ax.plot([0], [0], "k+", ms=10)
        viol = [r for r in sel if r.get("contact_violation")]
        if viol:
            xy = [r["inputs"]["d_rate"] for r in viol], [r["inputs"]["d_torso"] for r in viol]
            ax.plot(*xy, "kx", ms=4, label="ideal contact force infeasible (lift-off/slip)")
            ax.legend(fontsize=6, loc="lower left")
        frac = doc["summary"][e]["fraction_converged"]
        ax.set_title(f"{e}: {100 * frac:.0f}% converge", fontsize=10)
        ax.set_xlabel("offset on dq1+ [rad/s]  (+: slower)")  # dq1: the stance leg's (shin's) absolute rate
    axes[0][0].set_ylabel("offset on the torso's q_n+ [rad] (q3+: three links)")
    fig.suptitle("Basin of attraction (green: converges, yellow: walks, red: falls or loses contact)", fontsize=10)
    return save_figure(fig, path)
