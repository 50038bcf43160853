"""The regressor τ = Y θ and the base parameters, against independent engines.

References:

* Pinocchio's ``computeJointTorqueRegressor`` (its standard parameters per joint frame,
  [m, mc_x, mc_y, mc_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz], I about the joint-frame origin)
  on a model built in the test from the DH numbers (tests/engines.py). For standard DH the
  link frame is the joint frame times the DH transform, so the test maps krondyn's link-frame
  parameters to joint-frame ones with Pinocchio's own ``SE3.act`` on ``Inertia`` objects.
* Pinocchio's ``rnea`` (with armature G² Jm) plus the friction G² B q̇ + |G| Tc± written out here.
* The Robotics Toolbox for Python's ``rne`` for the PUMA 560 (motors and friction included).
* krondyn's own M, C, g from ``dynamics.py`` (a different derivation of the same model).
"""
import io
import json
import warnings
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
import symengine as se
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import krondyn
from krondyn.cli import main
from krondyn.io.expr import parse_expression
from krondyn.io.robotfile import robot_from_mapping
from krondyn.ident.regressor import (inertial_from_standard, linear_dynamics, parameter_names,
                               standard_from_inertial, standard_parameters)
from engines import assert_close, dh_numbers, pinocchio_from_dh, random_states, rx, rz, symbolic_evaluator, tr

import pinocchio as pin  # a test dependency (pyproject [test]): never skipped

# krondyn's order (m, mx, my, mz, xx, yy, zz, xy, xz, yz) → Pinocchio's (m, mx, my, mz, xx, xy, yy, xz, yz, zz)
TO_PIN = [0, 1, 2, 3, 4, 7, 5, 8, 9, 6]


def random_inertia(rng):
    """A physically valid Pinocchio Inertia from a seeded generator."""
    A = rng.normal(size=(3, 3))
    return pin.Inertia(rng.uniform(0.5, 5.0), rng.uniform(-0.5, 0.5, 3), A @ A.T + 0.1 * np.eye(3))


def load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name)


def num(e, robot):
    return float(e.subs({se.Symbol(k): v for k, v in robot.parameters})) if e.free_symbols else float(e)


class Reference:
    """Y, τ of a robot from Pinocchio (+ motor columns and friction written out here)."""

    def __init__(self, robot):
        convention, rows, kinds, inertials, gravity, armature = dh_numbers(robot)
        self.model = pinocchio_from_dh(convention, rows, kinds, inertials, gravity, armature)
        self.data = self.model.createData()
        self.n = robot.n
        # link frame → joint frame of each body (Pinocchio's SE3 action on Inertia), as a 10×10 map
        self.maps = []
        rng = np.random.default_rng(5)
        for (theta, d, a, alpha) in rows:
            if convention == "standard":
                T = rz(theta) @ tr(0, 0, d) @ tr(a, 0, 0) @ rx(alpha)       # as pinocchio_from_dh
                tip = pin.SE3(T[:3, :3], T[:3, 3])
            else:
                tip = pin.SE3.Identity()
            X, Z = [], []
            for _ in range(12):
                inertia = random_inertia(rng)
                X.append(inertia.toDynamicParameters())
                Z.append(tip.act(inertia).toDynamicParameters())
            T, *_ = np.linalg.lstsq(np.array(X), np.array(Z), rcond=None)   # Z = X T
            self.maps.append(T.T[:, np.argsort(TO_PIN)])                       # krondyn link → pin joint
        self.gears, self.friction_coeffs = [], []
        for link in robot.links:
            a = link.actuator
            if a is None:
                self.gears.append(None)
                continue
            G = num(a.gear_ratio, robot)
            self.gears.append(G)
            sig = None if a.sigmoid is None else tuple(num(e, robot) for e in a.sigmoid)
            self.friction_coeffs.append((G, num(a.viscous, robot), num(a.coulomb[0], robot), num(a.coulomb[1], robot),
                                         sig))

    def Y(self, q, qd, qdd):
        Yp = np.array(pin.computeJointTorqueRegressor(self.model, self.data, q, qd, qdd)).reshape(self.n, 10 * self.n)
        cols = []
        for i, G in enumerate(self.gears):
            cols.append(Yp[:, 10 * i:10 * i + 10] @ self.maps[i])
            if G is not None:
                act = np.zeros((self.n, 4))
                act[i] = [G * G * qdd[i], G * G * qd[i], abs(G) * (qd[i] > 0), abs(G) * (qd[i] < 0)]
                cols.append(act)
                sig = self.friction_coeffs[sum(g is not None for g in self.gears[:i])][4]
                if sig is not None:                     # the sigmoid's column: τ_s / φ1 (Gaz et al. 2019)
                    _, p2, p3 = sig
                    col = np.zeros((self.n, 1))
                    col[i] = 1 / (1 + np.exp(-p2 * (qd[i] + p3))) - 1 / (1 + np.exp(-p2 * p3))
                    cols.append(col)
        return np.hstack(cols)

    def friction(self, qd):
        out = np.zeros(self.n)
        k = 0
        for i, G in enumerate(self.gears):
            if G is None:
                continue
            _, B, tp, tn, sig = self.friction_coeffs[k]
            k += 1
            out[i] = G * G * B * qd[i] + abs(G) * (tp if qd[i] > 0 else tn if qd[i] < 0 else 0.0)
            if sig is not None:
                p1, p2, p3 = sig
                out[i] += p1 / (1 + np.exp(-p2 * (qd[i] + p3))) - p1 / (1 + np.exp(-p2 * p3))
        return out

    def tau(self, q, qd, qdd):
        return np.array(pin.rnea(self.model, self.data, q, qd, qdd)).reshape(self.n) + self.friction(qd)


