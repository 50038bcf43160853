"""The configuration space (krondyn/configuration.py) and SO(3)/SE(3) numbers (krondyn/lie.py)
against Pinocchio 4.1: ``pin.integrate``, ``pin.difference``, ``pin.neutral``, ``pin.dIntegrate``,
``pin.dDifference`` on a free-flyer model, ``pin.exp3/log3/exp6/log6/Jexp3/Jexp6``; random states
(seeded), small angles (1e-9 … 1e-3 rad, where the series run) and rotations within 1e-7 of π.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import krondyn
from krondyn import lie
from krondyn.configuration import ConfigurationSpace, d_integrate, difference, integrate, neutral, random_configuration
from krondyn.errors import KrondynError, OptionError, StateError

N_JOINTS = 3
ANGLES = (0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-3, 0.05, 0.1, 0.4999, 0.5, 0.5001, 1.0, 2.0, 3.0,
          np.pi - 1e-4, np.pi - 1e-7)


def free_flyer_model(n: int = N_JOINTS):
    """A free-flyer root and n revolute joints (RX, RY, RZ, …) in a chain: Pinocchio's q, v layout."""
    model = pin.Model()
    parent = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    kinds = (pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)
    for i in range(n):
        parent = model.addJoint(parent, kinds[i % 3](), pin.SE3(np.eye(3), np.array([0.1, 0, 0])), f"j{i}")
    return model


def random_twists(rng, count):
    """Twists [v, w] with the angle |w| running through ANGLES (random axes and linear parts)."""
    out = []
    for k in range(count):
        theta = ANGLES[k % len(ANGLES)]
        axis = rng.standard_normal(3)
        axis /= np.linalg.norm(axis)
        out.append(np.concatenate([rng.uniform(-2, 2, 3), theta * axis]))
    return np.array(out)


@pytest.fixture(scope="module")
def model():
    return free_flyer_model()


@pytest.fixture(scope="module")
def space():
    return ConfigurationSpace(N_JOINTS, floating=True)


def pin_random_q(model, rng):
    q = np.concatenate([rng.uniform(-1, 1, 3), pin.Quaternion(pin.SE3.Random().rotation).coeffs(),
                        rng.uniform(-np.pi, np.pi, model.nq - 7)])
    quat = rng.standard_normal(4)
    q[3:7] = quat / np.linalg.norm(quat)
    return q


def test_sizes_and_neutral(model, space):
    assert (space.nq, space.nv) == (model.nq, model.nv) == (N_JOINTS + 7, N_JOINTS + 6)
    np.testing.assert_array_equal(space.neutral(), pin.neutral(model))
    fixed = ConfigurationSpace(2)
    np.testing.assert_array_equal(fixed.neutral(), np.zeros(2))


def test_integrate_matches_pinocchio(model, space):
    rng = np.random.default_rng(20261219)
    twists = random_twists(rng, 4 * len(ANGLES))
    qs = np.array([pin_random_q(model, rng) for _ in twists])
    vs = np.concatenate([twists, rng.uniform(-1, 1, (len(twists), N_JOINTS))], 1)
    ours = space.integrate(qs, vs)                       # one batch
    for q, v, got in zip(qs, vs, ours):
        want = pin.integrate(model, q, v)
        np.testing.assert_allclose(got, want, rtol=0, atol=2e-14 * (1 + np.abs(v).max()))
        np.testing.assert_allclose(space.integrate(q, v), got, rtol=0, atol=0)     # one state = the batch row
        assert abs(np.linalg.norm(got[3:7]) - 1) < 4e-16


def test_difference_matches_pinocchio_and_inverts_integrate(model, space):
    rng = np.random.default_rng(7)
    twists = random_twists(rng, 4 * len(ANGLES))
    q0 = np.array([pin_random_q(model, rng) for _ in twists])
    vs = np.concatenate([twists, rng.uniform(-1, 1, (len(twists), N_JOINTS))], 1)
    q1 = np.array([pin.integrate(model, a, v) for a, v in zip(q0, vs)])
    ours = space.difference(q0, q1)
    for a, b, v, got in zip(q0, q1, vs, ours):
        want = pin.difference(model, a, b)
        # near pi the rotation's log has the conditioning of acos: 1e-7 from pi costs ~8 digits
        tol = 1e-13 if np.linalg.norm(v[3:6]) < np.pi - 1e-3 else 1e-7
        np.testing.assert_allclose(got, want, rtol=0, atol=tol * (1 + np.abs(v).max()))
        np.testing.assert_allclose(got, v, rtol=0, atol=tol * (1 + np.abs(v).max()))   # the inverse


