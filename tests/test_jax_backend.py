"""The JAX backend (``compile(robot, backend="jax")``): every method against
the C backend to 1e-12 on the built-ins and on random chains, vmap batches
against single states, ``jax.jacfwd(tau)`` against central differences and
Pinocchio's ``computeRNEADerivatives``, ``jax.grad`` with respect to free
inertial parameters against central differences, a ``lax.scan`` RK4 rollout
against the same rollout on the C backend, float32 precision, the exported
standalone module, and the error without JAX."""
import subprocess
import sys
import warnings

import numpy as np
import pytest

import krondyn
from engines import assert_close, dh_numbers, friction_slope, pinocchio_from_dh, random_states

import jax  # a test dependency (pyproject [test]): never skipped
import jax.numpy as jnp
import pinocchio as pin

jax.config.update("jax_enable_x64", True)

ROBOTS = list(krondyn.builtin_names())


def _load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name)


def random_chain(seed: int, n: int):
    """A seeded random DH chain (standard or modified; revolute and prismatic joints)."""
    from krondyn.io.robotfile import robot_from_mapping
    rng = np.random.default_rng(seed)
    links = []
    for _ in range(n):
        a, b = rng.uniform(0.01, 1.0, 2)
        c = rng.uniform(abs(a - b) + 0.005, a + b - 0.001)
        Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        I = Q @ np.diag([a, b, c]) @ Q.T
        links.append(dict(joint=str(rng.choice(["revolute", "revolute", "prismatic"])),
                          theta=float(rng.uniform(-1, 1)), d=float(rng.uniform(-1, 1)),
                          a=float(rng.uniform(-1, 1)),
                          alpha=str(rng.choice(["pi/2", "-pi/2", "0"])) if rng.random() < 0.5 else float(rng.uniform(-3, 3)),
                          mass=float(rng.uniform(0.1, 10)), com=rng.uniform(-1, 1, 3).tolist(),
                          inertia=[I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]))
    return robot_from_mapping(dict(name=f"random{seed}", convention=str(rng.choice(["standard", "modified"])),
                                   gravity=rng.uniform(-10, 10, 3).tolist(), links=links))


CHAINS = [(1, 2), (2, 4), (3, 6)]


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("jax-cache")


@pytest.fixture(scope="module")
def models(cache_dir):
    out = {}

    def get(key, free=None):
        if (key, free) not in out:
            robot = random_chain(*key) if isinstance(key, tuple) else _load(key)
            out[key, free] = (krondyn.compile(robot, "c", free=free, cache_dir=cache_dir, quiet=True),
                              krondyn.compile(robot, "jax", free=free, cache_dir=cache_dir, quiet=True))
        return out[key, free]
    return get


METHODS = [("M", 1), ("C", 2), ("g", 1), ("tau", 3), ("qdd", 3), ("Mdot", 2), ("dM_dq", 1)]


SMALL = ("paper-3link", "planar2r", (1, 2), (2, 4))


@pytest.mark.parametrize("key", ROBOTS + CHAINS, ids=str)
def test_every_method_equals_the_c_backend(models, key):
    """A batch of states (eager: op-by-op dispatch compiles nothing) and, for
    the small arms, each state through jax.jit."""
    c, j = models(key)
    Q, QD, QDD = (np.stack(x) for x in zip(*random_states(c.n, 4, seed=7)))
    args = (Q, QD, QDD)
    for name, k in METHODS:
        assert_close(getattr(j, name)(*args[:k]), getattr(c, name)(*args[:k]), rtol=1e-12, what=f"{key} {name}")
    for a, b, what in zip(j.MCg(Q, QD), c.MCg(Q, QD), "MCg"):
        assert_close(a, b, rtol=1e-12, what=f"{key} MCg {what}")
    assert_close(j.friction(QD), c.friction(QD), rtol=1e-12, what=f"{key} friction")
    assert j.M(Q).dtype == jnp.float64
    if key in SMALL:
        for name, k in METHODS:
            f = jax.jit(getattr(j, name))
            for i in range(len(Q)):
                one = tuple(a[i] for a in args[:k])
                assert_close(f(*one), getattr(c, name)(*one), rtol=1e-12, what=f"{key} jit {name}")


