"""The CasADi backend (``compile(robot, backend="casadi")``): every function
against the C backend to 1e-12 on the built-ins and on random chains,
``Function.map`` batches against single calls, SX/MX symbols through the
methods (a small ``casadi.Opti`` problem solved by IPOPT, checked by the C
backend), ``casadi.jacobian`` of τ against Pinocchio's
``computeRNEADerivatives``, CasADi's own C code generation compiled with gcc
and loaded with ``casadi.external``, free parameters as inputs, the exported
standalone module, and the error without CasADi."""
import shutil
import subprocess
import sys
import warnings

import numpy as np
import pytest

import krondyn
from engines import assert_close, dh_numbers, friction_slope, pinocchio_from_dh, random_states
from krondyn import StateError
from test_jax_backend import CHAINS, random_chain

import casadi as ca  # a test dependency (pyproject [test]): never skipped
import pinocchio as pin

ROBOTS = list(krondyn.builtin_names())
METHODS = [("M", 1), ("C", 2), ("g", 1), ("tau", 3), ("qdd", 3), ("Mdot", 2), ("dM_dq", 1)]


def _load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name)


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("casadi-cache")


@pytest.fixture(scope="module")
def models(cache_dir):
    out = {}

    def get(key, free=None):
        if (key, free) not in out:
            robot = random_chain(*key) if isinstance(key, tuple) else _load(key)
            out[key, free] = (krondyn.compile(robot, "c", free=free, cache_dir=cache_dir, quiet=True),
                              krondyn.compile(robot, "casadi", free=free, cache_dir=cache_dir, quiet=True))
        return out[key, free]
    return get


@pytest.mark.parametrize("key", ROBOTS + CHAINS, ids=str)
def test_every_method_equals_the_c_backend(models, key):
    c, k = models(key)
    for q, qd, qdd in random_states(c.n, 4, seed=9):
        args = (q, qd, qdd)
        for name, m in METHODS:
            assert_close(getattr(k, name)(*args[:m]), getattr(c, name)(*args[:m]), rtol=1e-12, what=f"{key} {name}")
        for a, b, what in zip(k.MCg(q, qd), c.MCg(q, qd), "MCg"):
            assert_close(a, b, rtol=1e-12, what=f"{key} MCg {what}")
        M, C, g = c.MCg(q, qd)
        assert_close(k.bias(q, qd), C @ qd + g, rtol=1e-12, what="bias")
        Mb, b = k.functions["M_bias"](q, qd, k.params)
        assert_close(np.array(Mb), M, rtol=1e-12, what="M_bias M")
        assert_close(np.array(b).ravel(), C @ qd + g, rtol=1e-12, what="M_bias bias")
        assert_close(k.friction(qd), c.friction(qd), rtol=1e-12, what="friction")


@pytest.mark.parametrize("key", ["puma560", (3, 6)], ids=str)
def test_map_batch_equals_single(models, key):
    c, k = models(key)
    rng = np.random.default_rng(4)
    Q, QD, QDD = (rng.uniform(-2, 2, (5, c.n)) for _ in range(3))
    for name, m in METHODS + [("friction", 1)]:
        args = (Q, QD, QDD)[:m] if name != "friction" else (QD,)
        batch = getattr(k, name)(*args)
        singles = np.stack([getattr(k, name)(*(a[i] for a in args)) for i in range(5)])
        np.testing.assert_array_equal(batch, singles)
        assert_close(batch, getattr(c, name)(*args), rtol=1e-12, what=f"{name} vs C batch")


