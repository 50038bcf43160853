"""Mimic joints: q_f = a q_l + b, the model in the independent coordinates (q_full = G q + b).

References: Pinocchio 4.1 built from the same URDF with ``mimic=True`` (crba, rnea,
computeGeneralizedGravity: the follower has nq = nv = 0) and without it (the full model, for
Gᵀ C_full G, Gᵀ ∂τ_full G and J_full G); the virtual-work identity τᵀ δq = τ_fullᵀ G δq; the
friction and rotor terms written out by hand.

Two facts of Pinocchio 4.1 the tests work around (checked here): ``crba`` of a mimic model
on a Data that other algorithms have used returns a wrong M (a fresh Data gives the right
one), and ``computeCoriolisMatrix`` of a mimic model is not Gᵀ C_full G (its C v differs from
``rnea(q, v, 0) − g`` by ~0.2 on the chain below), so C is compared with Gᵀ C_full G of the full
model and C q̇ with the mimic model's rnea.
"""
import importlib.metadata
import io
import re
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import symengine as se

import krondyn
from krondyn.cli import main
from krondyn.errors import KrondynError, RobotFileError, TreeError
from krondyn.robot import Mimic

G_VALUE = 9.81


def _f(x) -> str:
    return " ".join(repr(float(v)) for v in np.atleast_1d(x))


def _inertial(rng) -> str:
    """A physically consistent inertial block (a box's principal moments) in a rotated frame."""
    m = float(rng.uniform(0.5, 2.0))
    d = rng.uniform(0.1, 0.5, 3)
    I = [float(x) for x in m / 12 * np.array([d[1]**2 + d[2]**2, d[0]**2 + d[2]**2, d[0]**2 + d[1]**2])]
    return (f'<inertial><origin xyz="{_f(rng.uniform(-0.2, 0.2, 3))}" rpy="{_f(rng.uniform(-1, 1, 3))}"/>'
            f'<mass value="{m!r}"/><inertia ixx="{I[0]!r}" iyy="{I[1]!r}" izz="{I[2]!r}" ixy="0" ixz="0" '
            'iyz="0"/></inertial>')


def _joint(rng, name, kind, parent, child, mimic="", axis=None) -> str:
    if axis is None:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{_f(rng.uniform(-0.5, 0.5, 3))}" rpy="{_f(rng.uniform(-1, 1, 3))}"/>'
            f'<axis xyz="{_f(axis)}"/><limit lower="-3" upper="3" effort="1" velocity="1"/>{mimic}</joint>')


def chain_urdf(seed: int = 0) -> str:
    """A 4-joint chain, two of them mimic joints: j2 = -0.7 j1 + 0.2 (revolute following a
    revolute) and j4 = 2 j3 + 0.1 (a revolute following a prismatic joint): n = 2."""
    rng = np.random.default_rng(seed)
    links = "".join(f'<link name="l{k}">{_inertial(rng)}</link>' for k in range(1, 5))
    return (f'<robot name="mimicchain"><link name="base"/>{links}'
            + _joint(rng, "j1", "revolute", "base", "l1")
            + _joint(rng, "j2", "revolute", "l1", "l2", '<mimic joint="j1" multiplier="-0.7" offset="0.2"/>')
            + _joint(rng, "j3", "prismatic", "l2", "l3")
            + _joint(rng, "j4", "revolute", "l3", "l4", '<mimic joint="j3" multiplier="2.0" offset="0.1"/>')
            + "</robot>")


def gripper_urdf(seed: int = 1) -> str:
    """A wrist and a parallel two-finger gripper (a tree): the right finger slides along −y as
    the left one slides along +y, mimicking it (multiplier 1, offset 0.005): n = 2."""
    rng = np.random.default_rng(seed)
    links = "".join(f'<link name="{k}">{_inertial(rng)}</link>' for k in ("palm", "left", "right"))
    return (f'<robot name="gripper"><link name="base"/>{links}'
            + _joint(rng, "wrist", "revolute", "base", "palm")
            + _joint(rng, "finger_left", "prismatic", "palm", "left", axis=np.array([0.0, 1.0, 0.0]))
            + _joint(rng, "finger_right", "prismatic", "palm", "right",
                     '<mimic joint="finger_left" multiplier="1" offset="0.005"/>', axis=np.array([0.0, -1.0, 0.0]))
            + "</robot>")


@pytest.fixture(scope="module")
def chain_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("mimic") / "chain.urdf"
    path.write_text(chain_urdf())
    return path


@pytest.fixture(scope="module")
def gripper_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("mimic") / "gripper.urdf"
    path.write_text(gripper_urdf())
    return path


def pin_model(path, *, mimic: bool):
    model = pin.buildModelFromUrdf(str(path), mimic=mimic)
    model.gravity.linear = np.array([0.0, 0.0, -G_VALUE])
    return model


def fresh(model):
    """A new Data for every call (Pinocchio 4.1's crba of a mimic model depends on the Data's past)."""
    return model.createData()


def GB(robot):
    G, b = robot.mimic_map()
    return np.array(G), np.array(b)


