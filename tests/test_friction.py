"""The sigmoid joint friction of Gaz et al. (2019) in every backend, export, derivative and the regressor.

τ_f = G²B q̇ + |G|Tc± + φ1/(1 + e^(−φ2(q̇+φ3))) − φ1/(1 + e^(−φ2φ3)) (``krondyn.robot.Actuator``),
checked against that formula written here in NumPy (the exponential form, not the tanh form the
backends use), τ against Pinocchio's rnea plus the formula, ∂τ/∂q̇ against central differences.
"""
from __future__ import annotations

import importlib.util
import math
import shutil
import subprocess
import warnings

import numpy as np
import pytest

import krondyn
from krondyn.chain import chain_numbers
from krondyn.io.robotfile import robot_from_mapping
from krondyn.errors import RobotFileError

from engines import assert_close

# Gaz et al. 2019, supplementary Table I (the built-in panda's friction)
PHI1 = [0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489]
PHI2 = [5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336]
PHI3 = [0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526]

# a 3-link arm: link 1 geared with viscous, Coulomb and sigmoid friction, link 2 a sigmoid only
# (joint side), link 3 without an actuator
ARM = {
    "name": "sigmoid-arm", "convention": "standard", "gravity": [0, 0, -9.81],
    "links": [
        {"joint": "revolute", "d": 0.3, "alpha": "pi/2", "mass": 2.0, "com": [0, -0.1, 0.02],
         "inertia": [0.03, 0.02, 0.025, 0.001, -0.002, 0.0005],
         "actuator": {"gear_ratio": -3.0, "rotor_inertia": 0.002, "viscous": 0.05, "coulomb": [0.2, -0.15],
                      "sigmoid": [0.7, 6.0, 0.04]}},
        {"joint": "revolute", "a": 0.4, "mass": 1.5, "com": [-0.2, 0.01, 0.0],
         "inertia": [0.002, 0.03, 0.03, 0.0, 0.001, 0.0],
         "actuator": {"sigmoid": [1.1, 12.0, -0.03]}},
        {"joint": "revolute", "a": 0.3, "alpha": "-pi/2", "mass": 0.8, "com": [-0.1, 0.0, 0.01],
         "inertia": [0.001, 0.008, 0.008, 0.0, 0.0, 0.0002]},
    ],
}


def _panda():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load("panda")


def reference_friction(robot, qd):
    """τ_f(q̇) by hand from the description's numbers (the exponential form of the sigmoid)."""
    qd = np.asarray(qd, float)
    out = np.zeros_like(qd)
    for i, link in enumerate(robot.links):
        a = link.actuator
        if a is None:
            continue
        G, B, tp, tn = (float(x) for x in (a.gear_ratio, a.viscous, *a.coulomb))
        w = qd[..., i]
        out[..., i] = G * G * B * w + np.where(w > 0, abs(G) * tp, np.where(w < 0, abs(G) * tn, 0.0))
        if a.sigmoid is not None:
            p1, p2, p3 = (float(x) for x in a.sigmoid)
            out[..., i] += p1 / (1 + np.exp(-p2 * (w + p3))) - p1 / (1 + np.exp(-p2 * p3))
    return out


def reference_friction_dqd(robot, qd):
    """∂τ_f,i/∂q̇_i by hand: G²B + φ1 φ2 σ(1 − σ), σ = 1/(1 + e^(−φ2(q̇+φ3)))."""
    qd = np.asarray(qd, float)
    out = np.zeros_like(qd)
    for i, link in enumerate(robot.links):
        a = link.actuator
        if a is None:
            continue
        G, B = float(a.gear_ratio), float(a.viscous)
        out[..., i] = G * G * B
        if a.sigmoid is not None:
            p1, p2, p3 = (float(x) for x in a.sigmoid)
            s = 1 / (1 + np.exp(-p2 * (qd[..., i] + p3)))
            out[..., i] += p1 * p2 * s * (1 - s)
    return out


def _states(n, count, seed):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        qd = rng.uniform(-1.5, 1.5, n)
        qd = np.where(np.abs(qd) < 0.05, 0.3, qd)          # away from the Coulomb jump
        yield rng.uniform(-np.pi, np.pi, n), qd, rng.uniform(-3, 3, n)


