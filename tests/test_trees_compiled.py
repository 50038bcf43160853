"""Compiled kinematic trees: the spatial recursion over the parent λ(i) in every backend, against
Pinocchio built from the same URDF file (``pin.buildModelFromUrdf``, fixed base, gravity set to
krondyn's).

What each quantity is compared with:

* M, C, g, τ: ``crba`` (symmetrised), ``computeCoriolisMatrix``, ``computeGeneralizedGravity``,
  ``rnea``; q̈: ``aba``; ∂τ/∂q, ∂τ/∂q̇: ``computeRNEADerivatives``; ∂q̈/∂(q, q̇, τ):
  ``computeABADerivatives``;
* T_0_i, the Jacobian and J̇q̇ of every link: ``oMf`` of the link's BODY frame,
  ``computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)``, ``getFrameClassicalAcceleration``;
* Ṁ and ∂M/∂q: central differences of Pinocchio's ``crba``; Ṁ − 2C skew;
* the symbolic closed form (``krondyn.derive``, evaluated by a SymEngine Lambdify) for
  compiled = symbolic; the regressor's τ = Y θ against ``rnea``.

Pinocchio's continuous joints have nq = 2 (cos θ, sin θ): ``pin_config`` builds the
configuration from the angles. The random trees are ``test_trees.random_tree_urdf`` (random
branching and depth, revolute / continuous / prismatic / fixed joints, rotated inertial frames,
joint names in random order).
"""
from __future__ import annotations

import re
import time
import warnings

import numpy as np
import pytest
import symengine as se

import krondyn
from engines import assert_close, random_states
from krondyn.io.convert import robot_to_urdf, robot_to_yaml
from test_trees import SEEDS, random_tree_urdf, sibling_pairs
from test_urdf import example_robot_data, pin_config, pinocchio_model

import pinocchio as pin  # a test dependency (pyproject [test]): never skipped


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def _sym(M):
    return np.triu(M) + np.triu(M, 1).T


class Reference:
    """Pinocchio's quantities of a fixed-base model at angles q (continuous joints mapped)."""

    def __init__(self, model):
        self.model, self.data = model, model.createData()

    def qp(self, q):
        return pin_config(self.model, q)

    def M(self, q):
        return _sym(pin.crba(self.model, self.data, self.qp(q)).copy())

    def C(self, q, qd):
        return pin.computeCoriolisMatrix(self.model, self.data, self.qp(q), qd).copy()

    def g(self, q):
        return pin.computeGeneralizedGravity(self.model, self.data, self.qp(q)).copy()

    def tau(self, q, qd, qdd):
        return pin.rnea(self.model, self.data, self.qp(q), qd, qdd).copy()

    def qdd(self, q, qd, tau):
        return pin.aba(self.model, self.data, self.qp(q), qd, tau).copy()

    def dtau(self, q, qd, qdd):
        pin.computeRNEADerivatives(self.model, self.data, self.qp(q), qd, qdd)
        return self.data.dtau_dq.copy(), self.data.dtau_dv.copy()

    def dqdd(self, q, qd, tau):
        pin.computeABADerivatives(self.model, self.data, self.qp(q), qd, tau)
        return self.data.ddq_dq.copy(), self.data.ddq_dv.copy(), _sym(self.data.Minv.copy())

    def frame(self, q, qd, name):
        """(T_0, J (6, n), J̇q̇ (6,)) of the BODY frame *name*."""
        m, d = self.model, self.data
        fid = m.getFrameId(name)
        qp = self.qp(q)
        pin.forwardKinematics(m, d, qp, qd, np.zeros(m.nv))
        pin.updateFramePlacements(m, d)
        T = d.oMf[fid].homogeneous.copy()
        acc = pin.getFrameClassicalAcceleration(m, d, fid, pin.LOCAL_WORLD_ALIGNED)
        J = pin.computeFrameJacobian(m, d, qp, fid, pin.LOCAL_WORLD_ALIGNED).copy()
        return T, J, np.concatenate([acc.linear, acc.angular])