# --- standard parameters ---------------------------------------------------------------------

def test_standard_parameters_are_pinocchio_s_dynamic_parameters():
    rng = np.random.default_rng(0)
    for _ in range(10):
        inertia = random_inertia(rng)
        ours = standard_from_inertial(inertia.mass, inertia.lever, inertia.inertia)
        assert_close(ours[TO_PIN], inertia.toDynamicParameters(), what="standard parameters")
        m, c, I = inertial_from_standard(ours)
        assert_close(I, inertia.inertia, what="inverse")
        assert_close(c, inertia.lever, what="inverse com")
    robot = load("puma560")
    names = parameter_names(robot)
    assert len(names) == 6 * 14 and names[:14] == ("m1", "h1x", "h1y", "h1z", "IO1xx", "IO1yy", "IO1zz", "IO1xy",
                                                   "IO1xz", "IO1yz", "Jm1", "B1", "Tcp1", "Tcn1")
    theta = standard_parameters(robot)
    link2 = robot.links[1]
    ref = pin.Inertia(17.4, np.array([-0.3638, 0.006, 0.2275]), np.diag([0.13, 0.524, 0.539]))
    assert_close(theta[14:24][TO_PIN], ref.toDynamicParameters(), what="PUMA link 2")
    assert theta[24:28].tolist() == [float(link2.actuator.rotor_inertia), float(link2.actuator.viscous),
                                     0.126, -0.071]


# --- Y against Pinocchio, the built-ins ------------------------------------------------------

@pytest.fixture(scope="module", params=krondyn.builtin_names())
def builtin(request):
    robot = load(request.param)
    return robot, krondyn.regressor(robot), Reference(robot)


def test_builtin_Y_and_tau_match_pinocchio_and_krondyn_dynamics(builtin):
    robot, reg, ref = builtin
    ev = symbolic_evaluator(krondyn.derive(robot, numeric=True))
    states = list(random_states(robot.n, 10, seed=21))
    Ys = reg.Y(*(np.array(x) for x in zip(*states)))                     # the batch path
    theta = reg.theta_array
    for (q, qd, qdd), Yb in zip(states, Ys):
        Y = reg.Y(q, qd, qdd)
        assert_close(Y, Yb, rtol=1e-14, what="single vs batch")
        assert_close(Y, ref.Y(q, qd, qdd), what="Y vs Pinocchio's regressor", floor=float(np.abs(Y).max()))
        tau = Y @ theta
        assert_close(tau, ref.tau(q, qd, qdd), what="Y theta vs Pinocchio rnea + friction")
        o = ev(q, qd)
        assert_close(tau, o["M"] @ qdd + o["C"] @ qd + o["g"] + ref.friction(qd), what="Y theta vs dynamics.py")


