"""One continuous phase on scipy's Fortran DOP853 with event location and work budgets.

``scipy.integrate.ode('dop853')`` runs Hairer's Fortran code: the step loop, error
control and step-size selection are compiled, only the right-hand side is Python.
Its ``solout`` callback sees every accepted step; it records the step, checks the
events for a sign change and the budgets, and stops the integrator when one fires.
The event time is then located exactly (not on an interpolant): a guess from the
cubic Hermite of the event function between the two bracketing accepted points,
then Newton on the event function with the state at each iterate obtained by
integrating from the bracket's left end (one or two DOP853 steps), so the located
state is as accurate as the integration itself.

DOP853 evaluates the right-hand side at the new point last in every step, so the
right-hand side keeps its last result (``cache``) and the callback reuses it for
the accelerations, torques and ground force at each accepted point for free.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable

import numpy as np
from scipy.integrate import ode

EventFn = Callable[[list, list], tuple[float, float]]
"""(y, f) -> (g, dg/dt): an event function and its time derivative at state y with y' = f."""


@dataclasses.dataclass
class Event:
    """A terminal event g(y) = 0 crossed in ``direction`` (-1: from above, +1: from below, 0: either)."""

    name: str
    fn: EventFn
    direction: int


EVALS_PER_STEP = 40
"""Right-hand-side evaluations allowed per accepted step of the work budget (DOP853 takes
12 per step, plus rejected steps and event location)."""


class BudgetExhausted(RuntimeError):
    """The phase used up its work or wall-clock budget inside the solver."""


class ClosedLoopRHS:
    """y' = (dq, ddq) under a scalar torque law; remembers its last evaluation (y, ddq, u).

    Args:
        plant: A :class:`~walker_mj.sim.scalar_plant.ScalarPlant`.
        law: f(q1, q2, q3, dq1, dq2, dq3) -> (u2, u3) [N m].
    """

    def __init__(self, plant, law) -> None:
        self.plant = plant
        self.law = law
        self.nfev = 0
        self.cache: tuple | None = None
        self.limit = (math.inf, math.inf)  # (most evaluations, wall-clock deadline) of the phase

    def __call__(self, t: float, y) -> list:
        if self.nfev >= self.limit[0] or (self.nfev & 255 == 0 and time.perf_counter() > self.limit[1]):
            # the solver can shrink its step without ever accepting one, so the accepted-step
            # budgets of the solout callback never run: the right-hand side enforces them too
            raise BudgetExhausted(
                f"{self.nfev} right-hand-side evaluations without finishing the step (work or wall-clock budget)"
            )
        # Python floats: the law and the plant run 2-3x slower on numpy float64 scalars
        q1, q2, q3, d1, d2, d3 = y if type(y) is list else y.tolist()
        u2, u3 = self.law(q1, q2, q3, d1, d2, d3)
        a1, a2, a3 = self.plant.accel(q1, q2, q3, d1, d2, d3, u2, u3)
        self.nfev += 1
        f = [d1, d2, d3, a1, a2, a3]
        self.cache = (q1, q2, q3, d1, d2, d3, f, u2, u3)
        return f

    def at(self, y) -> tuple[list, float, float]:
        """(f, u2, u3) at state y, from the cache when y is the last state evaluated."""
        c = self.cache
        if (
            c is not None
            and c[0] == y[0]
            and c[1] == y[1]
            and c[2] == y[2]
            and c[3] == y[3]
            and c[4] == y[4]
            and c[5] == y[5]
        ):
            return c[6], c[7], c[8]
        f = self(0.0, y)
        c = self.cache
        return f, c[7], c[8]


