"""Floating bases compiled (issue #21, items 2 and 4): M, C, g, MCg, τ, q̈, Ṁ, ∂M/∂q, the frames'
fk / J / J̇ v and the centroidal quantities of a free-flyer robot, in every backend, one state and
batches — against Pinocchio built from the same URDF with ``JointModelFreeFlyer()`` (real robots
of example-robot-data, random floating trees), to 1e-10 of each array's scale; Ṁ − 2C skew along v
(Ṁ by central differences along q ⊕ h v); M independent of the base's pose.
"""
from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import krondyn
from krondyn.configuration import ConfigurationSpace
from krondyn.errors import OptionError, StateError
from krondyn.io.urdf import robot_from_urdf_string
from krondyn.validate.pinocchio import robot_model
from test_floating import REAL, load_real
from test_trees import random_tree_urdf

LWA = pin.LOCAL_WORLD_ALIGNED
RTOL = 1e-10


def close(got, want, rtol=RTOL, what=""):
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got.shape == want.shape, (what, got.shape, want.shape)
    scale = max(np.abs(want).max(), 1.0)
    np.testing.assert_allclose(got, want, rtol=0, atol=rtol * scale, err_msg=what)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("floating-cache")


def build(robot, backend, cache):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.CompilerWarning)
        return krondyn.compile(robot, backend=backend, cache_dir=cache, quiet=True)


