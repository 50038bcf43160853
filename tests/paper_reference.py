"""Independent plain-SymPy derivation of the paper's Section 5 quantities.

This module rebuilds the three-link arm of Le, Nguyen & Nguyen (2020),
Section 5, from first principles, using nothing from krondyn, so that both
the paper's printed formulas (``tests/paper_printed.py``) and krondyn's
derivation can be checked against it.

Model (Table 1, Figure 2, eq. 60):

* standard DH, ``T_{i-1,i} = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` with
  joint 1: theta = q1, d = l0, a = 0,  alpha = -pi/2;
  joint 2: theta = q2, d = 0,  a = l1, alpha = 0;
  joint 3: theta = q3, d = 0,  a = l2, alpha = 0
  (Table 1 leaves d_1, a_1 and alpha_2 blank; these values follow Figure 2
  and eq. 56);
* centroids in the link frames ``r_C`` from (60);
* inertia about the centroid, axes parallel to the link frame,
  ``I_i = diag(Iixx, Iiyy, Iizz)``;
* gravity ``g0 = [0, 0, -g]`` in the base frame.

Computed quantities (paper equation in brackets):
``T_0_i`` (15), ``R_0_i``, ``omega_i`` from ``S(omega_i) = R^T Rdot`` (10),
``J_R_i`` (25), ``p_C0_i`` (14), ``J_T0_i`` (24), ``M`` (28), ``C`` from
Christoffel symbols of the first kind (equal to (52)), ``P`` (17),
``g = (dP/dq)^T`` (45), and ``Mdot - 2C`` with ``Mdot = sum_k dM/dq_k qd_k``.

``reference()`` returns a dict with the same keys as
``paper_printed.PRINTED`` (scalar ``M``/``C``/``Mdot - 2C`` entries are
``"M11"``, ``"C12"``, ``"Mdot_minus_2C_13"``, ...), plus the full matrices
``"M"``, ``"C"`` and ``"Mdot_minus_2C"``.  To stay fast, entries are tidied
with a cheap rule-based simplifier (``_tidy``: sin^2 -> 1 - cos^2 and Fu's
TR10i) and only the small ``omega_i`` entries go through ``trigsimp``;
``C`` and ``Mdot - 2C`` are returned expanded.  Compare results with
``simplify(a - b) == 0``, after ``expand_trig``, or numerically.  The result
is cached; a call takes about 1-2 s.
"""

import functools

import sympy as sp
from sympy.simplify.fu import TR10i

# Plain (assumption-free) symbols named as in krondyn/robots/paper-3link.yaml;
# they compare equal to the ones of tests/paper_printed.py and to sympified
# krondyn (SymEngine) symbols.  Defined here so this module imports nothing
# from the test suite.
q1, q2, q3 = sp.symbols("q1 q2 q3")
qd1, qd2, qd3 = sp.symbols("qd1 qd2 qd3")
l0, l1, l2 = sp.symbols("l0 l1 l2")
r0, r1, r2 = sp.symbols("r0 r1 r2")
m1, m2, m3 = sp.symbols("m1 m2 m3")
I1xx, I1yy, I1zz = sp.symbols("I1xx I1yy I1zz")
I2xx, I2yy, I2zz = sp.symbols("I2xx I2yy I2zz")
I3xx, I3yy, I3zz = sp.symbols("I3xx I3yy I3zz")
g = sp.symbols("g")

__all__ = ["reference", "dh", "DH_TABLE"]

Q = sp.Matrix([q1, q2, q3])
QD = sp.Matrix([qd1, qd2, qd3])

#: (theta, d, a, alpha) per joint, standard DH
DH_TABLE = (
    (q1, l0, 0, -sp.pi / 2),
    (q2, 0, l1, 0),
    (q3, 0, l2, 0),
)
R_C = (
    sp.Matrix([0, l0 - r0, 0]),
    sp.Matrix([r1 - l1, 0, 0]),
    sp.Matrix([r2 - l2, 0, 0]),
)
MASSES = (m1, m2, m3)
INERTIAS = (
    sp.diag(I1xx, I1yy, I1zz),
    sp.diag(I2xx, I2yy, I2zz),
    sp.diag(I3xx, I3yy, I3zz),
)
G0 = sp.Matrix([0, 0, -g])