@dataclasses.dataclass
class Phase:
    """Accepted points of one phase and how it ended.

    Attributes:
        t: Times of the accepted points [s], (N,).
        y: States (q, dq) there, (N, 6); f: their derivatives (dq, ddq), (N, 6); u: torques (N, 2) [N m].
        outcome: "event", "t_max", "stopped" (a ``check`` callback stopped it) or "failed".
        event: Name of the event that ended the phase, or the check's / failure's message.
        t_end, y_end: Where the phase ended (the located event point for "event").
    """

    t: np.ndarray
    y: np.ndarray
    f: np.ndarray
    u: np.ndarray
    outcome: str
    event: str
    t_end: float
    y_end: np.ndarray


def _solver(rhs, rtol: float, atol: float, nsteps: int, first_step: float = 0.0):
    s = ode(rhs)
    s.set_integrator("dop853", rtol=rtol, atol=atol, nsteps=nsteps, first_step=first_step)
    return s


def _advance(rhs, t0: float, y0, t1: float, rtol: float, atol: float) -> np.ndarray:
    """State at t1 integrating from (t0, y0) with the first step spanning the whole interval."""
    if t1 <= t0:
        return np.asarray(y0, dtype=float)
    s = _solver(rhs, rtol, atol, 1000, first_step=t1 - t0)
    s.set_initial_value(y0, t0)
    return np.asarray(s.integrate(t1), dtype=float)


def hermite_root(g0: float, d0: float, g1: float, d1: float, h: float) -> float:
    """Fraction tau in [0, 1] where the cubic Hermite of g (values g0, g1, rates d0, d1, span h) vanishes."""
    tau = g0 / (g0 - g1) if g0 != g1 else 0.5
    for _ in range(10):
        t2, t3 = tau * tau, tau * tau * tau
        val = g0 * (2 * t3 - 3 * t2 + 1) + h * d0 * (t3 - 2 * t2 + tau) + g1 * (3 * t2 - 2 * t3) + h * d1 * (t3 - t2)
        der = 6 * (g1 - g0) * (tau - t2) + h * d0 * (3 * t2 - 4 * tau + 1) + h * d1 * (3 * t2 - 2 * tau)
        if der == 0.0:
            break
        new = min(max(tau - val / der, 0.0), 1.0)
        if abs(new - tau) < 1e-15:
            return new
        tau = new
    return tau


def _locate(rhs, ev: Event, t0: float, y0, f0, t1: float, y1, f1, rtol: float, atol: float):
    """(t, y) of ev's zero in [t0, t1] (bracketed by a sign change), on the integrated trajectory."""
    g0, d0 = ev.fn(y0, f0)
    g1, d1 = ev.fn(y1, f1)
    te = t0 + hermite_root(g0, d0, g1, d1, t1 - t0) * (t1 - t0)
    ye = np.asarray(y1, dtype=float)
    for _ in range(5):
        ye = _advance(rhs, t0, y0, te, rtol, atol)
        yl = ye.tolist()
        g, dg = ev.fn(yl, rhs.at(yl)[0])
        if dg == 0.0 or not np.isfinite(g):
            break
        step = g / dg
        new = min(max(te - step, t0), t1)
        if abs(new - te) <= 1e-14 * max(1.0, abs(te)):
            break
        te = new
    else:
        ye = _advance(rhs, t0, y0, te, rtol, atol)
    return te, ye


class _Recorder:
    """The ``solout`` callback: records accepted points, watches events, check and budgets."""

    def __init__(self, rhs, events, check, deadline: float, max_points: int) -> None:
        self.rhs, self.events, self.check = rhs, events, check
        self.deadline, self.max_points = deadline, max_points
        self.t: list[float] = []
        self.y: list[list] = []
        self.f: list[list] = []
        self.u: list[tuple] = []
        self.g: list[float] = []
        self.fired: list[Event] = []
        self.stop = ""

    def __call__(self, t: float, y) -> int:
        yl = y.tolist()
        if self.t and t <= self.t[-1]:
            return 0  # a restart's initial point, already recorded
        f, u2, u3 = self.rhs.at(yl)
        g = [ev.fn(yl, f)[0] for ev in self.events]
        if self.t:
            for ev, a, b in zip(self.events, self.g, g):
                if (ev.direction <= 0 and a > 0.0 >= b) or (ev.direction >= 0 and a < 0.0 <= b):
                    self.fired.append(ev)
        self.t.append(t)
        self.y.append(yl)
        self.f.append(f)
        self.u.append((u2, u3))
        self.g = g
        if self.fired:
            return -1
        if not all(map(math.isfinite, f)):
            self.stop = "non-finite state or rates"
        elif self.check is not None:
            self.stop = self.check(t, yl, f, u2, u3) or ""
        if not self.stop and len(self.t) > self.max_points:
            self.stop = f"more than {self.max_points} integrator steps in one step (work budget)"
        if not self.stop and time.perf_counter() > self.deadline:
            self.stop = "wall-clock budget of the step exhausted"
        return -1 if self.stop else 0