def test_puma_Y_theta_is_the_toolbox_rne():
    import roboticstoolbox as rtb
    puma = rtb.models.DH.Puma560()
    reg = krondyn.regressor(load("puma560"))
    for q, qd, qdd in random_states(6, 20, seed=31):
        assert_close(reg.tau(q, qd, qdd), puma.rne(q, qd, qdd), rtol=1e-10, what="Y theta vs rtb rne")


# --- Y against Pinocchio, random chains ------------------------------------------------------

def _inertia(draw):
    a, b = draw(st.floats(0.01, 1.0)), draw(st.floats(0.01, 1.0))
    c = (a + b) / 2 + draw(st.floats(-0.45, 0.45)) * abs(a - b) if a != b else a
    R = np.linalg.qr(np.array([[draw(st.floats(-1, 1)) for _ in range(3)] for _ in range(3)]) + 3 * np.eye(3))[0]
    I = R @ np.diag([a, b, c]) @ R.T
    return [float(I[0, 0]), float(I[1, 1]), float(I[2, 2]), float(I[0, 1]), float(I[0, 2]), float(I[1, 2])]


@st.composite
def random_chain(draw):
    n = draw(st.integers(1, 4))
    convention = draw(st.sampled_from(["standard", "modified"]))
    num_ = st.floats(-1.0, 1.0, allow_nan=False)
    links = []
    for _ in range(n):
        link = dict(joint=draw(st.sampled_from(["revolute", "revolute", "prismatic"])),
                    theta=draw(num_), d=draw(num_), a=draw(num_),
                    alpha=draw(st.one_of(st.sampled_from(["pi/2", "-pi/2", "0"]), st.floats(-3.1, 3.1))),
                    mass=draw(st.floats(0.1, 10.0)), com=[draw(num_), draw(num_), draw(num_)],
                    inertia=_inertia(draw))
        if draw(st.booleans()):
            link["actuator"] = dict(gear_ratio=draw(st.sampled_from([-50.0, 1.0, 30.0])),
                                    rotor_inertia=draw(st.floats(0.0, 1e-3)), viscous=draw(st.floats(0.0, 1e-2)),
                                    coulomb=[draw(st.floats(0.0, 0.5)), -draw(st.floats(0.0, 0.5))])
        links.append(link)
    g = [draw(st.floats(-10, 10)) for _ in range(3)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)     # e.g. a triangle inequality
        return robot_from_mapping(dict(name="random", convention=convention, gravity=g, links=links))


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robot=random_chain(), seed=st.integers(0, 2**31))
def test_random_chains_match_pinocchio_regressor(robot, seed):
    reg = krondyn.regressor(robot)
    ref = Reference(robot)
    for q, qd, qdd in random_states(robot.n, 3, seed=seed):
        Y = reg.Y(q, qd, qdd)
        Yr = ref.Y(q, qd, qdd)
        assert_close(Y, Yr, what="Y", floor=float(np.abs(Yr).max()))
        tau_r = ref.tau(q, qd, qdd)
        floor = float(np.abs(Yr).max() * np.abs(reg.theta_array).max())
        assert_close(Y @ reg.theta_array, tau_r, what="Y theta", floor=floor)


# --- base parameters -------------------------------------------------------------------------

def _rank(W, rtol=1e-8):
    norms = np.linalg.norm(W, axis=0)
    W = W[:, norms > 1e-10 * norms.max()]
    s = np.linalg.svd(W / np.linalg.norm(W, axis=0), compute_uv=False)
    return int(np.sum(s > rtol * s[0]))