@pytest.fixture(scope="module")
def arm():
    return robot_from_mapping(ARM, source="sigmoid-arm.yaml")


@pytest.fixture(scope="module")
def models(arm, tmp_path_factory):
    cache = tmp_path_factory.mktemp("friction-cache")
    out = {b: krondyn.compile(arm, b, cache_dir=cache, quiet=True) for b in ("c", "numpy")}
    jax = pytest.importorskip("jax")
    jax.config.update("jax_enable_x64", True)          # as tests/test_jax_backend.py: float64 results
    pytest.importorskip("casadi")
    out.update({b: krondyn.compile(arm, b, cache_dir=cache, quiet=True) for b in ("jax", "casadi")})
    return out


def _pinocchio(robot):
    pin = pytest.importorskip("pinocchio")
    from krondyn.validate.pinocchio import build_model
    model = build_model(chain_numbers(robot))
    return pin, model, model.createData()


# ---- the description -----------------------------------------------------------------------

def test_panda_carries_the_published_friction():
    robot = _panda()
    for i, link in enumerate(robot.links):
        assert tuple(float(x) for x in link.actuator.sigmoid) == (PHI1[i], PHI2[i], PHI3[i])
        a = link.actuator
        assert (float(a.gear_ratio), float(a.rotor_inertia), float(a.viscous)) == (1.0, 0.0, 0.0)
        assert tuple(float(x) for x in a.coulomb) == (0.0, 0.0)


@pytest.mark.parametrize("sigmoid,field,text", [
    ([-0.5, 5.0, 0.0], "sigmoid[0]", "phi1 (the amplitude) = -0.5 < 0"),
    ([0.5, -5.0, 0.0], "sigmoid[1]", "phi2 (the slope) = -5 < 0"),
    ([0.5, 5.0], "sigmoid", "expected 3 values, got 2"),
    ("0.5", "sigmoid", "expected a list of 3 values"),
])
def test_bad_sigmoid_is_one_clear_error(sigmoid, field, text):
    data = {**ARM, "links": [dict(ARM["links"][0], actuator={"sigmoid": sigmoid}), *ARM["links"][1:]]}
    with pytest.raises(RobotFileError) as err:
        robot_from_mapping(data, source="arm.yaml")
    msg = str(err.value)
    assert msg.startswith(f"arm.yaml: links[1].actuator.{field}") and text in msg, msg


def test_sigmoid_with_a_parameter_and_round_trip_through_yaml(arm, tmp_path):
    from krondyn.io.convert import robot_to_yaml
    data = {**ARM, "parameters": {"s": 6.0},
            "links": [dict(ARM["links"][0], actuator=dict(ARM["links"][0]["actuator"], sigmoid=[0.7, "s", 0.04])),
                      *ARM["links"][1:]]}
    robot = robot_from_mapping(data, source="arm.yaml")
    assert robot.where_used("s") == ("links[1].actuator.sigmoid",)
    path = tmp_path / "arm.yaml"
    path.write_text(robot_to_yaml(robot))
    back = krondyn.load(str(path))
    assert [None if link.actuator is None else link.actuator.sigmoid for link in back.links] == \
        [None if link.actuator is None else link.actuator.sigmoid for link in robot.links]
    qd = np.array([0.4, -0.7, 1.0])
    np.testing.assert_array_equal(reference_friction(krondyn.substitute(back), qd),
                                  reference_friction(arm, qd))
    # the sigmoid is part of the description's identity (cache keys, export hashes)
    other = krondyn.load(str(path), parameters={"s": 6.5})
    assert other.canonical() != back.canonical()


def test_symbolic_friction_is_the_formula(arm):
    model = krondyn.derive(arm)
    f = model.dynamics.friction()
    import symengine as se
    for qd in ([0.4, -0.7, 1.0], [-0.2, 0.3, -1.2]):
        sub = {se.Symbol(f"qd{i + 1}"): v for i, v in enumerate(qd)}
        got = [float(e.subs(sub)) for e in f]
        np.testing.assert_allclose(got, reference_friction(arm, qd), rtol=1e-14, atol=1e-15)