def random_floating(seed):
    text, _ = random_tree_urdf(seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = robot_from_urdf_string(text, source=f"tree{seed}.urdf", tree=True, floating=True)
    # Pinocchio's model of the same numbers (its URDF reader gives continuous joints two q entries)
    return robot, robot_model(robot)


def states(robot, count, seed):
    rng = np.random.default_rng(seed)
    space = ConfigurationSpace.of(robot)
    Q = space.random_configuration(rng, count, position_box=(-2.0, 2.0))
    return Q, rng.standard_normal((count, robot.nv)), rng.standard_normal((count, robot.nv))


def symmetric(M):
    return np.triu(M) + np.triu(M, 1).T


def check_dynamics(model, ref, Q, V, A):
    """M, C, g, MCg, τ, q̈, Ṁ against Pinocchio, each state alone and the batch."""
    data = ref.createData()
    M_b, C_b, g_b = (np.asarray(x) for x in model.MCg(Q, V))
    tau_b = np.asarray(model.tau(Q, V, A))
    for k, (q, v, a) in enumerate(zip(Q, V, A)):
        M = symmetric(pin.crba(ref, data, q))
        C = pin.computeCoriolisMatrix(ref, data, q, v)
        g = pin.computeGeneralizedGravity(ref, data, q)
        tau = pin.rnea(ref, data, q, v, a)
        close(model.M(q), M, what="M")
        close(model.C(q, v), C, what="C")
        close(model.g(q), g, what="g")
        close(model.tau(q, v, a), tau, what="tau")
        if np.linalg.eigvalsh(M)[0] > 1e-9 * np.abs(M).max():     # Romeo's massless links: M singular
            close(model.qdd(q, v, tau), a, what="qdd")
        else:
            with pytest.raises(StateError, match="not positive definite"):
                model.qdd(q, v, tau)
        close(model.Mdot(q, v), C + C.T, what="Mdot")
        close(M_b[k], M, what="batch M")
        close(C_b[k], C, what="batch C")
        close(g_b[k], g, what="batch g")
        close(tau_b[k], tau, what="batch tau")
        # C v = nle − g: the Coriolis vector of the same C
        close(np.asarray(model.C(q, v)) @ v, pin.nonLinearEffects(ref, data, q, v) - g, what="C v")


@pytest.mark.parametrize("relative", [r for r, _ in REAL], ids=[r.split("/")[-1][:-5] for r, _ in REAL])
def test_real_robots_match_pinocchio_free_flyer(relative, cache):
    """Every real floating robot of example-robot-data, NumPy backend (Solo12 to Romeo's 55 joints):
    the dynamics at two states and a batch, then a frame, the centroidal quantities and the
    derivatives at one."""
    robot, ref = load_real(relative)
    model = build(robot, "numpy", cache)
    assert (model.n, model.nq, model.nv) == (robot.n, ref.nq, ref.nv)
    Q, V, A = states(robot, 2, 7)
    check_dynamics(model, ref, Q, V, A)
    # one state of everything else: a link frame (the last link), the centroidal quantities and the
    # tangent-space derivatives
    q, v, a = Q[0], V[0], A[0]
    name = robot.links[-1].name
    data = ref.createData()
    pin.forwardKinematics(ref, data, q, v, np.zeros(robot.nv))
    pin.updateFramePlacements(ref, data)
    fid = ref.getFrameId(name)
    close(model.fk(q, name), data.oMf[fid].homogeneous, what="fk")
    close(model.jacobian(q, name), pin.computeFrameJacobian(ref, ref.createData(), q, fid, LWA), what="J")
    close(model.jacobian_dot_qd(q, v, name), pin.getFrameClassicalAcceleration(ref, data, fid, LWA).vector,
          what="Jdot v")
    close(model.com(q), pin.centerOfMass(ref, ref.createData(), q), what="com")
    close(model.centroidal_map(q), pin.computeCentroidalMap(ref, ref.createData(), q), what="A_G")
    dA = pin.computeCentroidalMapTimeVariation(ref, ref.createData(), q, v)
    close(model.centroidal_map_dot_v(q, v), dA @ v, what="dA_G v")
    d = ref.createData()
    dq, dv, _ = (x.copy() for x in pin.computeRNEADerivatives(ref, d, q, v, a))
    got = model.tau_derivatives(q, v, a)
    close(got[0], dq, what="dtau_dq")
    close(got[1], dv, what="dtau_dv")


@pytest.mark.parametrize("seed", [3, 11, 29])
@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_random_floating_trees_match_pinocchio(seed, backend, cache):
    robot, ref = random_floating(seed)
    check_dynamics(build(robot, backend, cache), ref, *states(robot, 3, seed))


@pytest.mark.parametrize("relative", ["solo_description/robots/solo12.urdf", "talos_data/robots/talos_reduced.urdf"])
def test_compiled_c_of_real_robots(relative, cache):
    robot, ref = load_real(relative)
    check_dynamics(build(robot, "c", cache), ref, *states(robot, 2, 5))


@pytest.fixture(scope="module")
def solo(cache):
    robot, ref = load_real("solo_description/robots/solo12.urdf")
    return robot, ref, build(robot, "c", cache)


def test_M_is_independent_of_the_base_pose_and_g_of_its_position(solo):
    robot, _, model = solo
    Q, _, _ = states(robot, 4, 1)
    joints = Q[0, 7:]
    Q[:, 7:] = joints
    M = np.asarray(model.M(Q))
    assert all(np.array_equal(M[0], M[k]) for k in range(4))
    g = np.asarray(model.g(Q))
    moved = Q.copy()
    moved[:, :3] += 3.0
    assert np.array_equal(np.asarray(model.g(moved)), g)


def test_Mdot_minus_2C_is_skew_along_v(solo):
    """Ṁ by central differences of M along q ⊕ h v (h = 1e-6) equals C + Cᵀ; Ṁ − 2C is skew."""
    robot, _, model = solo
    space = ConfigurationSpace.of(robot)
    Q, V, _ = states(robot, 3, 2)
    h = 1e-6
    for q, v in zip(Q, V):
        Md = (np.asarray(model.M(space.integrate(q, h * v))) - np.asarray(model.M(space.integrate(q, -h * v)))) / (2 * h)
        C = np.asarray(model.C(q, v))
        close(Md, C + C.T, rtol=1e-7, what="Mdot by differences")
        S = Md - 2 * C
        close(S + S.T, np.zeros_like(S), rtol=1e-7, what="skew")
        # ∂M/∂q in the tangent space: the base's six columns are zero, the joints' as differences
        dM = np.asarray(model.dM_dq(q)).reshape(robot.nv, robot.nv, robot.nv)
        assert not dM[:, :, :6].any()
        close(np.einsum("ijk,k->ij", dM, v), Md, rtol=1e-7, what="dM_dq v")


def test_frames_and_centroidal_quantities_match_pinocchio(solo):
    """fk, J (LOCAL_WORLD_ALIGNED), J̇ v (classical acceleration at v̇ = 0) of feet and links; mass,
    com, J_com, A_G and Ȧ_G v — one state and a batch."""
    robot, ref, model = solo
    Q, V, _ = states(robot, 3, 4)
    names = ["FL_FOOT", "HR_FOOT", robot.links[4].name]
    Jall = np.asarray(model.jacobians(Q, names))
    assert model.mass() == pytest.approx(pin.computeTotalMass(ref), rel=1e-14)
    for k, (q, v) in enumerate(zip(Q, V)):
        data = ref.createData()
        pin.forwardKinematics(ref, data, q, v, np.zeros(robot.nv))
        pin.updateFramePlacements(ref, data)
        for f, name in enumerate(names):
            fid = ref.getFrameId(name)
            close(model.fk(q, name), data.oMf[fid].homogeneous, what="fk")
            J = pin.computeFrameJacobian(ref, ref.createData(), q, fid, LWA)
            close(model.jacobian(q, name), J, what="J")
            close(Jall[k, f], J, what="jacobians")
            close(model.jacobian_dot_qd(q, v, name), pin.getFrameClassicalAcceleration(ref, data, fid, LWA).vector,
                  what="Jdot v")
        T = np.asarray(model.fk(q))
        assert T.shape == (robot.n, 4, 4)
        close(T[4], data.oMf[ref.getFrameId(robot.links[4].name)].homogeneous, what="fk of every link")
        close(model.com(q), pin.centerOfMass(ref, ref.createData(), q), what="com")
        close(model.com_jacobian(q), pin.jacobianCenterOfMass(ref, ref.createData(), q), what="J_com")
        close(model.centroidal_map(q), pin.computeCentroidalMap(ref, ref.createData(), q), what="A_G")
        dA = pin.computeCentroidalMapTimeVariation(ref, ref.createData(), q, v)
        close(model.centroidal_map_dot_v(q, v), dA @ v, what="dA_G v")
    close(np.asarray(model.centroidal_map_dot_v(Q, V))[1], model.centroidal_map_dot_v(Q[1], V[1]), what="batch")
    close(np.asarray(model.com(Q))[2], model.com(Q[2]), what="batch com")


def test_jax_and_casadi_backends(cache):
    """The same numbers from JAX (one state, a batch, under jit) and CasADi (numbers and symbols)."""
    import casadi as ca
    import jax
    jax.config.update("jax_enable_x64", True)            # as tests/test_jax_backend.py: float64 results
    robot, ref = random_floating(3)
    Q, V, A = states(robot, 2, 9)
    jm = build(robot, "jax", cache)
    check_dynamics(jm, ref, Q, V, A)
    f = jax.jit(lambda q, v: jm.C(q, v))
    close(f(Q[0], V[0]), jm.C(Q[0], V[0]), rtol=1e-14, what="jit")
    close(jm.centroidal_map(Q[0]), pin.computeCentroidalMap(ref, ref.createData(), Q[0]), what="jax A_G")
    cm = build(robot, "casadi", cache)
    check_dynamics(cm, ref, Q, V, A)
    q, v, a = ca.SX.sym("q", robot.nq), ca.SX.sym("v", robot.nv), ca.SX.sym("a", robot.nv)
    fn = ca.Function("tau", [q, v, a], [cm.tau(q, v, a)])
    close(np.array(fn(Q[1], V[1], A[1])).ravel(), pin.rnea(ref, ref.createData(), Q[1], V[1], A[1]), what="casadi SX")


def test_bad_states_and_what_is_not_compiled_yet(solo, cache):
    """One-line errors; the closed-form method takes a fixed base only."""
    robot, _, model = solo
    q = ConfigurationSpace.of(robot).neutral()
    with pytest.raises(StateError, match=r"M: q: expected shape \(19,\) or \(N, 19\)"):
        model.M(q[:-1])
    bad = q.copy()
    bad[6] = 1.1
    with pytest.raises(StateError, match="the base quaternion .* has norm 1.1"):
        model.g(bad)
    with pytest.raises(StateError, match="qd"):
        model.C(q, np.zeros(robot.n))
    with pytest.raises(StateError, match="like q"):
        model.jacobian_dot_qd(q, np.zeros((2, robot.nv)), "FL_FOOT")
    with pytest.raises(OptionError, match="method: 'closed-form' takes a fixed base only"):
        krondyn.compile(robot, backend="numpy", method="closed-form", cache=False)
    other = model.with_params([])
    assert np.array_equal(np.asarray(other.M(q)), np.asarray(model.M(q)))
    assert "floating" in repr(model)


def check_derivatives(model, ref, Q, V, A):
    """∂τ/∂q (tangent space), ∂τ/∂v; ∂v̇/∂q, ∂v̇/∂v, M⁻¹ against Pinocchio's computeRNEADerivatives
    and computeABADerivatives, each state and the batch."""
    data = ref.createData()
    dq_b, dv_b = (np.asarray(x) for x in model.tau_derivatives(Q, V, A))
    for k, (q, v, a) in enumerate(zip(Q, V, A)):
        dq, dv, _ = (x.copy() for x in pin.computeRNEADerivatives(ref, data, q, v, a))
        got = model.tau_derivatives(q, v, a)
        close(got[0], dq, what="dtau_dq")
        close(got[1], dv, what="dtau_dv")
        close(dq_b[k], dq, what="batch dtau_dq")
        close(dv_b[k], dv, what="batch dtau_dv")
        tau = pin.rnea(ref, data, q, v, a)
        pin.computeABADerivatives(ref, data, q, v, tau)
        Minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
        aq, av, minv = model.qdd_derivatives(q, v, tau)
        close(aq, data.ddq_dq, what="dqdd_dq")
        close(av, data.ddq_dv, what="dqdd_dv")
        close(minv, Minv, what="Minv")


@pytest.mark.parametrize("backend", ["c", "numpy", "jax"])
def test_derivatives_match_pinocchio(backend, cache):
    import jax
    jax.config.update("jax_enable_x64", True)
    robot, ref = load_real("solo_description/robots/solo12.urdf")
    check_derivatives(build(robot, backend, cache), ref, *states(robot, 2, 21))


@pytest.mark.parametrize("seed", [3, 11])
def test_derivatives_of_random_floating_trees(seed, cache):
    robot, ref = random_floating(seed)
    check_derivatives(build(robot, "c", cache), ref, *states(robot, 2, seed))


def test_derivatives_of_talos(cache):
    robot, ref = load_real("talos_data/robots/talos_reduced.urdf")
    check_derivatives(build(robot, "numpy", cache), ref, *states(robot, 1, 8))


def test_linearize_in_the_tangent_space_equals_finite_differences(solo):
    """A, B against central differences of the flow in the chart at q: δ̇ = J_r(δ_b)⁻¹ v_b
    (krondyn.lie's SE(3) right Jacobian), δ̇_J = v_J, v̇ = qdd(q ⊕ δ, v, τ)."""
    from krondyn.lie import se3_right_jacobian
    robot, _, model = solo
    space = ConfigurationSpace.of(robot)
    Q, V, T = states(robot, 2, 13)
    nv = robot.nv
    A_b, B_b = model.linearize(Q, V, T)
    for k, (q, v, tau) in enumerate(zip(Q, V, T)):
        def flow(x, t):
            d, w = x[:nv], x[nv:]
            top = np.concatenate([np.linalg.solve(se3_right_jacobian(d[:6]), w[:6]), w[6:]])
            return np.concatenate([top, model.qdd(space.integrate(q, d), w, t)])
        x0, h = np.concatenate([np.zeros(nv), v]), 1e-6
        An = np.stack([(flow(x0 + h * e, tau) - flow(x0 - h * e, tau)) / (2 * h) for e in np.eye(2 * nv)], axis=1)
        Bn = np.stack([(flow(x0, tau + h * e) - flow(x0, tau - h * e)) / (2 * h) for e in np.eye(nv)], axis=1)
        A, B = model.linearize(q, v, tau)
        close(A, An, rtol=1e-7, what="A")
        close(B, Bn, rtol=1e-7, what="B")
        close(A[:6, :6], An[:6, :6], rtol=1e-8, what="the kinematic block")
        assert np.array_equal(A_b[k], A) and np.array_equal(B_b[k], B)


def test_the_c_extension_takes_q_itself(solo):
    """The C kernels turn q into z themselves (templates/common.c): the same bits as the front's z,
    the same one-line errors (the quaternion rule per row, non-finite entries, an array of nv)."""
    robot, _, model = solo
    Q, V, A = states(robot, 4, 17)
    Z = np.stack([model._z("M", q) for q in Q])
    assert np.array_equal(model.MCg(Q, V)[1], model._inner.MCg(Z, V)[1])
    # the C backend's threads= goes to the kernels (the same bits in one thread or two)
    assert np.array_equal(model.qdd(Q, V, A, threads=1), model.qdd(Q, V, A, threads=2))
    assert np.array_equal(model.tau(Q[2], V[2], A[2]), model._inner.tau(Z[2], V[2], A[2]))
    bad = Q.copy()
    bad[2, 5] += 1e-6
    with pytest.raises(StateError, match=r"^MCg: q: row 2: the base quaternion \(entries 4..7, x y z w\) has norm"):
        model.MCg(bad, V)
    bad = Q.copy()
    bad[1, 9] = np.inf
    with pytest.raises(StateError, match=r"^tau: q: entry \[1, 9\] is not finite$"):
        model.tau(bad, V, A)
    for wrong in (np.zeros(robot.nv), np.zeros((2, robot.nv)), np.zeros(robot.nq + 1)):
        with pytest.raises(StateError, match=r"q: expected shape \(19,\) or \(N, 19\)"):
            model.M(wrong)


# --- the standalone exports: kernels of q = [p, quaternion, joints] itself ----------------------

def _exported_rows(text, nv):
    rows = [np.array(r.split(), dtype=float) for r in text.strip().splitlines() if r.strip()]
    return [(x[:nv * nv].reshape(nv, nv), x[nv * nv:2 * nv * nv].reshape(nv, nv), x[2 * nv * nv:2 * nv * nv + nv],
             x[2 * nv * nv + nv:]) for x in rows]


def _against_pinocchio(rows, ref, Q, V, A, what):
    data = ref.createData()
    assert len(rows) == len(Q), what
    for (M, C, g, tau), q, v, a in zip(rows, Q, V, A):
        close(M, symmetric(pin.crba(ref, data, q)), what=f"{what} M")
        close(C, pin.computeCoriolisMatrix(ref, data, q, v), what=f"{what} C")
        close(g, pin.computeGeneralizedGravity(ref, data, q), what=f"{what} g")
        close(tau, pin.rnea(ref, data, q, v, a), what=f"{what} tau")


def test_c_and_python_exports_of_a_floating_base(tmp_path):
    import importlib.util
    import shutil
    import subprocess
    from krondyn.codegen.export import export
    robot, ref = random_floating(11)
    Q, V, A = states(robot, 3, 4)
    nq, nv = robot.nq, robot.nv
    (path,) = export(robot, "python", tmp_path / "py", quiet=True)
    assert f"q has {nq} entries" in path.read_text()
    spec = importlib.util.spec_from_file_location("exported_floating", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    rows = [(np.array(mod.M(list(q))), np.array(mod.C(list(q), list(v))), np.array(mod.g(list(q))),
             np.array(mod.tau(list(q), list(v), list(a)))) for q, v, a in zip(Q, V, A)]
    _against_pinocchio(rows, ref, Q, V, A, "Python export")
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    out = tmp_path / "c"
    export(robot, "c", out, name="tree", quiet=True)
    driver = f"""
#include <stdio.h>
#include "tree.h"
int main(void) {{
    double q[{nq}], v[{nv}], a[{nv}], M[{nv * nv}], C[{nv * nv}], g[{nv}], tau[{nv}];
    int i;
    while (1) {{
        for (i = 0; i < {nq}; i++) if (scanf("%lf", &q[i]) != 1) return 0;
        for (i = 0; i < {nv}; i++) if (scanf("%lf", &v[i]) != 1) return 1;
        for (i = 0; i < {nv}; i++) if (scanf("%lf", &a[i]) != 1) return 1;
        tree_M(q, M); tree_C(q, v, C); tree_g(q, g); tree_tau(q, v, a, tau);
        for (i = 0; i < {nv * nv}; i++) printf("%.17g ", M[i]);
        for (i = 0; i < {nv * nv}; i++) printf("%.17g ", C[i]);
        for (i = 0; i < {nv}; i++) printf("%.17g ", g[i]);
        for (i = 0; i < {nv}; i++) printf("%.17g ", tau[i]);
        printf("\\n");
    }}
}}
"""
    (out / "driver.c").write_text(driver)
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "driver.c", "tree.c", "-lm", "-o",
                    "driver"], cwd=out, check=True, capture_output=True)
    lines = [" ".join(repr(float(x)) for x in np.concatenate([q, v, a])) for q, v, a in zip(Q, V, A)]
    res = subprocess.run([str(out / "driver")], input="\n".join(lines) + "\n", capture_output=True, text=True,
                         check=True)
    _against_pinocchio(_exported_rows(res.stdout, nv), ref, Q, V, A, "C export")


