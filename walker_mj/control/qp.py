"""An exact solver for the CLF-QP's small fixed-size problem: two decision variables and a relaxation.

The problem (:mod:`walker_mj.control.clf_qp` builds it in the output accelerations x = mu)::

    minimise   |x - r|^2 + p delta^2
    subject to g . x <= h + delta          (the relaxed CLF condition)
               a_k . x <= b_k, k = 1..m    (motor box, unilateral normal force, friction cone)

over x in R^2 and delta (delta >= 0 comes for free: a negative delta is never better).  The
relaxation eliminates in closed form (delta = max(0, g . x - h)), which leaves the convex, C^1,
piecewise-quadratic f(x) = |x - r|^2 + p max(0, g . x - h)^2 on the polygon of the linear
constraints.  The solver is exact in a finite number of operations:

1. the polygon is the motor box (a parallelogram given by its corners) clipped by the other
   half-planes (Sutherland-Hodgman, each edge labelled by the constraint that makes it);
2. f's unconstrained minimiser is r where g . r <= h, else the minimiser of the penalised
   quadratic, r - p (g . r - h) / (1 + p |g|^2) g; if it lies in the polygon it is the answer;
3. otherwise the answer lies on the boundary: on each edge f is a convex 1-D piecewise
   quadratic whose minimum is at one of three candidates (each piece's clamped stationary
   point and the clamped kink), and the best edge wins.

An empty polygon (the contact half-planes exclude the whole box) is reported, and the caller
decides what to drop.  The answer is the same as any QP library's to rounding
(tests/test_clf_qp.py checks it against one on random problems, infeasible ones included);
scripts/bench_qp.py times it against the libraries side by side.
"""

from __future__ import annotations

INFEASIBLE = -1
"""Status of a problem whose polygon is empty."""

_EPS = 1e-12


def clip(poly: list, a0: float, a1: float, b: float, label: int) -> list:
    """The convex polygon ``poly`` (vertices (x0, x1, label of the edge to the next vertex))
    cut by the half-plane a . x <= b; the new edge along a . x = b carries ``label``."""
    out = []
    n = len(poly)
    tol = _EPS * (abs(b) + 1.0)
    for i in range(n):
        px, py, lab = poly[i]
        qx, qy, _ = poly[(i + 1) % n]
        sp = a0 * px + a1 * py - b
        sq = a0 * qx + a1 * qy - b
        if sp <= tol:
            out.append((px, py, lab))
            if sq > tol:  # leaving: the cut point starts the new edge
                t = sp / (sp - sq)
                out.append((px + t * (qx - px), py + t * (qy - py), label))
        elif sq <= tol:  # entering: the cut point starts the rest of the old edge
            t = sp / (sp - sq)
            out.append((px + t * (qx - px), py + t * (qy - py), lab))
    return out


def _f(x0, x1, obj):
    """The eliminated objective |x - r|^2 + p max(0, g . x - h)^2, obj = (r0, r1, g0, g1, h, p)."""
    r0, r1, g0, g1, h, p = obj
    e = g0 * x0 + g1 * x1 - h
    return (x0 - r0) ** 2 + (x1 - r1) ** 2 + (p * e * e if e > 0.0 else 0.0)


def _clamp(t: float) -> float:
    return 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)


def _edge_min(v, d, obj):
    """(f, t) of f's minimum on the segment v + t d, t in [0, 1] (v, d: points (x0, x1); obj as :func:`_f`'s)."""
    (vx, vy), (dx, dy) = v, d
    r0, r1, g0, g1, h, p = obj
    ex, ey = vx - r0, vy - r1
    dd = dx * dx + dy * dy
    if dd <= 0.0:
        return _f(vx, vy, obj), 0.0
    gv, gd = g0 * vx + g1 * vy - h, g0 * dx + g1 * dy
    ed = ex * dx + ey * dy
    cands = (_clamp(-ed / dd), _clamp(-(ed + p * gd * gv) / (dd + p * gd * gd)), _clamp(-gv / gd) if gd != 0.0 else 0.0)
    best, tb = 1e300, 0.0
    for t in cands:
        f = _f(vx + t * dx, vy + t * dy, obj)
        if f < best:
            best, tb = f, t
    return best, tb


