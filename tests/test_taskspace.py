"""Forward kinematics, Jacobians and J̇q̇ of compiled models (krondyn.codegen.taskspace)
against Pinocchio: framesForwardKinematics, computeFrameJacobian(LOCAL_WORLD_ALIGNED)
and getFrameClassicalAcceleration (q̈ = 0), on the built-ins (Pinocchio model built by
krondyn.validate.pinocchio from the same numbers, with a frame per link and the tool)
and on example-robot-data's UR5 and Panda URDFs (Pinocchio's own URDF parser), to 1e-12
relative; the tool key of robot files and URDF tips; batches; bad arguments."""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import krondyn
from krondyn.io.robotfile import robot_from_mapping
from krondyn.robot import substitute
from engines import assert_close, random_states
from test_urdf import example_robot_data, pin_config, pinocchio_model

import pinocchio as pin  # a test dependency (pyproject [test]): never skipped

BUILTINS = ["planar2r", "paper-3link", "puma560", "stanford", "panda"]
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def load(name, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return krondyn.load(name, **kw)


def numbers(T):
    return np.array([[float(x) for x in row] for row in T])


def pinocchio_with_frames(robot):
    """Pinocchio's model of *robot* (krondyn.validate.pinocchio) with an operational frame
    at every link frame i (joint frame · tip_i) and one at the tool (· tool)."""
    from krondyn.validate.pinocchio import build_model
    from krondyn.chain import chain_numbers
    chain = chain_numbers(robot)
    model = build_model(chain)
    frames = []
    for i, link in enumerate(chain.links):
        jid = i + 1
        tip = link.tip
        frames.append(model.addFrame(pin.Frame(f"link{i + 1}", jid, 0, pin.SE3(tip[:3, :3].copy(), tip[:3, 3].copy()),
                                               pin.FrameType.OP_FRAME)))
    T = chain.links[-1].tip @ numbers(substitute(robot).tool)
    frames.append(model.addFrame(pin.Frame("tool", robot.n, 0, pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()),
                                           pin.FrameType.OP_FRAME)))
    return model, frames


def check_against(model, frames, fast, q_of, states, rtol=1e-12):
    """fk, jacobian, jacobian_dot_qd of *fast* against Pinocchio's frames (frames[i] is
    link i + 1, frames[-1] the tool); q_of maps joint angles to Pinocchio's configuration."""
    data = model.createData()
    n = fast.n
    links = list(range(1, n + 1)) + ["tool"]
    for q, qd, _ in states:
        qp = q_of(q)
        pin.framesForwardKinematics(model, data, qp)
        T = fast.fk(q)
        scale = max(1.0, float(np.abs(T[:, :3, 3]).max()))
        for link, fid in zip(links, frames):
            ref = data.oMf[fid].homogeneous
            ours = fast.fk(q, link=link)
            assert_close(ours, ref, rtol=rtol, what=f"fk link {link}", floor=scale)
            if link != "tool":
                assert np.array_equal(T[link - 1], ours)
            J_ref = pin.computeFrameJacobian(model, data, qp, fid, LWA)
            assert_close(fast.jacobian(q, link=link), J_ref, rtol=rtol, what=f"jacobian {link}", floor=scale)
        pin.forwardKinematics(model, data, qp, qd, np.zeros(n))
        pin.updateFramePlacements(model, data)
        vmax = max(1.0, float(np.abs(qd).max()))
        for link, fid in zip(links, frames):
            a_ref = pin.getFrameClassicalAcceleration(model, data, fid, LWA).vector
            assert_close(fast.jacobian_dot_qd(q, qd, link=link), a_ref, rtol=rtol, what=f"Jdot qd {link}",
                         floor=scale * vmax ** 2)


@pytest.mark.parametrize("backend", ["c", "numpy"])
@pytest.mark.parametrize("name", BUILTINS)
def test_builtins_match_pinocchio_frames(name, backend):
    robot = load(name)
    fast = krondyn.compile(robot, backend=backend, quiet=True)
    model, frames = pinocchio_with_frames(robot)
    check_against(model, frames, fast, lambda q: q, random_states(robot.n, 6, seed=11))


def test_tool_key_of_a_robot_file_moves_the_tool_frame():
    data = dict(name="tooled", convention="standard", gravity=[0, 0, -9.81],
                tool={"xyz": [0.05, -0.02, 0.12], "rpy": [0.3, -0.2, 0.9]},
                links=[dict(joint="revolute", a=0.5, alpha="pi/2", mass=2.0, com=[-0.2, 0, 0], inertia=[0.1, 0.2, 0.2]),
                       dict(joint="prismatic", theta=0.3, a=0.1, mass=1.0, com=[0, 0, -0.1], inertia=[0.1, 0.1, 0.05]),
                       dict(joint="revolute", d=0.2, a=0.3, alpha=-0.4, mass=1.5, com=[-0.1, 0.02, 0],
                            inertia=[0.02, 0.03, 0.04, 0.001, -0.002, 0.003])])
    robot = robot_from_mapping(data)
    fast = krondyn.compile(robot, quiet=True)
    model, frames = pinocchio_with_frames(robot)
    check_against(model, frames, fast, lambda q: q, random_states(3, 6, seed=5))
    # the tool frame is frame n moved by the transform of the file
    from krondyn.symbolic.transforms import rpy_transform
    tool = numbers(rpy_transform((0.05, -0.02, 0.12), (0.3, -0.2, 0.9)))
    q = np.array([0.4, 0.1, -1.2])
    assert_close(fast.fk(q, link="tool"), fast.fk(q, link=3) @ tool, rtol=1e-14, floor=1.0)
    # and it is part of the description's identity
    plain = robot_from_mapping({k: v for k, v in data.items() if k != "tool"})
    assert plain.canonical() != robot.canonical()


