"""MuJoCo's documented soft-contact law for one planar point contact, written from its documentation.

The sources (``mujoco/doc/`` of the installed package; the derivation is in ``docs/theory.md``):

* ``modeling.rst``, *Solver parameters* (``CSolverImpedance``, ``CSolverReference``, ``CSolverFriction``):
  the impedance ``d(r)`` from ``solimp`` (:func:`impedance`), the stiffness and damping of the reference
  acceleration from ``solref`` in its time-constant or direct form (:func:`reference_gains`);
* ``computation/index.rst``, *Parameters* (``soParameters``): ``R_ii = (1 - d_i) / d_i * Ahat_ii`` with
  ``Ahat`` the diagonal approximation from the bodies' inverse weights at ``qpos0``, and the reference
  acceleration ``aref_i = -b_i (J v)_i - k_i r_i`` (no ``dJ/dt v`` term); *Friction cones* (``coCones``):
  a pyramid of ``2 (condim - 1)`` edges ``J_n +- mu J_t`` or the elliptic cone; *Constraint solver*: the
  forces are the unique minimiser of ``1/2 f^T (A + R) f + f^T (a_u - aref)`` over the cone (:func:`solve`);
  *NoSlip*: the friction dimensions re-solved with ``R = 0``, the normal forces held (:func:`noslip`).

The planar walker's contact frame (a sphere on the floor plane) has its first tangent along y, which no
planar motion moves: two of the pyramid's four edges are the pure normal ``J_n``.  They carry equal forces
at the optimum, so they are one normal edge with half the edge regulariser.  In the plane the elliptic
cone ``|f_t| <= mu f_n`` is the same set as a two-edge pyramid, so both cones are one linear
complementarity problem on edge forces, solved exactly (:func:`lcp`).  What the documentation does not
spell out -- the pyramid's edge regulariser ``2 mu^2 (1 + mu^2) / impratio`` times the normal row's and
the elliptic tangent's ``1 / impratio`` -- is stated in ``docs/theory.md`` with the check that reads it
back from MuJoCo's ``efc_R`` (``tests/test_compliant.py``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

MIN_IMP, MAX_IMP = 1e-4, 0.9999
"""MuJoCo's clamp of the impedance (``mjMINIMP``, ``mjMAXIMP``: modeling.rst, *Impedance*)."""


def impedance(r: float, solimp) -> float:
    """The impedance d(r) of a residual r [m] (negative: penetration) under ``solimp``
    (dmin, dmax, width [m], midpoint, power): modeling.rst's reflected sigmoid, clamped.  Also the compiled
    kernel's (:mod:`walker_mj.sim.compliant_kernel` compiles this function: indexing, not unpacking)."""
    d0, dw, width, mid, power = solimp[0], solimp[1], solimp[2], solimp[3], solimp[4]
    x = abs(r) / width if width > 0 else 1.0
    if x >= 1.0:
        d = dw
    else:
        if power == 1:
            y = x
        elif power == 2:  # MuJoCo's default: no pow
            y = x * x / mid if x <= mid else 1.0 - (1.0 - x) * (1.0 - x) / (1.0 - mid)
        elif x <= mid:
            y = x**power / mid ** (power - 1)
        else:
            y = 1.0 - (1.0 - x) ** power / (1.0 - mid) ** (power - 1)
        d = d0 + y * (dw - d0)
    return min(max(d, MIN_IMP), MAX_IMP)


def reference_gains(solref, dmax: float, d: float) -> tuple[float, float]:
    """(k, b) of the reference acceleration aref = -b v - k r (modeling.rst, eq:solref_standard and
    eq:solref_direct); ``solref`` as MuJoCo uses it (the time constant after ``refsafe``); compiled by the kernel too."""
    a, c = solref[0], solref[1]
    if a > 0:
        return d / (dmax * dmax * a * a * c * c), 2.0 / (dmax * a)
    return -a * d / (dmax * dmax), -c / dmax


@dataclasses.dataclass(frozen=True)
class ContactLaw:
    """The foot-floor contact as MuJoCo uses it (after priority, mixing and ``refsafe``).

    Attributes:
        solref: (time constant [s], damping ratio) or (-stiffness, -damping).
        solimp: (dmin, dmax, width [m], midpoint, power).
        friction: Sliding friction coefficient mu.
        cone: "pyramidal" or "elliptic"; impratio: frictional-to-normal impedance ratio.
        noslip: NoSlip sweeps (0: off).
    """

    solref: tuple
    solimp: tuple
    friction: float
    cone: str = "pyramidal"
    impratio: float = 1.0
    noslip: int = 0

    def edges(self) -> np.ndarray:
        """E, (2, k): contact-frame (normal, tangent) force of each edge force (k = 3 pyramid, 2 elliptic)."""
        mu = self.friction
        if self.cone == "pyramidal":
            return np.array([[1.0, 1.0, 1.0], [mu, -mu, 0.0]])
        return np.array([[1.0, 1.0], [mu, -mu]])

    def rows(self, dist: float, vn: float, vt: float, tran: float):
        """(E, R_edges (k, k), R_frame (2, 2), aref of the edges (k,), b) at depth ``dist`` [m] (< 0) and
        contact-frame velocities (vn, vt); ``tran``: the translational inverse weight (diagonal approximation)."""
        d = impedance(dist, self.solimp)
        k, b = reference_gains(self.solref, self.solimp[1], d)
        E = self.edges()
        rn = (1.0 - d) / d * tran
        if self.cone == "pyramidal":
            mu = self.friction
            r_edge = 2.0 * mu * mu * (1.0 + mu * mu) * rn / self.impratio
            R_e = np.diag([r_edge, r_edge, 0.5 * r_edge])  # the two pure-normal edges as one
            R_f = np.zeros((2, 2))
            aref = -b * (E.T @ np.array([vn, vt])) - k * dist
        else:
            R_e = np.zeros((2, 2))
            R_f = np.diag([rn, rn / self.impratio])
            aref_f = np.array([-b * vn - k * dist, -b * vt])
            # the frame's reference mapped to the edges: f = E g, so the linear term is g^T E^T (a_u - aref)
            aref = E.T @ aref_f
        return E, R_e, R_f, aref, b