def test_friction_puma(models):
    c, j = models("puma560")
    assert j.has_friction
    qd = np.array([1.5, -0.5, 0.0, 2.0, -1.0, 0.3])
    assert np.any(c.friction(qd) != 0)
    assert_close(j.friction(qd), c.friction(qd), rtol=1e-14)
    q, qdd = np.full(6, 0.3), np.full(6, -0.2)
    assert_close(j.qdd(q, qd, c.tau(q, qd, qdd)), qdd, rtol=1e-12)


@pytest.mark.parametrize("key", ["puma560", (2, 4)], ids=str)
def test_vmap_batch_equals_single(models, key):
    c, j = models(key)
    rng = np.random.default_rng(3)
    Q, QD, QDD = (rng.uniform(-2, 2, (3, c.n)) for _ in range(3))
    for name, k in METHODS:
        args = (Q, QD, QDD)[:k]
        batch = getattr(j, name)(*args)                         # the model maps with vmap
        explicit = jax.vmap(getattr(j.module, name), in_axes=(0,) * k + (None,))(*args, jnp.asarray(j.params))
        singles = np.stack([np.asarray(getattr(j, name)(*(a[i] for a in args))) for i in range(3)])
        np.testing.assert_array_equal(np.asarray(batch), np.asarray(explicit))
        assert_close(batch, singles, rtol=1e-14, what=name)
        assert_close(batch, getattr(c, name)(*args), rtol=1e-12, what=f"{name} vs C batch")


@pytest.mark.parametrize("name", ["panda", "paper-3link"])
def test_jacfwd_tau_equals_pinocchio_rnea_derivatives_and_differences(models, name):
    c, j = models(name)
    robot = _load(name)
    pm = pinocchio_from_dh(*dh_numbers(robot))
    pd = pm.createData()
    jac = jax.jacfwd(j.tau, argnums=(0, 1, 2))
    for q, qd, qdd in random_states(c.n, 2, seed=11):
        dq, dv, da = (np.asarray(x) for x in jac(q, qd, qdd))
        r_dq, r_dv, r_da = (np.array(x) for x in pin.computeRNEADerivatives(pm, pd, q, qd, qdd))
        r_da = np.triu(r_da) + np.triu(r_da, 1).T
        r_dv = r_dv + np.diag(friction_slope(robot, qd))    # Pinocchio has no friction (the panda's sigmoid)
        assert_close(dq, r_dq, rtol=1e-11, what="dtau/dq vs Pinocchio")
        assert_close(dv, r_dv, rtol=1e-11, what="dtau/dqd vs Pinocchio")
        assert_close(da, r_da, rtol=1e-11, what="dtau/dqdd = M vs Pinocchio")
        # central differences on the C backend
        h = 1e-6
        for k in range(c.n):
            e = np.zeros(c.n)
            e[k] = h
            fd = (c.tau(q + e, qd, qdd) - c.tau(q - e, qd, qdd)) / (2 * h)
            assert_close(dq[:, k], fd, rtol=1e-7, floor=np.abs(dq).max(), what=f"dtau/dq{k} vs differences")


def test_grad_wrt_free_inertial_parameters_equals_finite_differences(models):
    c, j = models("paper-3link", "inertial")
    p0 = j.params
    assert len(p0) == 30
    rng = np.random.default_rng(5)
    q, qd, qdd = (np.stack(s) for s in zip(*[rng.uniform(-1.5, 1.5, (3, 3)) for _ in range(4)]))

    def loss(p):
        tau = j.tau(q, qd, qdd, params=p)                   # a batch of 4 (vmap)
        acc = j.qdd(q, qd, tau * 0.9, params=p)
        return jnp.sum(tau ** 2) + jnp.sum(jnp.sin(acc))

    grad = np.asarray(jax.jit(jax.grad(loss))(jnp.asarray(p0)))

    def loss_c(p):
        tau = c.tau(q, qd, qdd, params=p)
        return float(np.sum(tau ** 2) + np.sum(np.sin(c.qdd(q, qd, tau * 0.9, params=p))))
    assert abs(float(loss(jnp.asarray(p0))) - loss_c(p0)) <= 1e-12 * abs(loss_c(p0))
    fd = np.empty_like(p0)
    for k in range(len(p0)):
        h = 1e-6 * max(abs(p0[k]), 1e-2)
        e = np.zeros_like(p0)
        e[k] = h
        fd[k] = (loss_c(p0 + e) - loss_c(p0 - e)) / (2 * h)
    assert_close(grad, fd, rtol=1e-6, what="dloss/dp vs central differences")