def test_base_parameters_rank_regrouping_and_expressions(builtin):
    robot, reg, ref = builtin
    base = reg.base_parameters()
    states = list(random_states(robot.n, 150, seed=99))
    # base_count is the numerical rank of the stacked regressor, the reference's included
    W_ref = np.vstack([ref.Y(q, qd, qdd) for q, qd, qdd in states])
    assert base.count == _rank(W_ref)
    assert base.gap[0] > 1e6 * base.gap[1]
    # Y θ = Y_b (K θ) for any θ, at states the base parameters were not computed from
    rng = np.random.default_rng(3)
    q, qd, qdd = (np.array(x) for x in zip(*states[:40]))
    Y, Yb = reg.Y(q, qd, qdd), base.Y(q, qd, qdd)
    for _ in range(3):
        theta = rng.normal(size=reg.p)
        assert_close(Yb @ base.theta(theta), Y @ theta, rtol=1e-9, what="regrouping",
                     floor=float(np.abs(Y).max() * np.abs(theta).max()))
    # each expression, parsed by krondyn's whitelist parser, evaluates to K θ
    theta = rng.normal(size=reg.p)
    values = {se.Symbol(k): v for k, v in zip(reg.names, theta)}
    bt = base.theta(theta)
    for k, text in enumerate(base.expressions):
        assert text.split(" ")[0] == base.names[k]
        assert abs(float(parse_expression(text).subs(values)) - bt[k]) <= 1e-8 * max(1.0, np.abs(base.K[k]).max())
    assert set(base.unidentifiable) <= set(base.dependent)
    assert not np.any(base.K[:, list(base.unidentifiable)])


def test_base_parameters_of_the_puma_regroup_the_rotor_of_joint_1():
    """With standard DH, link 1 turns about y1 alone: Jm1 can only be seen as IO1yy + G1² Jm1 + …"""
    robot = load("puma560")
    base = krondyn.regressor(robot).base_parameters()
    first = base.expressions[0]
    G1 = float(robot.links[0].actuator.gear_ratio)
    assert first.startswith("IO1yy + ") and f"{G1 ** 2:.12g}*Jm1" in first
    assert {"Jm3", "Jm4", "Jm5", "Jm6", "B1", "Tcp1", "Tcn1"} <= set(base.names)


def test_base_parameter_options_are_checked():
    reg = krondyn.regressor(load("planar2r"))
    with pytest.raises(krondyn.KrondynError, match="rtol"):
        reg.base_parameters(rtol=2.0)
    with pytest.raises(krondyn.KrondynError, match="samples"):
        reg.base_parameters(samples=0)


# --- the symbolic form and the compiled model --------------------------------------------------

def test_linear_dynamics_is_the_dynamics_of_the_standard_parameters():
    """M(θ), P(θ) built linearly in θ equal dynamics.py's M and P once θ = θ(m, r_C, I_C)."""
    robot = load("paper-3link")
    M, P, theta_syms = linear_dynamics(robot)
    dyn = krondyn.dynamics(krondyn.kinematics(robot))
    rng = np.random.default_rng(4)
    for _ in range(5):
        values = {se.Symbol(k): float(v) for k, v in zip(robot.symbols, rng.uniform(0.2, 1.5, len(robot.symbols)))}
        values.update({se.Symbol(f"q{i + 1}"): float(x) for i, x in enumerate(rng.uniform(-3, 3, robot.n))})
        th = []
        for link in robot.links:
            ine = link.inertial
            th += list(standard_from_inertial(float(ine.mass.subs(values)), [float(c.subs(values)) for c in ine.com],
                                              [float(e.subs(values)) for e in ine.inertia]))
        # the robot's own I1xx, ... are inertias about the centre of mass; θ's IO1xx, ... about the origin
        lin = {**values, **dict(zip(theta_syms, th))}
        ours = np.array([[float(M[i, j].subs(lin)) for j in range(3)] for i in range(3)])
        ref = np.array([[float(dyn.M[i, j].subs(values)) for j in range(3)] for i in range(3)])
        assert_close(ours, ref, what="M(theta)")
        q2 = se.Symbol("q2")
        p0 = float(P.subs(lin)) - float(dyn.P.subs(values))
        p1 = (float(P.subs({**lin, q2: lin[q2] + 0.7}))
              - float(dyn.P.subs({**values, q2: values[q2] + 0.7})))
        assert abs(p1 - p0) <= 1e-10 * max(1.0, abs(float(dyn.P.subs(values))))   # same up to a constant