def test_difference_of_unrelated_configurations(model, space):
    rng = np.random.default_rng(3)
    q0 = space.random_configuration(rng, 50)
    q1 = space.random_configuration(rng, 50)
    ours = space.difference(q0, q1)
    for a, b, got in zip(q0, q1, ours):
        want = pin.difference(model, a, b)
        if np.linalg.norm(want[3:6]) < np.pi - 1e-6:
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        np.testing.assert_allclose(pin.integrate(model, a, got)[:3], b[:3], atol=1e-12)


def test_quaternion_sign_either_hemisphere(model, space):
    """q and -q are the same base pose: difference sees no rotation, integrate keeps the input's sign."""
    q = pin_random_q(model, np.random.default_rng(1))
    q_neg = q.copy()
    q_neg[3:7] *= -1
    np.testing.assert_allclose(space.difference(q, q_neg), np.zeros(space.nv), atol=1e-15)
    v = np.zeros(space.nv)
    v[3] = 1e-3
    np.testing.assert_allclose(space.integrate(q_neg, v), pin.integrate(model, q_neg, v), atol=1e-15)


def se3_right_jacobian_mp(xi, digits=50):
    """J_r of SE(3) in 50-digit arithmetic (mpmath): Barfoot's closed form (2017, eq. 7.86) with
    J_r(ξ) = J_l(−ξ), evaluated where no cancellation can reach 1e-17 — an exact reference."""
    import mpmath as mp
    with mp.workdps(digits):
        rho = [-mp.mpf(float(x)) for x in xi[:3]]
        phi = [-mp.mpf(float(x)) for x in xi[3:]]

        def sk(v):
            return mp.matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
        t = mp.sqrt(sum(x * x for x in phi))
        P, W = sk(rho), sk(phi)
        c1 = (t - mp.sin(t)) / t ** 3
        c2 = (t * t + 2 * mp.cos(t) - 2) / (2 * t ** 4)
        c3 = (2 * t - 3 * mp.sin(t) + t * mp.cos(t)) / (2 * t ** 5)
        Q = P / 2 + c1 * (W * P + P * W + W * P * W) + c2 * (W * W * P + P * W * W - 3 * W * P * W) \
            + c3 * (W * P * W * W + W * W * P * W)
        J3 = mp.eye(3) + (1 - mp.cos(t)) / t ** 2 * W + c1 * W * W
        out = np.zeros((6, 6))
        for i in range(3):
            for j in range(3):
                out[i, j] = out[i + 3, j + 3] = float(J3[i, j])
                out[i, j + 3] = float(Q[i, j])
    return out


def test_d_integrate_and_d_difference_match_pinocchio(model, space):
    """dIntegrate against Pinocchio, and ∂/∂v against a 50-digit reference at every angle.

    Pinocchio 4.1's Jexp6 loses digits between 1e-4 and 0.05 rad (measured here: 2e-8 at 1e-3 rad
    against the 50-digit value, where krondyn's is within 1e-16), so there it is compared with the
    reference only; d_difference likewise (Pinocchio's Jlog6)."""
    rng = np.random.default_rng(11)
    twists = random_twists(rng, 2 * len(ANGLES))
    for xi in twists:
        q = pin_random_q(model, rng)
        v = np.concatenate([xi, rng.uniform(-1, 1, N_JOINTS)])
        dq, dv = space.d_integrate(q, v)
        theta = np.linalg.norm(xi[3:])
        pin_accurate = not 1e-5 < theta < 0.08
        np.testing.assert_allclose(dq, pin.dIntegrate(model, q, v, pin.ArgumentPosition.ARG0), atol=1e-13)
        if theta > 0:
            np.testing.assert_allclose(dv[:6, :6], se3_right_jacobian_mp(xi), rtol=0, atol=2e-15)
        if pin_accurate:
            np.testing.assert_allclose(dv, pin.dIntegrate(model, q, v, pin.ArgumentPosition.ARG1), atol=1e-13)
        np.testing.assert_array_equal(dv[6:, 6:], np.eye(N_JOINTS))
        if theta < 3.0 and pin_accurate:                 # J_r is singular at 2 pi; well conditioned here
            q1 = pin.integrate(model, q, v)
            d0, d1 = space.d_difference(q, q1)
            np.testing.assert_allclose(d0, pin.dDifference(model, q, q1, pin.ArgumentPosition.ARG0), atol=1e-11)
            np.testing.assert_allclose(d1, pin.dDifference(model, q, q1, pin.ArgumentPosition.ARG1), atol=1e-11)