@pytest.mark.parametrize("name, tip, pin_tip", [
    ("panda_description/urdf/panda.urdf", "panda_hand", "panda_hand"),
    ("panda_description/urdf/panda.urdf", "panda_hand_tcp", "panda_hand_tcp"),
    ("ur_description/urdf/ur5_robot.urdf", "tool0", "tool0"),
])
def test_urdf_frames_and_the_tip_behind_fixed_joints(name, tip, pin_tip):
    path = example_robot_data(name)
    robot = load(str(path), tip=tip)
    keep = {j for j in (f"panda_joint{i}" for i in range(1, 8))} if "panda" in name else None
    model = pinocchio_model(path, keep=keep)
    # link frame i is the child link of moving joint i (fixed joints merged)
    frames = [model.getFrameId(link.name) for link in robot.links] + [model.getFrameId(pin_tip)]
    assert frames[-1] < model.nframes
    fast = krondyn.compile(robot, quiet=True)
    check_against(model, frames, fast, lambda q: pin_config(model, q), random_states(robot.n, 6, seed=3))


def test_batches_equal_single_states_exactly():
    robot = load("puma560")
    for backend in ("c", "numpy"):
        fast = krondyn.compile(robot, backend=backend, quiet=True)
        rng = np.random.default_rng(7)
        Q, QD = rng.uniform(-2, 2, (13, 6)), rng.uniform(-2, 2, (13, 6))
        T, J, A = fast.fk(Q), fast.jacobian(Q, link=4), fast.jacobian_dot_qd(Q, QD)
        Tt = fast.fk(Q, link="tool")
        assert T.shape == (13, 6, 4, 4) and J.shape == (13, 6, 6) and A.shape == (13, 6) and Tt.shape == (13, 4, 4)
        for k in range(13):
            assert np.array_equal(T[k], fast.fk(Q[k]))
            assert np.array_equal(Tt[k], fast.fk(Q[k], link="tool"))
            assert np.array_equal(J[k], fast.jacobian(Q[k], link=4))
            assert np.array_equal(A[k], fast.jacobian_dot_qd(Q[k], QD[k]))


def test_c_and_numpy_backends_agree():
    robot = load("stanford")
    c, p = (krondyn.compile(robot, backend=b, quiet=True) for b in ("c", "numpy"))
    for q, qd, _ in random_states(6, 4, seed=2):
        assert_close(c.fk(q), p.fk(q), rtol=1e-14, floor=1.0)
        assert_close(c.jacobian(q), p.jacobian(q), rtol=1e-14, floor=1.0)
        assert_close(c.jacobian_dot_qd(q, qd), p.jacobian_dot_qd(q, qd), rtol=1e-13, floor=1.0)


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_bad_arguments_are_one_line_errors_naming_the_argument(backend):
    fast = krondyn.compile(load("planar2r"), backend=backend, quiet=True)
    q = np.zeros(2)
    cases = [(lambda: fast.fk(q, link=3), r"fk: link: 3 is out of range: expected 1\.\.2 or 'tool'"),
             (lambda: fast.fk(q, link=0), r"fk: link: 0 is out of range"),
             (lambda: fast.jacobian(q, link="hand"), r"jacobian: link: no frame 'hand'"),
             (lambda: fast.jacobian(q, link=1.0), r"jacobian: link: expected an integer 1\.\.2 or 'tool'"),
             (lambda: fast.jacobian_dot_qd(q, np.zeros(3)), r"jacobian_dot_qd: qd: expected shape"),
             (lambda: fast.fk(np.zeros(3)), r"fk: q: expected shape \(2,\) or \(N, 2\)"),
             (lambda: fast.tau_derivatives(q, q, np.zeros((4, 2))), r"tau_derivatives: qdd: expected shape"),
             (lambda: fast.qdd_derivatives(q, q, [np.nan, 0]), r"qdd_derivatives: tau: .*(not finite|non-finite)")]
    for call, pattern in cases:
        with pytest.raises(krondyn.StateError, match=pattern) as err:
            call()
        assert "\n" not in str(err.value)