def states(n, count=3, seed=7):
    rng = np.random.default_rng(seed)
    return [tuple(rng.uniform(-1, 1, (3, n))) for _ in range(count)]


def close(a, b, tol=1e-11):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(1.0, float(np.abs(b).max()))
    assert np.abs(a - b).max() <= tol * scale, (np.abs(a - b).max(), a, b)


def load(path, **kw):
    return krondyn.load(path, parameters={"g": G_VALUE}, **kw)


# ---------------------------------------------------------------------------
# the description

def test_urdf_mimic_joints_are_honoured_by_default(chain_file):
    robot = load(chain_file)
    assert robot.n == 2 and len(robot.links) == 4
    assert robot.coordinate_of == (0, 0, 1, 1)
    assert [link.mimic for link in robot.links] == [None, Mimic(0, -0.7, 0.2), None, Mimic(2, 2.0, 0.1)]
    G, b = robot.mimic_map()
    assert G == ((1.0, 0.0), (-0.7, 0.0), (0.0, 1.0), (0.0, 2.0)) and b == (0.0, 0.2, 0.0, 0.1)
    assert str(robot.joint_variable(1)) == str(se.RealDouble(-0.7) * se.Symbol("q1") + se.RealDouble(0.2))
    independent = load(chain_file, mimic=False)
    assert independent.n == 4 and not independent.has_mimic
    assert independent.canonical() != robot.canonical()
    assert robot.without_mimic().canonical() == independent.canonical()


def test_robot_file_mimic_key(tmp_path):
    path = tmp_path / "arm.yaml"
    path.write_text(_YAML)
    robot = krondyn.load(path)
    assert robot.n == 2 and robot.links[2].mimic == Mimic(1, -2.0, 0.25)
    assert krondyn.load(path, mimic=False).n == 3


# ---------------------------------------------------------------------------
# the symbolic closed form (the paper's path) against Pinocchio

def _numeric(matrix, q, qd=None):
    sub = {se.Symbol(f"q{i + 1}"): float(x) for i, x in enumerate(q)}
    if qd is not None:
        sub.update({se.Symbol(f"qd{i + 1}"): float(x) for i, x in enumerate(qd)})
    return np.array([[float(matrix[r, c].subs(sub)) for c in range(matrix.cols)] for r in range(matrix.rows)])


def test_symbolic_model_matches_pinocchio_mimic(chain_file):
    robot = load(chain_file)
    dyn = krondyn.derive(robot, numeric=True).dynamics
    mimic, full = pin_model(chain_file, mimic=True), pin_model(chain_file, mimic=False)
    assert mimic.nv == robot.n == 2
    G, b = GB(robot)
    for q, qd, _ in states(2):
        M, g, C, U = (_numeric(dyn.M, q), _numeric(dyn.g, q).ravel(), _numeric(dyn.C, q, qd),
                      _numeric(dyn.U, q, qd))
        close(M, pin.crba(mimic, fresh(mimic), q))
        close(g, pin.computeGeneralizedGravity(mimic, fresh(mimic), q))
        close(C, G.T @ pin.computeCoriolisMatrix(full, fresh(full), G @ q + b, G @ qd) @ G)
        close(C @ qd + g, pin.rnea(mimic, fresh(mimic), q, qd, np.zeros(2)))
        S = U - 2 * C                                    # Ṁ − 2C skew (U = Ṁ, eq. 40)
        close(S + S.T, np.zeros((2, 2)), 1e-13)
    # the frames of every link and the tool Jacobian J_full G
    model = krondyn.derive(robot, numeric=True)
    q = np.array([0.4, -0.3])
    qf = G @ q + b
    d = fresh(full)
    pin.forwardKinematics(full, d, qf)
    pin.updateFramePlacements(full, d)
    assert len(model.fk) == 4
    for i, link in enumerate(robot.links):
        close(_numeric(model.fk[i].se, q), d.oMf[full.getFrameId(link.name)].homogeneous)
    J = pin.computeFrameJacobian(full, d, qf, full.getFrameId("l4"), pin.LOCAL_WORLD_ALIGNED)
    close(_numeric(model.jacobian("tool").se, q), J @ G)
    close(_numeric(model.jacobian(2).se, q),
          pin.computeFrameJacobian(full, d, qf, full.getFrameId("l2"), pin.LOCAL_WORLD_ALIGNED) @ G)


# ---------------------------------------------------------------------------
# the compiled models: every quantity

