"""krondyn.compile: the C and NumPy backends against Pinocchio (built in the
test from the same DH numbers), against the symbolic model, and against each
other; batches, forward dynamics, Ṁ, ∂M/∂q, runtime parameters, friction,
argument checks and the compiler fallback."""
import json
import warnings

import numpy as np
import pytest
import symengine as se

import krondyn
from engines import (PinocchioRef, assert_close, dh_numbers, pinocchio_from_dh, random_states,
                     symbolic_evaluator)

import pinocchio as pin  # a test dependency (pyproject [test]): never skipped

ROBOTS = list(krondyn.builtin_names())


def _load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name)


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("krondyn-cache")


class _Built(dict):
    """One robot's models, built on first use: "robot", "c", "numpy", "pin", "sym"."""

    def __init__(self, name, cache_dir):
        super().__init__(robot=_load(name))
        self.cache_dir = cache_dir

    def __missing__(self, key):
        robot = self["robot"]
        if key in ("c", "numpy"):
            value = krondyn.compile(robot, key, cache_dir=self.cache_dir, quiet=True)
        elif key == "pin":
            value = PinocchioRef(pinocchio_from_dh(*dh_numbers(robot)))
        elif key == "sym":
            value = symbolic_evaluator(krondyn.derive(robot, numeric=True))
        else:
            raise KeyError(key)
        self[key] = value
        return value


@pytest.fixture(scope="module")
def compiled(cache_dir):
    """name -> _Built (models built once per module, on first use)."""
    out = {}

    def get(name):
        if name not in out:
            out[name] = _Built(name, cache_dir)
        return out[name]
    return get


def _scale_C(M, qd):
    return float(np.abs(M).max()) * float(np.abs(qd).max(initial=1.0))


@pytest.mark.parametrize("name", ROBOTS)
def test_c_backend_matches_pinocchio(compiled, name):
    """M (with G²Jm as armature), C (Pinocchio's C is the Christoffel C = eq. 52), g,
    and τ = rnea + friction, to 1e-10 relative at 10 seeded random states."""
    d = compiled(name)
    model, ref = d["c"], d["pin"]
    assert model.backend == "c"
    for q, qd, qdd in random_states(model.n, 10, seed=11):
        M = ref.M(q)
        assert_close(model.M(q), M, what=f"{name} M")
        assert_close(model.C(q, qd), ref.C(q, qd), what=f"{name} C", floor=_scale_C(M, qd))
        assert_close(model.g(q), ref.g(q), what=f"{name} g", floor=float(np.abs(M).max()))
        assert_close(model.tau(q, qd, qdd), ref.tau(q, qd, qdd) + model.friction(qd), what=f"{name} tau",
                     floor=float(np.abs(M).max()))


# the symbolic C of the 7-DOF panda takes seconds to Lambdify; its C is checked
# against Pinocchio above and its M and g against the symbolic model below
SYMBOLIC = [name for name in ROBOTS if name != "panda"]


@pytest.mark.parametrize("name", SYMBOLIC)
@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_matches_symbolic_model_1e12(compiled, name, backend):
    """Both backends equal the symbolic M, C (52), g and U = Ṁ to 1e-12 relative."""
    d = compiled(name)
    model, sym = d[backend], d["sym"]
    for q, qd, _ in random_states(model.n, 8, seed=5):
        ref = sym(q, qd)
        assert_close(model.M(q), ref["M"], rtol=1e-12, what="M")
        floor = _scale_C(ref["M"], qd)
        assert_close(model.C(q, qd), ref["C"], rtol=1e-12, what="C", floor=floor)
        assert_close(model.C(q, qd), ref["C_christoffel"], rtol=1e-12, what="C vs Christoffel", floor=floor)
        assert_close(model.g(q), ref["g"], rtol=1e-12, what="g", floor=float(np.abs(ref["M"]).max()))
        assert_close(model.Mdot(q, qd), ref["Mdot"], rtol=1e-12, what="Mdot", floor=floor)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_panda_M_g_match_symbolic_model_1e12(compiled, backend):
    d = compiled("panda")
    dyn = krondyn.derive(d["robot"], numeric=True).dynamics
    f = se.Lambdify(list(dyn.robot.q), list(dyn.M) + list(dyn.g), cse=True)
    n = 7
    for q, _, _ in random_states(n, 5, seed=5):
        out = np.asarray(f(q)).ravel()
        assert_close(d[backend].M(q), out[:n * n].reshape(n, n), rtol=1e-12, what="M")
        assert_close(d[backend].g(q), out[n * n:], rtol=1e-12, what="g", floor=1.0)