def test_symbols_jacobian_equals_pinocchio_rnea_derivatives(models):
    c, k = models("panda")
    pm = pinocchio_from_dh(*dh_numbers(_load("panda")))
    pd = pm.createData()
    q, qd, qdd = (ca.SX.sym(s, 7) for s in ("q", "qd", "qdd"))
    tau = k.tau(q, qd, qdd)                          # SX in, SX out
    assert isinstance(tau, ca.SX)
    jac = ca.Function("J", [q, qd, qdd], [ca.jacobian(tau, q), ca.jacobian(tau, qd), ca.jacobian(tau, qdd)])
    mx = ca.MX.sym("q", 7)
    assert isinstance(k.M(mx), ca.MX)
    for x, xd, xdd in random_states(7, 3, seed=1):
        dq, dv, da = (np.array(a) for a in jac(x, xd, xdd))
        r = [np.array(a) for a in pin.computeRNEADerivatives(pm, pd, x, xd, xdd)]
        r[2] = np.triu(r[2]) + np.triu(r[2], 1).T
        r[1] = r[1] + np.diag(friction_slope(_load("panda"), xd))   # Pinocchio has no friction (the sigmoid)
        assert_close(dq, r[0], rtol=1e-11, what="dtau/dq")
        assert_close(dv, r[1], rtol=1e-11, what="dtau/dqd")
        assert_close(da, r[2], rtol=1e-11, what="dtau/dqdd")


def test_opti_problem_with_the_methods(models):
    """Find qdd with tau(q, qd, qdd) = tau* (a root-finding NLP); compare with C qdd."""
    c, k = models("paper-3link")
    q, qd = np.array([0.3, -0.4, 0.5]), np.array([0.2, 0.1, -0.3])
    target = np.array([1.0, -2.0, 0.5])
    opti = ca.Opti()
    a = opti.variable(3)
    r = k.tau(q, qd, a) - target
    opti.minimize(ca.sumsqr(r))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "tol": 1e-14})
    sol = opti.solve()
    assert_close(sol.value(a), c.qdd(q, qd, target), rtol=1e-8)


def test_free_inertial_parameters_stay_inputs(models):
    c, k = models("paper-3link", "inertial")
    f = k.functions["tau"]
    assert f.size1_in(3) == 30 and f.name_in(3) == "p"
    rng = np.random.default_rng(2)
    p = c.params * rng.uniform(0.8, 1.2, 30)
    q, qd, qdd = rng.uniform(-1, 1, (3, 3))
    assert_close(k.tau(q, qd, qdd, params=p), c.tau(q, qd, qdd, params=p), rtol=1e-12)
    # dtau/dp symbolically vs central differences on the C backend
    P = ca.SX.sym("p", 30)
    J = ca.Function("J", [P], [ca.jacobian(k.tau(q, qd, qdd, params=P), P)])
    jac = np.array(J(p))
    for i in range(0, 30, 3):
        h = 1e-6 * max(abs(p[i]), 1e-2)
        e = np.zeros(30)
        e[i] = h
        fd = (c.tau(q, qd, qdd, params=p + e) - c.tau(q, qd, qdd, params=p - e)) / (2 * h)
        assert_close(jac[:, i], fd, rtol=1e-6, floor=np.abs(jac).max(), what=f"dtau/dp{i}")


@pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None, reason="no C compiler")
def test_casadi_c_codegen_compiles_and_agrees(models, tmp_path):
    c, k = models("puma560")
    gen = ca.CodeGenerator("kd_puma", {"with_header": True})
    for name in ("M", "bias", "tau", "qdd"):
        gen.add(k.functions[name])
    gen.generate(str(tmp_path) + "/")
    cc = shutil.which("gcc") or shutil.which("cc")
    so = tmp_path / "kd_puma.so"
    subprocess.run([cc, "-O2", "-fPIC", "-shared", str(tmp_path / "kd_puma.c"), "-o", str(so), "-lm"],
                   check=True, capture_output=True)
    q, qd, qdd = next(random_states(6, 1, seed=8))
    tau = np.array(ca.external("tau", str(so))(q, qd, qdd, [])).ravel()
    assert_close(tau, c.tau(q, qd, qdd), rtol=1e-12)
    M = np.array(ca.external("M", str(so))(q, []))
    assert_close(M, c.M(q), rtol=1e-12)
    acc = np.array(ca.external("qdd", str(so))(q, qd, c.tau(q, qd, qdd), [])).ravel()
    assert_close(acc, qdd, rtol=1e-10)