@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_compiled_model_matches_pinocchio_mimic(chain_file, backend):
    robot = load(chain_file)
    model = krondyn.compile(robot, backend=backend, cache=False, quiet=True)
    assert model.n == 2
    mimic, full = pin_model(chain_file, mimic=True), pin_model(chain_file, mimic=False)
    G, b = GB(robot)
    Q = []
    for q, qd, qdd in states(2):
        qf, qdf, qddf = G @ q + b, G @ qd, G @ qdd
        M, C, g = model.MCg(q, qd)
        close(M, pin.crba(mimic, fresh(mimic), q))
        close(g, pin.computeGeneralizedGravity(mimic, fresh(mimic), q))
        close(C, G.T @ pin.computeCoriolisMatrix(full, fresh(full), qf, qdf) @ G)
        close(model.tau(q, qd, qdd), pin.rnea(mimic, fresh(mimic), q, qd, qdd))
        tau = np.array([0.3, -0.8])
        nle = pin.rnea(mimic, fresh(mimic), q, qd, np.zeros(2))
        close(model.qdd(q, qd, tau), np.linalg.solve(pin.crba(mimic, fresh(mimic), q), tau - nle))
        Md = model.Mdot(q, qd)
        close(Md - 2 * C + (Md - 2 * C).T, np.zeros((2, 2)), 1e-13)
        d = fresh(full)
        pin.computeRNEADerivatives(full, d, qf, qdf, qddf)
        dq, dqd = model.tau_derivatives(q, qd, qdd)
        close(dq, G.T @ d.dtau_dq @ G)
        close(dqd, G.T @ d.dtau_dv @ G)
        # fk of every link (the full robot's frames) and the tool Jacobian J_full G
        d = fresh(full)
        pin.forwardKinematics(full, d, qf)
        pin.updateFramePlacements(full, d)
        T = model.fk(q)
        assert T.shape == (4, 4, 4)
        for i, link in enumerate(robot.links):
            close(T[i], d.oMf[full.getFrameId(link.name)].homogeneous)
        fid = full.getFrameId("l4")
        J = pin.computeFrameJacobian(full, d, qf, fid, pin.LOCAL_WORLD_ALIGNED)
        close(model.jacobian(q, 4), J @ G)
        d = fresh(full)
        pin.forwardKinematics(full, d, qf, qdf, np.zeros(4))
        pin.updateFramePlacements(full, d)
        a = pin.getFrameClassicalAcceleration(full, d, fid, pin.LOCAL_WORLD_ALIGNED)
        close(model.jacobian_dot_qd(q, qd, 4), np.concatenate([a.linear, a.angular]))
        Q.append((q, qd, qdd))
    q, qd, qdd = (np.array(x) for x in zip(*Q))          # a batch gives the single-state results
    close(model.tau(q, qd, qdd), np.array([model.tau(*s) for s in Q]), 1e-15)
    close(model.jacobian(q, 4), np.array([model.jacobian(s[0], 4) for s in Q]), 1e-15)


@pytest.mark.parametrize("backend", ["jax", "casadi"])
def test_traced_backends_give_the_projected_model(chain_file, backend):
    if backend == "jax":
        import jax
        jax.config.update("jax_enable_x64", True)          # as tests/test_jax_backend.py: float64 results
    robot = load(chain_file)
    ref = krondyn.compile(robot, backend="numpy", cache=False, quiet=True)
    model = krondyn.compile(robot, backend=backend, cache=False, quiet=True)
    mimic = pin_model(chain_file, mimic=True)
    for q, qd, qdd in states(2, 2):
        close(np.asarray(model.M(q)), pin.crba(mimic, fresh(mimic), q))
        close(np.asarray(model.tau(q, qd, qdd)), pin.rnea(mimic, fresh(mimic), q, qd, qdd))
        close(np.asarray(model.C(q, qd)), ref.C(q, qd))
        close(np.asarray(model.tau_derivatives(q, qd, qdd)[0]), ref.tau_derivatives(q, qd, qdd)[0])
        # the task space from the full robot's model of the same backend: frames of every link, J_full G
        close(np.asarray(model.fk(q)), ref.fk(q), 1e-12)
        close(np.asarray(model.jacobian(q, 4)), ref.jacobian(q, 4), 1e-12)
        close(np.asarray(model.jacobian_dot_qd(q, qd, "tool")), ref.jacobian_dot_qd(q, qd, "tool"), 1e-12)
    q = states(2, 1)[0][0]
    if backend == "jax":                                   # traced: jit goes through the projection
        import jax
        close(np.asarray(jax.jit(lambda x: model.jacobian(x, 4))(q)), ref.jacobian(q, 4), 1e-12)
    else:                                                  # CasADi symbols go through it too
        import casadi as ca
        x = ca.SX.sym("q", 2)
        f = ca.Function("J", [x], [model.jacobian(x, 4)])
        close(np.array(f(q)), ref.jacobian(q, 4), 1e-12)


def test_export_runs_the_projected_model(chain_file, tmp_path):
    """The exported standalone Python module computes the same projected τ."""
    import importlib.util
    code, _, err = _run(["export", str(chain_file), "--lang", "python", "--output", str(tmp_path),
                         "--set", f"g={G_VALUE}", "--quiet"])
    assert code == 0, err
    files = sorted(tmp_path.glob("*.py"))
    spec = importlib.util.spec_from_file_location("exported_mimic", files[0])
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mimic = pin_model(chain_file, mimic=True)
    q, qd, qdd = states(2, 1)[0]
    close(np.asarray(mod.tau(q, qd, qdd)), pin.rnea(mimic, fresh(mimic), q, qd, qdd))