# ---- every backend ---------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ["c", "numpy", "jax", "casadi"])
def test_backends_friction_and_tau_match_the_formula_and_pinocchio(models, arm, backend):
    fast = models[backend]
    pin, pm, pd = _pinocchio(arm)
    assert fast.has_friction
    states = list(_states(arm.n, 6, seed=3))
    QD = np.array([s[1] for s in states])
    assert_close(np.asarray(fast.friction(QD)), reference_friction(arm, QD), rtol=1e-13, what="friction batch")
    for q, qd, qdd in states:
        ref = reference_friction(arm, qd)
        assert_close(np.asarray(fast.friction(qd)), ref, rtol=1e-13, what=f"{backend} friction")
        tau = np.asarray(fast.tau(q, qd, qdd))
        M, C, g = (np.asarray(x) for x in fast.MCg(q, qd))
        assert_close(tau, M @ qdd + C @ qd + g + ref, rtol=1e-12, what=f"{backend} tau = M qdd + C qd + g + f")
        rnea = pin.rnea(pm, pd, q, qd, qdd)
        assert_close(tau, rnea + ref, rtol=1e-11, what=f"{backend} tau vs Pinocchio rnea + f")
        # forward dynamics inverts it
        assert_close(np.asarray(fast.qdd(q, qd, tau)), qdd, rtol=1e-9, what=f"{backend} qdd", floor=1.0)


@pytest.mark.parametrize("backend", ["c", "numpy", "jax", "casadi"])
def test_dtau_dqd_has_the_sigmoid_slope(models, arm, backend):
    fast = models[backend]
    pin, pm, pd = _pinocchio(arm)
    n, h = arm.n, 1e-6
    E = np.eye(n) * h
    for q, qd, qdd in _states(n, 4, seed=5):
        dq, dqd = (np.asarray(x) for x in fast.tau_derivatives(q, qd, qdd))
        pin.computeRNEADerivatives(pm, pd, q, qd, qdd)
        expected = pd.dtau_dv + np.diag(reference_friction_dqd(arm, qd))
        assert_close(dqd, expected, rtol=1e-11, what=f"{backend} dtau_dqd vs Pinocchio + f'", floor=1.0)
        assert_close(dq, pd.dtau_dq, rtol=1e-11, what=f"{backend} dtau_dq", floor=1.0)
        fd = np.stack([(np.asarray(fast.tau(q, qd + E[j], qdd)) - np.asarray(fast.tau(q, qd - E[j], qdd))) / (2 * h)
                       for j in range(n)], axis=1)
        assert_close(dqd, fd, rtol=1e-7, what=f"{backend} dtau_dqd vs central differences", floor=1.0)
        tau = np.asarray(fast.tau(q, qd, qdd))
        a, b, c = (np.asarray(x) for x in fast.qdd_derivatives(q, qd, tau))
        fdb = np.stack([(np.asarray(fast.qdd(q, qd + E[j], tau)) - np.asarray(fast.qdd(q, qd - E[j], tau))) / (2 * h)
                        for j in range(n)], axis=1)
        assert_close(b, fdb, rtol=1e-6, what=f"{backend} dqdd_dqd vs central differences", floor=1.0)


def test_linearize_b_matrix_and_friction_in_a(models, arm):
    fast = models["c"]
    n = arm.n
    q, qd, _ = next(_states(n, 1, seed=9))
    tau = np.zeros(n)
    A, B = fast.linearize(q, qd, tau)
    _, dqd, Minv = fast.qdd_derivatives(q, qd, tau)
    np.testing.assert_allclose(A[n:, n:], dqd, rtol=1e-14, atol=0)
    # the friction's slope enters ∂q̈/∂q̇ as −M⁻¹ diag(f')
    pin, pm, pd = _pinocchio(arm)
    pin.computeABADerivatives(pm, pd, q, qd, tau - reference_friction(arm, qd))
    Mi = np.triu(pd.Minv) + np.triu(pd.Minv, 1).T
    assert_close(A[n:, n:], pd.ddq_dv - Mi @ np.diag(reference_friction_dqd(arm, qd)), rtol=1e-10, floor=1.0)