def unconstrained(r0: float, r1: float, g0: float, g1: float, h: float, p: float) -> tuple[float, float]:
    """The minimiser of |x - r|^2 + p max(0, g . x - h)^2 without the linear constraints."""
    e = g0 * r0 + g1 * r1 - h
    if e <= 0.0:
        return r0, r1
    k = p * e / (1.0 + p * (g0 * g0 + g1 * g1))
    return r0 - k * g0, r1 - k * g1


def solve(
    r0: float, r1: float, g0: float, g1: float, h: float, p: float, box: list, planes: list
) -> tuple[float, float, float, int, int]:
    """Minimise |x - r|^2 + p max(0, g . x - h)^2 over ``box`` cut by ``planes``.

    Args:
        r0, r1: The preferred point r.
        g0, g1, h: The relaxed condition g . x <= h + delta.
        p: Weight of the relaxation (> 0).
        box: The bounded convex polygon every answer must lie in (vertices (x0, x1, label) in
            cyclic order, each with the label of the edge to the next one).
        planes: Further half-planes (a0, a1, b, label): a . x <= b.

    Returns:
        (x0, x1, delta, active, status): the minimiser, its relaxation delta = max(0, g . x - h),
        the bit mask of the labels of the constraints active there (bit ``label``), and the
        number of polygon vertices (:data:`INFEASIBLE` when the polygon is empty, x = r then).
    """
    poly = box
    for a0, a1, b, lab in planes:
        poly = clip(poly, a0, a1, b, lab)
        if not poly:
            return r0, r1, 0.0, 0, INFEASIBLE
    x0, x1 = unconstrained(r0, r1, g0, g1, h, p)
    if _feasible(box, planes, x0, x1):  # on the constraints themselves: the clipped polygon may have slivers
        return x0, x1, max(0.0, g0 * x0 + g1 * x1 - h), 0, len(poly)
    n = len(poly)
    best, ib, tb = 1e300, 0, 0.0
    for i in range(n):
        vx, vy, _ = poly[i]
        wx, wy, _ = poly[(i + 1) % n]
        v, t = _edge_min((vx, vy), (wx - vx, wy - vy), (r0, r1, g0, g1, h, p))
        if v < best:
            best, ib, tb = v, i, t
    vx, vy, lab = poly[ib]
    wx, wy, _ = poly[(ib + 1) % n]
    x0, x1 = vx + tb * (wx - vx), vy + tb * (wy - vy)
    active = 1 << lab
    if tb <= 1e-9:
        active |= 1 << poly[ib - 1][2]
    elif tb >= 1.0 - 1e-9:
        active |= 1 << poly[(ib + 1) % n][2]
    return x0, x1, max(0.0, g0 * x0 + g1 * x1 - h), active, n


def _feasible(box: list, planes: list, x0: float, x1: float) -> bool:
    """Whether (x0, x1) is in ``box`` and meets every half-plane of ``planes`` (to clip's tolerance).

    Tested on the constraints, not on the clipped polygon: where several half-planes meet at one point
    (the friction cone's apex, F = 0, lies on the normal-force bound and both cone faces) the polygon
    has edges of rounding length whose direction is noise, and a test on them could put an interior
    point outside (the CLF-QP then jumped to the boundary at its stand-in box without a torque limit)."""
    if not _inside(box, x0, x1):
        return False
    for a0, a1, b, _ in planes:
        if a0 * x0 + a1 * x1 - b > _EPS * (abs(b) + 1.0):
            return False
    return True


def _inside(poly: list, x0: float, x1: float) -> bool:
    """Whether (x0, x1) lies in the convex polygon (either orientation, boundary included)."""
    n = len(poly)
    if n < 3:
        return False
    sign = 0.0
    for i in range(n):
        px, py, _ = poly[i]
        qx, qy, _ = poly[(i + 1) % n]
        c = (qx - px) * (x1 - py) - (qy - py) * (x0 - px)
        scale = 1e-12 * (abs(qx - px) + abs(qy - py)) * (abs(x0 - px) + abs(x1 - py) + 1.0)
        if abs(c) <= scale:
            continue
        if sign == 0.0:
            sign = c
        elif (c > 0.0) != (sign > 0.0):
            return False
    return True