# ---------------------------------------------------------------------------
# the gripper: torque mapping by virtual work

def test_gripper_torque_mapping_by_virtual_work(gripper_file):
    robot = load(gripper_file, tree=True)
    assert robot.n == 2 and not robot.is_chain and robot.links[2].mimic == Mimic(1, 1.0, 0.005)
    dyn = krondyn.derive(robot, numeric=True).dynamics
    full = pin_model(gripper_file, mimic=False)
    mimic = pin_model(gripper_file, mimic=True)
    G, b = GB(robot)
    rng = np.random.default_rng(3)
    for q, qd, qdd in states(2):
        M, C, g = _numeric(dyn.M, q), _numeric(dyn.C, q, qd), _numeric(dyn.g, q).ravel()
        tau = M @ qdd + C @ qd + g
        tau_full = pin.rnea(full, fresh(full), G @ q + b, G @ qd, G @ qdd)
        for _ in range(3):                                # δW = τ_fullᵀ δq_full = τᵀ δq, δq_full = G δq
            dq = rng.normal(size=2)
            close(tau @ dq, tau_full @ (G @ dq))
        close(tau, pin.rnea(mimic, fresh(mimic), q, qd, qdd))
        close(M, pin.crba(mimic, fresh(mimic), q))


# ---------------------------------------------------------------------------
# a follower's actuator: rotor inertia and friction, projected

_YAML = """
name: mimic3
gravity: [0, 0, -9.81]
links:
  - joint: revolute
    origin: {xyz: [0, 0, 0.1], rpy: [0.3, 0, 0]}
    axis: [0, 0, 1]
    mass: 1.2
    com: [0.1, 0.02, 0]
    inertia: [0.02, 0.03, 0.025]
    actuator: {gear_ratio: 50, rotor_inertia: 2e-5, viscous: 1e-3, coulomb: [0.02, -0.03]}
  - joint: revolute
    origin: {xyz: [0.3, 0, 0], rpy: [0, 0.4, 0]}
    axis: [0, 1, 0]
    mass: 0.8
    com: [0.1, 0, 0.01]
    inertia: [0.01, 0.012, 0.011]
    actuator: {gear_ratio: 30, rotor_inertia: 1e-5, viscous: 2e-3, coulomb: [0.01, -0.015]}
  - joint: revolute
    origin: {xyz: [0.25, 0, 0], rpy: [0, 0, 0.2]}
    axis: [0, 1, 0]
    mass: 0.5
    com: [0.05, 0, 0]
    inertia: [0.004, 0.005, 0.0045]
    actuator: {gear_ratio: -20, rotor_inertia: 3e-5, viscous: 4e-3, coulomb: [0.05, -0.07]}
    mimic: {joint: link2, multiplier: -2, offset: 0.25}
"""


def test_follower_actuator_is_projected(tmp_path):
    """M − M_rigid = Gᵀ diag(G²Jm) G and τ_f = Gᵀ f(G q̇), f_i = G_i²B_i q̇_i + |G_i| Tc±_i, by hand."""
    path = tmp_path / "arm.yaml"
    path.write_text(_YAML)
    robot = krondyn.load(path)
    rigid = krondyn.load(path)
    from dataclasses import replace
    rigid = replace(robot, links=tuple(replace(link, actuator=None) for link in robot.links))
    G, b = GB(robot)
    gear, Jm, B = np.array([50, 30, -20.0]), np.array([2e-5, 1e-5, 3e-5]), np.array([1e-3, 2e-3, 4e-3])
    tcp, tcn = np.array([0.02, 0.01, 0.05]), np.array([-0.03, -0.015, -0.07])

    def friction_full(v):
        return gear**2 * B * v + np.abs(gear) * np.where(v > 0, tcp, np.where(v < 0, tcn, 0.0))
    sym = krondyn.derive(robot, numeric=True).dynamics
    for backend in ("numpy", "c"):
        model = krondyn.compile(robot, backend=backend, cache=False, quiet=True)
        plain = krondyn.compile(rigid, backend=backend, cache=False, quiet=True)
        for q, qd, qdd in states(2):
            close(model.M(q) - plain.M(q), G.T @ np.diag(gear**2 * Jm) @ G, 1e-13)
            close(model.friction(qd), G.T @ friction_full(G @ qd), 1e-13)
            close(model.tau(q, qd, qdd) - plain.tau(q, qd, qdd),
                  G.T @ np.diag(gear**2 * Jm) @ G @ qdd + G.T @ friction_full(G @ qd), 1e-12)
            close(_numeric(sym.M, q), model.M(q))
            f = np.array([float(e.subs({se.Symbol(f"qd{i + 1}"): qd[i] for i in range(2)}))
                          for e in sym.friction()])
            close(f, G.T @ friction_full(G @ qd), 1e-13)


# ---------------------------------------------------------------------------
# the regressor and identification

