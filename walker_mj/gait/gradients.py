"""Cost and constraint Jacobians of the gait design in one tangent pass (no SLSQP finite differences).

Forward mode through the closed-form hybrid zero dynamics: every quantity of
:func:`walker_mj.gait.zero_dynamics.evaluate_alpha` carries its derivatives with
respect to all n decision variables at once (a leading axis of length n), pushed
through the same algebra (Bernstein matrices, the cumulative-Simpson operator,
the fixed point zeta* = Phi / (1 - delta^2), dq1 = -sqrt(2 zeta) / I, the torques,
the ground force, the step time).  The model's closed forms (D, G, H, the ground
force, the swing-foot position) have analytic tangents here; the swing foot's
touchdown velocity and the decision-vector completion (impact invariance,
mid-stance coefficient) are differentiated along each direction by central
differences (smooth closed forms, error ~1e-10 relative).

The cost and constraints are then differentiated *through the problem's own
functions*: the tangent of every :class:`ZeroDynamics` field is applied as a
small central perturbation of the fields and ``problem.from_zero_dynamics`` is
called on the perturbed records, so whatever the cost and the constraint
functions compute from the orbit, the Jacobian follows (a test compares it with
finite differences of ``problem.vector``).
"""

from __future__ import annotations

import numpy as np

from walker_mj.gait.decision import complete
from walker_mj.gait.zero_dynamics import ZETA_FLOOR, ZeroDynamics, evaluate_alpha
from walker_mj.model.three_link import RELABEL

EPS = 1e-5
"""Central-difference step along a (normalised) tangent direction."""


def _dir(fn, args, tans, eps: float = EPS):
    """Directional derivative of fn at args along each tangent (leading axis n), by central differences."""
    n = tans[0].shape[0]
    scale = np.ones(n)
    for t in tans:
        scale = np.maximum(scale, np.max(np.abs(t.reshape(n, -1)), axis=1))
    h = (eps / scale).reshape((n,) + (1,) * (tans[0].ndim - 1))
    plus = fn(*(a + h * t for a, t in zip(args, tans)))
    minus = fn(*(a - h * t for a, t in zip(args, tans)))
    hh = h.reshape((n,) + (1,) * (np.ndim(plus) - 1))
    return (plus - minus) / (2.0 * hh)


_W = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [1.0, 0.0, 1.0]])
"""phi = W q: absolute angles of stance leg, swing leg and torso (the model's convention)."""


def _D_tangent(model, q, q_t):
    """dD along q_t (analytic): D = W^T (P cos(phi_k - phi_l)) W, so dD = W^T (-P sin(dphi) d(dphi)) W."""
    ph, ph_t = q @ _W.T, q_t @ _W.T
    dphi = ph[..., :, None] - ph[..., None, :]
    dphi_t = ph_t[..., :, None] - ph_t[..., None, :]
    return _W.T @ (-model._P * np.sin(dphi) * dphi_t) @ _W


def _H_tangent(model, q, dq, q_t, dq_t):
    """dH along (q_t, dq_t) (analytic): H = W^T (sum_l P_kl sin(phi_k - phi_l) w_l^2 - g p_k sin phi_k)."""
    ph, w, ph_t, w_t = q @ _W.T, dq @ _W.T, q_t @ _W.T, dq_t @ _W.T
    dphi = ph[..., :, None] - ph[..., None, :]
    dphi_t = ph_t[..., :, None] - ph_t[..., None, :]
    P = model._P
    h_t = (
        np.einsum("...kl,...l->...k", P * np.cos(dphi) * dphi_t, w * w)
        + np.einsum("...kl,...l->...k", P * np.sin(dphi), 2.0 * w * w_t)
        - model.params.g * model._p1 * np.cos(ph) * ph_t
    )
    return h_t @ _W


def _G1_tangent(model, q, q_t):
    """dG1 along q_t (analytic): G = (-g p sin phi) W, and W's first column is (1, 1, 1)."""
    ph, ph_t = q @ _W.T, q_t @ _W.T
    return -model.params.g * np.sum(model._p1 * np.cos(ph) * ph_t, axis=-1)


def _foot_tangent(model, q, q_t):
    """d(swing-foot position) along q_t (analytic): foot = r e(phi_0) - r e(phi_1), e = (-sin, cos)."""
    r = model.params.r
    ph, ph_t = q @ _W.T, q_t @ _W.T
    x_t = r * (-np.cos(ph[..., 0]) * ph_t[..., 0] + np.cos(ph[..., 1]) * ph_t[..., 1])
    y_t = r * (-np.sin(ph[..., 0]) * ph_t[..., 0] + np.sin(ph[..., 1]) * ph_t[..., 1])
    return np.stack([x_t, y_t], axis=-1)


