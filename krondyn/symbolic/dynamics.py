r"""The dynamic model τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (paper §4, eqs 28–55).

* ``M`` — generalized inertia matrix, eq. (28):
  :math:`\mathbf M = \sum_i m_i (\mathbf J^0_{T_i})^T\mathbf J^0_{T_i} + \mathbf J_{R_i}^T\mathbf I_i\mathbf J_{R_i}`;
  on a tree link i adds only to the rows and columns of its support κ(i)
  (:meth:`~krondyn.robot.Robot.support`), so :math:`M_{jk}` of two joints on sibling branches
  (neither supports the other) is the exact zero, never built; C (52) and g (45) follow
  from M and P unchanged, and C's entries between sibling joints are exactly zero as well
* ``dM_dq`` — ∂M/∂q in the layout of Definition 2, n × n² (eq. 31)
* ``U``, ``V`` — eq. (53): :math:`\mathbf U = \frac{\partial\mathbf M}{\partial\mathbf q}(\mathbf 1_n\otimes\dot{\mathbf q})`,
  :math:`\mathbf V = \frac{\partial\mathbf M}{\partial\mathbf q}(\dot{\mathbf q}\otimes\mathbf 1_n)`; U = Ṁ (eq. 40)
* ``C`` — the Kronecker formula (52): :math:`\mathbf C = \tfrac12(\mathbf U + \mathbf V - \mathbf V^T)`,
  so that Ṁ − 2C = Vᵀ − V is skew-symmetric (eq. 55)
* ``C_christoffel`` — :math:`C_{ij} = \sum_k \tfrac12(\partial_k M_{ij} + \partial_j M_{ik} - \partial_i M_{jk})\dot q_k`
* ``C_factor`` — the factorisation of refs [11, 12] read off eq. (46): C' = U − Vᵀ/2 (same C q̇, not skew)
* ``P`` — potential energy, eq. (17); ``g`` = (∂P/∂q)ᵀ, eq. (45)
* ``K`` — kinetic energy ½ q̇ᵀ M q̇, eq. (27)
* actuators (optional, per link, motor-side values as in Corke's toolbox): the
  reflected rotor inertia G² Jm is added to M's diagonal, and ``viscous`` (G² B)
  and ``coulomb`` (|G| Tc+, |G| Tc−) give the joint-side friction
  τ_f = G² B q̇ + |G| Tc± (Tc+ for q̇ > 0, Tc− for q̇ < 0, zero at rest),
  kept apart from C q̇ (see ``docs/conventions.md``); ``sigmoid`` (φ1, φ2, φ3, joint side)
  adds the sigmoid friction of Gaz et al. (2019),
  τ_s = φ1/(1 + e^(−φ2(q̇+φ3))) − φ1/(1 + e^(−φ2φ3)) = φ1/2 (tanh(φ2(q̇+φ3)/2) − tanh(φ2φ3/2)),
  and :meth:`Dynamics.friction` gives the whole τ_f(q̇) as expressions.

On a floating base (:mod:`krondyn.symbolic.floating`) every quantity is over the velocity
v = [ν, q̇] (nv = n + 6; ν the base's velocity in the base frame, symbols ``vx … wz``): M (28) with
the base's six columns and the base body, ∂M/∂q over the nv coordinates (the base's blocks zero),
U, V along v, g (45) with gravity in the base frame R_WBᵀ g_W (the quaternion's symbols
``qx, qy, qz, qw``), and C = (52) + H, the base's Boltzmann–Hamel term (``hamel``), also in
``C_christoffel`` and ``C_factor``.

(52) and the Christoffel matrix are the same matrix, entry by entry:
:math:`U_{ij} = \sum_k \partial_k M_{ij}\dot q_k`, :math:`V_{ij} = \sum_k \partial_j M_{ik}\dot q_k`,
:math:`V_{ji} = \sum_k \partial_i M_{jk}\dot q_k`; ``tests/test_dynamics.py`` checks it symbolically.
"""
from __future__ import annotations

from dataclasses import dataclass

import symengine as se

from .floating import floating_gravity, floating_inertia_matrix, hamel_term, velocities
from .kinematics import Kinematics, mimic_multiplier
from .matcalc import column, identity, kron, matrix_derivative
from ..robot import Robot