@pytest.mark.parametrize("method", ["symbolic", "compiled"])
def test_regressor_of_a_mimic_robot(chain_file, method):
    robot = load(chain_file)
    reg = krondyn.regressor(robot, method=method)
    assert reg.n == 2 and reg.p == 40
    mimic = pin_model(chain_file, mimic=True)
    S = states(2, 4)
    q, qd, qdd = (np.array(x) for x in zip(*S))
    tau = reg.tau(q, qd, qdd)
    for k, (qs, qds, qdds) in enumerate(S):
        close(tau[k], pin.rnea(mimic, fresh(mimic), qs, qds, qdds))
    base = reg.base_parameters()
    assert 0 < base.count < reg.p


# ---------------------------------------------------------------------------
# the round trip through URDF and robot files, info, the command line

def test_convert_round_trip_keeps_the_mimic(chain_file, tmp_path):
    from krondyn.io.convert import robot_to_urdf, robot_to_yaml
    robot = load(chain_file)
    yaml_path = tmp_path / "chain.yaml"
    yaml_path.write_text(robot_to_yaml(robot))
    back = krondyn.load(yaml_path)
    urdf_path = tmp_path / "again.urdf"
    urdf_path.write_text(robot_to_urdf(back))
    again = krondyn.load(urdf_path)
    for r in (back, again):
        assert [link.mimic for link in r.links] == [link.mimic for link in robot.links]
    mimic = pin_model(urdf_path, mimic=True)
    model = krondyn.compile(again, backend="numpy", cache=False, quiet=True)
    q = np.array([0.4, -0.3])
    close(model.M(q), pin.crba(mimic, fresh(mimic), q))
    close(model.g(q), pin.computeGeneralizedGravity(mimic, fresh(mimic), q))


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def test_command_line_mimic_and_no_mimic(chain_file):
    import json
    code, out, err = _run(["eval", str(chain_file), "--q", "0.4,-0.3", "--set", f"g={G_VALUE}",
                           "--format", "json", "--quiet"])
    assert code == 0, err
    mimic = pin_model(chain_file, mimic=True)
    close(json.loads(out)["M"], pin.crba(mimic, fresh(mimic), np.array([0.4, -0.3])))
    code, out, err = _run(["eval", str(chain_file), "--no-mimic", "--q", "0.4,-0.3,0.1,0.2", "--quiet"])
    assert code == 0, err
    code, out, err = _run(["eval", str(chain_file), "--no-mimic", "--q", "0.4,-0.3", "--quiet"])
    assert code == 2 and len(err.strip().splitlines()) == 1
    code, out, err = _run(["info", str(chain_file), "--quiet"])
    assert code == 0, err
    assert "4 joints, 2 of them mimic joints: 2 coordinates" in out
    assert re.search(r"-0\.7·q1 \+ 0\.2 \(mimics l1\)", out) and "2·q2 + 0.1 (mimics l3)" in out


# ---------------------------------------------------------------------------
# refusals: one line naming the file and field

def _urdf_with(mimic_line: str, *, j1="revolute") -> str:
    link = '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>'
    return (f'<robot name="bad"><link name="base"/><link name="l1">{link}</link><link name="l2">{link}</link>'
            f'<joint name="j1" type="{j1}"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
            '<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>'
            f'<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>{mimic_line}</joint></robot>')


@pytest.mark.parametrize("line, j1, message", [
    ('<mimic joint="nothing"/>', "revolute", "joint='nothing': no joint of that name"),
    ('<mimic joint="j1"/>', "fixed", "follows joint 'j1', a fixed joint"),
    ('<mimic joint="j1" multiplier="nan"/>', "revolute", "multiplier"),
    ('<mimic joint="j1" multiplier="inf"/>', "revolute", "multiplier"),
    ('<mimic joint="j1" multiplier="0"/>', "revolute", "multiplier 0 makes the joint fixed"),
    ('<mimic joint="j1" multiplier="-1e7"/>', "revolute", "multiplier -1e+07: expected a finite number of magnitude "
                                                          "at most 1e+06"),
    ('<mimic joint="j1" offset="2e6"/>', "revolute", "offset 2e+06"),
    ('<mimic joint="j1" offset="1 2"/>', "revolute", "offset"),
    ('<mimic joint="j2"/>', "revolute", "itself"),
])
def test_bad_urdf_mimic(line, j1, message):
    from krondyn.io.urdf import robot_from_urdf_string
    with pytest.raises(RobotFileError) as err:
        robot_from_urdf_string(_urdf_with(line, j1=j1), source="bad.urdf")
    assert message in str(err.value) and "bad.urdf" in str(err.value)
    assert "joint 'j2' <mimic>" in str(err.value) and "\n" not in str(err.value)


def test_mimic_of_a_joint_outside_the_chain(gripper_file):
    with pytest.raises(RobotFileError, match=r"joint 'finger_right' <mimic>: follows joint 'finger_left', which is "
                                             r"not on the loaded chain or tree"):
        load(gripper_file, tip="right")
    assert load(gripper_file, tip="right", mimic=False).n == 2