def lcp(M: np.ndarray, q: np.ndarray, tol: float = 1e-12, warm: dict | None = None) -> np.ndarray:
    """z >= 0 with w = M z + q >= 0 and z^T w = 0, M a P-matrix (here positive definite): Murty's
    least-index principal pivoting, exact and finite for such M.

    ``warm``: the caller's store of the last active set per problem size, read as the start and updated
    (the last step's set is usually right: one linear solve); one store per walk keeps a walk's floats
    independent of what ran before it in the process."""
    start = warm.get(len(q)) if warm is not None else None
    n = len(q)
    basis = np.zeros(n, dtype=bool) if start is None or len(start) != n else start.copy()
    scale = tol * (1.0 + float(np.abs(q).max(initial=0.0)))
    for _ in range(2**n + 1):
        z = np.zeros(n)
        if basis.any():
            z[basis] = np.linalg.solve(M[np.ix_(basis, basis)], -q[basis])
        w = M @ z + q
        bad = np.flatnonzero((basis & (z < -scale)) | (~basis & (w < -scale)))
        if not bad.size:
            if warm is not None:
                warm[n] = basis
            return np.maximum(z, 0.0)
        basis[bad[0]] = not basis[bad[0]]
    raise FloatingPointError("compliant contact: the complementarity problem did not converge")


def solve(law: ContactLaw, contacts: list, Minv: np.ndarray, a_u: np.ndarray, warm: dict | None = None):
    """Contact forces of the active contacts.

    Args:
        contacts: One ``(Jn, Jt, dist, vn, vt, tran)`` per contact (Jacobian rows in the engine's
            coordinates, depth [m], velocities [m/s], inverse weight).
        Minv: Inverse mass matrix; a_u: the unconstrained acceleration; warm: :func:`lcp`'s warm start store.

    Returns:
        (f, J): frame forces (n_c, 2) = (normal, tangent) and the stacked frame Jacobian (2 n_c, nv).
    """
    nc = len(contacts)
    J = np.empty((2 * nc, len(a_u)))
    for i, c in enumerate(contacts):
        J[2 * i], J[2 * i + 1] = c[0], c[1]
    blocks = [law.rows(c[2], c[3], c[4], c[5]) for c in contacts]
    k = blocks[0][0].shape[1]
    E, Re, Rf = np.zeros((2 * nc, k * nc)), np.zeros((k * nc, k * nc)), np.zeros((2 * nc, 2 * nc))
    for i, (E_i, R_e, R_f, _, _) in enumerate(blocks):
        E[2 * i : 2 * i + 2, k * i : k * i + k] = E_i
        Re[k * i : k * i + k, k * i : k * i + k] = R_e
        Rf[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = R_f
    JM = J @ Minv
    A = JM @ J.T
    q = E.T @ (J @ a_u) - np.concatenate([b[3] for b in blocks])
    g = lcp(E.T @ (A + Rf) @ E + Re, q, warm=warm)
    f = (E @ g).reshape(-1, 2)
    if law.noslip > 0:
        sums = [g[k * i] + g[k * i + 1] for i in range(nc)]  # the frictional edges' sum (elliptic: f_n)
        f = noslip(law, f, A, J @ a_u, [c[4] for c in contacts], [b[4] for b in blocks], sums)
    return f, J


def noslip(law: ContactLaw, f: np.ndarray, A: np.ndarray, base: np.ndarray, vt, b, sums) -> np.ndarray:
    """computation/index.rst, *NoSlip* (dual pass): Gauss-Seidel sweeps over the tangential forces with R = 0,
    the normal forces held: each tangent's acceleration ``base + A f`` is set to its reference -b v_t (the
    pyramid's opposite edges differ by exactly that), clamped to the cone ``|f_t| <= mu s`` (s: the frictional
    edges' sum, the normal force for the elliptic cone)."""
    f = f.copy()
    for _ in range(law.noslip):
        for i in range(len(vt)):
            t = 2 * i + 1
            rest = base[t] + A[t] @ f.reshape(-1) - A[t, t] * f[i, 1]
            lim = law.friction * sums[i]
            f[i, 1] = min(max((-b[i] * vt[i] - rest) / A[t, t], -lim), lim)
    return f


def max_rate(law: ContactLaw) -> float:
    """The fastest rate of the contact's reference dynamics [1/s] (sizes the continuous mode's step)."""
    a, c = law.solref
    if a > 0:
        return 2.0 / (law.solimp[1] * a) + 1.0 / (law.solimp[1] * a * c)
    return -c / law.solimp[1] + math.sqrt(-a) / law.solimp[1]