def test_d_integrate_by_finite_differences(space):
    """An independent check: (q ⊕ v) ⊖ ... of a small step along each tangent direction."""
    rng = np.random.default_rng(5)
    q = space.random_configuration(rng)
    v = rng.uniform(-1, 1, space.nv)
    dq, dv = space.d_integrate(q, v)
    h = 1e-6
    base = space.integrate(q, v)
    for k in range(space.nv):
        e = np.zeros(space.nv)
        e[k] = h
        num_v = (space.difference(base, space.integrate(q, v + e)) - space.difference(base, space.integrate(q, v - e))) / (2 * h)
        num_q = (space.difference(base, space.integrate(space.integrate(q, e), v))
                 - space.difference(base, space.integrate(space.integrate(q, -e), v))) / (2 * h)
        np.testing.assert_allclose(dv[:, k], num_v, atol=1e-8)
        np.testing.assert_allclose(dq[:, k], num_q, atol=1e-8)


def test_lie_functions_match_pinocchio():
    rng = np.random.default_rng(99)
    for xi in random_twists(rng, 3 * len(ANGLES)):
        w = xi[3:]
        R = lie.so3_exp(w)
        np.testing.assert_allclose(R, pin.exp3(w), atol=1e-15)
        np.testing.assert_allclose(lie.quat_to_matrix(lie.quat_exp(w)), R, atol=1e-15)
        np.testing.assert_allclose(lie.so3_right_jacobian(w), pin.Jexp3(w), atol=1e-15)
        M = pin.exp6(pin.Motion(xi))
        Rm, p = lie.se3_exp(xi)
        np.testing.assert_allclose(Rm, M.rotation, atol=1e-15)
        np.testing.assert_allclose(p, M.translation, atol=1e-14)
        if not 1e-5 < np.linalg.norm(w) < 0.08:          # where Pinocchio's Jexp6 keeps its digits (above)
            np.testing.assert_allclose(lie.se3_right_jacobian(xi), pin.Jexp6(pin.Motion(xi)), atol=1e-14)
        if np.linalg.norm(w) > 0:
            np.testing.assert_allclose(lie.se3_right_jacobian(xi), se3_right_jacobian_mp(xi), rtol=0, atol=2e-15)
        np.testing.assert_allclose(lie.se3_adjoint(Rm, p), M.toActionMatrix(), atol=1e-15)
        theta = np.linalg.norm(w)
        tol = 1e-14 if theta < np.pi - 1e-3 else 2e-8       # log at pi: conditioning of the angle
        np.testing.assert_allclose(lie.so3_log(R), pin.log3(R), atol=tol)
        np.testing.assert_allclose(lie.se3_log(Rm, p), pin.log6(M).vector, atol=tol * (1 + np.abs(xi).max()))
        np.testing.assert_allclose(lie.quat_log(lie.quat_exp(w)), w, atol=1e-15 * (1 + theta))
        np.testing.assert_allclose(lie.matrix_to_quat(R), lie.quat_exp(w) * np.sign(np.cos(theta / 2) or 1),
                                   atol=1e-15)


def test_small_angles_lose_no_digits():
    """Below 1e-8 rad the closed forms would be 0/0 or cancel to nothing: exact series instead."""
    for theta in (0.0, 1e-300, 1e-20, 1e-12, 1e-8, 1e-5):
        w = np.array([theta, 0.0, 0.0])
        R = lie.so3_exp(w)
        assert np.all(np.isfinite(R))
        np.testing.assert_allclose(R[1, 2], -np.sin(theta), rtol=1e-15, atol=0)
        xi = np.array([1.0, 2.0, 3.0, *w])
        J = lie.se3_right_jacobian(xi)
        assert np.all(np.isfinite(J))
        # Q's leading term: -½ skew(v) (the right Jacobian's linear/angular block at w = 0)
        np.testing.assert_allclose(J[:3, 3:], -0.5 * lie.skew(xi[:3]), atol=2 * theta + 1e-300)
        got = lie.se3_log(*lie.se3_exp(xi))
        np.testing.assert_allclose(got, xi, rtol=1e-15, atol=1e-300)
        np.testing.assert_allclose(lie.quat_log(lie.quat_exp(w)), w, rtol=1e-15, atol=0)