@pytest.mark.parametrize("mimic, field, message", [
    ("{joint: link3}", "links[3].mimic.joint", "cannot mimic itself"),
    ("{joint: nowhere}", "links[3].mimic.joint", "no link named 'nowhere'"),
    ("{joint: link2, multiplier: .inf}", "links[3].mimic.multiplier", "non-finite"),
    ("{joint: link2, offset: m1}", "links[3].mimic.offset", "not use parameter names"),
    ("{joint: link2, multiplier: 0}", "links[3].mimic.multiplier", "fixed"),
    ("{joint: link2, multiplier: 1e7}", "links[3].mimic.multiplier", "larger than 1e+06"),
    ("{joint: link2, gain: 2}", "links[3].mimic.gain", "unknown key"),
    ("link2", "links[3].mimic", "expected a mapping"),
])
def test_bad_robot_file_mimic(tmp_path, mimic, field, message):
    text = _YAML.replace("mimic: {joint: link2, multiplier: -2, offset: 0.25}", f"mimic: {mimic}")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(RobotFileError) as err:
        krondyn.load(path)
    assert err.value.field == field and message in err.value.message


def test_robot_file_mimic_chain_and_sigmoid_are_refused(tmp_path):
    text = _YAML.replace("    actuator: {gear_ratio: 30,", "    mimic: {joint: link1}\n    actuator: {gear_ratio: 30,")
    path = tmp_path / "chain.yaml"
    path.write_text(text)
    with pytest.raises(RobotFileError, match=r"links\[3\]\.mimic\.joint: link 'link2' is itself a mimic joint"):
        krondyn.load(path)
    text = _YAML.replace("coulomb: [0.05, -0.07]}", "coulomb: [0.05, -0.07], sigmoid: [0.1, 10, 0.1]}")
    path.write_text(text)
    with pytest.raises(RobotFileError, match=r"links\[3\]\.mimic: a mimic joint's actuator cannot have a sigmoid"):
        krondyn.load(path)


def test_robot_constructor_checks_the_mimic():
    robot = krondyn.load("planar2r")
    from dataclasses import replace
    for mimic, message in ((Mimic(5), "the leader must be the index of another link"),
                           (Mimic(1), "the leader must be the index of another link"),
                           (Mimic(0, float("nan")), "multiplier must be a finite number"),
                           (Mimic(0, 1.0, 1e9), "offset 1000000000.0 is larger than 1e"),
                           (Mimic(0, 0.0), "multiplier 0 makes the joint fixed")):
        with pytest.raises(TreeError, match=message):
            replace(robot, links=(robot.links[0], replace(robot.links[1], mimic=mimic)))
    with pytest.raises(KrondynError, match="mimic: expected True or False"):
        krondyn.load("planar2r", mimic="no")


# ---------------------------------------------------------------------------
# the Panda with its fingers (example-robot-data): nv = 8 as Pinocchio's mimic=True

def _panda() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if str(f).endswith("panda_description/urdf/panda.urdf"):
            return Path(dist.locate_file(f))
    raise FileNotFoundError("example-robot-data does not ship the Panda")


def test_panda_with_fingers_symbolic_matches_pinocchio_mimic():
    path = _panda()
    robot = load(path, tree=True)
    model = pin_model(path, mimic=True)
    assert robot.n == model.nv == 8 and len(robot.links) == 9
    assert robot.links[8].mimic == Mimic(7, 1.0, 0.0)
    dyn = krondyn.derive(robot, numeric=True).dynamics
    rng = np.random.default_rng(11)
    q = np.concatenate([rng.uniform(-1, 1, 7), [0.02]])
    close(_numeric(dyn.M, q), pin.crba(model, fresh(model), q), 1e-10)
    close(_numeric(dyn.g, q).ravel(), pin.computeGeneralizedGravity(model, fresh(model), q), 1e-10)


def test_panda_with_fingers_compiled_matches_pinocchio_mimic():
    path = _panda()
    robot = load(path, tree=True)
    model = krondyn.compile(robot, backend="numpy", cache=False, quiet=True)
    ref = pin_model(path, mimic=True)
    for q, qd, qdd in states(8, 2):
        M, C, g = model.MCg(q, qd)
        close(M, pin.crba(ref, fresh(ref), q), 1e-10)
        close(g, pin.computeGeneralizedGravity(ref, fresh(ref), q), 1e-10)
        close(model.tau(q, qd, qdd), pin.rnea(ref, fresh(ref), q, qd, qdd), 1e-10)
        tau = np.linspace(-1, 1, 8)
        nle = pin.rnea(ref, fresh(ref), q, qd, np.zeros(8))
        close(model.qdd(q, qd, tau), np.linalg.solve(pin.crba(ref, fresh(ref), q), tau - nle), 1e-9)