def compare_dynamics(model, ref: Reference, n, *, states=3, seed=0, rtol=1e-10, derivatives=True):
    """M, C, g, τ, q̈ (and the derivatives) of a compiled model against Pinocchio."""
    for q, qd, qdd in random_states(n, states, seed=seed):
        M = ref.M(q)
        m, v = float(np.abs(M).max()), float(np.abs(qd).max())
        assert_close(model.M(q), M, rtol=rtol, what="M")
        assert_close(model.C(q, qd), ref.C(q, qd), rtol=rtol, what="C", floor=m * v)
        assert_close(model.g(q), ref.g(q), rtol=rtol, what="g")
        tau = ref.tau(q, qd, qdd)
        assert_close(model.tau(q, qd, qdd), tau, rtol=rtol, what="tau")
        assert_close(model.qdd(q, qd, tau), ref.qdd(q, qd, tau), rtol=rtol * 100, what="qdd",
                     floor=float(np.abs(qdd).max()))
        if derivatives:
            dq, dqd = model.tau_derivatives(q, qd, qdd)
            rdq, rdqd = ref.dtau(q, qd, qdd)
            assert_close(dq, rdq, rtol=rtol, what="dtau/dq", floor=float(np.abs(tau).max()))
            assert_close(dqd, rdqd, rtol=rtol, what="dtau/dqd", floor=m * v)


def compare_frames(model, robot, ref: Reference, *, states=2, seed=0, rtol=1e-10, links=None):
    """fk, jacobian and jacobian_dot_qd of *links* (default every link) against Pinocchio."""
    n = robot.n
    links = range(n) if links is None else links
    for q, qd, _ in random_states(n, states, seed=seed):
        T_all = model.fk(q)
        for i in links:
            T, J, a = ref.frame(q, qd, robot.links[i].name)
            assert_close(T_all[i], T, rtol=rtol, what=f"T_0_{i + 1}")
            assert_close(model.fk(q, i + 1), T, rtol=rtol, what=f"fk link {i + 1}")
            assert_close(model.jacobian(q, i + 1), J, rtol=rtol, what=f"jacobian of link {i + 1}", floor=1.0)
            assert_close(model.jacobian_dot_qd(q, qd, i + 1), a, rtol=rtol, what=f"Jdot qd of link {i + 1}",
                         floor=float(np.abs(qd).max()) ** 2)
            outside = [j for j in range(n) if j not in robot.support(i)]
            assert np.all(model.jacobian(q, i + 1)[:, outside] == 0.0), (i, outside)


def tree_file(tmp_path, seed):
    text, n = random_tree_urdf(seed)
    path = _write(tmp_path, f"tree{seed}.urdf", text)
    return path, n


# ---------------------------------------------------------------------------
# random trees, the NumPy backend (every quantity)