def test_octave_export_of_a_floating_base(tmp_path):
    import shutil
    import subprocess
    from krondyn.codegen.export import export
    octave = shutil.which("octave-cli") or shutil.which("octave")
    if octave is None:
        pytest.skip("octave not installed (CI installs it)")
    robot, ref = random_floating(3)
    Q, V, A = states(robot, 2, 6)
    export(robot, "octave", tmp_path, name="tree", quiet=True)
    script = []
    for q, v, a in zip(Q, V, A):
        vec = lambda x: "[" + " ".join(repr(float(e)) for e in x) + "]"           # noqa: E731
        script += [f"q = {vec(q)}; v = {vec(v)}; a = {vec(a)};",
                   "M = tree_M(q); C = tree_C(q, v); g = tree_g(q); t = tree_tau(q, v, a);",
                   "printf('%.17g ', reshape(M.', 1, []), reshape(C.', 1, []), g(:)', t(:)'); printf('\\n');"]
    res = subprocess.run([octave, "--no-gui", "--norc", "--quiet", "--no-window-system", "--eval", "\n".join(script)],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    _against_pinocchio(_exported_rows(res.stdout, robot.nv), ref, Q, V, A, "Octave export")


def test_jax_and_casadi_exports_of_a_floating_base(tmp_path):
    """The exported JAX and CasADi modules of a floating base take q = [p, quaternion, joints]: M, C,
    g, τ, q̈ against Pinocchio (the CasADi functions' q has nq entries)."""
    import importlib.util
    import jax
    from krondyn.codegen.export import export
    jax.config.update("jax_enable_x64", True)
    robot, ref = random_floating(3)
    Q, V, A = states(robot, 2, 8)
    mods = {}
    for lang in ("jax", "casadi"):
        (path,) = export(robot, lang, tmp_path / lang, name="tree", quiet=True)
        spec = importlib.util.spec_from_file_location(f"floating_{lang}", path)
        mods[lang] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mods[lang])
    F = mods["casadi"].functions()
    p = mods["casadi"].PARAMS
    assert F["M"].size1_in(0) == robot.nq
    jm = mods["jax"]
    rows = {"jax": [(jm.M(q), jm.C(q, v), jm.g(q), jm.tau(q, v, a)) for q, v, a in zip(Q, V, A)],
            "casadi": [(F["M"](q, p), F["C"](q, v, p), F["g"](q, p), F["tau"](q, v, a, p)) for q, v, a in zip(Q, V, A)]}
    for lang, got in rows.items():
        got = [tuple(np.asarray(x, dtype=float).squeeze() for x in r) for r in got]
        _against_pinocchio(got, ref, Q, V, A, f"{lang} export")
    data = ref.createData()
    for q, v, a in zip(Q, V, A):
        tau = pin.rnea(ref, data, q, v, a)
        close(jm.qdd(q, v, tau), a, what="jax export qdd")
        close(np.asarray(F["qdd"](q, v, tau, p)).ravel(), a, what="casadi export qdd")