@pytest.mark.parametrize("backend", ["c", "numpy", "jax", "casadi"])
def test_panda_with_fingers_every_backend_and_the_finger_frames(backend):
    """The Panda with its mimic finger, compiled in every backend: M, τ against Pinocchio's
    mimic=True model; C against Gᵀ C_full G of the full model (Pinocchio 4.1's mimic C is not
    that: docs/urdf.md) with Ṁ − 2C skew; the frames of the hand and of both fingers (fk, J,
    J̇ q̇) against Pinocchio's frames of the mimic model."""
    if backend == "jax":
        import jax
        jax.config.update("jax_enable_x64", True)
    path = _panda()
    robot = load(path, tree=True)
    model = krondyn.compile(robot, backend=backend, quiet=True)
    ref, full = pin_model(path, mimic=True), pin_model(path, mimic=False)
    G, b = GB(robot)
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for q, qd, qdd in states(8, 2):
        close(model.M(q), pin.crba(ref, fresh(ref), q), 1e-10)
        close(model.tau(q, qd, qdd), pin.rnea(ref, fresh(ref), q, qd, qdd), 1e-10)
        C = np.asarray(model.C(q, qd), dtype=float)
        close(C, G.T @ pin.computeCoriolisMatrix(full, fresh(full), G @ q + b, G @ qd) @ G, 1e-10)
        S = np.asarray(model.Mdot(q, qd), dtype=float) - 2 * C
        close(S, -S.T, 1e-10)
        for frame in ("panda_hand", "panda_leftfinger", "panda_rightfinger"):
            data, fid = fresh(ref), ref.getFrameId(frame)
            pin.forwardKinematics(ref, data, q, qd, np.zeros(8))
            pin.updateFramePlacements(ref, data)
            close(model.fk(q, link=frame), data.oMf[fid].homogeneous, 1e-10)
            close(model.jacobian(q, link=frame), pin.computeFrameJacobian(ref, data, q, fid, LWA), 1e-10)
            acc = pin.getFrameClassicalAcceleration(ref, data, fid, LWA)
            close(model.jacobian_dot_qd(q, qd, link=frame), np.concatenate([acc.linear, acc.angular]), 1e-10)
        # the centre of mass of the moving links, as Pinocchio's (its body 0, panda_link0 fixed
        # to the world, is not in data.mass[0] nor in centerOfMass)
        data = fresh(ref)
        close(model.com(q), pin.centerOfMass(ref, data, q), 1e-12)
        close(model.mass(), data.mass[0], 1e-14)
        close(model.com_jacobian(q), pin.jacobianCenterOfMass(ref, fresh(ref), q), 1e-12)
        close(model.centroidal_map(q), pin.computeCentroidalMap(ref, fresh(ref), q), 1e-12)
        # Ȧ_G q̇ = Ȧ_full G q̇ (G constant; Pinocchio's time variation refuses mimic models)
        qf, vf = G @ q + b, G @ qd
        close(model.centroidal_map_dot_v(q, qd), pin.computeCentroidalMapTimeVariation(full, fresh(full), qf, vf) @ vf,
              1e-11)
        frames = ["panda_hand", "panda_leftfinger", "panda_rightfinger"]
        J = np.asarray(model.jacobians(q, frames))
        assert J.shape == (3, 6, 8)
        for f, frame in enumerate(frames):
            assert np.array_equal(J[f], np.asarray(model.jacobian(q, link=frame))), frame


# ---------------------------------------------------------------------------
# the plants and simulation

def test_pinocchio_plant_of_a_mimic_robot(chain_file):
    """The plant is built from the description (not the URDF) and projected: it must agree
    with Pinocchio's own parser of the file, mimic=True."""
    from krondyn.errors import PlantError
    from krondyn.validate import mujoco_plant, pinocchio_plant
    robot = load(chain_file)
    plant = pinocchio_plant(robot)
    ref = pin_model(chain_file, mimic=True)
    assert plant.n == 2
    for q, qd, qdd in states(2):
        close(plant.M(q), pin.crba(ref, fresh(ref), q))
        close(plant.g(q), pin.computeGeneralizedGravity(ref, fresh(ref), q))
        close(plant.tau(q, qd, qdd), pin.rnea(ref, fresh(ref), q, qd, qdd))
        tau = pin.rnea(ref, fresh(ref), q, qd, qdd)
        close(plant.qdd(q, qd, tau), qdd, 1e-10)
    with pytest.raises(PlantError, match="the MuJoCo plant does not take mimic joints"):
        mujoco_plant(robot)


def test_simulation_of_a_mimic_robot_conserves_energy(chain_file):
    """Unforced, frictionless: the energy ½ q̇ᵀ M q̇ + P (P from every link's frame, the mimic
    joints' included) stays constant, and the compiled model follows the Pinocchio plant."""
    from krondyn.validate import pinocchio_plant
    robot = load(chain_file)
    model = krondyn.compile(robot, backend="c", quiet=True)
    q0, qd0 = np.array([0.3, 0.1]), np.array([0.5, -0.2])
    res = krondyn.simulate(model, lambda t, q, qd: np.zeros(2), (0, 0.5), q0, qd0, rtol=1e-11, atol=1e-11)
    assert res.success
    assert np.ptp(res.energy) <= 1e-8 * max(1.0, float(np.abs(res.energy).max()))
    ref = krondyn.simulate(pinocchio_plant(robot), lambda t, q, qd: np.zeros(2), (0, 0.5), q0, qd0,
                           rtol=1e-11, atol=1e-11)
    assert np.abs(res.q - ref.q).max() <= 1e-8


