"""Independent symbolic Euler-Lagrange derivation (sympy) of the seed's model."""

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

from oracle.three_link import ThreeLinkModel  # noqa: E402
from walker_mj.params import WalkerParams  # noqa: E402

from conftest import random_params  # noqa: E402


def _symbolic_model():
    """D, C (Christoffel symbols, seed eq. 14), G (eq. 15) from the seed's printed kinematics."""
    q1, q2, q3 = q = sp.symbols("q1 q2 q3")
    dq = sp.symbols("dq1 dq2 dq3")
    r, l, m, mh, mt, g = sp.symbols("r l m m_h m_t g", positive=True)
    # the seed's forward kinematics, section II.A, exactly as printed
    P = {
        "m1": (m, sp.Matrix([-r * sp.sin(q1) / 2, r * sp.cos(q1) / 2])),
        "m2": (m, sp.Matrix([r * (sp.sin(q1 + q2) - 2 * sp.sin(q1)) / 2, -r * (sp.cos(q1 + q2) - 2 * sp.cos(q1)) / 2])),
        "mh": (mh, sp.Matrix([-r * sp.sin(q1), r * sp.cos(q1)])),
        "mt": (mt, sp.Matrix([l * sp.sin(q1 + q3) - r * sp.sin(q1), r * sp.cos(q1) - l * sp.cos(q1 + q3)])),
    }
    qv, dqv = sp.Matrix(q), sp.Matrix(dq)
    K = 0
    V = 0
    for mass, pos in P.values():
        vel = pos.jacobian(qv) * dqv
        K += sp.Rational(1, 2) * mass * (vel.T * vel)[0]
        V += mass * g * pos[1]
    D = sp.hessian(K, dq)  # eq. 12
    C = sp.zeros(3, 3)
    for k in range(3):
        for j in range(3):
            C[k, j] = sum(
                sp.Rational(1, 2) * (sp.diff(D[k, j], q[i]) + sp.diff(D[k, i], q[j]) - sp.diff(D[i, j], q[k])) * dq[i]
                for i in range(3)
            )
    G = sp.Matrix([sp.diff(V, qi) for qi in q])
    args = (q, dq, (r, l, m, mh, mt, g))
    return (sp.lambdify(args, D, "numpy"), sp.lambdify(args, C, "numpy"), sp.lambdify(args, G, "numpy"))


def test_D_C_G_equal_symbolic_derivation(rng):
    """D, C and G equal an independent sympy Euler-Lagrange derivation at random states (1e-10)."""
    fD, fC, fG = _symbolic_model()
    for params in [WalkerParams()] + [random_params(rng) for _ in range(3)]:
        model = ThreeLinkModel(params)
        p = (params.r, params.l, params.m, params.m_hip, params.m_torso, params.g)
        for _ in range(10):
            q = rng.uniform(-np.pi, np.pi, 3)
            dq = rng.normal(scale=3.0, size=3)
            D = np.array(fD(q, dq, p), dtype=float)
            C = np.array(fC(q, dq, p), dtype=float)
            G = np.array(fG(q, dq, p), dtype=float).ravel()
            np.testing.assert_allclose(model.D(q), D, atol=1e-10 * max(1.0, np.abs(D).max()))
            np.testing.assert_allclose(model.C(q, dq), C, atol=1e-10 * max(1.0, np.abs(C).max()))
            np.testing.assert_allclose(model.G(q), G, atol=1e-10 * max(1.0, np.abs(G).max()))