def test_sigmoid_cannot_overflow(models, arm):
    """exp(−φ2 (q̇ + φ3)) overflows for q̇ ≲ −710/φ2; the tanh form gives the limits
    −φ1/(1 + e^(−φ2φ3)) and φ1 − φ1/(1 + e^(−φ2φ3)), and the slope 0 there."""
    pin, pm, pd = _pinocchio(arm)
    p1, p2, p3 = (float(x) for x in arm.links[0].actuator.sigmoid)
    q1, q2, q3 = (float(x) for x in arm.links[1].actuator.sigmoid)
    low = -p1 / (1 + math.exp(-p2 * p3))
    high = q1 - q1 / (1 + math.exp(-q2 * q3))
    G = 3.0
    for backend, fast in models.items():
        f = np.asarray(fast.friction(np.array([-1e300, 1e300, -1e200])))
        assert np.all(np.isfinite(f)), backend
        np.testing.assert_allclose(f[1], high, rtol=1e-12, err_msg=backend)
        f = np.asarray(fast.friction(np.array([-800.0, 800.0, 0.0])))
        np.testing.assert_allclose(f[0] - (G * G * 0.05 * -800.0 + G * -0.15), low, rtol=1e-12, atol=1e-12,
                                   err_msg=backend)
        np.testing.assert_allclose(f[1:], [high, 0.0], rtol=1e-12, err_msg=backend)
        q, qd = np.zeros(3), np.array([-800.0, 800.0, 0.0])
        d = np.asarray(fast.tau_derivatives(q, qd, np.zeros(3))[1])
        pin.computeRNEADerivatives(pm, pd, q, qd, np.zeros(3))
        assert_close(np.diag(d - pd.dtau_dv), [G * G * 0.05, 0.0, 0.0], rtol=1e-9, floor=np.abs(d).max(),
                     what=f"{backend}: the slope at |q̇| = 800")


def test_free_parameters_reach_the_sigmoid(arm, tmp_path):
    data = {**ARM, "parameters": {"phi": 1.1},
            "links": [ARM["links"][0], dict(ARM["links"][1], actuator={"sigmoid": ["phi", 12.0, -0.03]}),
                      ARM["links"][2]]}
    robot = robot_from_mapping(data, source="arm.yaml")
    for backend in ("c", "numpy"):
        fast = krondyn.compile(robot, backend, free=["phi"], cache_dir=tmp_path, quiet=True)
        qd = np.array([0.3, -0.5, 0.2])
        np.testing.assert_allclose(fast.friction(qd, params=[2.2])[1], 2 * reference_friction(arm, qd)[1],
                                   rtol=1e-13)
        np.testing.assert_allclose(fast.friction(qd)[1], reference_friction(arm, qd)[1], rtol=1e-13)


def test_panda_tau_is_pinocchio_plus_published_friction(tmp_path):
    robot = _panda()
    fast = krondyn.compile(robot, cache_dir=tmp_path, quiet=True)
    pin, pm, pd = _pinocchio(robot)
    for q, qd, qdd in _states(7, 3, seed=1):
        ref = np.array([PHI1[i] / (1 + math.exp(-PHI2[i] * (qd[i] + PHI3[i])))
                        - PHI1[i] / (1 + math.exp(-PHI2[i] * PHI3[i])) for i in range(7)])
        assert_close(fast.friction(qd), ref, rtol=1e-13, what="panda friction")
        assert_close(fast.tau(q, qd, qdd), pin.rnea(pm, pd, q, qd, qdd) + ref, rtol=1e-11, what="panda tau")


# ---- exports -------------------------------------------------------------------------------

def _tau_reference(models, arm, states):
    fast = models["c"]
    return [np.asarray(fast.tau(q, qd, qdd)) for q, qd, qdd in states]