def integrate_phase(
    rhs: ClosedLoopRHS,
    y0,
    t0: float,
    t_max: float,
    rtol: float,
    atol: float,
    events: list[Event],
    accept: Callable[[str, np.ndarray], bool] | None = None,
    check: Callable | None = None,
    max_points: int = 4000,
    wall_budget: float = 10.0,
) -> Phase:
    """Integrate y' = rhs(y) from (t0, y0) until an accepted event, ``check`` stops it, or t0 + t_max.

    Args:
        rhs: The closed-loop right-hand side.
        y0: Initial state (q, dq) [rad, rad/s].
        t0, t_max: Start time and longest phase duration [s].
        rtol, atol: DOP853 tolerances.
        events: Terminal events, watched at every accepted step.
        accept: accept(name, y_event) -> False to ignore that crossing (e.g. an unarmed touch).
        check: check(t, y, f, u2, u3) -> message to stop the phase at an accepted point, or "".
        max_points: Work budget: most accepted steps in the phase.
        wall_budget: Wall-clock budget of the phase [s].

    Returns:
        A :class:`Phase`; a failed integration (budget, non-finite state, the solver's own
        failure) has outcome "failed" and the reason in ``event``.
    """
    rec = _Recorder(rhs, events, check, time.perf_counter() + wall_budget, max_points)
    rhs.limit = (rhs.nfev + EVALS_PER_STEP * max_points, rec.deadline)
    try:
        return _integrate(rhs, rec, y0, t0, t_max, rtol, atol, accept, max_points)
    finally:
        rhs.limit = (math.inf, math.inf)


def _integrate(
    rhs: ClosedLoopRHS, rec: "_Recorder", y0, t0: float, t_max: float, rtol: float, atol: float, accept, max_points: int
) -> Phase:
    """The body of :func:`integrate_phase` (restarts after ignored events, budgets, outcomes)."""
    t_end, y_start, t_start = t0 + t_max, list(map(float, y0)), t0
    while True:
        s = _solver(rhs, rtol, atol, max(1, max_points - len(rec.t) + 2))
        s.set_solout(rec)
        s.set_initial_value(y_start, t_start)
        try:
            s.integrate(t_end)
        except BudgetExhausted as exc:
            return _phase(rec, "failed", str(exc), rec.t[-1] if rec.t else t0, np.array(rec.y[-1] if rec.y else y0))
        code = s.get_return_code()
        if rec.fired:
            hit = _first_accepted(rhs, rec, accept, rtol, atol)
            if hit is not None:
                return _phase(rec, "event", *hit)
            rec.fired = []
            t_start, y_start = rec.t[-1], rec.y[-1]
            continue
        if rec.stop:
            outcome = "stopped" if not rec.stop.startswith(("more than", "wall-clock", "non-finite")) else "failed"
            return _phase(rec, outcome, rec.stop, rec.t[-1], np.array(rec.y[-1]))
        if code < 0:
            msg = {
                -2: "integrator step budget exhausted",
                -3: "step size became too small",
                -4: "problem became stiff",
            }.get(code, f"integrator failed (code {code})")
            return _phase(rec, "failed", msg, rec.t[-1] if rec.t else t0, np.array(rec.y[-1] if rec.y else y0))
        return _phase(rec, "t_max", "", rec.t[-1], np.array(rec.y[-1]))