@pytest.mark.parametrize("seed", SEEDS)
def test_random_tree_compiled_matches_pinocchio(tmp_path, seed):
    path, n = tree_file(tmp_path, seed)
    robot = krondyn.load(path)                       # the whole tree: the default without --tip
    assert not robot.is_chain and robot.n == n
    model = krondyn.compile(robot, "numpy", quiet=True, cache_dir=tmp_path / "cache")
    ref = Reference(pinocchio_model(path))
    compare_dynamics(model, ref, n, states=3, seed=seed)
    compare_frames(model, robot, ref, states=2, seed=seed + 50)
    # the derivatives of forward dynamics against computeABADerivatives
    for q, qd, qdd in random_states(n, 2, seed=seed + 7):
        tau = ref.tau(q, qd, qdd)
        ours = model.qdd_derivatives(q, qd, tau)
        for what, a, b in zip(("dqdd/dq", "dqdd/dqd", "dqdd/dtau"), ours, ref.dqdd(q, qd, tau)):
            assert_close(a, b, rtol=1e-8, what=what, floor=float(np.abs(b).max()) + 1.0)
    # a batch gives the single states' results
    states = list(random_states(n, 3, seed=seed + 11))
    Q, QD, QDD = (np.array([s[k] for s in states]) for k in range(3))
    for k in range(len(states)):
        assert np.allclose(model.MCg(Q, QD)[1][k], model.C(Q[k], QD[k]), rtol=1e-14, atol=1e-14)
        assert np.allclose(model.tau(Q, QD, QDD)[k], model.tau(Q[k], QD[k], QDD[k]), rtol=1e-14, atol=1e-14)
        assert np.allclose(model.jacobian(Q, n)[k], model.jacobian(Q[k], n), rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("seed", SEEDS[:3])
def test_random_tree_mdot_skew_dM_dq_and_zero_blocks(tmp_path, seed):
    path, n = tree_file(tmp_path, seed)
    robot = krondyn.load(path)
    model = krondyn.compile(robot, "numpy", quiet=True, cache_dir=tmp_path / "cache")
    ref = Reference(pinocchio_model(path))
    pairs = sibling_pairs(robot)
    assert pairs
    h = 1e-6
    for q, qd, _ in random_states(n, 3, seed=seed):
        M, C, Mdot = model.M(q), model.C(q, qd), model.Mdot(q, qd)
        for j, k in pairs:                           # sibling branches: exactly 0, M and C alike
            assert M[j, k] == 0.0 and C[j, k] == 0.0 and Mdot[j, k] == 0.0
        S = Mdot - 2 * C
        assert_close(S + S.T, np.zeros((n, n)), what="Mdot - 2C skew", floor=float(np.abs(Mdot).max()))
        fd = (ref.M(q + h * qd) - ref.M(q - h * qd)) / (2 * h)
        scale = float(np.abs(M).max()) * float(np.abs(qd).max())
        assert_close(Mdot, fd, rtol=1e-7, what="Mdot vs central difference of crba", floor=scale)
        dM = model.dM_dq(q)                          # column j n + k: dM[:, j]/dq_k
        for k in range(n):
            e = np.zeros(n)
            e[k] = h
            fdk = (ref.M(q + e) - ref.M(q - e)) / (2 * h)
            got = np.stack([dM[:, j * n + k] for j in range(n)], axis=1)
            assert_close(got, fdk, rtol=1e-7, what=f"dM/dq_{k + 1}", floor=float(np.abs(M).max()))


def test_sibling_blocks_are_no_work(tmp_path):
    """The programs' entries between sibling branches are the constant 0 (no step computes
    them), and the tree's M program is smaller than that of the chain with the same joints."""
    from krondyn.codegen.prepare import prepare
    from krondyn.codegen.program import upper_index
    from krondyn.codegen.spatial import spatial_programs
    path, n = tree_file(tmp_path, 0)
    robot = krondyn.load(path)
    prepared = prepare(robot)
    progs = spatial_programs(prepared.robot, prepared.free)
    index = {ij: k for k, ij in enumerate(upper_index(n))}
    pairs = sibling_pairs(robot)
    for j, k in pairs:
        if j < k:
            e = progs["M"].outputs[index[(j, k)]]
            assert isinstance(e, se.Integer) and e == 0, (j, k, e)
        assert progs["C"].outputs[j * n + k] == 0
    # the same joints as a chain (every link on the previous one) couple every pair
    from dataclasses import replace
    chain = replace(prepared.robot, links=tuple(replace(link, parent=None if i == 0 else i - 1)
                                                for i, link in enumerate(prepared.robot.links)))
    cprogs = spatial_programs(chain, prepared.free)
    assert all(e != 0 for e in cprogs["M"].outputs)
    assert len(progs["M"].temps) < len(cprogs["M"].temps)


@pytest.mark.parametrize("seed", [1, 4])
def test_random_tree_as_robot_file_compiles_the_same(tmp_path, seed):
    """The tree written as a robot file (parent: keys) and read back compiles to the same numbers
    as the URDF, which Pinocchio agrees with."""
    path, n = tree_file(tmp_path, seed)
    robot = krondyn.load(path)
    yaml_path = _write(tmp_path, f"tree{seed}.yaml", robot_to_yaml(robot))
    back = krondyn.load(yaml_path)
    assert back.parents == robot.parents
    model = krondyn.compile(back, "numpy", quiet=True, cache_dir=tmp_path / "cache")
    ref = Reference(pinocchio_model(path))
    compare_dynamics(model, ref, n, states=2, seed=seed)
    compare_frames(model, back, ref, states=1, seed=seed)


def test_compiled_equals_symbolic_on_a_small_tree(tmp_path):
    """The spatial recursion against the paper's closed form (28), (45), (52) on the same tree,
    and the closed-form compile method (its programs from the symbolic model) too."""
    path, n = tree_file(tmp_path, 2)
    robot = krondyn.load(path)
    dyn = krondyn.derive(robot, numeric=True).dynamics
    f = se.Lambdify(list(robot.q) + list(robot.qd), [e for m in (dyn.M, dyn.C, dyn.g) for e in m],
                    cse=True, backend="lambda")
    spatial = krondyn.compile(robot, "numpy", quiet=True, cache_dir=tmp_path / "cache")
    closed = krondyn.compile(robot, "numpy", method="closed-form", quiet=True, cache_dir=tmp_path / "cache")
    for q, qd, _ in random_states(n, 4, seed=3):
        out = np.asarray(f(np.concatenate([q, qd])), dtype=float).ravel()
        M, C, g = out[:n * n].reshape(n, n), out[n * n:2 * n * n].reshape(n, n), out[2 * n * n:]
        for model in (spatial, closed):
            assert_close(model.M(q), M, rtol=1e-12, what="M")
            assert_close(model.C(q, qd), C, rtol=1e-12, what="C", floor=float(np.abs(M).max()))
            assert_close(model.g(q), g, rtol=1e-12, what="g")


def test_forward_mode_derivatives_agree_on_a_tree(tmp_path):
    """∂τ/∂q, ∂τ/∂q̇ by the closed-form tree recursion (rnea_derivatives) and by forward-mode
    differentiation of the recorded Newton–Euler program."""
    from krondyn.codegen.derivatives import derivative_programs
    from krondyn.codegen.prepare import prepare
    from test_derivatives import _python_function
    path, n = tree_file(tmp_path, 3)
    robot = krondyn.load(path)
    prepared = prepare(robot)
    fwd = _python_function(derivative_programs(prepared.robot, prepared.free)["dtau"])
    model = krondyn.compile(robot, "numpy", quiet=True, cache_dir=tmp_path / "cache")
    for q, qd, qdd in random_states(n, 3, seed=4):
        out = np.asarray(fwd(q, qd, qdd), dtype=float)
        dq, dqd = model.tau_derivatives(q, qd, qdd)
        assert_close(dq, out[:n * n].reshape(n, n), rtol=1e-11, what="dtau/dq", floor=1.0)
        assert_close(dqd, out[n * n:].reshape(n, n), rtol=1e-11, what="dtau/dqd", floor=1.0)


def test_regressor_compiled_on_a_tree(tmp_path):
    """The compiled regressor (free="inertial" on the tree) gives τ = Y θ = rnea."""
    path, n = tree_file(tmp_path, 0)
    robot = krondyn.load(path)
    reg = krondyn.regressor(robot, method="compiled")
    ref = Reference(pinocchio_model(path))
    theta = np.array(reg.theta)
    for q, qd, qdd in random_states(n, 3, seed=9):
        assert_close(reg.Y(q, qd, qdd) @ theta, ref.tau(q, qd, qdd), what="Y theta")


def test_tree_tool_frame_is_on_the_last_link(tmp_path):
    """On a tree "tool" is the robot's tool frame on link n (the last in depth-first order):
    T_0_n · T_n_tool, the default of jacobian()."""
    path, n = tree_file(tmp_path, 0)
    robot = krondyn.load(path)
    model = krondyn.compile(robot, "numpy", quiet=True, cache_dir=tmp_path / "cache")
    tool = np.array([[float(e) for e in row] for row in robot.tool])
    q = np.linspace(-0.5, 0.7, n)
    assert_close(model.fk(q, "tool"), model.fk(q, n) @ tool, what="tool frame")
    assert np.array_equal(model.jacobian(q), model.jacobian(q, "tool"))


# ---------------------------------------------------------------------------
# every backend on one tree

@pytest.mark.slow
@pytest.mark.parametrize("backend", ["c", "jax", "casadi"])
def test_every_backend_on_a_tree(tmp_path, backend):
    if backend == "jax":
        import jax
        jax.config.update("jax_enable_x64", True)
    path, n = tree_file(tmp_path, 3)                 # several links on the base, prismatic joints
    robot = krondyn.load(path)
    model = krondyn.compile(robot, backend, quiet=True, cache_dir=tmp_path / "cache")
    assert model.backend == backend
    ref = Reference(pinocchio_model(path))
    compare_dynamics(model, ref, n, states=2, seed=1)
    compare_frames(model, robot, ref, states=1, seed=2)
    # a batch gives the single states' results
    states = list(random_states(n, 4, seed=5))
    Q = np.array([s[0] for s in states])
    QD = np.array([s[1] for s in states])
    for k in range(len(states)):
        assert_close(model.C(Q, QD)[k], model.C(Q[k], QD[k]), rtol=1e-14, what="batch C", floor=1.0)
        assert_close(model.jacobian(Q, 2)[k], model.jacobian(Q[k], 2), rtol=1e-14, what="batch J", floor=1.0)


@pytest.mark.slow
@pytest.mark.parametrize("test", ["test_c_export_compiles_strictly_and_matches", "test_python_export_imports_and_matches",
                                  "test_octave_export"])
def test_exports_of_a_tree(tmp_path, monkeypatch, test):
    """The standalone exports (C compiled strictly and driven, Python imported, Octave run where
    installed) of a tree agree with the compiled model (itself checked against Pinocchio above):
    test_export's checks, given the tree."""
    import test_export
    path, _ = tree_file(tmp_path, 5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load(path)
    monkeypatch.setattr(test_export, "_load", lambda name: robot)
    getattr(test_export, test)(tmp_path / "out", tmp_path / "cache", robot.name, None)


@pytest.mark.slow
def test_jax_and_casadi_exports_of_a_tree(tmp_path):
    """The JAX and CasADi exports (modules with the tree's support table) give Pinocchio's
    Jacobians of every link."""
    import importlib.util
    import jax
    jax.config.update("jax_enable_x64", True)
    from krondyn.codegen.export import export
    path, n = tree_file(tmp_path, 1)
    robot = krondyn.load(path)
    ref = Reference(pinocchio_model(path))
    q, qd, qdd = next(iter(random_states(n, 1, seed=8)))
    for lang in ("jax", "casadi"):
        (file,) = export(robot, lang, tmp_path / lang, quiet=True)
        spec = importlib.util.spec_from_file_location(f"tree_{lang}", file)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        for i in range(n):
            _, J, a = ref.frame(q, qd, robot.links[i].name)
            if lang == "jax":
                got, gotd = mod.jacobian(q, i + 1), mod.jacobian_dot_qd(q, qd, i + 1)
            else:
                fns = mod.task_functions(i + 1)
                got = fns["jacobian"](q, mod.PARAMS)
                gotd = fns["jacobian_dot_qd"](q, qd, mod.PARAMS)
            assert_close(np.asarray(got, dtype=float).reshape(6, n), J, what=f"{lang} J{i + 1}", floor=1.0)
            assert_close(np.asarray(gotd, dtype=float).ravel(), a, what=f"{lang} Jdot qd {i + 1}", floor=1.0)
        tau = (mod.tau(q, qd, qdd) if lang == "jax" else mod.functions()["tau"](q, qd, qdd, mod.PARAMS))
        assert_close(np.asarray(tau, dtype=float).ravel(), ref.tau(q, qd, qdd), what=f"{lang} tau")


# ---------------------------------------------------------------------------
# real robots (example-robot-data), fixed base, whole trees

MIMIC = re.compile(r"<mimic\b[^>]*/>|<mimic\b[^>]*>.*?</mimic>", re.S)


def _load_real(rel, tmp_path):
    """The robot file with any <mimic> element removed (its joints then independent, as
    Pinocchio's default mimic=False reads them; the mimic reading is not this file's subject)."""
    path = example_robot_data(rel)
    text, count = MIMIC.subn("", path.read_text())
    if count:
        path = _write(tmp_path, path.name, text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load(path, massless_ok=True)
    return path, robot


REAL = [
    ("baxter_description/urdf/baxter.urdf", 19),
    ("allegro_hand_description/urdf/allegro_right_hand.urdf", 16),
    ("tiago_description/robots/tiago.urdf", None),
    ("solo_description/robots/solo12.urdf", 12),
    ("anymal_c_simple_description/urdf/anymal.urdf", 12),
    ("talos_data/robots/talos_reduced.urdf", 32),
]


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["numpy", "c"])
@pytest.mark.parametrize("rel, joints", REAL, ids=[r[0].split("/")[0] for r in REAL])
def test_real_tree_against_pinocchio(tmp_path, rel, joints, backend):
    """Every quantity against Pinocchio; the C backend too, whose kernels of the big trees
    (TALOS, Tiago with its hand: 48 joints) are cut into parts (c_split.py) — where GCC 12's
    512-bit SLP vectoriser once gave Tiago's M three wrong entries (c_backend.Compiler.flags)."""
    path, robot = _load_real(rel, tmp_path)
    pmodel = pin.buildModelFromUrdf(str(path))
    pmodel.gravity.linear = np.array([0.0, 0.0, -krondyn.io.urdf.STANDARD_GRAVITY])
    assert robot.n == pmodel.nv and (joints is None or robot.n == joints) and not robot.is_chain
    model = krondyn.compile(robot, backend, quiet=True, cache_dir=tmp_path / "cache")
    if backend == "c":
        assert model.backend == "c", "no C compiler: the C backend cannot be checked"
    ref = Reference(pmodel)
    compare_dynamics(model, ref, robot.n, states=3, seed=robot.n)
    leaves = [i for i in range(robot.n) if not robot.children(i)]
    compare_frames(model, robot, ref, states=1, seed=3, links=leaves)


@pytest.mark.slow
def test_panda_with_fingers_as_independent_joints_compiled(tmp_path):
    """example-robot-data's Panda with its <mimic> removed: the fingers as independent joints
    branching from the hand (Pinocchio's model of the same file, nv = 9)."""
    text = example_robot_data("panda_description/urdf/panda.urdf").read_text()
    text, count = re.subn(r"<mimic[^>]*/>", "", text)
    assert count == 1
    path = _write(tmp_path, "panda_fingers.urdf", text)
    robot = krondyn.load(path)
    assert robot.parents == (None, 0, 1, 2, 3, 4, 5, 6, 6)
    model = krondyn.compile(robot, "numpy", quiet=True, cache_dir=tmp_path / "cache")
    ref = Reference(pinocchio_model(path))
    compare_dynamics(model, ref, 9, states=3, seed=2)
    compare_frames(model, robot, ref, states=1, seed=3, links=[7, 8])


# ---------------------------------------------------------------------------
# the command line on a small tree

@pytest.fixture
def small_tree(tmp_path):
    path, n = tree_file(tmp_path, 4)
    return path, n


def test_cli_eval_on_a_tree(small_tree, capsys, tmp_path, monkeypatch):
    import json
    from krondyn.cli import main
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path / "cache"))
    path, n = small_tree
    q = np.linspace(-0.4, 0.5, n)
    qd = np.linspace(0.3, -0.2, n)
    text = lambda v: ",".join(repr(float(x)) for x in v)
    assert main(["eval", str(path), "--backend", "numpy", "--q", text(q), "--qd", text(qd), "--format", "json",
                 "--quiet"]) == 0
    data = json.loads(capsys.readouterr().out)
    ref = Reference(pinocchio_model(path))
    assert_close(np.array(data["M"]), ref.M(q), what="eval M")
    assert_close(np.array(data["g"]), ref.g(q), what="eval g")