def _force_tangent(model, q, dq, ddq, q_t, dq_t, ddq_t):
    """d(stance ground force) along (q_t, dq_t, ddq_t) (analytic), shape (n, N, 2).

    F = sum_k p_k (de(phi_k) ddphi_k - e(phi_k) w_k^2) + m_tot g e_y with e = (-sin, cos), de = (-cos, -sin)."""
    p = model._p1
    ph, w, a = q @ _W.T, dq @ _W.T, ddq @ _W.T
    ph_t, w_t, a_t = q_t @ _W.T, dq_t @ _W.T, ddq_t @ _W.T
    c, s = np.cos(ph), np.sin(ph)
    ww = w * w
    fx = p * (s * ph_t * a - c * a_t + c * ph_t * ww + 2.0 * s * w * w_t)
    fy = p * (-c * ph_t * a - s * a_t + s * ph_t * ww - 2.0 * c * w * w_t)
    return np.stack([fx.sum(-1), fy.sum(-1)], axis=-1)


def _complete_tangents(problem, x: np.ndarray, h: float = 1e-6):
    """(alpha, q1p, q1m, dqe, F2) and their derivatives wrt x (leading axis n), central differences."""
    deg = problem.settings.degree
    alpha, q1p, q1m, (dqe, F2) = complete(problem.model, x, deg)
    n = x.size
    d = {
        "alpha": np.empty((n,) + alpha.shape),
        "q1p": np.empty(n),
        "q1m": np.empty(n),
        "dqe": np.empty((n, 5)),
        "F2": np.empty((n, 2)),
    }
    for k in range(n):
        e = np.zeros(n)
        e[k] = h
        ap, pp, mp, (dp, fp) = complete(problem.model, x + e, deg)
        if np.array_equal(dp, dqe) and np.array_equal(fp, F2):
            # x_k leaves the impact alone: the completion is affine in x_k, a one-sided difference is exact
            am, pm, mm, (dm, fm), w = alpha, q1p, q1m, (dqe, F2), h
        else:
            am, pm, mm, (dm, fm) = complete(problem.model, x - e, deg)
            w = 2 * h
        for key, (a, b) in (
            ("alpha", (ap, am)),
            ("q1p", (pp, pm)),
            ("q1m", (mp, mm)),
            ("dqe", (dp, dm)),
            ("F2", (fp, fm)),
        ):
            d[key][k] = (a - b) / w
    return (alpha, q1p, q1m, dqe, F2), d


def _grid_tangents(problem, alpha, q1p, q1m, d):
    """Tangents of s-grid kinematics: dth, b, db, ddb, q, lam (each with a leading n axis)."""
    g = problem.grid
    s = g.s
    dth, dth_t = q1m - q1p, d["q1m"] - d["q1p"]
    Bt = lambda B: np.einsum("Nj,kij->kNi", B, d["alpha"])  # noqa: E731  (B @ alpha'.T per direction)
    db = g.B1 @ alpha.T / dth
    ddb = g.B2 @ alpha.T / dth**2
    t = {
        "dth": dth_t,
        "b": Bt(g.B0),
        "db": Bt(g.B1) / dth - db[None] * (dth_t / dth)[:, None, None],
        "ddb": Bt(g.B2) / dth**2 - 2.0 * ddb[None] * (dth_t / dth)[:, None, None],
    }
    t["q"] = np.concatenate([(d["q1p"][:, None] + s[None] * dth_t[:, None])[..., None], t["b"]], axis=2)
    t["lam"] = np.concatenate([np.zeros(t["db"].shape[:2] + (1,)), t["db"]], axis=2)
    return t