def test_compile_with_free_inertial_agrees_with_the_regressor():
    robot = load("puma560")
    model = krondyn.compile(robot, backend="numpy", free="inertial", cache=False, quiet=True)
    reg = krondyn.regressor(robot)
    rng = np.random.default_rng(8)
    theta = reg.theta_array.copy()
    params = []
    for i in range(6):
        m, c = rng.uniform(0.5, 5), rng.uniform(-0.2, 0.2, 3)
        A = rng.normal(size=(3, 3))
        I = A @ A.T * 0.05 + 0.01 * np.eye(3)
        entries = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        params += [m, *c, *entries]
        theta[14 * i:14 * i + 10] = standard_from_inertial(m, c, entries)
    # one naming scheme (krondyn.robot.COM_FIELDS / STANDARD_FIELDS): quantity, link, axes
    assert model.free[:10] == ("m1", "c1x", "c1y", "c1z", "I1xx", "I1yy", "I1zz", "I1xy", "I1xz", "I1yz")
    assert reg.names[:10] == ("m1", "h1x", "h1y", "h1z", "IO1xx", "IO1yy", "IO1zz", "IO1xy", "IO1xz", "IO1yz")
    for q, qd, qdd in random_states(6, 10, seed=9):
        assert_close(model.tau(q, qd, qdd, params=np.array(params)), reg.tau(q, qd, qdd, theta),
                     what="compile(free='inertial') vs Y theta")
    # and at the robot file's own values
    q, qd, qdd = next(random_states(6, 1, seed=10))
    assert_close(model.tau(q, qd, qdd), reg.tau(q, qd, qdd), what="defaults")


# --- errors and the command line -------------------------------------------------------------

def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:      # an option refused while parsing (exit status 2)
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def test_regressor_needs_numeric_geometry():
    robot = robot_from_mapping(dict(name="sym", convention="standard", links=[
        dict(joint="revolute", theta=0, d=0, a="l1", alpha=0, mass="m", com=[0, 0, 0], inertia=[1, 1, 1])]))
    with pytest.raises(krondyn.KrondynError, match="no value for l1"):
        krondyn.regressor(robot)
    reg = krondyn.regressor(robot.with_parameters(l1=0.5))        # inertial values may be missing
    assert np.isnan(reg.theta_array[0]) and reg.Y([0.1], [0.2], [0.3]).shape == (1, 10)
    with pytest.raises(krondyn.KrondynError, match="no value for m1"):
        reg.tau([0.1], [0.2], [0.3])


def test_cli_regressor_json_matches_the_toolbox():
    import roboticstoolbox as rtb
    q, qd, qdd = np.array([0.1, -0.7, 0.4, 1.2, -0.3, 2.0]), np.array([0.5, -1, 0, 0.3, 1e-3, -2]), np.linspace(-1, 1, 6)
    text = lambda x: ",".join(repr(float(v)) for v in x)           # noqa: E731
    code, out, _ = run(["regressor", "puma560", "--q", text(q), "--qd", text(qd), f"--qdd={text(qdd)}",
                        "--format", "json"])
    assert code == 0
    data = json.loads(out)
    assert {"Y", "theta", "names", "base_count", "base_names"} <= set(data)
    Y, theta = np.array(data["Y"]), np.array(data["theta"])
    assert Y.shape == (6, 84) and len(data["names"]) == 84 and len(data["base_names"]) == data["base_count"]
    assert_close(Y @ theta, rtb.models.DH.Puma560().rne(q, qd, qdd), rtol=1e-10, what="Y theta vs rtb")
    assert_close(np.array(data["Y_base"]) @ np.array(data["base_theta"]), Y @ theta, rtol=1e-9, what="base")
    code, out, _ = run(["regressor", "planar2r", "--q", "0.3,-0.4"])
    assert code == 0 and "base parameters:" in out and "b1 = " in out


def test_cli_regressor_errors_are_one_line():
    for argv, message in [(["regressor", "planar2r", "--q", "1"], "--q: expected 2 comma-separated values"),
                          (["regressor", "planar2r", "--q", "1,x"], "--q: value 2"),
                          (["regressor", "planar2r", "--q", "1,2", "--rank-tol", "0"], "--rank-tol"),
                          (["regressor", "planar2r", "--q", "1,2", "--samples", "0"], "--samples")]:
        code, out, err = run(argv)
        assert code == 2 and out == "" and message in err and err.count("\n") == 1, (argv, err)
