"""Kinematic trees: the description (``Link.parent``), URDF trees, robot-file ``parent:``, and
the symbolic closed form on trees (paper eqs 10–26, (28) summed over the tree, (45), (52)).

The reference is Pinocchio built from the same URDF file (``pin.buildModelFromUrdf``, gravity
set to krondyn's): its joint order, parents, crba, computeCoriolisMatrix,
computeGeneralizedGravity, rnea and frame placements / Jacobians. krondyn's symbolic matrices
are evaluated with a SymEngine Lambdify of the matrices themselves (no codegen, no text eval).
The random trees (seeded) have 3–6 moving joints with random branching, revolute, continuous and
prismatic joints on random unit axes, fixed joints whose links are merged, random inertias with
rotated inertial frames, and joint names in random order (so that Pinocchio's order — the joints
below a link by name — differs from the file's).
"""
from __future__ import annotations

import re
import string
import warnings

import numpy as np
import pytest
import symengine as se
import yaml

import krondyn
from krondyn.errors import KrondynError, RobotFileError
from krondyn.io.convert import robot_to_urdf, robot_to_yaml
from krondyn.io.robotfile import robot_from_mapping
from krondyn.io.urdf import STANDARD_GRAVITY, robot_from_urdf_string
from krondyn.robot import IDENTITY, Inertial, JointType, Link, Robot, TreeError
from engines import assert_close, random_states
from test_urdf import compare_with_pinocchio, example_robot_data, pin_config, pinocchio_model

import pinocchio as pin  # a test dependency (pyproject [test]): never skipped


# ---------------------------------------------------------------------------
# random trees written as URDF