def test_lax_scan_rk4_rollout_equals_the_c_backend(models):
    c, j = models("paper-3link")
    dt, steps = 1e-3, 300
    tau = np.array([1.0, -0.5, 0.2])

    def f(x):
        return jnp.concatenate([x[3:], j.qdd(x[:3], x[3:], tau)])

    def step(x, _):
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), None
    x0 = np.array([0.1, 0.2, 0.3, 0.0, 0.0, 0.0])
    xT, _ = jax.jit(lambda x: jax.lax.scan(step, x, None, length=steps))(x0)

    def fc(x):
        return np.concatenate([x[3:], c.qdd(x[:3], x[3:], tau)])
    x = x0.copy()
    for _ in range(steps):
        k1 = fc(x)
        k2 = fc(x + dt / 2 * k1)
        k3 = fc(x + dt / 2 * k2)
        k4 = fc(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert_close(xT, x, rtol=1e-11)
    assert np.abs(x - x0).max() > 0.01


def test_params_errors_and_repr(cache_dir):
    robot = _load("planar2r")
    j = krondyn.compile(robot, "jax", free=["m2"], cache_dir=cache_dir, quiet=True)
    assert j.free == ("m2",) and "JaxModel" in repr(j)
    with pytest.raises(krondyn.StateError, match="params: expected 1 values"):
        j.M(np.zeros(2), params=[1.0, 2.0])
    with pytest.raises(krondyn.StateError, match=r"q: expected shape \(2,\) or \(N, 2\)"):
        j.M(np.zeros(3))
    c = krondyn.compile(robot, "c", free=["m2"], cache_dir=cache_dir, quiet=True)
    for p in ([0.5], [2.0]):
        assert_close(j.M(np.array([0.3, 0.4]), params=p), c.M(np.array([0.3, 0.4]), params=p), rtol=1e-14)
    assert_close(j.with_params([2.0]).M(np.array([0.3, 0.4])), c.M(np.array([0.3, 0.4]), params=[2.0]),
                 rtol=1e-14)


def test_float32_precision_without_x64():
    """Without jax_enable_x64 the results are float32, within the documented 1e-5."""
    code = ("import numpy as np, krondyn, jax.numpy as jnp\n"
            "r = krondyn.load('panda')\n"
            "j = krondyn.compile(r, 'jax', quiet=True); c = krondyn.compile(r, 'c', quiet=True)\n"
            "q, qd, qdd = np.random.default_rng(0).uniform(-2, 2, (3, 7))\n"
            "M = j.M(q); t = j.tau(q, qd, qdd); a = j.qdd(q, qd, c.tau(q, qd, qdd))\n"
            "err = lambda x, y: float(np.abs(np.asarray(x, float) - y).max() / np.abs(y).max())\n"
            "print(M.dtype, err(M, c.M(q)), err(t, c.tau(q, qd, qdd)), err(a, qdd))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    dtype, eM, et, ea = proc.stdout.split()
    assert dtype == "float32"
    assert float(eM) < 1e-6 and float(et) < 1e-5 and float(ea) < 1e-4
    assert max(float(eM), float(et)) > 1e-12       # really float32


def test_without_jax_a_one_line_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "jax", None)
    with pytest.raises(krondyn.KrondynError, match=r"pip install 'krondyn\[jax\]'") as err:
        krondyn.compile(_load("planar2r"), "jax", cache=False, quiet=True)
    assert "\n" not in str(err.value)


def test_exported_module_runs_without_krondyn(tmp_path, models):
    c, _ = models("puma560")
    from krondyn.codegen.export import export
    files = export(_load("puma560"), "jax", tmp_path, quiet=True)
    assert [f.name for f in files] == ["puma560_jax.py"]
    q, qd, qdd = (np.round(x, 6) for x in next(random_states(6, 1, seed=2)))
    code = ("import sys\nsys.modules['krondyn'] = None\n"
            f"sys.path.insert(0, {str(tmp_path)!r})\n"
            "import jax; jax.config.update('jax_enable_x64', True)\n"
            "import numpy as np, puma560_jax as m\n"
            f"q, qd, qdd = np.array({q.tolist()}), np.array({qd.tolist()}), np.array({qdd.tolist()})\n"
            "t = jax.jit(m.tau)(q, qd, qdd)\n"
            "M = m.M(q); a = m.qdd(q, qd, t)\n"
            "print(' '.join(repr(float(x)) for x in list(np.ravel(t)) + list(np.ravel(M)) + list(np.ravel(a))))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                          cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    vals = np.array([float(x) for x in proc.stdout.split()])
    assert_close(vals[:6], c.tau(q, qd, qdd), rtol=1e-12, what="tau")
    assert_close(vals[6:42], c.M(q).ravel(), rtol=1e-12, what="M")
    assert_close(vals[42:], qdd, rtol=1e-10, what="qdd")


def _example(name):
    import runpy
    from pathlib import Path
    return runpy.run_path(str(Path(__file__).resolve().parents[1] / "examples" / name), run_name="example")


def test_paper_arm_shooting_example_shortened():
    """examples/jax_paper_arm.py with 30 RK4 steps: the gradient through the
    lax.scan rollout equals central differences of the loss, L-BFGS reaches the
    goal, and the torques replayed open loop on the C model (DOP853) follow the
    JAX rollout to within the rollout's own RK4 error, estimated by halving
    its step on the C model (Richardson: error ≈ 16/15 |x_dt - x_dt/2|); which
    of the nearby optima L-BFGS stops at, and so that error (0.5-2e-4 rad),
    depends on the last bits of the dynamics."""
    ex = _example("jax_paper_arm.py")
    out = ex["solve"](steps=30, maxiter=300)
    assert out["goal_error"] < 1e-3 and out["final_speed"] < 1e-2
    U, t = out["U"], out["t"]
    c_model = krondyn.compile(krondyn.load("paper-3link"), quiet=True)
    n, h = U.shape[1], (t[1] - t[0]) / 2

    def f(x, u):
        return np.concatenate([x[n:], c_model.qdd(x[:n], x[n:], u)])
    x = np.concatenate([out["X"][0]])
    for u in U:
        for _ in range(2):
            k1 = f(x, u)
            k2 = f(x + h / 2 * k1, u)
            k3 = f(x + h / 2 * k2, u)
            k4 = f(x + h * k3, u)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    rk4_error = 16 / 15 * np.abs(out["X"][-1, :n] - x[:n]).max()
    assert out["sim"].success and out["sim_vs_rollout"] < 1e-3
    assert abs(out["sim_vs_rollout"] - rk4_error) < 0.2 * rk4_error + 1e-6, (out["sim_vs_rollout"], rk4_error)
    z = out["z"] + 0.01 * np.random.default_rng(0).normal(size=out["z"].shape)
    vg = out["value_and_grad"]                  # jitted once by the example
    _, grad = vg(z)

    def loss(x):
        return vg(x)[0]
    for k in (0, 17, 50, 89):
        e = np.zeros_like(z)
        e[k] = 1e-6
        fd = (float(loss(z + e)) - float(loss(z - e))) / 2e-6
        assert abs(float(grad[k]) - fd) <= 1e-6 * max(abs(fd), 1.0), (k, float(grad[k]), fd)


@pytest.mark.slow
def test_paper_arm_shooting_example_runs():
    assert _example("jax_paper_arm.py")["main"]([]) == 0


TASK = [("fk", 1, {}), ("fk", 1, {"link": 2}), ("fk", 1, {"link": "tool"}), ("jacobian", 1, {}),
        ("jacobian", 1, {"link": 1}), ("jacobian_dot_qd", 2, {}), ("jacobian_dot_qd", 2, {"link": 2}),
        ("tau_derivatives", 3, {}), ("qdd_derivatives", 3, {})]


@pytest.mark.parametrize("key", ["puma560", "stanford", (2, 4)], ids=str)
def test_task_space_and_derivatives_equal_the_c_backend(models, key):
    c, j = models(key)
    Q, QD, QDD = (np.stack(x) for x in zip(*random_states(c.n, 3, seed=13)))
    for name, k, kw in TASK:
        args = (Q, QD, QDD)[:k]
        ours, ref = getattr(j, name)(*args, **kw), getattr(c, name)(*args, **kw)
        for a, b in zip(ours if isinstance(ref, tuple) else (ours,), ref if isinstance(ref, tuple) else (ref,)):
            assert_close(a, b, rtol=1e-12, what=f"{key} {name} {kw}")
        one = getattr(j, name)(*(a[0] for a in args), **kw)
        ref1 = getattr(c, name)(*(a[0] for a in args), **kw)
        for a, b in zip(one if isinstance(ref1, tuple) else (one,), ref1 if isinstance(ref1, tuple) else (ref1,)):
            assert_close(a, b, rtol=1e-12, what=f"{key} {name} {kw} single")


def test_jacfwd_tau_equals_the_analytic_tau_derivatives(models):
    c, j = models("puma560")                 # with friction: viscous term on dtau/dqd
    jac = jax.jacfwd(j.tau, argnums=(0, 1, 2))
    for q, qd, qdd in random_states(6, 2, seed=17):
        qd = qd + 0.1 * np.sign(qd)          # away from the Coulomb jump
        dq, dv, da = jac(q, qd, qdd)
        r_dq, r_dv = c.tau_derivatives(q, qd, qdd)
        assert_close(dq, r_dq, rtol=1e-12, what="dtau/dq")
        assert_close(dv, r_dv, rtol=1e-12, what="dtau/dqd")
        assert_close(da, c.M(q), rtol=1e-12, what="dtau/dqdd = M")


def test_sines_of_q_are_hoisted_and_evaluated_once_under_jit(models):
    """The kernels compute sin(q_i), cos(q_i) first, as two vector operations
    behind a fence: in XLA's optimised code for jit(M, tau) of the Panda there
    is one vector sine and one vector cosine per kernel that needs them (before
    the fence, XLA copied them into every output's fusion: 174 of each)."""
    import re
    _, kj = models("panda")
    q = jnp.asarray(np.random.default_rng(3).uniform(-1, 1, 7))
    hlo = jax.jit(lambda q, qd: (kj.M(q), kj.tau(q, qd, jnp.zeros_like(qd)))).lower(q, q).compile().as_text()
    sines = re.findall(r"= f64\[(\d*)\]\S* sine\(", hlo)
    cosines = re.findall(r"= f64\[(\d*)\]\S* cosine\(", hlo)
    assert 1 <= len(sines) <= 2 and 1 <= len(cosines) <= 2, (len(sines), len(cosines))
    assert all(s == "6" for s in sines + cosines), (sines, cosines)   # q_0's axis is vertical: 6 angles
    # and the results are those of the C backend
    c, _ = models("panda")
    assert_close(np.asarray(kj.M(q)), c.M(np.asarray(q)), rtol=1e-12, what="M")


def test_hoisted_functions_only_read_inputs():
    """sin/cos of input expressions (with offsets) are hoisted once each; a sine of a
    temporary is not (the values: every method against the C backend above, on
    DH robots whose angles carry offsets)."""
    import symengine as se
    from krondyn.codegen.jax_backend import JAX, hoisted_functions, kernel_source
    from krondyn.codegen.program import build_program, input_symbols
    q0, q1 = se.Symbol("_q_0"), se.Symbol("_q_1")
    a = se.sin(q0 + 0.5) * q1
    exprs = [a + se.cos(q1), se.sin(se.sin(q0 + 0.5) * q1) + se.cos(q1) * a, se.sin(q0 + 0.5)]
    prog = build_program("g", [("g", exprs)], input_symbols(2, 0))
    h = hoisted_functions(prog)
    assert {str(c) for c in h["sin"]} == {str(se.sin(q0 + 0.5))} and [str(c) for c in h["cos"]] == ["cos(_q_1)"]
    src = kernel_source(prog, JAX, "_g", "_stack", fence="_fence")
    assert src.count("_jnp.sin(") == 2 and "_fence(" in src     # hoisted sin(q0 + 0.5) and sin(temp)