def test_near_pi_rotations():
    """Rotations within 1e-7 of a half turn, and the half turn itself, in every axis direction."""
    rng = np.random.default_rng(2)
    for delta in (0.0, 1e-12, 1e-9, 1e-7):
        for _ in range(20):
            axis = rng.standard_normal(3)
            axis /= np.linalg.norm(axis)
            w = (np.pi - delta) * axis
            R = lie.so3_exp(w)
            back = lie.so3_log(R)
            assert np.all(np.isfinite(back))
            assert abs(np.linalg.norm(back) - (np.pi - delta)) < 1e-14
            np.testing.assert_allclose(lie.so3_exp(back), R, atol=1e-15)     # the same rotation
            if delta > 0:
                np.testing.assert_allclose(back, w, atol=5e-9)


def test_random_configuration(space, model):
    rng = np.random.default_rng(4)
    qs = space.random_configuration(rng, 4000, position_box=(-2.0, 3.0))
    assert qs.shape == (4000, space.nq)
    np.testing.assert_allclose(np.linalg.norm(qs[:, 3:7], axis=1), 1, atol=1e-15)
    assert qs[:, :3].min() >= -2 and qs[:, :3].max() <= 3
    assert np.all(np.abs(qs[:, 7:]) <= np.pi)
    # uniform rotations (Haar measure): E[R] = 0 and E[|w_quat|] = 4 / (3 pi) (density (2/pi) sqrt(1 - w^2) on [-1, 1]) (Monte Carlo, 4000 draws)
    R = lie.quat_to_matrix(qs[:, 3:7])
    assert np.abs(R.mean(0)).max() < 0.05
    assert abs(np.abs(qs[:, 6]).mean() - 4 / (3 * np.pi)) < 0.02
    # seeded: the same stream twice
    np.testing.assert_array_equal(space.random_configuration(5), space.random_configuration(5))


def test_robot_methods_and_functions():
    robot = krondyn.load("planar2r")
    space = ConfigurationSpace.of(robot)
    assert (space.nq, space.nv, space.floating) == (2, 2, False)
    np.testing.assert_array_equal(integrate(robot, [0.1, 0.2], [1.0, 2.0]), [1.1, 2.2])
    np.testing.assert_array_equal(difference(robot, [0.1, 0.2], [1.1, 2.2]), [1.0, 2.0])
    np.testing.assert_array_equal(neutral(robot), [0.0, 0.0])
    dq, dv = d_integrate(robot, [0.1, 0.2], [1.0, 2.0])
    np.testing.assert_array_equal(dq, np.eye(2))
    q = random_configuration(robot, 0)
    assert q.shape == (2,)


def test_quaternion_rule():
    space = ConfigurationSpace(0, floating=True)
    q = space.neutral()
    v = np.zeros(6)
    ok = q.copy()
    ok[6] = 1 + 9e-10                       # within 1e-9: accepted as it is
    space.integrate(ok, v)
    bad = q.copy()
    bad[6] = 1 + 2e-9
    with pytest.raises(StateError, match=r"q: the base quaternion .* norm 1.000000002, not 1 within 1e-09"):
        space.integrate(bad, v)
    with pytest.raises(StateError, match=r"q1: row 1: the base quaternion"):
        space.difference(q, np.array([q, bad]))
    np.testing.assert_allclose(np.linalg.norm(space.normalize(bad)[3:7]), 1, atol=1e-16)
    with pytest.raises(StateError, match="norm below 1e-6"):
        space.normalize(np.zeros(7))
    with pytest.raises(StateError, match=r"v: expected shape \(6,\)"):
        space.integrate(q, np.zeros(7))
    with pytest.raises(StateError, match="not finite"):
        space.integrate(q, [np.nan, 0, 0, 0, 0, 0])
    assert issubclass(StateError, KrondynError)
    from krondyn.errors import NonFiniteError
    with pytest.raises(NonFiniteError, match="integrate: the result overflows"):
        space.integrate([1.5e308, 0, 0, 0, 0, 0, 1], [1e308, 0, 0, 0, 0, 0])
    with pytest.raises(NonFiniteError, match="difference: the result overflows"):
        ConfigurationSpace(1).difference([-1e308], [1e308])
    with pytest.raises(StateError, match="more than 1000000"):
        ConfigurationSpace(1).integrate(np.zeros((1_000_001, 1)), np.zeros(1))


def test_bad_options():
    space = ConfigurationSpace(1, floating=True, lower=(np.nan,), upper=(np.nan,), prismatic=(True,))
    with pytest.raises(OptionError, match="joint 1 is prismatic and has no position limits"):
        space.random_configuration(0)
    with pytest.raises(OptionError, match="rng: expected"):
        ConfigurationSpace(1).random_configuration("seed")
    with pytest.raises(OptionError, match="position_box"):
        ConfigurationSpace(1, floating=True).random_configuration(0, position_box=(1.0, -1.0))
    with pytest.raises(OptionError, match="size"):
        ConfigurationSpace(1).random_configuration(0, size=-1)
    with pytest.raises(OptionError, match="size"):
        ConfigurationSpace(1).random_configuration(0, size=1_000_001)