def zero_dynamics_tangent(problem, x: np.ndarray) -> tuple[ZeroDynamics, dict[str, np.ndarray]]:
    """The candidate's :class:`ZeroDynamics` (by the problem's own evaluation) and d(field)/dx of its fields.

    Each tangent has a leading axis over the n decision variables, then the field's shape.
    """
    m = problem.model
    (alpha, q1p, q1m, dqe_u, F2_u), d = _complete_tangents(problem, x)
    floor = 0.5 * problem.settings.dq1_min
    zd = evaluate_alpha(m, alpha, q1p, q1m, problem.grid, dq1_floor=floor, impact=(dqe_u, F2_u))
    g, t = problem.grid, _grid_tangents(problem, alpha, q1p, q1m, d)
    dth, dth_t = q1m - q1p, t["dth"]
    q, lam = zd.q, zd.lam
    D = m.D(q)
    D_t = _D_tangent(m, q, t["q"])
    I_t = np.einsum("kni,ni->kn", D_t[:, :, 0, :], lam) + np.einsum("ni,kni->kn", D[:, 0, :], t["lam"])
    G1_t = _G1_tangent(m, q, t["q"])
    dphi_t = -(G1_t * zd.I + zd.G1 * I_t) * dth - (zd.G1 * zd.I)[None] * dth_t[:, None]
    phi_t = dphi_t @ g.cumulative.T
    # impact momentum ratio delta = sigma+ / I(q-) with sigma+ = D(q+)[0] . dq+ (unit dq1-)
    qp_t = t["q"][:, -1] @ RELABEL.T
    dqp_u = RELABEL @ dqe_u[:3]
    dqp_u_t = d["dqe"][:, :3] @ RELABEL.T
    Dp0_t = _D_tangent(m, zd.q_plus, qp_t)[:, 0, :]
    sig_t = Dp0_t @ dqp_u + dqp_u_t @ m.D(zd.q_plus)[0]
    delta_t = (sig_t - zd.delta * I_t[:, -1]) / zd.I[-1]
    d2_t = 2.0 * zd.delta * delta_t
    denom = 1.0 - zd.delta2
    zm_t = (phi_t[:, -1] + zd.zeta_minus * d2_t) / denom
    zeta_t = d2_t[:, None] * zd.zeta_minus + zd.delta2 * zm_t[:, None] + phi_t
    out = {
        "q": t["q"],
        "lam": t["lam"],
        "ddb": t["ddb"],
        "I": I_t,
        "G1": G1_t,
        "phi": phi_t,
        "zeta": zeta_t,
        "delta": delta_t,
        "delta2": d2_t,
        "phi_end": phi_t[:, -1],
        "zeta_minus": zm_t,
        "q_minus": t["q"][:, -1],
        "q_plus": qp_t,
    }
    out.update(_motion_tangents(problem, zd, D, D_t, t, out, floor, dth, dth_t))
    out.update(_impact_tangents(problem, zd, dqe_u, F2_u, d, dqp_u, dqp_u_t, out))
    return zd, out


def _motion_tangents(problem, zd: ZeroDynamics, D, D_t, t, out, floor: float, dth: float, dth_t):
    """Tangents of dq1, dq, ddq, u, ground force, foot, time, period, speed, cost."""
    m, g = problem.model, problem.grid
    I, I_t, lam, ddb = zd.I, out["I"], zd.lam, zd.ddb
    Ipos = np.where(np.abs(I) > 1e-9, I, 1e-9)
    Ipos_t = np.where(np.abs(I) > 1e-9, I_t, 0.0)
    zf = np.maximum(zd.zeta, ZETA_FLOOR)
    zf_t = np.where(zd.zeta > ZETA_FLOOR, out["zeta"], 0.0)
    v = np.sqrt(2.0 * zf) / np.abs(Ipos)
    v_t = zf_t / (np.sqrt(2.0 * zf) * np.abs(Ipos)) - v * np.sign(Ipos) * Ipos_t / np.abs(Ipos)
    dq1 = zd.dq1
    dq1_t = -np.where(v > floor, v_t, 0.0)
    dq_t = t["lam"] * dq1[None, :, None] + lam[None] * dq1_t[..., None]
    Hv_t = _H_tangent(m, zd.q, zd.dq, t["q"], dq_t)
    sq, sq_t = dq1 * dq1, 2.0 * dq1 * dq1_t
    D0, D0_t = D[:, 0, :], D_t[:, :, 0, :]
    Hv = m.H(zd.q, zd.dq)
    inner = np.einsum("ni,ni->n", D0[:, 1:], ddb)
    inner_t = np.einsum("kni,ni->kn", D0_t[:, :, 1:], ddb) + np.einsum("ni,kni->kn", D0[:, 1:], t["ddb"])
    top = Hv[:, 0] + inner * sq
    top_t = Hv_t[..., 0] + inner_t * sq + inner * sq_t
    qdd1 = -top / Ipos
    qdd1_t = -top_t / Ipos + top * Ipos_t / Ipos**2
    ddq_t = t["lam"] * qdd1[None, :, None] + lam[None] * qdd1_t[..., None]
    ddq_t[..., 1:] += t["ddb"] * sq[None, :, None] + ddb[None] * sq_t[..., None]
    tau_t = np.einsum("knij,nj->kni", D_t, zd.ddq) + np.einsum("nij,knj->kni", D, ddq_t) + Hv_t
    u_t = tau_t[..., 1:]
    grf_t = _force_tangent(m, zd.q, zd.dq, zd.ddq, t["q"], dq_t, ddq_t)
    foot_t = _foot_tangent(m, zd.q, t["q"])
    dtds = dth / dq1
    dtds_t = dth_t[:, None] / dq1 - dth * dq1_t / dq1**2
    t_t = dtds_t @ g.cumulative.T
    L, P = zd.step_length, zd.step_period
    L_t, P_t = foot_t[:, -1, 0], t_t[:, -1]
    uu = np.einsum("ni,ni->n", zd.u, zd.u)
    work = float(g.simpson @ (uu * dtds))
    work_t = (2.0 * np.einsum("kni,ni->kn", u_t, zd.u) * dtds + uu * dtds_t) @ g.simpson
    return {
        "dq1": dq1_t,
        "dq": dq_t,
        "ddq": ddq_t,
        "u": u_t,
        "grf": grf_t,
        "foot": foot_t,
        "t": t_t,
        "step_length": L_t,
        "step_period": P_t,
        "speed": L_t / P - L * P_t / P**2,
        "cost": work_t / L - work * L_t / L**2,
        "dq1_minus": dq1_t[:, -1],
    }


