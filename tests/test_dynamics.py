"""The derivation's structural properties, symbolically and against Pinocchio
over random chains (hypothesis)."""
import numpy as np
import pytest
import symengine as se
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import krondyn
from krondyn.symbolic.checks import check_model, symbolic_checks
from krondyn.io.robotfile import robot_from_mapping
from engines import PinocchioRef, assert_close, dh_numbers, pinocchio_from_dh, random_states, symbolic_evaluator

import pinocchio  # noqa: F401  a test dependency (pyproject [test]): never skipped


def symbolic_chain(joints, convention="standard"):
    links = []
    for i, j in enumerate(joints, 1):
        links.append(dict(joint=j, theta=f"th{i}", d=f"d{i}", a=f"a{i}", alpha=f"al{i}", mass=f"m{i}",
                          com=[f"cx{i}", f"cy{i}", f"cz{i}"],
                          inertia=[f"xx{i}", f"yy{i}", f"zz{i}", f"xy{i}", f"xz{i}", f"yz{i}"]))
    return robot_from_mapping(dict(name="sym", convention=convention, gravity=["gx", "gy", "gz"], links=links))


@pytest.mark.parametrize("joints,convention", [(["revolute", "revolute"], "standard"),
                                               (["revolute", "revolute"], "modified"),
                                               (["prismatic", "revolute"], "modified"),
                                               (["revolute", "prismatic"], "standard")])
def test_identities_hold_symbolically_for_fully_symbolic_chains(joints, convention):
    """(52) = Christoffel C, Mdot - 2C = V^T - V skew, C' qd = C qd, with every
    length, angle, inertial parameter and gravity component symbolic (the
    paper's 3-link arm, lengths and inertias symbolic, is checked the same way
    in test_factorisation_of_refs_11_12_is_not_skew)."""
    res = symbolic_checks(krondyn.derive(symbolic_chain(joints, convention)))
    assert res == {"M symmetric": True, "Mdot - 2C skew": True, "C equals Christoffel C": True,
                   "C' qd equals C qd": True}


def test_factorisation_of_refs_11_12_is_not_skew():
    """C' = U - V^T/2 gives the same C qd but Mdot - 2C' is not skew (paper §4)."""
    report = check_model(krondyn.derive(krondyn.load("paper-3link")), states=5)
    assert report.ok
    assert report.factor_skew_error > 1e-3
    dyn = krondyn.derive(krondyn.load("paper-3link")).dynamics
    S = se.DenseMatrix(dyn.U) - 2 * se.DenseMatrix(dyn.C_factor)
    assert any(se.expand(S[i, j] + S[j, i]) != 0 for i in range(3) for j in range(3))


def test_mdot_minus_2c_equals_vt_minus_v():
    """Eq. (55) entry by entry."""
    dyn = krondyn.derive(krondyn.load("paper-3link")).dynamics
    lhs = se.DenseMatrix(dyn.U) - 2 * se.DenseMatrix(dyn.C)
    rhs = se.DenseMatrix(dyn.V).T - se.DenseMatrix(dyn.V)
    assert all(se.expand(lhs[i, j] - rhs[i, j]) == 0 for i in range(3) for j in range(3))


def test_mdot_is_U_and_matches_finite_difference():
    model = krondyn.derive(krondyn.load("paper-3link"), numeric=True)
    ev = symbolic_evaluator(model)
    for q, qd, _ in random_states(3, 5, seed=3):
        h = 1e-6
        Mp, Mm = ev(q + h * qd, qd)["M"], ev(q - h * qd, qd)["M"]
        assert_close(ev(q, qd)["Mdot"], (Mp - Mm) / (2 * h), rtol=1e-7, what="Mdot")