@pytest.mark.parametrize("name", ROBOTS)
def test_backends_agree_1e12(compiled, name):
    d = compiled(name)
    c, npy = d["c"], d["numpy"]
    rng = np.random.default_rng(3)
    Q, QD, QDD = (rng.uniform(-3, 3, (9, c.n)) for _ in range(3))
    for single in (True, False):
        args = (Q[0], QD[0], QDD[0]) if single else (Q, QD, QDD)
        for fname, nargs in (("M", 1), ("C", 2), ("g", 1), ("tau", 3), ("Mdot", 2), ("dM_dq", 1),
                             ("qdd", 3)):
            a, b = getattr(c, fname)(*args[:nargs]), getattr(npy, fname)(*args[:nargs])
            assert_close(a, b, rtol=1e-12, what=f"{name} {fname}", floor=1.0)
        for x, y in zip(c.MCg(*args[:2]), npy.MCg(*args[:2])):
            assert_close(x, y, rtol=1e-12, what=f"{name} MCg", floor=1.0)


@pytest.mark.parametrize("name", ["planar2r", "paper-3link"])
@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_closed_form_method_and_no_cse_agree(compiled, cache_dir, name, backend):
    """The paper's formula taken literally (symbolic M, ∂M/∂q, C assembled by (52))
    and the spatial kernels give the same numbers; so does code without CSE."""
    d = compiled(name)
    ref = d["c"]
    others = [krondyn.compile(d["robot"], backend, method="closed-form", cache_dir=cache_dir, quiet=True)]
    if backend == "numpy" or name == "planar2r":
        others.append(krondyn.compile(d["robot"], backend, cse=False, cache_dir=cache_dir, quiet=True))
    for model in others:
        for q, qd, qdd in random_states(ref.n, 5, seed=8):
            assert_close(model.M(q), ref.M(q), rtol=1e-12, what="M")
            assert_close(model.C(q, qd), ref.C(q, qd), rtol=1e-12, what="C", floor=1.0)
            assert_close(model.g(q), ref.g(q), rtol=1e-12, what="g", floor=1.0)
            assert_close(model.tau(q, qd, qdd), ref.tau(q, qd, qdd), rtol=1e-12, what="tau", floor=1.0)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_batch_equals_loop_of_single_states(compiled, backend):
    """A batch (37 states: full vector blocks and a scalar tail) gives each state's
    single-call result; shapes (N, n, n) and (N, n)."""
    model = compiled("panda")[backend]
    n = model.n
    rng = np.random.default_rng(0)
    Q, QD, QDD = (rng.uniform(-3, 3, (37, n)) for _ in range(3))
    TAU = model.tau(Q, QD, QDD)
    batch = {"M": model.M(Q), "C": model.C(Q, QD), "g": model.g(Q), "tau": TAU,
             "qdd": model.qdd(Q, QD, TAU), "Mdot": model.Mdot(Q, QD), "dM_dq": model.dM_dq(Q)}
    assert batch["M"].shape == (37, n, n) and batch["g"].shape == (37, n)
    assert batch["dM_dq"].shape == (37, n, n * n)
    M3, C3, g3 = model.MCg(Q, QD)
    for i in range(37):
        np.testing.assert_allclose(batch["M"][i], model.M(Q[i]), rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(batch["C"][i], model.C(Q[i], QD[i]), rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(batch["g"][i], model.g(Q[i]), rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(batch["tau"][i], model.tau(Q[i], QD[i], QDD[i]), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(batch["qdd"][i], model.qdd(Q[i], QD[i], TAU[i]), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(batch["Mdot"][i], model.Mdot(Q[i], QD[i]), rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(batch["dM_dq"][i], model.dM_dq(Q[i]), rtol=1e-14, atol=1e-15)
        np.testing.assert_array_equal(M3[i], batch["M"][i])
        np.testing.assert_array_equal(C3[i], batch["C"][i])
        np.testing.assert_allclose(g3[i], batch["g"][i], rtol=1e-14, atol=1e-14)  # g of MCg: another kernel
    assert model.M(np.zeros((0, n))).shape == (0, n, n)


@pytest.mark.parametrize("name", ROBOTS)
def test_forward_dynamics_matches_aba(compiled, name):
    """qdd(q, qd, tau) against Pinocchio's ABA (with armature; friction removed first)."""
    d = compiled(name)
    model, ref = d["c"], d["pin"]
    for q, qd, qdd in random_states(model.n, 6, seed=21):
        tau = ref.tau(q, qd, qdd)
        expected = pin.aba(ref.model, ref.data, q, qd, tau).copy()
        got = model.qdd(q, qd, tau + model.friction(qd))
        assert_close(got, expected, rtol=1e-9, what=f"{name} qdd vs aba", floor=1.0)
        assert_close(got, qdd, rtol=1e-9, what=f"{name} qdd round trip", floor=1.0)


@pytest.mark.parametrize("name", ["paper-3link", "puma560", "panda"])
def test_Mdot_finite_difference_and_pinocchio_identity(compiled, name):
    """Ṁ against a central difference of M along q̇, and Ṁ = C + Cᵀ with Pinocchio's C."""
    d = compiled(name)
    model, ref = d["c"], d["pin"]
    h = 1e-6
    for q, qd, _ in random_states(model.n, 4, seed=2):
        fd = (model.M(q + h * qd) - model.M(q - h * qd)) / (2 * h)
        assert_close(model.Mdot(q, qd), fd, rtol=1e-6, what="Mdot vs finite difference", floor=1.0)
        Cp = ref.C(q, qd)
        assert_close(model.Mdot(q, qd), Cp + Cp.T, rtol=1e-10, what="Mdot = C + C^T (Pinocchio)", floor=1.0)


@pytest.mark.parametrize("name", ["paper-3link", "stanford"])
def test_dM_dq_matches_symbolic_definition_2(compiled, name):
    """dM_dq in the layout of Definition 2 (column j n + k = ∂M[:, j]/∂q_k)
    against a Lambdify of the symbolic dM_dq, and a finite difference."""
    d = compiled(name)
    model = d["c"]
    dyn = krondyn.derive(d["robot"], numeric=True).dynamics
    n = model.n
    f = se.Lambdify(list(dyn.robot.q), list(dyn.dM_dq), cse=True)
    h = 1e-6
    for q, _, _ in random_states(n, 4, seed=4):
        expected = np.asarray(f(q)).reshape(n, n * n)
        got = model.dM_dq(q)
        assert_close(got, expected, rtol=1e-12, what="dM_dq", floor=1.0)
        for k in range(n):
            e = np.zeros(n)
            e[k] = h
            fd = (model.M(q + e) - model.M(q - e)) / (2 * h)
            assert_close(got[:, [j * n + k for j in range(n)]], fd, rtol=1e-6, what=f"dM/dq_{k}", floor=1.0)


def test_exact_trigonometry_for_exact_angles(cache_dir):
    """alpha = pi/2 written exactly, or as the float 1.5707963267948966 in a
    parameter, folds to cos = 0: the same generated code (same cache key), and
    no 6.1e-17 in the sources."""
    from krondyn.codegen.prepare import prepare

    base = {"name": "twist", "convention": "standard", "gravity": [0, 0, -9.81],
            "links": [{"joint": "revolute", "a": 0.3, "alpha": "pi/2", "mass": 1.0, "com": [-0.1, 0, 0],
                       "inertia": [0.01, 0.02, 0.03]},
                      {"joint": "revolute", "a": 0.2, "mass": 0.5, "com": [-0.1, 0, 0], "inertia": [0.01, 0.01, 0.01]}]}
    from krondyn.io.robotfile import robot_from_mapping
    exact = robot_from_mapping(base)
    floated = dict(base, parameters={"twist": 1.5707963267948966},
                   links=[dict(base["links"][0], alpha="twist"), base["links"][1]])
    floated = robot_from_mapping(floated)
    assert prepare(exact).key == prepare(floated).key
    model = krondyn.compile(floated, "c", cache_dir=cache_dir, quiet=True)
    text = "".join(p.read_text() for p in sorted((__import__("pathlib").Path(model.info["path"])).glob("kd_*.c")))
    assert "e-17" not in text and "e-16" not in text
    # the symbolic model substituted with the float has 6e-17 entries; ours is exact
    q = np.array([0.3, -0.7])
    assert model.M(q)[0, 1] == model.M(q)[1, 0]


def test_free_parameters(cache_dir):
    robot = _load("paper-3link")
    model = krondyn.compile(robot, "c", free=["m2", "l1"], cache_dir=cache_dir, quiet=True)
    assert model.free == ("m2", "l1")
    np.testing.assert_array_equal(model.params, [robot.values["m2"], robot.values["l1"]])
    other = robot.with_parameters(m2=3.5, l1=0.25)
    ref = krondyn.compile(other, "numpy", cache_dir=cache_dir, quiet=True)
    sym = symbolic_evaluator(krondyn.derive(other, numeric=True))
    for q, qd, qdd in random_states(3, 4, seed=9):
        p = [3.5, 0.25]
        assert_close(model.M(q, params=p), sym(q, qd)["M"], rtol=1e-12, what="M(params)")
        assert_close(model.C(q, qd, params=p), ref.C(q, qd), rtol=1e-12, what="C(params)", floor=1.0)
        assert_close(model.g(q, params=p), ref.g(q), rtol=1e-12, what="g(params)", floor=1.0)
        assert_close(model.tau(q, qd, qdd, params=p), ref.tau(q, qd, qdd), rtol=1e-12, what="tau", floor=1.0)
        assert_close(model.with_params(p).M(q), ref.M(q), rtol=1e-12, what="with_params")
    # batches with params
    Q = np.random.default_rng(1).uniform(-1, 1, (10, 3))
    assert_close(model.M(Q, params=[3.5, 0.25]), ref.M(Q), rtol=1e-12, what="batch M(params)")


def test_free_inertial_parameters(cache_dir):
    """free="inertial": 10 fresh parameters per link, defaults from the file; changing
    them equals recompiling a robot with those inertial values."""
    robot = _load("paper-3link")
    model = krondyn.compile(robot, "numpy", free="inertial", cache_dir=cache_dir, quiet=True)
    assert len(model.free) == 30 and model.free[:4] == ("m1", "c1x", "c1y", "c1z")
    v = robot.values
    assert model.params[model.free.index("c1y")] == pytest.approx(v["l0"] - v["r0"])
    assert model.params[model.free.index("I3zz")] == v["I3zz"]     # the paper's own name, same quantity
    nominal = krondyn.compile(robot, "numpy", cache_dir=cache_dir, quiet=True)
    q, qd = np.array([0.2, -0.4, 0.9]), np.array([0.5, 1.0, -2.0])
    assert_close(model.M(q), nominal.M(q), rtol=1e-12, what="defaults")
    p = model.params
    p[model.free.index("m3")] = 2.5
    changed = krondyn.compile(robot.with_parameters(m3=2.5), "numpy", cache_dir=cache_dir, quiet=True)
    assert_close(model.M(q, params=p), changed.M(q), rtol=1e-12, what="m3 changed")
    assert_close(model.C(q, qd, params=p), changed.C(q, qd), rtol=1e-12, what="C, m3 changed", floor=1.0)
    cmodel = krondyn.compile(robot, "c", free="inertial", cache_dir=cache_dir, quiet=True)
    assert_close(cmodel.MCg(q, qd, params=p)[1], changed.C(q, qd), rtol=1e-12, what="C backend", floor=1.0)


def test_parameter_errors(cache_dir):
    robot = _load("planar2r")
    with pytest.raises(krondyn.KrondynError, match="free: 'nope' is not a parameter"):
        krondyn.compile(robot, "numpy", free=["nope"], cache=False)
    missing = robot.without_values(["m2"])
    with pytest.raises(krondyn.KrondynError, match="no value for m2"):
        krondyn.compile(missing, "numpy", cache=False)
    model = krondyn.compile(missing, "numpy", free=["m2"], cache_dir=cache_dir, quiet=True)
    assert np.isnan(model.params[0])
    with pytest.raises(krondyn.StateError, match="params: no value for m2"):
        model.M(np.zeros(2))
    assert model.M(np.zeros(2), params=[0.8]).shape == (2, 2)
    with pytest.raises(krondyn.StateError, match="params"):
        model.M(np.zeros(2), params=[0.8, 1.0])


def test_friction(compiled):
    """Joint-side friction G²B q̇ + |G|Tc± (Tc+ for q̇ > 0, Tc− for q̇ < 0, 0 at rest),
    from the file's actuator numbers; τ includes it."""
    d = compiled("puma560")
    model, robot = d["c"], d["robot"]
    assert model.has_friction
    vals = robot.values
    num = lambda e: float(e.subs({se.Symbol(k): v for k, v in vals.items()})) if e.free_symbols else float(e)
    qd = np.array([1.5, -0.5, 0.0, 2.0, -1.0, 0.3])
    expected = []
    for link, w in zip(robot.links, qd):
        a = link.actuator
        G, B, tp, tn = num(a.gear_ratio), num(a.viscous), num(a.coulomb[0]), num(a.coulomb[1])
        expected.append(G * G * B * w + (abs(G) * tp if w > 0 else abs(G) * tn if w < 0 else 0.0))
    for m in (d["c"], d["numpy"]):
        np.testing.assert_allclose(m.friction(qd), expected, rtol=1e-14)
        np.testing.assert_allclose(m.friction(np.tile(qd, (3, 1))), np.tile(expected, (3, 1)), rtol=1e-14)
    q, qdd = np.full(6, 0.3), np.full(6, -0.2)
    M, C, g = model.MCg(q, qd)
    np.testing.assert_allclose(model.tau(q, qd, qdd), M @ qdd + C @ qd + g + expected, rtol=1e-12, atol=1e-12)
    # the panda's friction is the sigmoid of Gaz et al. (2019), Table I, joint side
    panda = compiled("panda")["c"]
    assert panda.has_friction
    w = np.array(qd[:6].tolist() + [1.0])
    phi = [[float(e) for e in link.actuator.sigmoid] for link in compiled("panda")["robot"].links]
    expected = [p1 / (1 + np.exp(-p2 * (x + p3))) - p1 / (1 + np.exp(-p2 * p3)) for (p1, p2, p3), x in zip(phi, w)]
    np.testing.assert_allclose(panda.friction(w), expected, rtol=1e-13)
    assert np.all(panda.friction(np.zeros(7)) == 0)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_argument_checks(compiled, backend):
    model = compiled("paper-3link")[backend]
    q = np.array([0.1, 0.2, 0.3])
    expected = model.M(q)
    np.testing.assert_array_equal(model.M([0.1, 0.2, 0.3]), expected)                 # lists
    np.testing.assert_allclose(model.M(q.astype(np.float32)), model.M(q.astype(np.float32).astype(float)))
    Q = np.tile(q, (4, 2))[:, ::2]                                                      # non-contiguous
    np.testing.assert_array_equal(model.M(Q)[2], model.M(np.ascontiguousarray(Q)[2]))
    with pytest.raises(krondyn.StateError, match=r"M: q: expected shape \(3,\) or \(N, 3\)"):
        model.M(np.zeros(4))
    with pytest.raises(krondyn.StateError, match="qd: expected shape"):
        model.C(np.zeros((2, 3)), np.zeros(3))
    with pytest.raises(krondyn.StateError, match="not finite|non-finite"):
        model.g([0.0, np.nan, 0.0])
    with pytest.raises(krondyn.StateError, match="not an array of numbers"):
        model.g(["a", "b", "c"])
    with pytest.raises(TypeError):
        model.C(q)
    np.testing.assert_array_equal(model.C(q=q, qd=q), model.C(q, q))


def test_C_qd_and_skew_symmetry(compiled):
    """Ṁ − 2C is skew-symmetric (eq. 55); C q̇ + g = τ at q̈ = 0."""
    model = compiled("stanford")["c"]
    for q, qd, _ in random_states(model.n, 5, seed=6):
        S = model.Mdot(q, qd) - 2 * model.C(q, qd)
        assert_close(S + S.T, np.zeros_like(S), rtol=1e-12, floor=float(np.abs(S).max()), what="skew")
        assert_close(model.C(q, qd) @ qd + model.g(q), model.tau(q, qd, np.zeros(model.n)),
                     rtol=1e-12, what="C qd + g", floor=1.0)


def test_no_compiler_falls_back_to_numpy(monkeypatch, cache_dir):
    from krondyn.codegen import CompilerWarning, c_backend
    monkeypatch.setattr(c_backend, "find_compiler", lambda: None)
    with pytest.warns(CompilerWarning, match="no C compiler found"):
        model = krondyn.compile(_load("planar2r"), cache_dir=cache_dir, quiet=True)
    assert model.backend == "numpy"
    assert model.M(np.zeros(2)).shape == (2, 2)


def test_info_and_ops(compiled):
    model = compiled("panda")["c"]
    info = model.info
    assert info["cache"] in ("built", "hit") and info["width"] in (1, 2, 4, 8)
    assert set(info["ops"]) >= {"kin", "M", "C", "g", "tau"}
    assert "panda" in repr(model)


def test_eval_cli_uses_compiled_model(capsys, compiled, monkeypatch, cache_dir):
    from krondyn.cli import main
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(cache_dir))
    assert main(["eval", "puma560", "--q", "0.1,0.2,0.3,0.4,0.5,0.6", "--qd", "1,-1,0,0.5,0,2",
                 "--qdd", "0,1,0,0,1,0", "--format", "json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert list(out) == ["M", "C", "g", "tau", "friction"]
    model = compiled("puma560")["c"]
    q, qd, qdd = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]), np.array([1, -1, 0, 0.5, 0, 2.0]), np.array([0, 1, 0, 0, 1, 0.0])
    np.testing.assert_allclose(out["tau"], model.tau(q, qd, qdd), rtol=1e-14)
    np.testing.assert_allclose(out["friction"], model.friction(qd), rtol=1e-14)
    M, C, g = np.array(out["M"]), np.array(out["C"]), np.array(out["g"])
    np.testing.assert_allclose(out["tau"], M @ qdd + C @ qd + g + np.array(out["friction"]), rtol=1e-12, atol=1e-12)
    assert main(["eval", "paper-3link", "--q", "0,pi/2,0", "--format", "json", "--quiet"]) == 0
    assert list(json.loads(capsys.readouterr().out)) == ["M", "C", "g", "tau"]


def test_progress_is_silent_off_a_terminal(capsys, cache_dir):
    krondyn.compile(_load("planar2r"), "numpy", cache_dir=cache_dir)
    assert capsys.readouterr().err == ""


def test_batches_release_the_gil(compiled):
    """While a batch runs in C in another thread, this thread keeps running Python: it
    completes many loop iterations in the middle half of the call (with the GIL held it could run none
    until the call returned). A count, not a duration; benchmarks/timings.py measures
    the share of the call this thread ran."""
    import threading
    import time
    model = compiled("panda")["c"]
    Q = np.random.default_rng(0).uniform(-1, 1, (300_000, 7))
    span = {}

    def work():
        span["t0"] = time.perf_counter()
        model.MCg(Q, Q)
        span["t1"] = time.perf_counter()
    t = threading.Thread(target=work)
    stamps = []
    t.start()
    while t.is_alive():
        stamps.append(time.perf_counter())
    t.join()
    t0, t1 = span["t0"], span["t1"]
    lo, hi = t0 + 0.25 * (t1 - t0), t1 - 0.25 * (t1 - t0)      # the middle half of the call
    inside = sum(1 for s in stamps if lo < s < hi)
    assert inside > 1000, (inside, t1 - t0)


GENERAL = {
    # first joint prismatic along a tilted axis; URDF-style origins with rpy
    "slider": {"name": "slider", "gravity": [0, 0, -9.81],
               "links": [{"joint": "prismatic", "origin": {"xyz": [0.1, 0, 0.2], "rpy": [0.3, 0, 0]},
                          "axis": [0.6, 0, 0.8], "mass": 2.0, "com": [0.05, 0.01, 0.0],
                          "inertia": [0.02, 0.03, 0.025, 0.001, 0.0, -0.002]},
                         {"joint": "revolute", "origin": {"xyz": [0, 0.1, 0.3], "rpy": ["pi/2", 0, 0.2]},
                          "axis": [0, 1, 0], "mass": 1.5, "com": [0.2, 0, 0.05],
                          "inertia": [0.01, 0.02, 0.02, 0, 0.001, 0],
                          "actuator": {"gear_ratio": 30, "rotor_inertia": 1.0e-5}},
                         {"joint": "revolute", "origin": {"xyz": [0.4, 0, 0], "rpy": [0, "-pi/2", 0]},
                          "axis": [0, 0, -1], "mass": 0.7, "com": [0.1, 0.02, 0],
                          "inertia": [0.004, 0.006, 0.005, 0.0005, 0, 0.0003]}]},
    # first joint about a horizontal axis: gravity turns with q1 in the kernels' frame
    "pendulum": {"name": "pendulum", "gravity": [0, -9.81, -1.0],
                 "links": [{"joint": "revolute", "origin": {"xyz": [0, 0, 0.5], "rpy": [0, 0, 0]},
                            "axis": [1, 0, 0], "mass": 1.2, "com": [0, 0.3, 0.1],
                            "inertia": [0.03, 0.025, 0.02, 0.002, 0.001, 0.0]},
                           {"joint": "prismatic", "origin": {"xyz": [0, 0.6, 0], "rpy": [0.1, 0.2, 0.3]},
                            "axis": [0, 1, 0], "mass": 0.4, "com": [0, 0.05, 0],
                            "inertia": [0.001, 0.002, 0.001]}]},
}


@pytest.mark.parametrize("name", sorted(GENERAL))
@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_general_joints_match_symbolic_model(cache_dir, name, backend):
    """Origins with rpy, unaligned and negative axes, a prismatic first joint, a first
    axis across gravity, products of inertia, a rotor: against the symbolic model."""
    from krondyn.io.robotfile import robot_from_mapping
    robot = robot_from_mapping(GENERAL[name])
    model = krondyn.compile(robot, backend, cache_dir=cache_dir, quiet=True)
    sym = symbolic_evaluator(krondyn.derive(robot, numeric=True))
    for q, qd, qdd in random_states(robot.n, 6, seed=17):
        ref = sym(q, qd)
        floor = _scale_C(ref["M"], qd)
        assert_close(model.M(q), ref["M"], rtol=1e-12, what="M")
        assert_close(model.C(q, qd), ref["C"], rtol=1e-12, what="C", floor=floor)
        assert_close(model.g(q), ref["g"], rtol=1e-12, what="g", floor=1.0)
        assert_close(model.tau(q, qd, qdd), ref["M"] @ qdd + ref["C"] @ qd + ref["g"], rtol=1e-12,
                     what="tau", floor=1.0)


def test_compile_request_is_validated_once_and_frozen(cache_dir):
    """One frozen request carries every option; a bad backend or method names the
    argument and lists the choices; the backend table drives the build."""
    import dataclasses

    from krondyn.codegen import BACKENDS, METHODS, CompileRequest, compile_request
    robot = _load("planar2r")
    req = CompileRequest(robot, "numpy", "closed-form", ["g"], cache_dir=cache_dir, quiet=True)
    assert req.free == ("g",) and isinstance(req.cache_dir, str)
    with pytest.raises(dataclasses.FrozenInstanceError):
        req.backend = "c"
    with pytest.raises(krondyn.KrondynError, match=r"backend: expected one of 'c', 'numpy'"):
        CompileRequest(robot, "fortran")
    with pytest.raises(krondyn.KrondynError, match=r"method: expected one of 'spatial', 'closed-form'"):
        CompileRequest(robot, "numpy", "lagrange")
    with pytest.raises(krondyn.KrondynError, match="robot: expected a krondyn Robot"):
        CompileRequest("planar2r")
    assert set(BACKENDS) >= {"c", "numpy"} and set(METHODS) == {"spatial", "closed-form"}
    model = compile_request(req)
    assert model.backend == "numpy" and model.free == ("g",) and model.info["method"] == "closed-form"
    # against Pinocchio's generalized gravity for the same DH numbers, at the runtime g
    ref = PinocchioRef(pinocchio_from_dh(*dh_numbers(robot)))
    q = np.array([0.3, -0.7])
    assert_close(model.g(q, params=[robot.values["g"]]), ref.g(q), rtol=1e-12, what="g")