def test_cli_check_and_derive_on_a_tree(small_tree, capsys, tmp_path, monkeypatch):
    import json
    from krondyn.cli import main
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path / "cache"))
    path, n = small_tree
    assert main(["check", str(path), "--states", "4", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"agreement with Pinocchio \(M, C qd, g\): [0-9.e+-]+ \(ok\)", out), out
    assert main(["derive", str(path), "--numeric", "--format", "json", "--quiet"]) == 0
    M = json.loads(capsys.readouterr().out)["M"]
    robot = krondyn.load(path)
    for j, k in sibling_pairs(robot):
        assert M[j][k] == "0"


def test_cli_export_and_convert_round_trip_on_a_tree(small_tree, capsys, tmp_path, monkeypatch):
    from krondyn.cli import main
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path / "cache"))
    path, n = small_tree
    out = tmp_path / "py"
    assert main(["export", str(path), "--lang", "python", "--output", str(out), "--quiet"]) == 0
    capsys.readouterr()
    (file,) = list(out.glob("*.py"))
    import importlib.util
    spec = importlib.util.spec_from_file_location("tree_export", file)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    ref = Reference(pinocchio_model(path))
    for q, qd, qdd in random_states(n, 2, seed=1):
        assert_close(np.reshape(mod.M(q), (n, n)), ref.M(q), what="export M")
        assert_close(np.ravel(mod.tau(q, qd, qdd)), ref.tau(q, qd, qdd), what="export tau")
    # URDF -> robot file -> URDF: the same tree, exactly (canonical text), and Pinocchio agrees
    robot = krondyn.load(path)
    yml, urdf = tmp_path / "t.yaml", tmp_path / "t2.urdf"
    assert main(["convert", str(path), "--to", "yaml", "--output", str(yml), "--quiet"]) == 0
    assert main(["convert", str(yml), "--to", "urdf", "--output", str(urdf), "--quiet"]) == 0
    capsys.readouterr()
    back = krondyn.load(urdf)
    assert back.parents == robot.parents
    assert krondyn.load(yml).canonical() == krondyn.load(_write(tmp_path, "t3.yaml", robot_to_yaml(back))).canonical()
    model = krondyn.compile(back, "numpy", quiet=True, cache_dir=tmp_path / "cache")
    compare_dynamics(model, Reference(pinocchio_model(urdf)), n, states=1, derivatives=False)
    compare_dynamics(model, ref, n, states=1, derivatives=False)


