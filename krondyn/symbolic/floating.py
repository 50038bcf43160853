r"""The closed form of a floating-base robot: eqs (28), (45), (52) with the base's six columns.

Pinocchio's free-flyer convention (``docs/conventions.md``, "Floating bases"):
q = [p_WB, quaternion (x, y, z, w), q_1 … q_n], v = [ν, q̇] with ν = [v_B; ω_B] the base's
linear and angular velocity **in the base frame**; τ = [f_B; n_B; τ_1 … τ_n]. Every link
quantity of :func:`~krondyn.symbolic.kinematics.kinematics` is relative to the base
(frame 0 = the base frame), so it holds unchanged; the base adds:

**Jacobians.** The centre of mass C_l of body l (every link and the base body itself) moves
in the base frame with :math:`\mathbf v_{C_l} = \mathbf v_B + \boldsymbol\omega_B\times\mathbf p^0_{C_l}
+ \mathbf J^0_{T_l}\dot{\mathbf q}` and turns with :math:`\boldsymbol\omega_l = (\mathbf R^0_l)^T\boldsymbol\omega_B
+ \mathbf J_{R_l}\dot{\mathbf q}` (link frame), so over v

.. math:: \bar{\mathbf J}_{T_l} = [\mathbf 1_3,\ -\mathbf S(\mathbf p^0_{C_l}),\ \mathbf J^0_{T_l}],
   \qquad \bar{\mathbf J}_{R_l} = [\mathbf 0,\ (\mathbf R^0_l)^T,\ \mathbf J_{R_l}].

**M (28)** :math:`= \sum_l m_l\bar{\mathbf J}_{T_l}^T\bar{\mathbf J}_{T_l} + \bar{\mathbf J}_{R_l}^T\mathbf I_l
\bar{\mathbf J}_{R_l}` over the base body and the links: functions of the joint angles only,
never of the base pose.

**g (45)** :math:`= -\sum_l m_l\bar{\mathbf J}_{T_l}^T\mathbf g_B` with gravity in the base frame
:math:`\mathbf g_B = \mathbf R(x, y, z, w)^T\mathbf g_W`, quadratic in the quaternion's symbols:
base rows :math:`[-m\,\mathbf g_B;\ -\mathbf h_c\times\mathbf g_B]` (m the total mass, h_c its first
moment about the base origin), joint rows ∂P/∂q_j of eq. (45) with g⁰ = g_B.

**C (52) and the Boltzmann–Hamel term.** ν is a quasi-velocity (not the derivative of
coordinates), so Lagrange's equations gain, in the base rows, Euler–Poincaré's
:math:`[\boldsymbol\omega_B\times\mathbf p;\ \boldsymbol\omega_B\times\mathbf l + \mathbf v_B\times\mathbf p]`
with :math:`[\mathbf p; \mathbf l] = \mathbf M_{b,:}\mathbf v` the base's momentum. With
∂M/∂q over the nv velocity coordinates (the base's six blocks zero: M does not depend on the
base pose) and U, V of (53) along v,

.. math:: \mathbf C = \tfrac12(\mathbf U + \mathbf V - \mathbf V^T) + \mathbf H,\qquad
   \mathbf H = \tfrac12(\mathbf M\hat{\mathbf A} - \hat{\mathbf A}^T\mathbf M) - \tfrac12\bar{\mathbf H},

:math:`\hat{\mathbf A} = \mathrm{diag}(\mathrm{ad}_\nu, \mathbf 0)`,
:math:`\mathrm{ad}_\nu = [[\mathbf S(\boldsymbol\omega_B), \mathbf S(\mathbf v_B)], [\mathbf 0, \mathbf S(\boldsymbol\omega_B)]]`,
:math:`\bar{\mathbf H} = \mathrm{diag}([[\mathbf 0, \mathbf S(\mathbf p)], [\mathbf S(\mathbf p), \mathbf S(\mathbf l)]], \mathbf 0)`.
H is skew-symmetric, so Ṁ − 2C = Vᵀ − V − 2H stays skew (55) with Ṁ = U (the joints' rates
only), and H v = −ad_νᵀ [p; l] is the Euler–Poincaré term (:math:`\hat{\mathbf A}\mathbf v = 0`,
:math:`\hat{\mathbf A}^T\mathbf M\mathbf v = \bar{\mathbf H}\mathbf v`). Of the skew splits with that
H v, this one is Pinocchio's ``computeCoriolisMatrix`` (Echeandia & Wensing's C) entry by
entry (``tests/test_floating_symbolic.py``).

The base's symbols: the quaternion ``qx, qy, qz, qw`` (:data:`BASE_QUATERNION`), the base
velocity ``vx, vy, vz, wx, wy, wz`` (:data:`BASE_VELOCITY`, ν in the base frame), the base
position ``px, py, pz`` (:data:`BASE_POSITION`, in the potential energy P only).
"""
from __future__ import annotations