def _rpy_matrix(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return Rz @ Ry @ Rx


def _f(x) -> str:
    return repr(float(x))


def random_tree_urdf(seed: int) -> tuple[str, int]:
    """A random tree as URDF text and its number of moving joints."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 7))
    # bodies 1..n hang from an earlier body (0: the base); some joints get a fixed link in between
    parents = [int(rng.integers(0, i + 1)) for i in range(n)]
    if parents == list(range(n)):                             # a chain: make the last joint branch
        parents[-1] = int(rng.integers(0, n - 1))
    names = ["".join(rng.choice(list(string.ascii_lowercase), 6)) for _ in range(n)]
    kinds = rng.choice(["revolute", "continuous", "prismatic"], n, p=[0.45, 0.2, 0.35])
    links, joints = ['  <link name="base"/>'], []

    def inertial():
        m = rng.uniform(0.3, 2.0)
        a, b = rng.uniform(0.005, 0.03, 2)
        c = rng.uniform(abs(a - b) + 1e-3, a + b)          # principal moments: triangle inequality
        xyz, rpy = rng.uniform(-0.1, 0.1, 3), rng.uniform(-np.pi, np.pi, 3)
        R = _rpy_matrix(rng.uniform(-np.pi, np.pi, 3))
        I = R @ np.diag([a, b, c]) @ R.T                      # off-diagonal entries in the inertial frame
        return (f'<inertial><origin xyz="{" ".join(map(_f, xyz))}" rpy="{" ".join(map(_f, rpy))}"/>'
                f'<mass value="{_f(m)}"/><inertia ixx="{_f(I[0, 0])}" iyy="{_f(I[1, 1])}" izz="{_f(I[2, 2])}" '
                f'ixy="{_f(I[0, 1])}" ixz="{_f(I[0, 2])}" iyz="{_f(I[1, 2])}"/></inertial>')

    body_link = {0: "base"}
    for i in range(n):
        parent = body_link[parents[i]]
        if rng.uniform() < 0.3:                               # a fixed link between
            mid = f"{names[i]}_mount"
            links.append(f'  <link name="{mid}">{inertial()}</link>')
            joints.append(f'  <joint name="{names[i]}_fix" type="fixed"><parent link="{parent}"/>'
                          f'<child link="{mid}"/><origin xyz="{" ".join(map(_f, rng.uniform(-0.2, 0.2, 3)))}" '
                          f'rpy="{" ".join(map(_f, rng.uniform(-1, 1, 3)))}"/></joint>')
            parent = mid
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        if rng.uniform() < 0.4:
            axis = np.eye(3)[rng.integers(3)] * rng.choice([-1, 1])
        limit = ('<limit lower="-2" upper="2" effort="10" velocity="3"/>' if kinds[i] != "continuous" else "")
        joints.append(f'  <joint name="{names[i]}" type="{kinds[i]}"><parent link="{parent}"/>'
                      f'<child link="L{names[i]}"/><origin xyz="{" ".join(map(_f, rng.uniform(-0.3, 0.3, 3)))}" '
                      f'rpy="{" ".join(map(_f, rng.uniform(-np.pi, np.pi, 3)))}"/>'
                      f'<axis xyz="{" ".join(map(_f, axis))}"/>{limit}</joint>')
        links.append(f'  <link name="L{names[i]}">{inertial()}</link>')
        body_link[i + 1] = f"L{names[i]}"
    order = rng.permutation(len(joints))                       # the file's order is not the reading order
    body = links + [joints[k] for k in order]
    return f'<robot name="tree{seed}">\n' + "\n".join(body) + "\n</robot>\n", n


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def pinocchio_order(model):
    """Pinocchio's joints as (child link name, parent index or None), joint 1 first."""
    out = []
    for j in range(1, model.njoints):
        frame = next(f for f in model.frames if f.parentJoint == j and f.type == pin.FrameType.BODY)
        p = model.parents[j]
        out.append((frame.name, None if p == 0 else p - 1))
    return out


def sibling_pairs(robot):
    return [(j, k) for j in range(robot.n) for k in range(robot.n)
            if j not in robot.support(k) and k not in robot.support(j)]


SEEDS = list(range(6))


@pytest.mark.parametrize("seed", SEEDS)
def test_random_tree_matches_pinocchio(tmp_path, seed):
    text, n = random_tree_urdf(seed)
    path = _write(tmp_path, f"tree{seed}.urdf", text)
    robot = krondyn.load(path, tree=True)
    model = pinocchio_model(path)
    assert robot.n == n == model.nv and not robot.is_chain
    # the coordinates are Pinocchio's: same joint order, same parents, no permutation
    assert [(link.name, p) for link, p in zip(robot.links, robot.parents)] == pinocchio_order(model)
    # M, C, C qd, g, tau to 1e-10 relative at 8 random states
    compare_with_pinocchio(robot, model, states=8, seed=seed)


@pytest.mark.parametrize("seed", SEEDS)
def test_random_tree_skew_zero_blocks_and_frames(tmp_path, seed):
    text, _ = random_tree_urdf(seed)
    path = _write(tmp_path, f"tree{seed}.urdf", text)
    robot = krondyn.load(path, tree=True)
    model = krondyn.derive(robot, numeric=True)
    dyn, kin = model.dynamics, model.kinematics
    n = robot.n
    # the sibling blocks of M and C are the exact zero, as are the Jacobian columns outside κ(i)
    pairs = sibling_pairs(robot)
    for j, k in pairs:
        assert dyn.M[j, k] == 0 and isinstance(dyn.M[j, k], se.Integer), (j, k, dyn.M[j, k])
        assert dyn.C[j, k] == 0 and isinstance(dyn.C[j, k], se.Integer), (j, k)
    for i in range(n):
        for c in set(range(n)) - set(robot.support(i)):
            assert all(kin.J_T0_i[i][r, c] == 0 and kin.J_R_i[i][r, c] == 0 for r in range(3)), (i, c)
    # Mdot − 2C skew, Mdot (= U, eq. 40) against a central difference of Pinocchio's crba along qd
    pmodel = pinocchio_model(path)
    data = pmodel.createData()

    def crba(q):
        M = pin.crba(pmodel, data, pin_config(pmodel, q))
        return np.triu(M) + np.triu(M, 1).T

    args = list(robot.q) + list(robot.qd)
    f = se.Lambdify(args, [e for m in (dyn.U, dyn.C) for e in m], cse=True, backend="lambda")
    for q, qd, _ in random_states(n, 5, seed=seed):
        out = np.asarray(f(np.concatenate([q, qd]))).reshape(2, n, n)
        Mdot, C = out
        S = Mdot - 2 * C
        assert_close(S + S.T, np.zeros((n, n)), what="Mdot - 2C skew", floor=float(np.abs(Mdot).max()))
        h = 1e-6
        fd = (crba(q + h * qd) - crba(q - h * qd)) / (2 * h)
        assert_close(Mdot, fd, rtol=1e-7, what="Mdot vs central difference of crba",
                     floor=float(np.abs(crba(q)).max()) * float(np.abs(qd).max()))
    # frames of every leaf: T_0_i and the 6 × n Jacobian [linear; angular] at the frame origin
    leaves = [i for i in range(n) if not robot.children(i)]
    ev_T = se.Lambdify(list(robot.q), [e for i in leaves for e in kin.T_0_i[i]], cse=True, backend="lambda")
    jac = {i: model.jacobian(i + 1).as_sympy() for i in leaves}
    import sympy as sp
    ev_J = sp.lambdify([sp.Symbol(str(s)) for s in robot.q], [jac[i] for i in leaves], "numpy")
    for q, _, _ in random_states(n, 3, seed=seed + 100):
        qp = pin_config(pmodel, q)
        pin.framesForwardKinematics(pmodel, data, qp)
        Ts = np.asarray(ev_T(q)).reshape(len(leaves), 4, 4)
        Js = ev_J(*q)
        for T, J, i in zip(Ts, Js, leaves):
            fid = pmodel.getFrameId(robot.links[i].name)
            assert_close(T, data.oMf[fid].homogeneous, what=f"T_0_{i + 1}")
            ref = pin.computeFrameJacobian(pmodel, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)
            assert_close(np.asarray(J, dtype=float), ref, what=f"jacobian of link {i + 1}")


def test_definition_method_agrees_on_a_tree(tmp_path):
    """eq. 10 evaluated literally (R^T Rdot over the support) gives the recursion's omega."""
    text, n = random_tree_urdf(2)
    robot = krondyn.load(_write(tmp_path, "t.urdf", text), tree=True)
    from krondyn.robot import substitute
    work = substitute(robot)
    a = krondyn.kinematics(work)
    b = krondyn.kinematics(work, method="definition")
    f = se.Lambdify(list(robot.q) + list(robot.qd), [e for w in (*a.omega_i, *b.omega_i) for e in w],
                    backend="lambda")
    for q, qd, _ in random_states(n, 3, seed=1):
        out = np.asarray(f(np.concatenate([q, qd]))).reshape(2, n, 3)
        assert_close(out[1], out[0], what="omega by definition")


# ---------------------------------------------------------------------------
# a real tree

@pytest.mark.slow
def test_panda_with_both_fingers_as_independent_joints(tmp_path):
    """example-robot-data's Panda with its <mimic> removed: 7 arm joints and two finger joints
    branching from the hand (Pinocchio's model of the same file, mimic=False, nv = 9)."""
    text = example_robot_data("panda_description/urdf/panda.urdf").read_text()
    text, count = re.subn(r"<mimic[^>]*/>", "", text)
    assert count == 1
    path = _write(tmp_path, "panda_fingers.urdf", text)
    robot = krondyn.load(path, tree=True)
    model = pinocchio_model(path)
    assert robot.n == model.nv == 9
    assert robot.parents == (None, 0, 1, 2, 3, 4, 5, 6, 6)
    assert [(link.name, p) for link, p in zip(robot.links, robot.parents)] == pinocchio_order(model)
    compare_with_pinocchio(robot, model, states=4)
    dyn = krondyn.derive(robot, numeric=True).dynamics
    assert dyn.M[7, 8] == 0 and dyn.M[8, 7] == 0          # the two fingers do not couple


@pytest.mark.parametrize("rel", ["allegro_hand_description/urdf/allegro_right_hand.urdf",
                                 "solo_description/robots/solo12.urdf",
                                 "talos_data/robots/talos_reduced.urdf"])
def test_real_trees_load_in_pinocchio_order(rel):
    path = example_robot_data(rel)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load(path, tree=True, massless_ok=True)
    model = pin.buildModelFromUrdf(str(path))
    assert robot.n == model.nv and not robot.is_chain
    assert [(link.name, p) for link, p in zip(robot.links, robot.parents)] == pinocchio_order(model)


def test_tree_with_a_mimic_joint_has_the_independent_coordinates():
    """The Panda's second finger mimics the first: 8 coordinates as Pinocchio's mimic=True
    (the model itself: tests/test_mimic.py)."""
    path = example_robot_data("panda_description/urdf/panda.urdf")
    robot = krondyn.load(path, tree=True)
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    assert robot.n == model.nv == 8 and len(robot.links) == 9
    assert robot.links[8].mimic is not None and robot.links[8].mimic.leader == 7


# ---------------------------------------------------------------------------
# refusals

FOUR_BAR = """<robot name="fourbar">
  <link name="ground"/>
  <link name="crank"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="rocker"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="coupler"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j_crank" type="revolute"><parent link="ground"/><child link="crank"/><axis xyz="0 0 1"/></joint>
  <joint name="j_rocker" type="revolute"><parent link="ground"/><child link="rocker"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="j_c1" type="revolute"><parent link="crank"/><child link="coupler"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="j_c2" type="revolute"><parent link="rocker"/><child link="coupler"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/></joint>
</robot>"""


@pytest.mark.parametrize("tree", [False, True])
def test_four_bar_loop_is_refused_naming_the_loop(tree):
    with pytest.raises(RobotFileError) as info:
        robot_from_urdf_string(FOUR_BAR, source="fourbar.urdf", tree=tree)
    text = str(info.value)
    assert "\n" not in text
    assert text == ("fourbar.urdf: link 'coupler': is the child of two joints, 'j_c1' and 'j_c2' (a closed loop: "
                    "'coupler' <-j_c1- 'crank' <- 'ground' -> 'rocker' -j_c2-> 'coupler'; "
                    "krondyn handles open trees only)")


def test_cli_four_bar_exit_2_one_line(tmp_path, capsys):
    from krondyn.cli import main
    path = _write(tmp_path, "fourbar.urdf", FOUR_BAR)
    assert main(["derive", str(path), "--tree"]) == 2
    err = capsys.readouterr().err
    assert "a closed loop: 'coupler' <-j_c1- 'crank'" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_tree_option_conflicts():
    text, _ = random_tree_urdf(0)
    with pytest.raises(RobotFileError, match=r"--tip: a tip link cuts out one chain"):
        robot_from_urdf_string(text, tree=True, tip="base")
    with pytest.raises(RobotFileError, match=r"--tree: only URDF files take --tree"):
        krondyn.load("planar2r", tree=True)


def _link(name, parent=krondyn.robot.PREVIOUS):
    z = se.Integer(0)
    return Link(name=name, joint=JointType.REVOLUTE, origin=IDENTITY, axis=(z, z, se.Integer(1)), tip=IDENTITY,
                inertial=Inertial(se.Integer(1), (z, z, z), (se.Integer(1),) * 3 + (z,) * 3), parent=parent)


def test_robot_parents_are_checked_and_helpers():
    g = (se.Integer(0), se.Integer(0), se.Integer(-10))
    chain = Robot("c", (_link("a"), _link("b"), _link("c")), g)
    assert chain.parents == (None, 0, 1) and chain.is_chain
    assert chain == Robot("c", (_link("a", None), _link("b", 0), _link("c", 1)), g)
    assert "parents" not in chain.canonical()                 # a chain's text (cache keys) as before trees
    tree = Robot("t", (_link("a"), _link("b", 0), _link("c", 0), _link("d", None)), g)
    assert not tree.is_chain and tree.children(0) == (1, 2) and tree.children(None) == (0, 3)
    assert tree.ancestors(2) == (0,) and tree.support(2) == (0, 2) and tree.support(3) == (3,)
    assert "parents=[None, 0, 0, None]" in tree.canonical()
    for bad in (1, 5, -1, 0.0, True):
        with pytest.raises(TreeError, match=r"links\[2\] \(b\): parent must be the index of an earlier link"):
            Robot("t", (_link("a"), _link("b", bad)), g, source="x.yaml")
    with pytest.raises(TreeError, match=r"links\[1\] \(a\): the first link's parent must be None"):
        Robot("t", (_link("a", 0),), g)


def test_compile_and_eval_on_a_tree(tmp_path, capsys):
    """A tree compiles (tests/test_trees_compiled.py checks every quantity): krondyn.load reads the
    whole tree by default (tree=True gives the same robot), and eval prints Pinocchio's M."""
    import json
    text, n = random_tree_urdf(1)
    path = _write(tmp_path, "t.urdf", text)
    robot = krondyn.load(path)
    assert robot == krondyn.load(path, tree=True) and not robot.is_chain
    model = pinocchio_model(path)
    q = np.linspace(-0.3, 0.6, n)
    M = pin.crba(model, model.createData(), pin_config(model, q))
    assert_close(krondyn.compile(robot, "numpy", quiet=True, cache_dir=tmp_path).M(q), np.triu(M) + np.triu(M, 1).T,
                 what="compiled M of a tree")
    from krondyn.cli import main
    for extra in ([], ["--tree"]):
        assert main(["eval", str(path), *extra, "--backend", "numpy", "--q", ",".join(repr(float(x)) for x in q), "--format", "json",
                     "--quiet"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert_close(np.array(out["M"]), np.triu(M) + np.triu(M, 1).T, what="eval M of a tree")


def test_cli_derive_tree_json(tmp_path, capsys):
    import json
    text, n = random_tree_urdf(0)
    path = _write(tmp_path, "t.urdf", text)
    from krondyn.cli import main
    assert main(["derive", str(path), "--tree", "--numeric", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    robot = krondyn.load(path, tree=True)
    M = data["M"]
    assert len(M) == n
    for j, k in sibling_pairs(robot):
        assert M[j][k] == "0"


# ---------------------------------------------------------------------------
# robot files: parent:, and the round trip through convert

TREE_YAML = """
name: ytree
gravity: [0, 0, -g]
parameters: {g: 9.81, m: 1.5}
links:
  - name: torso
    joint: revolute
    origin: {xyz: [0, 0, 0.2], rpy: [0, 0, 0]}
    axis: [0, 0, 1]
    mass: m
    com: [0, 0, 0.1]
    inertia: [0.02, 0.03, 0.025, 0.001, 0, 0.002]
  - name: left
    joint: revolute
    origin: {xyz: [0, 0.4, 0.3], rpy: [0.3, 0, 0]}
    axis: [0, 1, 0]
    mass: 1
    com: [0.1, 0, 0]
    inertia: [0.01, 0.012, 0.011]
  - name: left2
    joint: prismatic
    origin: {xyz: [0.2, 0, 0], rpy: [0, 0.2, 0]}
    axis: [1, 0, 0]
    mass: 0.5
    com: [0.05, 0, 0]
    inertia: [0.002, 0.003, 0.003]
  - name: right
    parent: torso
    joint: revolute
    origin: {xyz: [0, -0.4, 0.3], rpy: [-0.3, 0, 0]}
    axis: [0, 1, 0]
    mass: 1
    com: [0.1, 0, 0]
    inertia: [0.01, 0.012, 0.011]
  - name: tail
    parent: null
    joint: revolute
    origin: {xyz: [0.5, 0, 0], rpy: [0, 0, 0]}
    axis: [1, 0, 0]
    mass: 0.7
    com: [0, 0.1, 0]
    inertia: [0.004, 0.003, 0.003]
"""


def test_robot_file_parent_round_trip_through_convert(tmp_path):
    path = _write(tmp_path, "ytree.yaml", TREE_YAML)
    robot = krondyn.load(path)
    assert robot.parents == (None, 0, 1, 0, None)
    # YAML: parent: only where it is not the previous link, and the same description back
    text = robot_to_yaml(robot)
    data = yaml.safe_load(text)
    assert [item.get("parent", "-") for item in data["links"]] == ["-", "-", "-", "torso", None]
    again = robot_from_mapping(data, source=robot.source)
    assert again.parents == robot.parents
    assert [(a.name, a.joint, a.axis, a.inertial) for a in again.links] == \
           [(b.name, b.joint, b.axis, b.inertial) for b in robot.links]
    for a, b in zip(again.links, robot.links):
        np.testing.assert_allclose(_numbers(a.origin, robot), _numbers(b.origin, robot), rtol=0, atol=4e-16)
    assert robot_to_yaml(again) == text                      # a fixed point
    # URDF: the same tree read back with tree=True, and Pinocchio agrees with the original
    urdf = _write(tmp_path, "ytree.urdf", robot_to_urdf(robot))
    back = krondyn.load(urdf, tree=True)
    assert back.parents == robot.parents and [k.name for k in back.links] == [k.name for k in robot.links]
    model = pinocchio_model(urdf)
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    assert [(link.name, p) for link, p in zip(back.links, back.parents)] == pinocchio_order(model)
    compare_with_pinocchio(robot, model, states=5)
    # robot file -> URDF -> robot file keeps the tree
    assert [item.get("parent", "-") for item in yaml.safe_load(robot_to_yaml(back))["links"]] == \
           ["-", "-", "-", "torso", None]


def _numbers(t, robot):
    vals = {se.Symbol(k): v for k, v in robot.parameters}
    return np.array([[float(e.subs(vals)) for e in row] for row in t])


def test_robot_file_parent_errors(tmp_path):
    base = yaml.safe_load(TREE_YAML)
    cases = [("nosuch", r"links\[4\]\.parent: no link named 'nosuch'"),
             ("tail", r"links\[4\]\.parent: link 'tail' comes at or after this link"),
             ("right", r"links\[4\]\.parent: link 'right' comes at or after this link"),
             (3, r"links\[4\]\.parent: expected the name of an earlier link or null")]
    for value, message in cases:
        data = yaml.safe_load(TREE_YAML)
        data["links"][3]["parent"] = value
        with pytest.raises(RobotFileError, match=message):
            robot_from_mapping(data, source="y.yaml")
    assert base["links"][3]["parent"] == "torso"


def test_urdf_of_a_tree_not_depth_first_is_refused():
    data = yaml.safe_load(TREE_YAML)
    data["links"][1]["parent"] = None            # left on the base, left2 on torso: torso's subtree
    data["links"][2]["parent"] = "torso"         # (left2, right) does not follow torso directly
    robot = robot_from_mapping(data, source="y.yaml")
    assert robot.parents == (None, None, 0, 0, None)
    with pytest.raises(RobotFileError, match=r"not in depth-first order"):
        robot_to_urdf(robot)
    # the symbolic model does not need the order
    dyn = krondyn.derive(robot, numeric=True).dynamics
    assert dyn.M[0, 1] == 0 and dyn.M[1, 2] == 0 and dyn.M[2, 3] == 0 and dyn.M[0, 2] != 0


def test_cli_convert_tree_urdf_to_yaml(tmp_path, capsys):
    from krondyn.cli import main
    text, _ = random_tree_urdf(3)
    path = _write(tmp_path, "t.urdf", text)
    out = tmp_path / "t.yaml"
    assert main(["convert", str(path), "--tree", "--to", "yaml", "-o", str(out)]) == 0
    robot = krondyn.load(out)
    assert robot.parents == krondyn.load(path, tree=True).parents


@pytest.mark.parametrize("seed", [0, 4])
def test_regressor_on_a_tree_against_rnea(tmp_path, seed):
    """τ = Y(q, q̇, q̈) θ (the symbolic regressor is built from the tree's kinematics) against
    Pinocchio's rnea."""
    text, n = random_tree_urdf(seed)
    path = _write(tmp_path, "t.urdf", text)
    robot = krondyn.load(path, tree=True)
    reg = krondyn.regressor(robot, method="symbolic")     # "compiled": tests/test_trees_compiled.py
    model = pinocchio_model(path)
    data = model.createData()
    theta = np.array(reg.theta)
    for q, qd, qdd in random_states(n, 4, seed=seed):
        tau = pin.rnea(model, data, pin_config(model, q), qd, qdd)
        assert_close(reg.Y(q, qd, qdd) @ theta, tau, what="Y theta")


def test_numeric_plants_on_a_tree(tmp_path, capsys):
    """The Pinocchio plant builds the tree from krondyn's description (and agrees with Pinocchio's
    own URDF parser); so does the MuJoCo plant (agreeing with the Pinocchio plant); ``krondyn check --tree`` checks against Pinocchio."""
    text, n = random_tree_urdf(0)
    path = _write(tmp_path, "t.urdf", text)
    robot = krondyn.load(path, tree=True)
    from krondyn.validate import mujoco_plant, pinocchio_plant
    plant = pinocchio_plant(robot)
    ref = pinocchio_model(path)
    data = ref.createData()
    for q, qd, qdd in random_states(n, 3, seed=5):
        qp = pin_config(ref, q)
        assert_close(plant.tau(q, qd, qdd), pin.rnea(ref, data, qp, qd, qdd), what="plant tau")
        assert_close(plant.M(q), np.triu(pin.crba(ref, data, qp)) + np.triu(pin.crba(ref, data, qp), 1).T,
                     what="plant M")
    # the MuJoCo plant nests the tree's bodies (MuJoCo's own joint order is Pinocchio's here)
    mj = mujoco_plant(robot)
    for q, qd, qdd in random_states(n, 3, seed=6):
        tau = plant.tau(q, qd, qdd)
        assert_close(mj.M(q), plant.M(q), what="MuJoCo M")
        assert_close(mj.qdd(q, qd, tau), qdd, what="MuJoCo qdd")
        assert_close(mj.tau(q, qd, qdd), tau, what="MuJoCo tau")
    from krondyn.cli import main
    assert main(["check", str(path), "--tree", "--states", "5"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"agreement with Pinocchio \(M, C qd, g\): [0-9.e+-]+ \(ok\)", out), out


@pytest.mark.parametrize("which", ["ur5", "testarm"])
def test_tree_reading_of_a_chain_file_is_the_chain(which):
    from test_urdf import DATA
    path = (example_robot_data("ur_description/urdf/ur5_robot.urdf") if which == "ur5"
            else DATA / "testarm.urdf")
    chain = krondyn.load(path)
    tree = krondyn.load(path, tree=True)
    assert tree.is_chain and tree == chain and tree.canonical() == chain.canonical()


SMALL_TREE = """
name: vee
gravity: [0, 0, -g]
parameters: {g: 9.81}
convention: standard
links:
  - {name: hub, joint: revolute, d: 0, a: l1, mass: m1, com: [c1 - l1, 0, 0], inertia: [0, 0, I1]}
  - {name: left, joint: revolute, a: l2, mass: m2, com: [c2 - l2, 0, 0], inertia: [0, 0, I2]}
  - {name: right, parent: hub, joint: revolute, a: l3, mass: m3, com: [c3 - l3, 0, 0], inertia: [0, 0, I3]}
"""


def test_cli_derive_simplify_on_a_symbolic_tree(tmp_path, capsys):
    """A planar V (a hub with two one-link branches), symbolic: --simplify gives the textbook
    entries; M[2,3] (between the two branches) is 0 without simplification."""
    path = _write(tmp_path, "vee.yaml", SMALL_TREE)
    robot = krondyn.load(path)
    dyn = krondyn.derive(robot).dynamics
    assert dyn.M[1, 2] == 0 and isinstance(dyn.M[1, 2], se.Integer)
    import sympy as sp
    q2, l1, c2, m2, I2 = sp.symbols("q2 l1 c2 m2 I2")
    # M[1,2] of a planar two-link chain (hub + left): I2 + m2 (c2² + l1 c2 cos q2)
    assert sp.simplify(sp.sympify(str(dyn.M[0, 1])) - (I2 + m2 * (c2**2 + l1 * c2 * sp.cos(q2)))) == 0
    from krondyn.cli import main
    assert main(["derive", str(path), "--simplify"]) == 0
    out = capsys.readouterr().out
    assert "M[2,3] = 0" in out