def test_cli_eval_and_derive_include_task_space_and_derivatives():
    """`krondyn eval --include fk,jacobian,derivatives --tau` and `krondyn derive --include
    fk,jacobian`: the printed numbers against Pinocchio at the same state."""
    import json
    import subprocess
    import sys

    import sympy as sp
    q, qd, tau = [0.3, -0.7, 0.4], [0.5, 0.2, -0.1], [1.0, -2.0, 0.5]
    args = [sys.executable, "-m", "krondyn", "eval", "paper-3link", "--q=" + ",".join(map(str, q)),
            "--qd=" + ",".join(map(str, qd)), "--tau=" + ",".join(map(str, tau)),
            "--include", "fk,jacobian,derivatives", "--format", "json", "--quiet"]
    out = json.loads(subprocess.run(args, capture_output=True, text=True, check=True).stdout)
    assert {"fk", "jacobian", "dtau_dq", "dtau_dqd", "dqdd_dq", "dqdd_dqd"} <= set(out)
    robot = load("paper-3link")
    model, frames = pinocchio_with_frames(robot)
    data = model.createData()
    qa, qda = np.array(q), np.array(qd)
    pin.framesForwardKinematics(model, data, qa)
    for i in range(3):
        assert_close(np.array(out["fk"][i]), data.oMf[frames[i]].homogeneous, rtol=1e-12, floor=1.0)
    assert_close(np.array(out["jacobian"]), pin.computeFrameJacobian(model, data, qa, frames[-1], LWA),
                 rtol=1e-12, floor=1.0)
    pin.computeRNEADerivatives(model, data, qa, qda, np.zeros(3))
    assert_close(np.array(out["dtau_dq"]), data.dtau_dq, rtol=1e-10, floor=1.0)
    assert_close(np.array(out["dtau_dqd"]), data.dtau_dv, rtol=1e-10, floor=1.0)
    pin.computeABADerivatives(model, data, qa, qda, np.array(tau))
    assert_close(np.array(out["dqdd_dq"]), data.ddq_dq, rtol=1e-10, floor=1.0)
    # the symbolic forms
    args = [sys.executable, "-m", "krondyn", "derive", "paper-3link", "--numeric", "--include", "fk,jacobian",
            "--format", "json", "--quiet"]
    sym = json.loads(subprocess.run(args, capture_output=True, text=True, check=True).stdout)
    values = {sp.Symbol(f"q{i + 1}"): q[i] for i in range(3)}

    def num(rows):
        return np.array([[float(sp.sympify(e, locals={}).subs(values)) for e in row] for row in rows])
    assert_close(num(sym["T_0_3"]), data.oMf[frames[2]].homogeneous, rtol=1e-12, floor=1.0)
    assert_close(num(sym["J_tool"]), pin.computeFrameJacobian(model, data, qa, frames[-1], LWA), rtol=1e-12,
                 floor=1.0)


def test_convert_keeps_the_tool_frame_both_ways():
    """Robot file → YAML → robot keeps `tool`; → URDF (a fixed joint to a link
    `tool`) → robot gives the same tool frame (checked numerically with fk and, for the
    URDF, with Pinocchio's own parser)."""
    import yaml
    from krondyn.chain import chain_numbers, link_transforms
    from krondyn.io.convert import robot_to_urdf, robot_to_yaml
    from krondyn.io.urdf import robot_from_urdf_string
    data = dict(name="tooled", convention="standard", gravity=[0, 0, -9.81],
                tool={"xyz": [0.05, -0.02, 0.12], "rpy": [0.3, -0.2, 0.9]},
                links=[dict(joint="revolute", a=0.5, alpha="pi/2", mass=2.0, com=[-0.2, 0, 0], inertia=[0.1, 0.2, 0.2]),
                       dict(joint="revolute", d=0.2, a=0.3, alpha=-0.4, mass=1.5, com=[-0.1, 0.02, 0],
                            inertia=[0.02, 0.03, 0.04, 0.001, -0.002, 0.003])])
    robot = robot_from_mapping(data)
    back = robot_from_mapping(yaml.safe_load(robot_to_yaml(robot)))
    # (convert writes xyz, rpy recovered from the rotation: exact to round-off)
    assert_close(numbers(back.tool), numbers(robot.tool), rtol=1e-15, floor=1.0)
    text = robot_to_urdf(robot)
    assert 'name="tool_joint" type="fixed"' in text
    urdf = robot_from_urdf_string(text)
    model = pin.buildModelFromXML(text)
    data_ = model.createData()
    for q, _, _ in random_states(2, 4, seed=9):
        T_ours = link_transforms(chain_numbers(robot), q)[-1] @ numbers(robot.tool)
        T_back = link_transforms(chain_numbers(urdf), q)[-1] @ numbers(urdf.tool)
        assert_close(T_back, T_ours, rtol=1e-12, floor=1.0)
        pin.framesForwardKinematics(model, data_, pin_config(model, q))
        assert_close(data_.oMf[model.getFrameId("tool")].homogeneous, T_ours, rtol=1e-12, floor=1.0)
