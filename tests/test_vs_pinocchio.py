"""Every built-in DH robot against Pinocchio built in the test from the same DH numbers:
M, C, C q̇, g and τ at 20 seeded random states, to 1e-10 relative."""
import numpy as np
import pytest

import krondyn
from engines import (PinocchioRef, assert_close, dh_numbers, pinocchio_from_dh, random_states,
                     symbolic_evaluator)

import pinocchio as pin  # a test dependency (pyproject [test]): never skipped

DH_ROBOTS = [name for name in krondyn.builtin_names()]


@pytest.fixture(scope="module", params=DH_ROBOTS)
def pair(request):
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load(request.param)
    ref = PinocchioRef(pinocchio_from_dh(*dh_numbers(robot)))
    return robot, symbolic_evaluator(krondyn.derive(robot, numeric=True)), ref


def test_M_C_g_tau_match_pinocchio(pair):
    robot, ev, ref = pair
    for q, qd, qdd in random_states(robot.n, 20, seed=1):
        ours = ev(q, qd)
        assert_close(ours["M"], ref.M(q), what="M")
        assert_close(ours["C"], ref.C(q, qd), what="C (52)")
        assert_close(ours["C"] @ qd, ref.C(q, qd) @ qd, what="C qd")
        assert_close(ours["g"], ref.g(q), what="g")
        tau = ours["M"] @ qdd + ours["C"] @ qd + ours["g"]
        assert_close(tau, ref.tau(q, qd, qdd), what="tau")


def test_comparison_C_share_C_qd(pair):
    robot, ev, ref = pair
    for q, qd, _ in random_states(robot.n, 5, seed=2):
        ours = ev(q, qd)
        cqd = ref.C(q, qd) @ qd
        assert_close(ours["C_christoffel"] @ qd, cqd, what="Christoffel C qd")
        assert_close(ours["C_factor"] @ qd, cqd, what="U - V^T/2 qd")