def test_exported_module_runs_without_krondyn(tmp_path, models):
    from krondyn.codegen.export import export
    c, _ = models("paper-3link", "inertial")
    files = export(_load("paper-3link"), "casadi", tmp_path, free="inertial", quiet=True)
    assert [f.name for f in files] == ["paper_3link_casadi.py"]
    q, qd, qdd = (np.round(x, 6) for x in next(random_states(3, 1, seed=3)))
    code = ("import sys\nsys.modules['krondyn'] = None\n"
            f"sys.path.insert(0, {str(tmp_path)!r})\n"
            "import numpy as np, paper_3link_casadi as m\n"
            "F = m.functions()\n"
            f"q, qd, qdd = {q.tolist()}, {qd.tolist()}, {qdd.tolist()}\n"
            "t = np.array(F['tau'](q, qd, qdd, m.PARAMS)).ravel()\n"
            "M = np.array(F['M'](q, m.PARAMS)).ravel()\n"
            "print(' '.join(repr(float(x)) for x in list(t) + list(M)))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    vals = np.array([float(x) for x in proc.stdout.split()])
    assert_close(vals[:3], c.tau(q, qd, qdd), rtol=1e-12, what="tau")
    assert_close(vals[3:], c.M(q).ravel(), rtol=1e-12, what="M")


def test_without_casadi_a_one_line_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "casadi", None)
    with pytest.raises(krondyn.KrondynError, match=r"pip install 'krondyn\[casadi\]'") as err:
        krondyn.compile(_load("planar2r"), "casadi", cache=False, quiet=True)
    assert "\n" not in str(err.value)


def test_argument_errors(models):
    c, k = models("planar2r")
    with pytest.raises(krondyn.StateError, match=r"q: expected shape \(2,\) or \(N, 2\)"):
        k.M(np.zeros(3))
    with pytest.raises(krondyn.StateError, match="qd: expected shape"):
        k.C(np.zeros((3, 2)), np.zeros((4, 2)))
    assert "CasadiModel" in repr(k)


def _example(name):
    import runpy
    from pathlib import Path
    return runpy.run_path(str(Path(__file__).resolve().parents[1] / "examples" / name), run_name="example")


def test_panda_point_to_point_example_shortened_reaches_the_goal_on_pinocchio():
    """examples/casadi_panda_p2p.py with 20 intervals: IPOPT converges within the
    URDF's limits, and its torques, open loop on Pinocchio, end within 1e-4 rad."""
    ex = _example("casadi_panda_p2p.py")
    out = ex["solve"](intervals=20)
    assert out["status"] == "Solve_Succeeded"
    lim_q, lim_qd, lim_tau = out["limits"]
    n = out["U"].shape[0]
    assert np.all(np.abs(out["U"]) <= lim_tau[:, None] * (1 + 1e-9))
    assert np.all(np.abs(out["X"][n:]) <= lim_qd[:, None] * (1 + 1e-9))
    assert np.all((out["X"][:n] >= lim_q[:, :1] - 1e-9) & (out["X"][:n] <= lim_q[:, 1:] + 1e-9))
    res = out["sim"]
    assert res.success and res.plant == "pinocchio"
    assert out["goal_error"] < 1e-4
    assert np.abs(res.q[0] - ex["Q_START"]).max() == 0 and np.abs(res.q[-1] - ex["Q_GOAL"]).max() < 1e-4
    assert np.abs(res.qd[-1]).max() < 1e-3                  # at rest at the goal


@pytest.mark.slow
def test_panda_point_to_point_example_runs():
    assert _example("casadi_panda_p2p.py")["main"]([]) == 0


@pytest.mark.parametrize("key", ["puma560", (2, 4)], ids=str)
def test_task_space_and_derivatives_equal_the_c_backend(models, key):
    from test_jax_backend import TASK
    c, k = models(key)
    Q, QD, QDD = (np.stack(x) for x in zip(*random_states(c.n, 3, seed=13)))
    for name, m, kw in TASK + [("fk", 1, {"link": None})]:
        args = (Q, QD, QDD)[:m]
        for i in (None, 0):
            a_args = args if i is None else tuple(a[i] for a in args)
            ours, ref = getattr(k, name)(*a_args, **kw), getattr(c, name)(*a_args, **kw)
            for a, b in zip(ours if isinstance(ref, tuple) else (ours,), ref if isinstance(ref, tuple) else (ref,)):
                assert_close(a, b, rtol=1e-12, what=f"{key} {name} {kw} {i}")
    q = ca.SX.sym("q", c.n)
    assert isinstance(k.jacobian(q), ca.SX)