def test_identification_of_a_mimic_robot(chain_file):
    """Torques from Pinocchio's mimic=True model along a smooth trajectory: the least-squares base
    parameters are the robot's own (noise-free data), and Y θ reproduces the torques."""
    from krondyn.io.runs import run_for
    robot = load(chain_file)
    ref = pin_model(chain_file, mimic=True)
    t = np.linspace(0, 6, 600)
    w = np.array([[0.7, 1.3], [1.1, 0.4]])
    q = np.column_stack([0.8 * np.sin(w[0, 0] * t) + 0.3 * np.cos(w[1, 0] * t),
                         0.5 * np.sin(w[0, 1] * t) + 0.4 * np.cos(w[1, 1] * t)])
    qd = np.column_stack([0.8 * w[0, 0] * np.cos(w[0, 0] * t) - 0.3 * w[1, 0] * np.sin(w[1, 0] * t),
                          0.5 * w[0, 1] * np.cos(w[0, 1] * t) - 0.4 * w[1, 1] * np.sin(w[1, 1] * t)])
    qdd = np.column_stack([-0.8 * w[0, 0]**2 * np.sin(w[0, 0] * t) - 0.3 * w[1, 0]**2 * np.cos(w[1, 0] * t),
                           -0.5 * w[0, 1]**2 * np.sin(w[0, 1] * t) - 0.4 * w[1, 1]**2 * np.cos(w[1, 1] * t)])
    tau = np.array([pin.rnea(ref, fresh(ref), *s) for s in zip(q, qd, qdd)])
    result = krondyn.identify(robot, run_for(robot, t, q, qd, qdd, tau), consistent=False)
    close(result.ls, result.truth, 1e-7)
    reg = krondyn.regressor(robot)
    close(reg.tau(q, qd, qdd), tau, 1e-11)


@pytest.mark.parametrize("options", [{"method": "closed-form"}, {"free": "inertial"}])
def test_compiled_variants_of_a_mimic_robot(chain_file, options):
    """The closed-form kernels (52) and runtime inertial parameters (10 per link, the followers'
    links too) are projected the same way."""
    robot = load(chain_file)
    model = krondyn.compile(robot, backend="numpy", cache=False, quiet=True, **options)
    if "free" in options:
        assert len(model.free) == 40
    ref, full = pin_model(chain_file, mimic=True), pin_model(chain_file, mimic=False)
    G, b = GB(robot)
    for q, qd, qdd in states(2, 2):
        close(model.tau(q, qd, qdd), pin.rnea(ref, fresh(ref), q, qd, qdd))
        close(model.M(q), pin.crba(ref, fresh(ref), q))
        close(model.C(q, qd), G.T @ pin.computeCoriolisMatrix(full, fresh(full), G @ q + b, G @ qd) @ G)


def test_panda_with_fingers_round_trips_through_a_robot_file_and_urdf(tmp_path, capsys):
    """URDF → robot file → URDF keeps the mimic finger (a tree whose coordinates are fewer than
    its links), and ``krondyn info`` draws the robot file's tree with the follower's law."""
    from krondyn.cli import main
    from krondyn.io.convert import robot_to_urdf, robot_to_yaml
    robot = load(_panda(), tree=True)
    yml = tmp_path / "panda.yaml"
    yml.write_text(robot_to_yaml(robot))
    back_yaml = load(yml)
    urdf = tmp_path / "back.urdf"
    urdf.write_text(robot_to_urdf(back_yaml))
    back = load(urdf)
    assert back.n == 8 and len(back.links) == 9 and back.links[8].mimic == robot.links[8].mimic
    assert back.parents == robot.parents
    q = np.concatenate([np.linspace(-0.5, 0.5, 7), [0.02]])
    for r in (back_yaml, back):
        close(_numeric(krondyn.derive(r, numeric=True).dynamics.M, q),
              _numeric(krondyn.derive(robot, numeric=True).dynamics.M, q), 1e-12)
    assert main(["info", str(yml)]) == 0
    out = capsys.readouterr().out
    assert "q8 (mimics panda_leftfinger)" in out


def test_a_jax_state_of_the_wrong_shape_is_a_state_error(chain_file):
    """On a mimic model a JAX array goes through the same state check as on any model."""
    import jax
    import jax.numpy as jnp
    jax.config.update("jax_enable_x64", True)
    model = krondyn.compile(load(chain_file), "jax", quiet=True, cache=False)
    for fn, args in (("jacobian", (jnp.zeros(4),)), ("fk", (jnp.zeros((2, 3)),)), ("com", (jnp.zeros(1),)),
                     ("jacobian_dot_qd", (jnp.zeros(2), jnp.zeros(3)))):
        with pytest.raises(krondyn.StateError, match=rf"{fn}: q?d?: expected shape \(2,\) or \(N, 2\)"):
            getattr(model, fn)(*args)
