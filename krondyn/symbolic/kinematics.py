r"""Link kinematics: transforms, centroids, angular velocities and Jacobians
(paper §2–3, eqs 10–26).

For link i with joint transform ``A_i = origin_i · motion_i(q_i) · tip_i`` and parent λ(i)
(:attr:`~krondyn.robot.Link.parent`; i − 1 on a chain):

* ``T_0_i = T_0_λ(i) A_i`` (eq. 15; ``A_1 A_2 … A_i`` on a chain), ``R_0_i`` its rotation,
  ``p_0_i`` its origin;
* ``p_C0_i`` from :math:`[\mathbf p^0_{C_i}; 1] = \mathbf T^0_i [\mathbf r_{C_i}; 1]` (eq. 14);
* ``omega_i`` from :math:`\mathbf S(\boldsymbol\omega_i) = (\mathbf R^0_i)^T\dot{\mathbf R}^0_i`
  (eq. 10) and ``omega0_i`` from :math:`\mathbf S(\boldsymbol\omega^0_i) = \dot{\mathbf R}^0_i(\mathbf R^0_i)^T`
  (eq. 12), i.e. :math:`\boldsymbol\omega^0_i = \mathbf R^0_i\boldsymbol\omega_i` (eq. 21);
* ``J_T0_i`` = ∂p_C0_i/∂q (eq. 24), ``J_R_i`` = ∂ω_i/∂q̇ (eq. 25), ``J_R0_i`` = ∂ω⁰_i/∂q̇ (eq. 23).
  On a tree, p_C0_i and ω_i depend only on the coordinates of κ(i), link i and its ancestors
  (:meth:`~krondyn.robot.Robot.support`), so every other column is exactly zero (the derivative
  of an expression free of that symbol).
* A mimic joint (:class:`~krondyn.robot.Mimic`) has the joint variable a·q_l + b and the rate a·q̇_l
  of its leader's coordinate l (:meth:`~krondyn.robot.Robot.joint_variable`): the Jacobians are
  then those of the n independent coordinates, J = J_full G (q_full = G q + b), and every later
  stage — M (28), C (52), g (45) — is the projected model Gᵀ M_full G, Gᵀ C_full G, Gᵀ g_full
  without further change.

How eq. 10 is evaluated. With :math:`\mathbf R^0_i = \mathbf R^0_{i-1}\mathbf A_i`, the product rule
turns eq. 10 into :math:`\mathbf S(\boldsymbol\omega_i) = \mathbf A_i^T\mathbf S(\boldsymbol\omega_{i-1})\mathbf A_i
+ \mathbf A_i^T\dot{\mathbf A}_i` once the exact identity :math:`(\mathbf R^0_{i-1})^T\mathbf R^0_{i-1}=\mathbf 1`
is used, and :math:`\mathbf A_i^T\dot{\mathbf A}_i = \mathbf S(\mathbf P_i^T\mathbf a_i)\dot q_i` for a revolute
joint with axis a_i and fixed rotation P_i after the motion (zero for a prismatic one). So
:math:`\boldsymbol\omega_i = \mathbf A_i^T\boldsymbol\omega_{i-1} + \mathbf P_i^T\mathbf a_i\dot q_i`.
On a tree, i − 1 reads λ(i), the parent of link i. This is eq. 10 with orthogonality applied exactly instead of being left for a
simplifier (SymEngine would otherwise carry unsimplified c² + s² factors through
every later stage). ``method="definition"`` evaluates eq. 10 literally — R^T Ṙ
with Ṙ = Σ_k ∂R/∂q_k q̇_k (Theorem 2) — and the tests check both agree.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import symengine as se

from ..errors import OptionError
from .matcalc import column
from ..robot import JointType, Robot
from .transforms import axis_rotation, to_matrix, trans

__all__ = ["Kinematics", "kinematics", "skew", "vee"]

Matrix = se.ImmutableMatrix


@dataclass(frozen=True)
class Kinematics:
    """Kinematic quantities of every link, in the paper's notation.

    Each field is a tuple over links 1..n of SymEngine immutable matrices.
    """
    robot: Robot
    T_0_i: tuple[Matrix, ...]      # (15), 4×4
    R_0_i: tuple[Matrix, ...]      # 3×3
    p_0_i: tuple[Matrix, ...]      # 3×1, frame origins
    p_C0_i: tuple[Matrix, ...]     # (14), 3×1
    omega_i: tuple[Matrix, ...]    # (10), 3×1 in frame i
    omega0_i: tuple[Matrix, ...]   # (12)/(21), 3×1 in the base frame
    J_T0_i: tuple[Matrix, ...]     # (24), 3×n
    J_R_i: tuple[Matrix, ...]      # (25), 3×n
    J_R0_i: tuple[Matrix, ...]     # (23), 3×n


def skew(w) -> se.DenseMatrix:
    """S(ω) of eq. (1): the cross-product matrix of a 3-vector."""
    x, y, z = (w[0], w[1], w[2])
    return se.DenseMatrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])


def vee(S) -> se.DenseMatrix:
    """The vector ω of a cross-product matrix S(ω) (inverse of eq. 1)."""
    return column([S[2, 1], S[0, 2], S[1, 0]])


def _rot(T) -> se.DenseMatrix:
    return se.DenseMatrix(3, 3, [T[i, j] for i in range(3) for j in range(3)])


def kinematics(robot: Robot, *, method: Literal["recursive", "definition"] = "recursive") -> Kinematics:
    """Derive the link kinematics of *robot* (paper eqs 10–26).

    Parameters
    ----------
    robot : Robot
        From :func:`krondyn.load`.
    method : {"recursive", "definition"}, keyword-only
        How eq. 10 is evaluated (see the module docstring). Both give the same
        angular velocities; "recursive" gives far smaller expressions.

    Returns
    -------
    Kinematics

    Examples
    --------
    >>> import krondyn
    >>> kin = krondyn.kinematics(krondyn.load("paper-3link"))
    >>> kin.omega_i[0].T
    [0, -qd1, 0]
    <BLANKLINE>
    """
    from ..robot import require_robot
    robot = require_robot(robot)          # on a floating base: every quantity relative to the base (frame 0)
    if method not in ("recursive", "definition"):
        raise OptionError(f"method: expected 'recursive' or 'definition', got {method!r}")
    q, qd = robot.q, robot.qd
    Ts, Rs, ps, pcs, ws, w0s, JTs, JRs, JR0s = ([] for _ in range(9))
    T_lin, w_lin = [], []       # T_0_i and omega_i as DenseMatrix, for the children
    for i, link in enumerate(robot.links):
        parent = robot.parents[i]
        T = se.eye(4) if parent is None else T_lin[parent]               # T_0_λ(i)
        w_prev = column([0, 0, 0]) if parent is None else w_lin[parent]  # omega_λ(i)
        origin, tip = to_matrix(link.origin), to_matrix(link.tip)
        qi = robot.joint_variable(i)                                   # q_i, or a q_l + b (a mimic joint)
        if link.joint is JointType.REVOLUTE:
            motion = to_matrix(axis_rotation(link.axis, qi))
        else:
            motion = to_matrix(trans(*(a * qi for a in link.axis)))
        A = origin * motion * tip
        T = T * A
        T_lin.append(T)
        R = _rot(T)
        Ts.append(Matrix(T))
        Rs.append(Matrix(R))
        ps.append(Matrix(column([T[0, 3], T[1, 3], T[2, 3]])))
        rc = link.inertial.com
        pc = T * column([rc[0], rc[1], rc[2], 1])                       # (14)
        pc = column([pc[0], pc[1], pc[2]])
        pcs.append(Matrix(pc))
        if method == "recursive":
            A_R = _rot(A)
            P = _rot(tip)
            w = A_R.T * w_prev
            if link.joint is JointType.REVOLUTE:
                w = w + P.T * column(list(link.axis)) * robot.joint_rate(i)
        else:
            support = sorted({robot.coordinate_of[k] for k in robot.support(i)})   # κ(i)'s coordinates
            Rdot = se.zeros(3, 3)
            for k in support:
                Rdot = Rdot + R.diff(q[k]) * qd[k]                     # Theorem 2
            S = (R.T * Rdot).expand()                                  # (10)
            w = vee(S).applyfunc(_trig_reduce([q[k] for k in support]))
        w_lin.append(w)
        ws.append(Matrix(w))
        w0 = R * w                                                     # (21)
        w0s.append(Matrix(w0))
        JTs.append(Matrix(se.DenseMatrix(pc).jacobian(se.DenseMatrix(list(q)))))   # (24)
        JRs.append(Matrix(se.DenseMatrix(w).jacobian(se.DenseMatrix(list(qd)))))   # (25)
        JR0s.append(Matrix(se.DenseMatrix(w0).jacobian(se.DenseMatrix(list(qd)))))  # (23)
    return Kinematics(robot, tuple(Ts), tuple(Rs), tuple(ps), tuple(pcs), tuple(ws),
                      tuple(w0s), tuple(JTs), tuple(JRs), tuple(JR0s))


def _trig_reduce(qs):
    """sin² + cos² = 1 for the given angles, applied to an expanded expression."""
    def reduce(expr):
        for qk in qs:
            s, c = se.sin(qk), se.cos(qk)
            expr = expr.subs({s**2: 1 - c**2}).expand()
        return expr
    return reduce


def mimic_multiplier(link):
    """The mimic multiplier a of *link* as an exact number (1 for an independent joint)."""
    if link.mimic is None:
        return se.Integer(1)
    x = float(link.mimic.multiplier)
    return se.Integer(int(x)) if x.is_integer() and abs(x) < 2**53 else se.RealDouble(x)