from hypothesis import example, given, settings, strategies as st  # noqa: E402

_finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)
_angle = st.one_of(st.floats(0, 1e-6), st.floats(0, np.pi - 1e-6), st.sampled_from(ANGLES[:-1]))
_unit = st.tuples(_finite, _finite, _finite).filter(lambda a: np.linalg.norm(a) > 1e-3)


@settings(max_examples=300, deadline=None)
@given(p=st.tuples(_finite, _finite, _finite), axis=_unit, theta=_angle, lin=st.tuples(_finite, _finite, _finite),
       quat=st.tuples(_finite, _finite, _finite, _finite).filter(lambda a: np.linalg.norm(a) > 1e-3),
       joint=_finite, rate=_finite)
@example(p=(0.0, 0.0, 0.0), axis=(0.0, 1.0, 0.0), theta=0.00025, lin=(0.0, 0.0, 1.0), quat=(0.0, 0.0, 0.0, 1.0),
         joint=0.0, rate=0.0)
def test_property_integrate_difference(p, axis, theta, lin, quat, joint, rate):
    """q ⊕ v ⊖ q = v (rotation below π), q ⊕ v ⊕ (−v) = q (the group law), unit quaternions out,
    and Pinocchio's integrate — for any position, orientation and twist, tiny angles included."""
    space = ConfigurationSpace(1, floating=True)
    quat = np.array(quat) / np.linalg.norm(quat)
    q = np.array([*p, *quat, joint])
    axis = np.array(axis) / np.linalg.norm(axis)
    v = np.array([*lin, *(theta * axis), rate])
    q1 = space.integrate(q, v)
    assert abs(np.linalg.norm(q1[3:7]) - 1) < 4e-16
    scale = 1 + np.abs(v).max() + np.abs(q).max()
    np.testing.assert_allclose(space.difference(q, q1), v, rtol=0, atol=1e-9 * scale)
    back = space.integrate(q1, -v)
    np.testing.assert_allclose(back[:3], q[:3], rtol=0, atol=1e-13 * scale)
    assert abs(abs(back[3:7] @ q[3:7]) - 1) < 1e-14
    # the exact SE(3) exponential (40 digits): position and rotation to the rounding of doubles
    p1, R1 = _exact_integrate(q, v)
    np.testing.assert_allclose(q1[:3], p1, rtol=0, atol=1e-14 * scale)
    np.testing.assert_allclose(lie.quat_to_matrix(q1[3:7]), R1, rtol=0, atol=1e-14)
    # Pinocchio: the same to its own rounding, which in p grows as ε|v|/θ for small θ above its
    # Taylor threshold (1 − cos θ cancels: at θ = 2.5e-4, v = (0, 0, 1) it is 1.1e-13 off the
    # exact 1.24999999348958e-4, krondyn 0; found by this test)
    model = free_flyer_model(1)
    pin_error = 2e-14 * scale + (8 * np.finfo(float).eps * np.abs(lin).max() / theta if theta else 0.0)
    np.testing.assert_allclose(q1, pin.integrate(model, q, v), rtol=0, atol=pin_error)


def _exact_integrate(q, v):
    """q ⊕ v of a free-flyer in 40-digit arithmetic: p + R V(ω) v, R exp(ω̂) (base frame)."""
    import mpmath as mp
    with mp.workdps(40):
        x, y, z, w = (mp.mpf(float(a)) for a in q[3:7])
        R = mp.matrix([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                       [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                       [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        a, b, c = (mp.mpf(float(e)) for e in v[3:6])
        W = mp.matrix([[0, -c, b], [c, 0, -a], [-b, a, 0]])
        th = mp.sqrt(a * a + b * b + c * c)
        eye = mp.eye(3)
        if th == 0:
            E, V = eye, eye
        else:
            A, B, C = mp.sin(th) / th, (1 - mp.cos(th)) / th ** 2, (th - mp.sin(th)) / th ** 3
            E, V = eye + A * W + B * W * W, eye + B * W + C * W * W
        p1 = mp.matrix([mp.mpf(float(e)) for e in q[:3]]) + R * V * mp.matrix([mp.mpf(float(e)) for e in v[:3]])
        R1 = R * E
        return (np.array([float(p1[i]) for i in range(3)]),
                np.array([[float(R1[i, j]) for j in range(3)] for i in range(3)]))