def test_python_export_has_the_sigmoid(models, arm, tmp_path):
    from krondyn.codegen.export import export
    (path,) = export(arm, "python", tmp_path, quiet=True)
    spec = importlib.util.spec_from_file_location("exported_sigmoid_arm", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    states = list(_states(3, 4, seed=2))
    for (q, qd, qdd), ref in zip(states, _tau_reference(models, arm, states)):
        assert_close(np.array(mod.tau(list(q), list(qd), list(qdd))), ref, rtol=1e-12, what="python export")
    big = (np.zeros(3), np.array([-800.0, 800.0, 0.0]), np.zeros(3))     # exp(9600) in the naive form
    assert_close(np.array(mod.tau(*(list(x) for x in big))), _tau_reference(models, arm, [big])[0], rtol=1e-12,
                 what="python export at |q̇| = 800")


def test_c_export_has_the_sigmoid(models, arm, tmp_path):
    from krondyn.codegen.export import export
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.fail("no C compiler (CI has one)")
    export(arm, "c", tmp_path, quiet=True)
    ident = "sigmoid_arm"
    driver = f"""
#include <stdio.h>
#include "{ident}.h"
int main(void) {{
    double q[3], qd[3], qdd[3], tau[3];
    int i;
    while (1) {{
        for (i = 0; i < 3; i++) if (scanf("%lf", &q[i]) != 1) return 0;
        for (i = 0; i < 3; i++) if (scanf("%lf", &qd[i]) != 1) return 1;
        for (i = 0; i < 3; i++) if (scanf("%lf", &qdd[i]) != 1) return 1;
        {ident}_tau(q, qd, qdd, tau);
        for (i = 0; i < 3; i++) printf("%.17g ", tau[i]);
        printf("\\n");
    }}
}}
"""
    (tmp_path / "driver.c").write_text(driver)
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "driver.c", f"{ident}.c", "-lm",
                    "-o", "driver"], cwd=tmp_path, check=True, capture_output=True)
    states = list(_states(3, 4, seed=2)) + [(np.zeros(3), np.array([-800.0, 800.0, 0.0]), np.zeros(3))]
    text = "\n".join(" ".join(repr(float(x)) for x in np.concatenate(s)) for s in states) + "\n"
    res = subprocess.run([str(tmp_path / "driver")], input=text, capture_output=True, text=True, check=True)
    rows = [np.array(r.split(), dtype=float) for r in res.stdout.strip().splitlines()]
    assert len(rows) == 5
    for got, ref in zip(rows, _tau_reference(models, arm, states)):
        assert_close(got, ref, rtol=1e-12, what="C export")


@pytest.mark.parametrize("lang", ["jax", "casadi"])
def test_jax_and_casadi_exports_have_the_sigmoid(models, arm, tmp_path, lang):
    from krondyn.codegen.export import export
    files = export(arm, lang, tmp_path, quiet=True)
    (path,) = [f for f in files if f.suffix == ".py"]
    spec = importlib.util.spec_from_file_location(f"exported_{lang}_sigmoid", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    tau = mod.tau if lang == "jax" else (lambda q, qd, qdd: mod.functions()["tau"](q, qd, qdd, mod.PARAMS))
    states = list(_states(3, 3, seed=2)) + [(np.zeros(3), np.array([-800.0, 800.0, 0.0]), np.zeros(3))]
    for (q, qd, qdd), ref in zip(states, _tau_reference(models, arm, states)):
        got = tau(q, qd, qdd)
        assert_close(np.asarray(got, dtype=float).ravel(), ref, rtol=1e-12, what=f"{lang} export")


def test_octave_and_julia_exports_have_the_sigmoid(models, arm, tmp_path):
    from krondyn.codegen.export import export
    files = export(arm, "octave", tmp_path / "m", quiet=True)
    text = next(f for f in files if f.name == "sigmoid_arm_tau.m").read_text()
    assert "tanh(a .* (qd + o)) - tanh(a .* o)" in text
    (jl,) = export(arm, "julia", tmp_path / "jl", quiet=True)
    assert "(tanh(a * (qd[i] + o)) - tanh(a * o))" in jl.read_text()
    octave = shutil.which("octave-cli") or shutil.which("octave")
    if octave is None:
        pytest.skip("octave not installed: the text checked only")
    states = list(_states(3, 3, seed=2)) + [(np.zeros(3), np.array([-800.0, 800.0, 0.0]), np.zeros(3))]
    script = [f"addpath('{tmp_path / 'm'}');", "format long;"]
    for q, qd, qdd in states:
        vec = lambda x: "[" + "; ".join(repr(float(v)) for v in x) + "]"
        script.append(f"disp(sprintf('%.17g ', sigmoid_arm_tau({vec(q)}, {vec(qd)}, {vec(qdd)})));")
    res = subprocess.run([octave, "--no-gui", "--norc", "--quiet", "--no-window-system", "--eval", "\n".join(script)],
                         capture_output=True, text=True, check=True, timeout=120)
    rows = [np.array(r.split(), dtype=float) for r in res.stdout.strip().splitlines()]
    assert len(rows) == 4
    for got, ref in zip(rows, _tau_reference(models, arm, states)):
        assert_close(got, ref, rtol=1e-12, what="Octave export")


# ---- simulation ------------------------------------------------------------------------------

def test_simulated_energy_falls_by_the_friction_work(tmp_path):
    """Zero torque on krondyn's plant: dE/dt = −q̇ᵀ τ_f(q̇), so E(t) − E(0) = −∫ q̇ᵀ τ_f dt (trapezoid).
    Smooth friction only (viscous and sigmoid: the Coulomb jump at q̇ = 0 makes the ODE stiff)."""
    links = [dict(ARM["links"][0], actuator=dict(ARM["links"][0]["actuator"], coulomb=[0, 0])), *ARM["links"][1:]]
    robot = robot_from_mapping({**ARM, "links": links}, source="smooth-arm.yaml")
    fast = krondyn.compile(robot, cache_dir=tmp_path, quiet=True)
    n = robot.n
    res = krondyn.simulate(fast, lambda t, q, qd: np.zeros(n), (0, 0.5), np.array([0.2, -0.3, 0.5]),
                           np.array([1.5, -1.0, 0.8]), rtol=1e-10, atol=1e-10, max_step=1e-3)
    assert res.success, res.message
    power = np.einsum("Ni,Ni->N", res.qd, reference_friction(robot, res.qd))
    assert np.all(power >= 0)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(res.t))])
    E = res.energy
    assert E[0] - E[-1] > 0.1
    np.testing.assert_allclose(E - E[0], -work, atol=1e-4 * (E[0] - E[-1]))