def _impact_tangents(problem, zd: ZeroDynamics, dqe_u, F2_u, d, dqp_u, dqp_u_t, out):
    """Tangents of the pre/post-impact rates, the impulse and the foot velocities at the impact."""
    m = problem.model
    dm, dm_t = zd.dq1_minus, out["dq1_minus"]
    lam_m_t = out["lam"][:, -1]
    dq_minus_t = lam_m_t * dm + zd.lam[-1][None] * dm_t[:, None]
    dq_plus_t = dqp_u_t * dm + dqp_u[None] * dm_t[:, None]
    vt_t = _dir(
        lambda qq, vv: m.point_velocity("swing_foot", qq, vv),
        [zd.q_minus[None].repeat(dm_t.size, 0), zd.dq_minus[None].repeat(dm_t.size, 0)],
        [out["q_minus"], dq_minus_t],
    )
    return {
        "dq_minus": dq_minus_t,
        "dq_plus": dq_plus_t,
        "dq1_plus": dq_plus_t[:, 0],
        "impulse": d["F2"] * dm + F2_u[None] * dm_t[:, None],
        "v_liftoff": d["dqe"][:, 3:] * dm + dqe_u[3:][None] * dm_t[:, None],
        "v_touchdown": vt_t,
    }


def tangent_jacobians(problem, x: np.ndarray, eps: float = 1e-6):
    """(d cost/dx, d ineq/dx, d eq/dx) of ``problem`` at x, or None where the tangent pass does not apply.

    The cost and constraints are differentiated through ``problem.from_zero_dynamics``
    by central perturbations of the orbit's fields along each tangent.
    """
    x = np.asarray(x, dtype=float)
    f0, g0, e0 = problem.vector(x)
    if f0 >= 1e6:  # the problem's hopeless-candidate marker: no orbit to differentiate
        return None
    try:
        with np.errstate(all="ignore"):
            zd, tan = zero_dynamics_tangent(problem, x)
    except (ValueError, np.linalg.LinAlgError, FloatingPointError, ZeroDivisionError):
        return None  # the caller falls back to finite differences (tests assert the tangent path is taken)
    if not all(np.all(np.isfinite(v)) for v in tan.values()):
        return None
    n = x.size
    gf, Jg, Je = np.empty(n), np.empty((g0.size, n)), np.empty((e0.size, n))
    scale = np.ones(n)
    for v in tan.values():
        scale = np.maximum(scale, np.max(np.abs(v.reshape(n, -1)), axis=1))
    for k in range(n):
        h = eps / scale[k]
        fp, gp, ep = problem.from_zero_dynamics(_shift(zd, tan, k, h))
        fm, gm, em = problem.from_zero_dynamics(_shift(zd, tan, k, -h))
        gf[k] = (fp - fm) / (2 * h)
        Jg[:, k] = (gp - gm) / (2 * h)
        Je[:, k] = (ep - em) / (2 * h)
    return gf, Jg, Je


class _Shifted(ZeroDynamics):
    """An orbit record whose fields are the base record's moved by h times their tangent along x_k.

    Fields are computed when first read (the cost and constraint functions read about half of them)."""

    def __getattr__(self, name: str):
        src = self.__dict__.get("_src")
        if src is None:
            raise AttributeError(name)
        zd, tan, k, h = src
        v = getattr(zd, name)
        if name in tan:
            v = (v + h * tan[name][k]) if isinstance(v, np.ndarray) else float(v + h * tan[name][k])
        self.__dict__[name] = v
        return v


def _shift(zd: ZeroDynamics, tan: dict, k: int, h: float) -> ZeroDynamics:
    """The orbit record with every field moved by h times its derivative along x_k (lazily)."""
    out = object.__new__(_Shifted)
    out.__dict__["_src"] = (zd, tan, k, h)
    return out