def test_casadi_frames_and_centroidal_quantities_on_symbols(cache):
    """Solo12 on a floating base in the CasADi backend: fk, jacobian, jacobians and J̇ v of named
    frames (the feet) and of a link, com and A_G as expressions of q and v (casadi.SX), made into
    one casadi.Function and evaluated at random states — Pinocchio's free-flyer values."""
    import casadi as ca
    robot, ref = load_real("solo_description/robots/solo12.urdf")
    model = build(robot, "casadi", cache)
    q, v = ca.SX.sym("q", robot.nq), ca.SX.sym("v", robot.nv)
    names = ["FL_FOOT", "HR_FOOT", robot.links[4].name]
    outs = [e for name in names for e in (model.fk(q, name), model.jacobian(q, name), model.jacobian_dot_qd(q, v, name))]
    outs += [model.jacobians(q, names), model.com(q), model.centroidal_map(q)]
    f = ca.Function("frames", [q, v], outs)
    Q, V, _ = states(robot, 2, 12)
    for x, w in zip(Q, V):
        got = [np.asarray(o) for o in f(x, w)]
        data = ref.createData()
        pin.forwardKinematics(ref, data, x, w, np.zeros(robot.nv))
        pin.updateFramePlacements(ref, data)
        Js = []
        for k, name in enumerate(names):
            fid = ref.getFrameId(name)
            J = pin.computeFrameJacobian(ref, ref.createData(), x, fid, LWA)
            Js.append(J)
            close(got[3 * k], data.oMf[fid].homogeneous, what=f"fk {name}")
            close(got[3 * k + 1], J, what=f"J {name}")
            close(got[3 * k + 2].ravel(), pin.getFrameClassicalAcceleration(ref, data, fid, LWA).vector,
                  what=f"Jdot v {name}")
        close(got[9], np.vstack(Js), what="jacobians")
        close(got[10].ravel(), pin.centerOfMass(ref, ref.createData(), x), what="com")
        close(got[11], pin.computeCentroidalMap(ref, ref.createData(), x), what="A_G")