# ---- the regressor ---------------------------------------------------------------------------

def test_regressor_sigmoid_column_is_linear_in_phi1(arm):
    reg = krondyn.regressor(arm)
    assert "Fs1" in reg.names and "Fs2" in reg.names and "Fs3" not in reg.names
    k1, k2 = reg.names.index("Fs1"), reg.names.index("Fs2")
    assert reg.theta[k1] == 0.7 and reg.theta[k2] == 1.1
    states = list(_states(arm.n, 5, seed=7))
    Q, QD, QDD = (np.array([s[j] for s in states]) for j in range(3))
    Y = reg.Y(Q, QD, QDD)
    for k, i in ((k1, 0), (k2, 1)):
        p1, p2, p3 = (float(x) for x in arm.links[i].actuator.sigmoid)
        col = 1 / (1 + np.exp(-p2 * (QD[:, i] + p3))) - 1 / (1 + np.exp(-p2 * p3))
        np.testing.assert_allclose(Y[:, i, k], col, rtol=1e-13)
        others = np.delete(Y[:, :, k], i, axis=1)
        assert np.all(others == 0)
    # Y θ is the whole τ, friction included, as the compiled model gives it
    fast = krondyn.compile(arm, backend="numpy", cache=False, quiet=True)
    assert_close(Y @ reg.theta_array, fast.tau(Q, QD, QDD), rtol=1e-11, what="Y theta")


def test_identification_recovers_phi1(arm):
    """Noise-free torques from the compiled model: least squares returns φ1 of both joints."""
    reg = krondyn.regressor(arm)
    base = reg.base_parameters()
    rng = np.random.default_rng(0)
    N = 400
    Q = rng.uniform(-np.pi, np.pi, (N, 3))
    QD = rng.uniform(-2, 2, (N, 3))
    QDD = rng.uniform(-3, 3, (N, 3))
    fast = krondyn.compile(arm, backend="numpy", cache=False, quiet=True)
    tau = fast.tau(Q, QD, QDD)
    W = base.Y(Q, QD, QDD).reshape(-1, base.count)
    est = np.linalg.lstsq(W, tau.reshape(-1), rcond=None)[0]
    for name, truth in (("Fs1", 0.7), ("Fs2", 1.1)):
        k = base.independent.index(reg.names.index(name))
        assert np.count_nonzero(base.K[k]) == 1, base.expressions[k]
        assert est[k] == pytest.approx(truth, rel=1e-9)