__all__ = ["Dynamics", "dynamics"]

Matrix = se.ImmutableMatrix


@dataclass(frozen=True)
class Dynamics:
    """The symbolic model (SymEngine immutable matrices)."""
    robot: Robot
    kinematics: Kinematics
    M: Matrix              # (28), n×n
    dM_dq: Matrix          # Definition 2, n×n²
    U: Matrix              # (53), = Mdot (40)
    V: Matrix              # (53)
    C: Matrix              # (52)
    C_christoffel: Matrix  # Christoffel symbols of the first kind
    C_factor: Matrix       # U - V^T/2, refs [11, 12]
    g: Matrix              # (45), n×1
    P: se.Basic            # (17)
    K: se.Basic            # (27)
    viscous: Matrix        # n×1, G² B per joint (0 without actuator)
    coulomb: Matrix        # n×2, |G| Tc+, |G| Tc- per joint
    sigmoid: Matrix        # n×3, φ1, φ2, φ3 per joint (joint side; 0 without a sigmoid friction)
    #: a floating base's Boltzmann–Hamel term of C (nv × nv, in C, C_christoffel and C_factor;
    #: :mod:`krondyn.symbolic.floating`); None on a fixed base
    hamel: Matrix | None = None

    def friction(self) -> Matrix:
        r"""The joint friction τ_f(q̇), n×1, as expressions in ``qd1..qdn``:
        :math:`G^2 B\dot q + |G| T_c^\pm + \tfrac{\varphi_1}2(\tanh\tfrac{\varphi_2(\dot q+\varphi_3)}2 - \tanh\tfrac{\varphi_2\varphi_3}2)`,
        the Coulomb term as Piecewise (Tc+ for q̇ > 0, Tc− for q̇ < 0, 0 at rest)."""
        out = se.zeros(self.robot.nv, 1)                # a floating base's six rows: 0
        for i, w in enumerate(velocities(self.robot)):
            coul = se.Piecewise((self.coulomb[i, 0], w > 0), (self.coulomb[i, 1], w < 0), (se.Integer(0), True))
            p1, p2, p3 = (self.sigmoid[i, k] for k in range(3))
            sig = p1 / 2 * (se.tanh(p2 * (w + p3) / 2) - se.tanh(p2 * p3 / 2))
            out[i, 0] = self.viscous[i, 0] * w + coul + sig
        return Matrix(out)


def inertia_matrix(kin: Kinematics, *, mirror: bool = True) -> se.DenseMatrix:
    """M of eq. (28), built symmetric (upper triangle mirrored); ``mirror=False``: the
    sum of eq. (28) as computed, both triangles (for checking its symmetry)."""
    robot = kin.robot
    n = robot.n
    M = se.zeros(n, n)
    for i, link in enumerate(robot.links):
        m = link.inertial.mass
        I = se.DenseMatrix(link.inertial.tensor)
        JT, JR = se.DenseMatrix(kin.J_T0_i[i]), se.DenseMatrix(kin.J_R_i[i])
        if robot.is_chain:
            M = M + (JT.T * JT) * m + JR.T * I * JR
        else:
            # (28) over the tree: link i adds to the block of its support κ(i) only, so an
            # entry between joints on sibling branches is never built (it stays the zero).
            S = sorted({robot.coordinate_of[k] for k in robot.support(i)})   # κ(i)'s coordinates
            JTs = se.DenseMatrix(3, len(S), [JT[r, c] for r in range(3) for c in S])
            JRs = se.DenseMatrix(3, len(S), [JR[r, c] for r in range(3) for c in S])
            block = (JTs.T * JTs) * m + JRs.T * I * JRs
            for a, ra in enumerate(S):
                for b, cb in enumerate(S):
                    M[ra, cb] = M[ra, cb] + block[a, b]
        if link.actuator is not None:
            c, a = robot.coordinate_of[i], mimic_multiplier(link)        # a mimic joint's rotor: a² G² Jm on its leader's
            M[c, c] = M[c, c] + a**2 * link.actuator.gear_ratio**2 * link.actuator.rotor_inertia
    if mirror:
        for r in range(n):
            for c in range(r + 1, n):
                M[c, r] = M[r, c]
    return M