def dh(theta, d, a, alpha):
    """Standard DH transform Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    ct, st = sp.cos(theta), sp.sin(theta)
    ca, sa = sp.cos(alpha), sp.sin(alpha)
    return sp.Matrix([
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0, sa, ca, d],
        [0, 0, 0, 1],
    ])


def _time_derivative(expr):
    """d/dt of an expression in q: sum_k d(expr)/dq_k qd_k (Theorem 2)."""
    return sum((sp.diff(expr, qk) * qdk for qk, qdk in zip(Q, QD)), sp.Integer(0))


def _is_sin_squared(x):
    return x.is_Pow and x.exp == 2 and isinstance(x.base, sp.sin)


def _tidy(expr):
    """Cheap, deterministic trig tidy-up (a fast stand-in for trigsimp).

    Expand, rewrite every sin(x)**2 as 1 - cos(x)**2 (so that
    sin^2 + cos^2 cancels), fold products into angle sums with Fu's rule
    TR10i (c2 c3 - s2 s3 -> cos(q2 + q3), ...), and pull out common factors.
    Full ``trigsimp`` gives the same results here but is much slower.
    """
    e = sp.expand(expr)
    e = sp.expand(e.replace(_is_sin_squared, lambda x: 1 - sp.cos(x.base.args[0]) ** 2))
    return sp.factor_terms(TR10i(e))


def _simp(m):
    """Tidy every entry of a matrix (see ``_tidy``)."""
    return m.applyfunc(_tidy)


def reference():
    """Derive all Section 5 quantities; see the module docstring.

    Returns a new dict each call (the derivation itself is cached); matrices
    are ``sympy.ImmutableMatrix``.
    """
    return dict(_derive())


@functools.lru_cache(maxsize=None)
def _derive():
    out = {}
    n = 3
    T = sp.eye(4)
    J_T, J_R = [], []
    for i, (row, r_c) in enumerate(zip(DH_TABLE, R_C), start=1):
        T = _simp(T * dh(*row))
        R = T[:3, :3]
        # (10): S(omega_i) = R^T Rdot
        S = _simp(R.T * R.applyfunc(_time_derivative))
        assert _simp(S + S.T) == sp.zeros(3, 3), "S(omega) not skew"
        omega = sp.Matrix([S[2, 1], S[0, 2], S[1, 0]]).applyfunc(sp.trigsimp)
        JR = omega.jacobian(QD)
        # (14): centroid in the base frame
        p_c = _simp((T * r_c.col_join(sp.Matrix([1])))[:3, :])
        JT = _simp(p_c.jacobian(Q))
        out[f"T_0_{i}"] = T
        out[f"R_0_{i}"] = R
        out[f"omega_{i}"] = omega
        out[f"J_R_{i}"] = JR
        out[f"r_C_{i}"] = r_c
        out[f"p_C0_{i}"] = p_c
        out[f"J_T0_{i}"] = JT
        J_T.append(JT)
        J_R.append(JR)

    # (28) generalized inertia matrix
    Mm = sp.zeros(n, n)
    for m_i, I_i, JT, JR in zip(MASSES, INERTIAS, J_T, J_R):
        Mm += m_i * JT.T * JT + JR.T * I_i * JR
    # tidy so that M (and hence C, Mdot) reads like (64)-(65): no q1,
    # c2 c23 + s2 s23 folded into c3, ...
    Mm = _simp(Mm)

    # C from Christoffel symbols of the first kind (equal to eq. 52)
    dM = [Mm.diff(qk) for qk in Q]
    C = sp.zeros(n, n)
    for i in range(n):
        for j in range(n):
            C[i, j] = sp.expand(sum(
                (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * QD[k] / 2
                for k in range(n)
            ))

    # (17) potential energy, (45) gravity vector
    P = sp.expand(-sum(
        (m_i * (G0.T * out[f"p_C0_{i}"])[0, 0] for i, m_i in enumerate(MASSES, 1)),
        sp.Integer(0),
    ))
    gvec = sp.Matrix([sp.diff(P, qk) for qk in Q])

    Mdot = Mm.applyfunc(_time_derivative)
    D = (Mdot - 2 * C).applyfunc(sp.expand)

    out["M"], out["C"], out["Mdot_minus_2C"] = Mm, C, D
    for i in range(n):
        for j in range(n):
            out[f"M{i + 1}{j + 1}"] = Mm[i, j]
            out[f"C{i + 1}{j + 1}"] = C[i, j]
            out[f"Mdot_minus_2C_{i + 1}{j + 1}"] = D[i, j]
    out["P"] = P
    out["g"] = gvec
    return {
        k: sp.ImmutableMatrix(v) if isinstance(v, sp.MatrixBase) else v
        for k, v in out.items()
    }