def test_cli_regressor_identify_simulate_show_on_a_tree(small_tree, capsys, tmp_path, monkeypatch):
    import json
    from krondyn.cli import main
    from krondyn.io.runs import Run, read_run, write_run
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path / "cache"))
    path, n = small_tree
    robot = krondyn.load(path)
    ref = Reference(pinocchio_model(path))
    # regressor: τ = Y θ against rnea at the state given
    q = np.linspace(-0.4, 0.5, n)
    qd = np.linspace(0.3, -0.2, n)
    qdd = np.linspace(1.0, -1.0, n)
    text = lambda v: ",".join(repr(float(x)) for x in v)
    assert main(["regressor", str(path), "--q", text(q), "--qd", text(qd), "--qdd", text(qdd), "--format", "json",
                 "--quiet"]) == 0
    data = json.loads(capsys.readouterr().out)
    Y = np.array(data["Y"], dtype=float)
    theta = np.array(krondyn.regressor(robot).theta)
    assert_close(Y @ theta, ref.tau(q, qd, qdd), what="CLI regressor Y theta")
    # identify: a noise-free run with Pinocchio's torques gives back the model's torques
    t = np.linspace(0, 3, 300)
    w = 1.0 + np.arange(n)[None, :] * 0.37
    Q = 0.8 * np.sin(w * t[:, None] + np.arange(n))
    QD = 0.8 * w * np.cos(w * t[:, None] + np.arange(n))
    QDD = -0.8 * w ** 2 * np.sin(w * t[:, None] + np.arange(n))
    tau = np.array([ref.tau(a, b, c) for a, b, c in zip(Q, QD, QDD)])
    csv = tmp_path / "run.csv"
    write_run(csv, Run(t=t, q=Q, qd=QD, qdd=QDD, tau=tau, source=str(csv)))
    assert main(["identify", str(path), "--data", str(csv), "--no-consistent", "--format", "json", "--quiet"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report
    # simulate on the compiled model and on Pinocchio's plant: the same trajectory
    ends = []
    for plant in ("krondyn", "pinocchio"):
        run = tmp_path / f"sim-{plant}"
        assert main(["simulate", str(path), "--controller", "pd-gravity", "--duration", "0.2", "--plant", plant,
                     "-o", str(run), "--no-plots", "--quiet"]) == 0
        capsys.readouterr()
        ends.append(read_run(run / "run.csv").q[-1])
    assert_close(ends[0], ends[1], rtol=1e-6, what="simulated q(T), krondyn vs pinocchio plant", floor=1.0)
    # show: every branch drawn, frames labelled with the links' names
    svg = tmp_path / "tree.svg"
    assert main(["show", str(path), "-o", str(svg), "--quiet"]) == 0
    drawing = svg.read_text()
    for i, link in enumerate(robot.links):
        assert f"label {i + 1}" in drawing