def test_one_state_calls_from_threads_and_m_bias(models):
    """One-state numbers go through Function.buffer, one per thread: calls from several
    threads at once give the C backend's values; M_bias is (M, C q̇ + g)."""
    import concurrent.futures
    c, k = models("panda")
    states = list(random_states(7, 40, seed=21))

    def work(i):
        q, qd, qdd = states[i]
        M, b = k.M_bias(q, qd)
        return i, M, b, k.tau(q, qd, qdd)
    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        results = list(pool.map(work, range(len(states))))
    for i, M, b, tau in results:
        q, qd, qdd = states[i]
        Mc, Cc, gc = c.MCg(q, qd)
        assert_close(M, Mc, rtol=1e-12, what="M_bias M")
        assert_close(b, Cc @ qd + gc, rtol=1e-12, what="M_bias bias")
        assert_close(tau, c.tau(q, qd, qdd), rtol=1e-12, what="tau")
    M1, b1 = k.M_bias(states[0][0], states[0][1])
    M1[:] = 0.0                                 # the result is the caller's, not the buffer
    assert np.abs(k.M_bias(states[0][0], states[0][1])[0]).max() > 0


def test_sparse_outputs_are_filled_dense():
    from krondyn.codegen.casadi_backend import _densified
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.vertcat(ca.horzcat(x[0], ca.SX(1, 1)), ca.horzcat(3 * x[1], x[0] * x[1]))])
    assert not f.sparsity_out(0).is_dense()
    d = _densified(f)
    assert d.sparsity_out(0).is_dense()
    np.testing.assert_array_equal(np.array(d([2.0, 5.0])), [[2.0, 0.0], [15.0, 10.0]])


def test_an_empty_batch_gives_empty_arrays_like_the_c_backend(models):
    """A batch of N = 0 states (Function.map refuses N = 0) gives empty arrays shaped as
    the C backend's, for every method and tuple output."""
    c, k = models("planar2r")
    Z = np.zeros((0, c.n))
    cases = [(name, m) for name, m in METHODS] + [("MCg", 2), ("friction", 1), ("fk", 1), ("jacobian", 1),
                                                  ("jacobian_dot_qd", 2), ("tau_derivatives", 3),
                                                  ("qdd_derivatives", 3)]
    for name, m in cases:
        args = (Z,) * m
        ours, theirs = getattr(k, name)(*args), getattr(c, name)(*args)
        ours, theirs = (ours, theirs) if isinstance(theirs, tuple) else ((ours,), (theirs,))
        assert [a.shape for a in ours] == [b.shape for b in theirs], name
    M, b = k.M_bias(Z, Z)
    assert M.shape == (0, c.n, c.n) and b.shape == (0, c.n)


def test_non_finite_numbers_are_refused_as_by_the_c_backend(models):
    """NaN or inf in a state or in params: the same one-line StateError as the C backend's."""
    c, k = models("puma560")
    q = np.zeros(6)
    bad = q.copy()
    bad[3] = np.nan
    Q = np.zeros((4, 6))
    Q[2, 1] = np.inf
    for args, name in (((bad,), "M"), ((Q,), "M"), ((q, bad), "C"), ((Q, np.zeros_like(Q)), "MCg")):
        with pytest.raises(StateError) as ours:
            getattr(k, name)(*args)
        with pytest.raises(StateError) as theirs:
            getattr(c, name)(*args)
        assert str(ours.value) == str(theirs.value)
    free_c, free_k = models("puma560", free=("g",))
    with pytest.raises(StateError) as ours:
        free_k.M(q, params=[np.nan])
    with pytest.raises(StateError) as theirs:
        free_c.M(q, params=[np.nan])
    assert str(ours.value) == str(theirs.value)
