"""The compiled ideal engine's Python side: availability, packing, and phases as :class:`Phase` records.

The kernel (:mod:`walker_mj.sim.kernel`, numba) runs a whole single-support phase:
the HZD law of an :class:`~walker_mj.control.hzd.HZDController` (Bezier outputs,
impact-aware correction, motor-basis saturation), the plant's closed form and
DOP853 with event location, without returning to Python.  numba is the optional
extra ``walker_mj[fast]``; without it, or for a controller the kernel does not
know (any other :class:`~walker_mj.control.base.Controller`), the ideal engine
uses the Fortran DOP853 path (:mod:`walker_mj.sim.phase_integrator`), which gives
the same figures to the integration tolerance.

The kernel enforces the work budgets (accepted steps and law evaluations of a
phase, :data:`~walker_mj.sim.phase_integrator.EVALS_PER_STEP` per accepted step),
which bound a phase to well under a second on any machine; it does not read a
clock.
"""

from __future__ import annotations

import hashlib
import importlib
import math
import os
import sys
import warnings
from pathlib import Path

import numpy as np

from walker_mj.control.hzd import HZDController
from walker_mj.control.hzd_fast import arm_law, bezier_array, law_array  # noqa: F401  (the law's layouts)
from walker_mj.model.scalar_form import closed_form_constants
from walker_mj.model.three_link import ThreeLinkModel
from walker_mj.sim.phase_integrator import EVALS_PER_STEP, Phase
from walker_mj.sim.records import ARM_DISTANCE
from walker_mj.sim.scalar_plant import FALL_HIP, FLOOR_TOLERANCE, ScalarPlant, arming_outcome

EVENT_NAMES = ("touch", "fall", "reverse", "arm")

_k = None  # the kernel module, imported on first use (numba's import takes about a second)
_WHY = ""

KERNEL_SOURCES = (
    "sim/kernel.py",
    "model/scalar_form.py",
    "control/hzd_fast.py",
    "control/chain.py",
    "sim/phase_integrator.py",
    "sim/mujoco_kernel.py",
    "sim/planar_compiled.py",
    "sim/compliant_law.py",
    "control/correction.py",
)
"""The files whose functions the kernel compiles (relative to the package; the planar MuJoCo ticks compile the
described robots' law and layout loops of ``sim/planar_compiled.py`` into ``sim/mujoco_kernel.py``, and
``sim/compliant_kernel.py`` compiles the contact law's impedance and reference gains of ``sim/compliant_law.py``)."""


def cache_dir(root: Path | None = None) -> Path:
    """numba's cache folder for the kernel: named by a hash of every file in :data:`KERNEL_SOURCES`.

    numba checks only the file of each cached function, so an edit of the shared closed
    form alone would leave a stale kernel; a new folder per source state cannot.  Under
    ``NUMBA_CACHE_DIR`` when that is set, else the package's ``sim/__pycache__``.
    """
    root = Path(__file__).resolve().parents[1] if root is None else Path(root)
    digest = hashlib.sha256()
    for rel in KERNEL_SOURCES:
        digest.update((root / rel).read_bytes())
    base = Path(os.environ["NUMBA_CACHE_DIR"]) if os.environ.get("NUMBA_CACHE_DIR") else root / "sim" / "__pycache__"
    return base / f"walker_mj-kernel-{digest.hexdigest()[:16]}"


def _kernel():
    """The kernel module, or None where numba is missing (the reason in ``_WHY``)."""
    global _k, _WHY
    if _k is None and not _WHY:
        _k, _WHY = load("kernel")
    return _k


def load(name: str):
    """(module, '') for the compiled module ``walker_mj.sim.NAME`` (one of :data:`KERNEL_SOURCES`), imported
    with numba's cache in :func:`cache_dir`; (None, why) where numba is missing or cannot cache here."""
    try:  # numba is optional (walker_mj[fast])
        import numba  # numba's import takes about a second: only when the compiled path runs
    except ImportError as exc:
        return None, f"numba is not installed ({exc}); install walker_mj[fast]"
    before = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(cache_dir())  # read when the module's functions are decorated
    try:
        module = importlib.import_module(f"walker_mj.sim.{name}")
    except RuntimeError as exc:  # numba found no writable cache folder (read-only install, unwritable HOME)
        if "cannot cache" not in str(exc):
            raise
        sys.modules.pop(f"walker_mj.sim.{name}", None)
        why = f"numba cannot cache the compiled kernel here ({exc})"
        warnings.warn(
            f"{why}: the ideal engine uses the Fortran DOP853 path (the same figures to the "
            f"integration tolerance, slower); set NUMBA_CACHE_DIR to a writable folder to compile it",
            RuntimeWarning,
            stacklevel=3,
        )
        return None, why
    finally:
        numba.config.CACHE_DIR = before
    return module, ""


