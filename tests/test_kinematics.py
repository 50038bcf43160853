"""Kinematics stage: eq. (10) evaluated literally equals the recursive evaluation;
eq. (12) and (21) agree; Jacobians are the derivatives of their definitions; the
frames match Pinocchio's."""
import numpy as np
import pytest
import symengine as se

import krondyn
from engines import dh_numbers, pinocchio_from_dh, random_states


def numeric(expr_matrix, robot, q, qd):
    sub = {**{s: v for s, v in zip(robot.q, q)}, **{s: v for s, v in zip(robot.qd, qd)},
           **{se.Symbol(k): v for k, v in robot.parameters}}
    m = se.DenseMatrix(expr_matrix).subs(sub)
    return np.array([[float(m[i, j]) for j in range(m.cols)] for i in range(m.rows)])


@pytest.mark.parametrize("name", ["paper-3link", "stanford"])
def test_definition_of_eq_10_equals_recursive_form(name):
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load(name)
    n = min(robot.n, 4)
    fast = krondyn.kinematics(robot)
    literal = krondyn.kinematics(robot, method="definition")
    for q, qd, _ in random_states(robot.n, 3, seed=5):
        for i in range(n):
            w_fast = numeric(fast.omega_i[i], robot, q, qd)
            w_def = numeric(literal.omega_i[i], robot, q, qd)
            np.testing.assert_allclose(w_fast, w_def, atol=1e-12)
            R = numeric(fast.R_0_i[i], robot, q, qd)
            # eq. (12): S(omega^0) = Rdot R^T, with Rdot by central differences along qd
            h = 1e-6
            Rp = numeric(fast.R_0_i[i], robot, q + h * qd, qd)
            Rm = numeric(fast.R_0_i[i], robot, q - h * qd, qd)
            S0 = (Rp - Rm) / (2 * h) @ R.T
            w0 = numeric(fast.omega0_i[i], robot, q, qd).ravel()
            np.testing.assert_allclose([S0[2, 1], S0[0, 2], S0[1, 0]], w0, atol=1e-7)
            np.testing.assert_allclose(R @ w_fast.ravel(), w0, atol=1e-12)          # eq. (21)
            JR = numeric(fast.J_R_i[i], robot, q, qd)
            np.testing.assert_allclose(JR @ qd, w_fast.ravel(), atol=1e-12)          # eq. (26)
            JT = numeric(fast.J_T0_i[i], robot, q, qd)
            pp = numeric(fast.p_C0_i[i], robot, q + h * qd, qd)
            pm = numeric(fast.p_C0_i[i], robot, q - h * qd, qd)
            np.testing.assert_allclose(JT @ qd, ((pp - pm) / (2 * h)).ravel(), atol=1e-7)  # eq. (24)


def test_link_frames_match_pinocchio():
    import pinocchio as pin
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load("panda")       # modified DH: Pinocchio's joint frame is link frame i
    kin = krondyn.kinematics(robot)
    model = pinocchio_from_dh(*dh_numbers(robot))
    data = model.createData()
    for q, qd, _ in random_states(robot.n, 5, seed=9):
        pin.forwardKinematics(model, data, q)
        for i in range(robot.n):
            T = numeric(kin.T_0_i[i], robot, q, qd)
            np.testing.assert_allclose(T, data.oMi[i + 1].homogeneous, atol=1e-12)