def dynamics(kin: Kinematics) -> Dynamics:
    """Derive M, ∂M/∂q, U, V, C, g of *kin*'s robot (paper eqs 28–55).

    Parameters
    ----------
    kin : Kinematics
        From :func:`krondyn.kinematics`.

    Returns
    -------
    Dynamics
    """
    if not isinstance(kin, Kinematics):
        from ..errors import KrondynError
        raise KrondynError(f"kin: expected the Kinematics of krondyn.kinematics(robot), got "
                           f"{'None' if kin is None else 'a ' + type(kin).__name__}")
    robot: Robot = kin.robot
    n, q = robot.n, robot.q
    v = velocities(robot)                                           # q̇, or [ν, q̇] on a floating base
    nv = len(v)
    if robot.floating:
        M = floating_inertia_matrix(kin)
        # ∂M/∂q over the nv velocity coordinates: M does not depend on the base pose, so the
        # base's six blocks are the zeros of derivatives by symbols M does not contain
        coords = tuple(se.Dummy(f"base{k}") for k in range(6)) + tuple(q)
        H = hamel_term(M, v)                                        # the base's Boltzmann–Hamel term
    else:
        M, coords, H = inertia_matrix(kin), q, None
    dM = matrix_derivative(M, coords)                               # Definition 2
    qdv = column(v)
    U = dM * kron(identity(nv), qdv)                                # (53), = Mdot (40)
    V = dM * kron(qdv, identity(nv))                                # (53)
    C = (U + V - V.T) / 2                                           # (52)
    Cf = U - V.T / 2                                                # refs [11, 12], from (46)
    if H is not None:
        C, Cf = C + H, Cf + H
    Cc = se.zeros(nv, nv)
    for i in range(nv):
        for j in range(nv):
            Cc[i, j] = sum((dM[i, j * nv + k] + dM[i, k * nv + j] - dM[j, k * nv + i]) * v[k]
                           for k in range(nv)) / 2 + (0 if H is None else H[i, j])
    if robot.floating:
        g, P = floating_gravity(kin)                                # (45), (17) with g_B = R_WBᵀ g_W
    else:
        g0 = column(list(robot.gravity))
        P = se.Integer(0)
        for i, link in enumerate(robot.links):
            P = P - link.inertial.mass * (g0.T * se.DenseMatrix(kin.p_C0_i[i]))[0, 0]   # (17)
        g = column([P.diff(qk) for qk in q])                        # (45)
    K = (qdv.T * M * qdv)[0, 0] / 2                                 # (27)
    base = nv - n                                                   # the base's rows: 6 or 0
    viscous, coulomb, sigmoid = se.zeros(nv, 1), se.zeros(nv, 2), se.zeros(nv, 3)
    for i, link in enumerate(robot.links):
        a = link.actuator
        if a is not None:
            # a mimic joint's friction, at q̇_f = a q̇_l, mapped onto its leader by virtual work:
            # a² G²B viscous, a |G|Tc± on the leader's Tc± (a > 0) or Tc∓ (a < 0); no sigmoid
            c, k = base + robot.coordinate_of[i], mimic_multiplier(link)
            viscous[c, 0] = viscous[c, 0] + k**2 * a.gear_ratio**2 * a.viscous
            pos, neg = se.Abs(a.gear_ratio) * a.coulomb[0], se.Abs(a.gear_ratio) * a.coulomb[1]
            if float(k) < 0:
                pos, neg = neg, pos
            coulomb[c, 0] = coulomb[c, 0] + k * pos
            coulomb[c, 1] = coulomb[c, 1] + k * neg
            for j, e in enumerate(a.sigmoid or ()):
                sigmoid[c, j] = e
    return Dynamics(robot, kin, Matrix(M), Matrix(dM), Matrix(U), Matrix(V), Matrix(C),
                    Matrix(Cc), Matrix(Cf), Matrix(g), P, K, Matrix(viscous), Matrix(coulomb),
                    Matrix(sigmoid), None if H is None else Matrix(H))
