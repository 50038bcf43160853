"""Derivatives of the dynamics (tau_derivatives, qdd_derivatives, linearize) against
Pinocchio's computeRNEADerivatives and computeABADerivatives (Pinocchio models built
from the same numbers by krondyn.validate.pinocchio, or by test_dynamics' DH builder
for random chains), to 1e-10 relative; central finite differences of tau and qdd as a
second check; the analytic derivative program against the forward-mode one; batches
equal single states exactly."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import krondyn
from engines import assert_close, friction_slope, random_states
from test_dynamics import random_chain

import pinocchio as pin  # a test dependency (pyproject [test]): never skipped

BUILTINS = ["planar2r", "paper-3link", "puma560", "stanford", "panda"]


def load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return krondyn.load(name)


def pinocchio_of(robot):
    from krondyn.chain import chain_numbers
    from krondyn.validate.pinocchio import build_model
    model = build_model(chain_numbers(robot))
    return model, model.createData()


def check_with_pinocchio(robot, fast, states, rtol=1e-10):
    model, data = pinocchio_of(robot)
    n = robot.n
    for q, qd, qdd in states:
        dq, dqd = fast.tau_derivatives(q, qd, qdd)
        pin.computeRNEADerivatives(model, data, q, qd, qdd)
        fr = fast.friction(qd)
        # Pinocchio has no joint friction: add d(friction)/dqd (viscous G^2 B, the sigmoid's slope; Coulomb
        # is piecewise constant), by hand from the description
        visc = np.diag(friction_slope(robot, qd))
        m_scale = float(np.abs(fast.M(q)).max())
        floor_q = m_scale * (np.abs(qdd).max() + np.abs(qd).max() ** 2) + _g_scale(robot)
        floor_qd = m_scale * np.abs(qd).max()
        assert_close(dq, data.dtau_dq, rtol=rtol, what=f"{robot.name} dtau_dq", floor=floor_q)
        assert_close(dqd, data.dtau_dv + visc, rtol=rtol, what=f"{robot.name} dtau_dqd", floor=floor_qd)
        tau = fast.tau(q, qd, qdd)
        a, b, c = fast.qdd_derivatives(q, qd, tau)
        # Pinocchio's forward dynamics without friction: the same q̈ from tau - friction
        pin.computeABADerivatives(model, data, q, qd, tau - fr)
        Minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
        assert_close(c, Minv, rtol=rtol, what=f"{robot.name} dqdd_dtau")
        assert_close(a, data.ddq_dq, rtol=rtol, what=f"{robot.name} dqdd_dq",
                     floor=float(np.abs(Minv).max()) * floor_q)
        assert_close(b, data.ddq_dv - Minv @ visc, rtol=rtol, what=f"{robot.name} dqdd_dqd",
                     floor=float(np.abs(Minv).max()) * floor_qd)


def _g_scale(robot):
    from krondyn.chain import chain_numbers
    chain = chain_numbers(robot)
    reach = sum(float(np.abs(link.origin[:3, 3]).sum() + np.abs(link.tip[:3, 3]).sum()) for link in chain.links)
    return sum(link.mass for link in chain.links) * float(np.linalg.norm(chain.gravity)) * max(reach, 1.0)


@pytest.mark.parametrize("backend", ["c", "numpy"])
@pytest.mark.parametrize("name", BUILTINS)
def test_builtins_match_pinocchio_derivatives(name, backend):
    robot = load(name)
    fast = krondyn.compile(robot, backend=backend, quiet=True)
    check_with_pinocchio(robot, fast, random_states(robot.n, 5, seed=21))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robot=random_chain(), seed=st.integers(0, 2**31))
def test_random_chains_match_pinocchio_derivatives(robot, seed):
    """Both DH conventions, prismatic joints, full inertia tensors (test_dynamics.random_chain)."""
    fast = krondyn.compile(robot, backend="numpy", cache=False, quiet=True)
    check_with_pinocchio(robot, fast, random_states(robot.n, 3, seed=seed))


@pytest.mark.parametrize("name", ["puma560", "stanford", "panda"])
def test_central_finite_differences_of_tau_and_qdd(name):
    robot = load(name)
    fast = krondyn.compile(robot, quiet=True)
    n, h = robot.n, 1e-6
    for q, qd, qdd in random_states(n, 3, seed=8):
        qd = np.where(np.abs(qd) < 0.1, 0.5, qd)        # Coulomb friction jumps at qd = 0
        dq, dqd = fast.tau_derivatives(q, qd, qdd)
        tau = fast.tau(q, qd, qdd)
        a, b, c = fast.qdd_derivatives(q, qd, tau)
        E = np.eye(n) * h
        fd = lambda f: np.stack([(f(E[j]) - f(-E[j])) / (2 * h) for j in range(n)], axis=1)
        assert_close(dq, fd(lambda e: fast.tau(q + e, qd, qdd)), rtol=1e-6, what="dtau_dq fd")
        assert_close(dqd, fd(lambda e: fast.tau(q, qd + e, qdd)), rtol=1e-6, what="dtau_dqd fd")
        assert_close(a, fd(lambda e: fast.qdd(q + e, qd, tau)), rtol=1e-6, what="dqdd_dq fd")
        assert_close(b, fd(lambda e: fast.qdd(q, qd + e, tau)), rtol=1e-6, what="dqdd_dqd fd")
        assert_close(c, fd(lambda e: fast.qdd(q, qd, tau + e)), rtol=1e-6, what="dqdd_dtau fd")


@pytest.mark.parametrize("name", ["paper-3link", "stanford", "panda"])
def test_analytic_program_equals_forward_mode_differentiation(name):
    """rnea_derivatives (the compiled dtau) against forward-mode differentiation of the
    Newton–Euler tape (krondyn.codegen.derivatives.derivative_programs), printed to Python."""
    from krondyn.codegen.derivatives import derivative_programs
    from krondyn.codegen.prepare import prepare
    robot = load(name)
    prepared = prepare(robot, None, options="test")
    prog = derivative_programs(prepared.robot, prepared.free)["dtau"]
    f = _python_function(prog)
    fast = krondyn.compile(robot, quiet=True)
    n = robot.n
    for q, qd, qdd in random_states(n, 4, seed=4):
        visc = np.diag(friction_slope(robot, qd))
        out = np.array(f(q, qd, qdd))
        dq, dqd = fast.tau_derivatives(q, qd, qdd)
        assert_close(dq, out[:n * n].reshape(n, n), rtol=1e-12, floor=1.0)
        assert_close(dqd, out[n * n:].reshape(n, n) + visc, rtol=1e-12, floor=1.0)


def _python_function(prog):
    """A Program of inputs q, qd, qdd as a Python function, evaluated step by step with
    SymEngine's numeric evaluation (independent of the backends' printers)."""
    import symengine as se
    names = {s: v for s, v in prog.symbols.items()}

    def f(q, qd, qdd):
        env = {}
        for s, (arr, i) in names.items():
            if arr in ("q", "qd", "qdd"):
                env[s] = se.RealDouble(float({"q": q, "qd": qd, "qdd": qdd}[arr][i]))
        for s, e in prog.temps:
            env[s] = se.RealDouble(float(e.xreplace(env)))
        return [float(se.sympify(e).xreplace(env)) for e in prog.outputs]
    return f


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_batches_equal_single_states_exactly(backend):
    robot = load("puma560")
    fast = krondyn.compile(robot, backend=backend, quiet=True)
    rng = np.random.default_rng(3)
    Q, QD, QDD = (rng.uniform(-2, 2, (11, 6)) for _ in range(3))
    dq, dqd = fast.tau_derivatives(Q, QD, QDD)
    tau = fast.tau(Q, QD, QDD)
    a, b, c = fast.qdd_derivatives(Q, QD, tau)
    A, B = fast.linearize(Q, QD, tau)
    assert dq.shape == dqd.shape == a.shape == (11, 6, 6) and A.shape == (11, 12, 12) and B.shape == (11, 12, 6)
    for k in range(11):
        one = fast.tau_derivatives(Q[k], QD[k], QDD[k])
        assert np.array_equal(dq[k], one[0]) and np.array_equal(dqd[k], one[1])
        one = fast.qdd_derivatives(Q[k], QD[k], tau[k])
        assert all(np.array_equal(x[k], y) for x, y in zip((a, b, c), one))
        A1, B1 = fast.linearize(Q[k], QD[k], tau[k])
        assert np.array_equal(A[k], A1) and np.array_equal(B[k], B1)


def test_linearize_matches_finite_differences_of_the_dynamics():
    """A, B of xdot = (qd, qdd(q, qd, tau)) by central differences, about an equilibrium
    (qd = 0, tau = g(q)) and about a moving state."""
    robot = load("paper-3link")
    fast = krondyn.compile(robot, quiet=True)
    n, h = 3, 1e-6

    def f(x, u):
        return np.concatenate([x[n:], fast.qdd(x[:n], x[n:], u)])
    for q, qd in ((np.array([0.3, -0.5, 0.8]), np.zeros(3)), (np.array([-1.0, 0.4, 0.2]), np.array([0.7, -0.3, 1.1]))):
        tau = fast.g(q) if not qd.any() else fast.tau(q, qd, np.array([0.2, 0.1, -0.3]))
        A, B = fast.linearize(q, qd, tau)
        x = np.concatenate([q, qd])
        Afd = np.stack([(f(x + e, tau) - f(x - e, tau)) / (2 * h) for e in np.eye(2 * n) * h], axis=1)
        Bfd = np.stack([(f(x, tau + e) - f(x, tau - e)) / (2 * h) for e in np.eye(n) * h], axis=1)
        assert_close(A, Afd, rtol=1e-6, what="A")
        assert_close(B, Bfd, rtol=1e-6, what="B")
        a, b, c = fast.qdd_derivatives(q, qd, tau)
        assert np.array_equal(A[n:, :n], a) and np.array_equal(A[n:, n:], b) and np.array_equal(B[n:], c)
        assert np.array_equal(A[:n, n:], np.eye(n)) and not A[:n, :n].any() and not B[:n].any()


def test_help_shows_signatures_and_docstrings():
    import inspect
    fast = krondyn.compile(load("planar2r"), quiet=True)
    assert str(inspect.signature(fast.M)) == "(q, *, params=None)"
    assert "Inertia matrix" in fast.M.__doc__ and "Returns" in fast.M.__doc__
    fast.fk(np.zeros(2))                                # builds the task-space module
    assert str(inspect.signature(fast.jacobian)) == "(q, link='tool', *, params=None)"
    assert "LOCAL_WORLD_ALIGNED" in fast.jacobian.__doc__
    assert "Coulomb" in fast.tau_derivatives.__doc__


def test_help_of_krondyn_compile_shows_its_signature_and_parameters():
    import inspect
    sig = inspect.signature(krondyn.compile)
    assert list(sig.parameters)[:3] == ["robot", "backend", "free"]
    assert sig.parameters["method"].kind is inspect.Parameter.KEYWORD_ONLY
    doc = inspect.getdoc(krondyn.compile)
    assert "Parameters" in doc and "Returns" in doc and "NumericModel" in doc