def _first_accepted(rhs, rec: _Recorder, accept, rtol: float, atol: float):
    """(name, t, y) of the earliest accepted event in the last bracket, or None."""
    hits = []
    for ev in rec.fired:
        te, ye = _locate(rhs, ev, rec.t[-2], rec.y[-2], rec.f[-2], rec.t[-1], rec.y[-1], rec.f[-1], rtol, atol)
        hits.append((te, ev.name, ye))
    for te, name, ye in sorted(hits, key=lambda h: h[0]):
        if accept is None or accept(name, ye):
            return name, te, ye
    return None


def _phase(rec: _Recorder, outcome: str, event: str, t_end: float, y_end: np.ndarray) -> Phase:
    """The recorded points up to t_end, with the end point (a located event) appended as a node."""
    t = list(rec.t)
    y, f, u = list(rec.y), list(rec.f), list(rec.u)
    while t and t[-1] > t_end:
        t.pop(), y.pop(), f.pop(), u.pop()
    yl = [float(v) for v in np.asarray(y_end, dtype=float)]
    if not t or t_end > t[-1]:
        fe, u2, u3 = rec.rhs.at(yl)
        t.append(float(t_end)), y.append(yl), f.append(fe), u.append((u2, u3))
    return Phase(
        t=np.array(t),
        y=np.array(y).reshape(-1, 6),
        f=np.array(f).reshape(-1, 6),
        u=np.array(u).reshape(-1, 2),
        outcome=outcome,
        event=event,
        t_end=float(t_end),
        y_end=np.array(yl),
    )


def hermite_sample(phase: Phase, ts: np.ndarray) -> np.ndarray:
    """States at times ``ts`` inside the phase, (len(ts), 6).

    Positions use the quintic Hermite on (q, dq, ddq) of the bracketing accepted
    points (error O(h^6)), rates its derivative (error O(h^5))."""
    t, y, f = phase.t, phase.y, phase.f
    if t.size < 2:
        return np.repeat(y[:1], ts.size, axis=0) if t.size else np.zeros((ts.size, 6))
    i = np.clip(np.searchsorted(t, ts, side="right") - 1, 0, t.size - 2)
    h = t[i + 1] - t[i]
    s = ((ts - t[i]) / h)[:, None]
    q0, q1, v0, v1, a0, a1 = y[i, :3], y[i + 1, :3], y[i, 3:], y[i + 1, 3:], f[i, 3:], f[i + 1, 3:]
    hh = h[:, None]
    s2, s3 = s * s, s * s * s
    s4, s5 = s3 * s, s3 * s2
    q = (
        q0 * (1 - 10 * s3 + 15 * s4 - 6 * s5)
        + q1 * (10 * s3 - 15 * s4 + 6 * s5)
        + hh * v0 * (s - 6 * s3 + 8 * s4 - 3 * s5)
        + hh * v1 * (-4 * s3 + 7 * s4 - 3 * s5)
        + hh * hh * a0 * (0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5)
        + hh * hh * a1 * (0.5 * s3 - s4 + 0.5 * s5)
    )
    # rates: the derivative of the same quintic (error O(h^5))
    v = (
        (q0 * (-30 * s2 + 60 * s3 - 30 * s4) + q1 * (30 * s2 - 60 * s3 + 30 * s4)) / hh
        + v0 * (1 - 18 * s2 + 32 * s3 - 15 * s4)
        + v1 * (-12 * s2 + 28 * s3 - 15 * s4)
        + hh * a0 * (s - 4.5 * s2 + 6 * s3 - 2.5 * s4)
        + hh * a1 * (1.5 * s2 - 4 * s3 + 2.5 * s4)
    )
    return np.concatenate([q, v], axis=1)