import symengine as se

from .kinematics import Kinematics, mimic_multiplier, skew
from .matcalc import column

__all__ = ["BASE_POSITION", "BASE_QUATERNION", "BASE_VELOCITY", "base_symbols", "velocities",
           "gravity_in_base", "floating_inertia_matrix", "floating_gravity", "hamel_term"]

#: p_WB, the base origin in the world frame
BASE_POSITION = tuple(se.Symbol(s) for s in ("px", "py", "pz"))
#: the quaternion (x, y, z, w) of R_WB
BASE_QUATERNION = tuple(se.Symbol(s) for s in ("qx", "qy", "qz", "qw"))
#: ν = [v_B; ω_B], the base's linear and angular velocity in the base frame
BASE_VELOCITY = tuple(se.Symbol(s) for s in ("vx", "vy", "vz", "wx", "wy", "wz"))


def base_symbols() -> tuple[se.Symbol, ...]:
    """Every symbol the base adds (position, quaternion, velocity)."""
    return BASE_POSITION + BASE_QUATERNION + BASE_VELOCITY


def velocities(robot) -> tuple[se.Symbol, ...]:
    """The velocity v's symbols: ``qd1..qdn``, on a floating base after ``vx..wz``."""
    return (BASE_VELOCITY if robot.floating else ()) + tuple(robot.qd)


def quaternion_matrix(x, y, z, w) -> se.DenseMatrix:
    """R_WB of the unit quaternion (x, y, z, w) (:func:`krondyn.lie.quat_to_matrix`)."""
    return se.DenseMatrix([[1 - 2 * (y**2 + z**2), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                           [2 * (x * y + z * w), 1 - 2 * (x**2 + z**2), 2 * (y * z - x * w)],
                           [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x**2 + y**2)]])


def gravity_in_base(robot) -> se.DenseMatrix:
    r""":math:`\mathbf g_B = \mathbf R_{WB}^T\mathbf g_W` (3 × 1) over the quaternion's symbols."""
    R = quaternion_matrix(*BASE_QUATERNION)
    return (R.T * column(list(robot.gravity))).expand()


def _bodies(kin: Kinematics):
    """(columns of v, m, r_C in the base frame, R_0_l, I about C, J_T0 over those, J_R over those)
    of the base body (when it has mass) and every link, the joint columns restricted to the
    link's support κ(l) (a tree's sibling entries are never built)."""
    robot = kin.robot
    b = robot.base.inertial
    if b is not None:
        yield (list(range(6)), b.mass, column(list(b.com)), se.eye(3), se.DenseMatrix(b.tensor),
               se.zeros(3, 0), se.zeros(3, 0))
    for i, link in enumerate(robot.links):
        S = sorted({robot.coordinate_of[k] for k in robot.support(i)})       # κ(l)'s coordinates
        JT, JR = se.DenseMatrix(kin.J_T0_i[i]), se.DenseMatrix(kin.J_R_i[i])
        JTs = se.DenseMatrix(3, len(S), [JT[r, c] for r in range(3) for c in S])
        JRs = se.DenseMatrix(3, len(S), [JR[r, c] for r in range(3) for c in S])
        yield (list(range(6)) + [6 + c for c in S], link.inertial.mass, se.DenseMatrix(kin.p_C0_i[i]),
               se.DenseMatrix(kin.R_0_i[i]), se.DenseMatrix(link.inertial.tensor), JTs, JRs)