def available() -> bool:
    """Whether the compiled kernel can be used (numba importable)."""
    return _kernel() is not None


def unavailable() -> str:
    """'' where the kernel imports, else why it does not."""
    return "" if _kernel() is not None else _WHY


def why_not(controller) -> str:
    """'' when the kernel can run ``controller``, else the reason."""
    if not isinstance(controller, HZDController):
        return f"the compiled kernel runs the HZD law only, not {type(controller).__name__}"
    for name in ("torque", "scalar", "constraint"):
        if getattr(type(controller), name) is not getattr(HZDController, name):
            return f"{type(controller).__name__} overrides HZDController.{name}"
    return _WHY if _kernel() is None else ""


def plant_array(model: ThreeLinkModel) -> np.ndarray:
    """The plant layout ``pp`` of :mod:`walker_mj.sim.kernel` for ``model``."""
    p = [float(x) for x in model._p1]
    g, rho, r, m = float(model.params.g), float(model.rho), float(model.params.r), float(model.m_total)
    out = np.array([*closed_form_constants(model), *p, m * g, rho, r - rho, m * rho, r], dtype=float)
    return out


class CompiledPhases:
    """Phases of one run of the ideal engine on the kernel: the plant ``model`` under ``controller``.

    The controller's impact-aware correction is read at the start of every phase (the
    engine arms it with ``on_impact`` before), and its saturation statistics are updated
    after every phase, as the Python law updates them at every call.
    """

    def __init__(self, model: ThreeLinkModel, controller: HZDController) -> None:
        why = why_not(controller)
        if why:
            raise ValueError(why)
        self.controller = controller
        self.pp = plant_array(model)
        self.lp = law_array(controller)
        self.bz = bezier_array(controller)
        self.stats = np.zeros(3)

    def _begin(self) -> None:
        arm_law(self.lp, self.controller)
        self.stats[:] = 0.0

    def _end(self) -> None:
        c = self.controller
        c.n_saturated += int(self.stats[1])
        if c.torque_limit is not None and self.stats[2] > c.demand_peak:
            c.demand_peak = float(self.stats[2])

    def run(
        self,
        y0,
        t0: float,
        t_max: float,
        rtol: float,
        atol: float,
        mu: float | None,
        fall_height: float,
        arm: float,
        floor_tol: float,
        max_points: int = 4000,
    ) -> Phase:
        """One phase from (t0, y0) (see :func:`walker_mj.sim.kernel.run_phase`) as a :class:`Phase`."""
        rows = max_points + 2
        T, Y, F, U = np.empty(rows), np.empty((rows, 6)), np.empty((rows, 6)), np.empty((rows, 2))
        self._begin()
        outcome, detail, n, value = _k.run_phase(
            np.asarray(y0, dtype=float),
            float(t0),
            float(t_max),
            float(rtol),
            float(atol),
            self.lp,
            self.bz,
            self.pp,
            math.inf if mu is None else float(mu),
            float(fall_height),
            float(arm),
            float(floor_tol),
            int(max_points),
            float(EVALS_PER_STEP * max_points),
            T,
            Y,
            F,
            U,
            self.stats,
        )
        self._end()
        kind, event = _describe(outcome, detail, value, T[n - 1], mu, max_points)
        return Phase(
            t=T[:n].copy(),
            y=Y[:n].copy(),
            f=F[:n].copy(),
            u=U[:n].copy(),
            outcome=kind,
            event=event,
            t_end=float(T[n - 1]),
            y_end=Y[n - 1].copy(),
        )

    def loads(self, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(torques (n, 2) [N m], stance ground force (n, 2) [N]) at sampled states xs (n, 6)."""
        xs = np.ascontiguousarray(xs, dtype=float)
        us, grf = np.empty((xs.shape[0], 2)), np.empty((xs.shape[0], 2))
        self._begin()
        _k.sample_loads(xs, self.lp, self.bz, self.pp, self.stats, us, grf)
        self._end()
        return us, grf


def _describe(outcome: int, detail: int, value: float, t: float, mu: float | None, max_points: int):
    """(Phase.outcome, Phase.event) of a kernel result, in the Fortran path's words."""
    if outcome == _k.EVENT:
        return "event", EVENT_NAMES[detail]
    if outcome == _k.T_MAX:
        return "t_max", ""
    if outcome == _k.STOPPED:
        if detail == _k.LIFT_OFF:
            return "stopped", f"stance foot lifts off at t={t:.4f} s (normal force {value:.4g} N)"
        return "stopped", f"stance foot slips at t={t:.4f} s (|Fx/Fy| = {value:.3g} > mu = {mu:g})"
    return "failed", {
        _k.NONFINITE: "non-finite state or rates",
        _k.POINTS: f"more than {max_points} integrator steps in one step (work budget)",
        _k.EVALS: (f"{int(value)}" if math.isfinite(value) else "too many")  # the batch passes no count (nan)
        + " right-hand-side evaluations without finishing the step (work budget)",
        _k.SMALL_STEP: "step size became too small",
    }[detail]


def step_batch(
    model: ThreeLinkModel,
    controller: HZDController,
    q_plus: np.ndarray,
    dq_plus: np.ndarray,
    rtol: float = 1e-9,
    atol: float = 1e-9,
    t_max: float = 2.0,
    mu: float | None = None,
    max_points: int = 4000,
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """One single-support phase from each of N post-impact states, in one compiled call.

    For the analyses that integrate many nearby trajectories (the finite-difference
    Poincare map): each start arms the controller's impact-aware correction as the
    engine's ``on_impact`` would (the controller is left armed for the last start).

    Args:
        model: The plant; controller: an :class:`HZDController` the kernel can run.
        q_plus, dq_plus: (N, 3) post-impact states [rad, rad/s].

    Returns:
        (pre-impact states (N, 6) at the armed touchdown, phase durations (N,) [s],
        per start '' or why the phase did not end in an armed touchdown, in the engine's words).
    """
    phases = CompiledPhases(model, controller)
    q_plus, dq_plus = np.atleast_2d(q_plus).astype(float), np.atleast_2d(dq_plus).astype(float)
    n = q_plus.shape[0]
    LP = np.empty((n, phases.lp.size))
    for i in range(n):
        controller.on_impact(q_plus[i], dq_plus[i])
        arm_law(phases.lp, phases.controller)
        LP[i] = phases.lp
    y_end, t_end, codes, stats = np.empty((n, 6)), np.empty(n), np.empty((n, 2), dtype=np.int64), np.zeros((n, 3))
    _k.run_batch(
        np.ascontiguousarray(np.hstack([q_plus, dq_plus])),
        LP,
        phases.bz,
        phases.pp,
        float(t_max),
        float(rtol),
        float(atol),
        math.inf if mu is None else float(mu),
        FALL_HIP * float(model.params.r),
        ARM_DISTANCE,
        FLOOR_TOLERANCE,
        int(max_points),
        float(EVALS_PER_STEP * max_points),
        y_end,
        t_end,
        codes,
        stats,
    )
    phases.stats = np.array([stats[:, 0].sum(), stats[:, 1].sum(), stats[:, 2].max(initial=0.0)])
    phases._end()
    plant = ScalarPlant(model)
    why = [
        _batch_reason(o, d, t, mu, max_points)
        if (o, d) != (_k.EVENT, _k.ARM)
        else arming_outcome(plant.foot_height(y[0], y[1]), plant.foot_height_rate(y[0], y[1], y[3], y[4]), t)[1]
        for (o, d), t, y in zip(codes.tolist(), t_end.tolist(), y_end.tolist())
    ]
    return y_end, t_end, why


def _batch_reason(outcome: int, detail: int, t: float, mu: float | None, max_points: int) -> str:
    """'' for an armed touchdown, else why the phase ended otherwise (not for an ARM event)."""
    if outcome == _k.EVENT:
        return "" if detail == _k.TOUCH else f"{'fell' if detail == _k.FALL else 'stance leg reversed'} at t={t:.3f} s"
    if outcome == _k.T_MAX:
        return f"no impact within {t:.2f} s"
    if outcome == _k.STOPPED:
        return f"the stance foot {'lifts off' if detail == _k.LIFT_OFF else 'slips'} at t={t:.4f} s"
    return _describe(outcome, detail, math.nan, t, mu, max_points)[1]