def test_rotor_inertia_adds_G2_Jm_to_diagonal():
    base = dict(name="a", convention="standard", links=[
        dict(joint="revolute", a=0.5, mass=2.0, com=[-0.25, 0, 0], inertia=[0.01, 0.05, 0.05]),
        dict(joint="revolute", a=0.4, mass=1.0, com=[-0.2, 0, 0], inertia=[0.01, 0.03, 0.03])])
    with_motor = dict(base, links=[dict(base["links"][0], actuator=dict(gear_ratio=-50, rotor_inertia=2e-4)),
                                   base["links"][1]])
    q = np.array([0.3, -0.7])
    M0 = symbolic_evaluator(krondyn.derive(robot_from_mapping(base)))(q, q)["M"]
    M1 = symbolic_evaluator(krondyn.derive(robot_from_mapping(with_motor)))(q, q)["M"]
    expected = M0.copy()
    expected[0, 0] += 50**2 * 2e-4
    assert_close(M1, expected, rtol=1e-14)


# --- random chains against Pinocchio -------------------------------------------------

def _inertia(draw):
    a, b = draw(st.floats(0.01, 1.0)), draw(st.floats(0.01, 1.0))
    c = draw(st.floats(abs(a - b) + 0.005, a + b - 0.001)) if a + b - 0.001 > abs(a - b) + 0.005 else (a + b) / 2
    angles = [draw(st.floats(-np.pi, np.pi)) for _ in range(3)]
    cz, sz = np.cos(angles[0]), np.sin(angles[0])
    cy, sy = np.cos(angles[1]), np.sin(angles[1])
    cx, sx = np.cos(angles[2]), np.sin(angles[2])
    R = (np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
         @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]))
    I = R @ np.diag([a, b, c]) @ R.T
    return [float(I[0, 0]), float(I[1, 1]), float(I[2, 2]), float(I[0, 1]), float(I[0, 2]), float(I[1, 2])]


@st.composite
def random_chain(draw):
    n = draw(st.integers(1, 4))
    convention = draw(st.sampled_from(["standard", "modified"]))
    num = st.floats(-1.0, 1.0, allow_nan=False)
    links = []
    for _ in range(n):
        alpha = draw(st.one_of(st.sampled_from(["pi/2", "-pi/2", "0", "pi"]), st.floats(-3.1, 3.1)))
        links.append(dict(joint=draw(st.sampled_from(["revolute", "revolute", "prismatic"])),
                          theta=draw(num), d=draw(num), a=draw(num), alpha=alpha,
                          mass=draw(st.floats(0.1, 10.0)), com=[draw(num), draw(num), draw(num)],
                          inertia=_inertia(draw)))
    g = [draw(st.floats(-10, 10)) for _ in range(3)]
    return robot_from_mapping(dict(name="random", convention=convention, gravity=g, links=links))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robot=random_chain(), seed=st.integers(0, 2**31))
def test_random_chains_match_pinocchio_and_have_the_properties(robot, seed):
    ev = symbolic_evaluator(krondyn.derive(robot, numeric=True))
    ref = PinocchioRef(pinocchio_from_dh(*dh_numbers(robot)))
    for q, qd, qdd in random_states(robot.n, 3, seed=seed):
        ours = ev(q, qd)
        M, C, g = ours["M"], ours["C"], ours["g"]
        # natural scales, for entries that are exactly zero (e.g. C of a spherical link)
        m_scale = np.abs(ref.M(q)).max()
        c_scale = m_scale * np.abs(qd).max()
        g_scale = sum(float(l.inertial.mass) for l in robot.links) * max(np.abs(dh_numbers(robot)[4]).max(), 1.0)
        t_scale = m_scale * (np.abs(qdd).max() + np.abs(qd).max() ** 2) + g_scale
        assert_close(M, ref.M(q), what="M")
        assert_close(C, ref.C(q, qd), what="C", floor=c_scale)
        assert_close(g, ref.g(q), what="g", floor=g_scale)
        assert_close(M @ qdd + C @ qd + g, ref.tau(q, qd, qdd), what="tau", floor=t_scale)
        assert_close(C @ qd + g, ref.tau(q, qd, np.zeros(robot.n)), what="C qd + g = RNEA(q, qd, 0)",
                     floor=t_scale)
        assert np.linalg.eigvalsh(M)[0] > 0
        S = ours["Mdot"] - 2 * C
        assert np.abs(S + S.T).max() <= 1e-10 * max(1.0, np.abs(ours["Mdot"]).max())