def _translational(pc, JT) -> se.DenseMatrix:
    """[1₃, −S(p_C), J_T0] (3 × (6 + k)): the base-frame velocity of a centre of mass over v."""
    return se.eye(3).row_join(-skew(pc)).row_join(JT)


def _rotational(R, JR) -> se.DenseMatrix:
    """[0, R^T, J_R] (3 × (6 + k)): a body's angular velocity in its own frame over v."""
    return se.zeros(3, 3).row_join(R.T).row_join(JR)


def floating_inertia_matrix(kin: Kinematics) -> se.DenseMatrix:
    """M of eq. (28) over v = [ν, q̇] (nv × nv, symmetric: the upper triangle mirrored), the base
    body included; rotor inertias G² Jm on the joints' diagonal as on a fixed base."""
    robot = kin.robot
    nv = robot.nv
    M = se.zeros(nv, nv)
    for cols, m, pc, R, I, JT, JR in _bodies(kin):
        Jt, Jr = _translational(pc, JT), _rotational(R, JR)
        block = (Jt.T * Jt) * m + Jr.T * I * Jr
        for a, ra in enumerate(cols):
            for b in range(a, len(cols)):
                M[ra, cols[b]] = M[ra, cols[b]] + block[a, b]
    for i, link in enumerate(robot.links):
        if link.actuator is not None:
            c = 6 + robot.coordinate_of[i]
            M[c, c] = M[c, c] + mimic_multiplier(link)**2 * link.actuator.gear_ratio**2 * link.actuator.rotor_inertia
    for r in range(nv):
        for c in range(r + 1, nv):
            M[c, r] = M[r, c]
    return M


def floating_gravity(kin: Kinematics) -> tuple[se.DenseMatrix, se.Basic]:
    r"""g of eq. (45) over v, :math:`-\sum_l m_l\bar{\mathbf J}_{T_l}^T\mathbf g_B` (nv × 1), and the
    potential energy (17), :math:`P = -\sum_l m_l\mathbf g_W^T(\mathbf p_{WB} + \mathbf R_{WB}\mathbf p^0_{C_l})
    = -m\,\mathbf g_W^T\mathbf p_{WB} - \sum_l m_l\mathbf g_B^T\mathbf p^0_{C_l}`."""
    robot = kin.robot
    gB = gravity_in_base(robot)
    g = se.zeros(robot.nv, 1)
    P = se.Integer(0)
    pWB, gW = column(list(BASE_POSITION)), column(list(robot.gravity))
    for cols, m, pc, _R, _I, JT, _JR in _bodies(kin):
        rows = -(_translational(pc, JT).T * gB) * m
        for a, ra in enumerate(cols):
            g[ra, 0] = g[ra, 0] + rows[a, 0]
        P = P - m * ((gW.T * pWB)[0, 0] + (gB.T * pc)[0, 0])
    return g, P


def hamel_term(M: se.DenseMatrix, v) -> se.DenseMatrix:
    r"""H = ½(M Â − Âᵀ M) − ½ H̄ of the module docstring (nv × nv, skew-symmetric), the base's
    Boltzmann–Hamel term of C, over M's entries and *v* (:func:`velocities`: ν first)."""
    nv = M.rows
    v = list(v)
    vB, wB = column(v[0:3]), column(v[3:6])
    A = se.zeros(nv, nv)                                     # diag(ad_ν, 0)
    for block, (r, c) in ((skew(wB), (0, 0)), (skew(vB), (0, 3)), (skew(wB), (3, 3))):
        for a in range(3):
            for b in range(3):
                A[r + a, c + b] = block[a, b]
    h = se.DenseMatrix(6, nv, [M[r, c] for r in range(6) for c in range(nv)]) * column(v)     # [p; l]
    p, l = column([h[0], h[1], h[2]]), column([h[3], h[4], h[5]])
    Hbar = se.zeros(nv, nv)
    for block, (r, c) in ((skew(p), (0, 3)), (skew(p), (3, 0)), (skew(l), (3, 3))):
        for a in range(3):
            for b in range(3):
                Hbar[r + a, c + b] = block[a, b]
    MA = M * A
    return (MA - MA.T - Hbar) / 2

