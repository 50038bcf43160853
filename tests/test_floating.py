"""Floating bases, description level: ``Base`` on ``Robot``, ``base: floating`` in robot files,
``krondyn.load(urdf, floating=True)``, ``--floating`` on the command line, ``krondyn info``, and
the one clear error of every stage that does not take a floating base yet.

The independent source: Pinocchio 4.1 reading the same URDF with ``JointModelFreeFlyer()``
(``buildModelFromUrdf``): nq, nv, the joint order, the base body's inertia (``model.inertias[1]``),
and M, RNEA and g of a Pinocchio model built from krondyn's description alone
(``krondyn.validate.pinocchio.robot_model``) on random configurations — so the description holds
everything the floating dynamics need (base body, placements, gravity in the world frame).
"""
from __future__ import annotations

import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import krondyn
from krondyn.configuration import ConfigurationSpace
from krondyn.errors import FloatingBaseError, KrondynError, RobotFileError
from krondyn.io.robotfile import robot_from_mapping
from krondyn.io.urdf import robot_from_urdf_string
from krondyn.robot import Base, BaseType
from krondyn.validate.pinocchio import robot_model
from test_urdf import example_robot_data

ROOT = Path(__file__).resolve().parents[1]




#: (file, joints) — the legged robots and humanoids of issue 21 item 8
REAL = [("solo_description/robots/solo12.urdf", 12),
        ("anymal_c_simple_description/urdf/anymal.urdf", 12),
        ("go1_description/urdf/go1.urdf", 12),
        ("a1_description/urdf/a1.urdf", 12),
        ("hyq_description/robots/hyq_no_sensors.urdf", 12),
        ("talos_data/robots/talos_reduced.urdf", 32),
        ("talos_data/robots/talos_full_v2.urdf", 44),
        ("g1_description/urdf/g1_29dof_rev_1_0.urdf", 29),
        ("romeo_description/urdf/romeo.urdf", 55),
        ("go2_description/urdf/go2.urdf", 12)]

ARM = """<robot name="float2">
  <link name="trunk">
    <inertial><origin xyz="0.01 -0.02 0.03" rpy="0.1 0.2 0.3"/><mass value="3"/>
      <inertia ixx="0.2" iyy="0.3" izz="0.4" ixy="0.01" ixz="-0.02" iyz="0.03"/></inertial>
  </link>
  <joint name="imu_mount" type="fixed"><parent link="trunk"/><child link="imu"/>
    <origin xyz="0.1 0 0.05" rpy="0 0.3 0"/></joint>
  <link name="imu">
    <inertial><origin xyz="0 0.01 0"/><mass value="0.5"/>
      <inertia ixx="0.01" iyy="0.02" izz="0.015" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="shoulder" type="revolute"><parent link="trunk"/><child link="upper"/>
    <origin xyz="0.2 0.1 0" rpy="0.2 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="3"/></joint>
  <link name="upper">
    <inertial><origin xyz="0 0 -0.2"/><mass value="1.5"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.003" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="elbow" type="continuous"><parent link="upper"/><child link="fore"/>
    <origin xyz="0 0 -0.4"/><axis xyz="1 0 0"/></joint>
  <link name="fore">
    <inertial><origin xyz="0 0 -0.15"/><mass value="0.8"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>
"""

FLOATING_FILE = {
    "name": "hopper",
    "gravity": [0, 0, "-g"],
    "parameters": {"g": 9.81, "mb": 4.0},
    "base": {"type": "floating", "name": "body", "mass": "mb", "com": [0, 0, 0.05], "inertia": [0.1, 0.2, 0.15]},
    "links": [{"name": "thigh", "joint": "revolute", "origin": {"xyz": [0, 0.1, 0]}, "axis": [0, 1, 0],
               "mass": 1.0, "com": [0, 0, -0.2], "inertia": [0.01, 0.01, 0.001]},
              {"name": "shin", "joint": "prismatic", "origin": {"xyz": [0, 0, -0.4]}, "axis": [0, 0, 1],
               "mass": 0.5, "com": [0, 0, -0.1], "inertia": [0.004, 0.004, 0.0005],
               "limits": {"position": [-0.1, 0.1]}}],
}


def pinocchio_urdf_model(path_or_text, *, text=False, g=9.80665):
    model = (pin.buildModelFromXML(path_or_text, pin.JointModelFreeFlyer()) if text
             else pin.buildModelFromUrdf(str(path_or_text), pin.JointModelFreeFlyer()))
    model.gravity.linear = np.array([0.0, 0.0, -g])
    return model


def body_names(model):
    """The child link of each joint after the free-flyer (Pinocchio's BODY frames)."""
    out = []
    for j in range(2, model.njoints):
        out.append(next(f.name for f in model.frames if f.parentJoint == j and f.type == pin.FrameType.BODY))
    return out


def compare_dynamics(robot, reference, states=3, seed=0, rtol=1e-10):
    """M, RNEA and g of robot_model(robot) against *reference* on random configurations."""
    ours = robot_model(robot)
    d, dr = ours.createData(), reference.createData()
    space = ConfigurationSpace.of(robot)
    rng = np.random.default_rng(seed)
    qs = space.random_configuration(rng, states, position_box=(-2.0, 2.0))
    for q in qs:
        v, a = rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)
        M, Mr = pin.crba(ours, d, q), pin.crba(reference, dr, q)
        scale = np.abs(Mr).max()
        np.testing.assert_allclose(M, Mr, rtol=0, atol=rtol * scale)
        tau, taur = pin.rnea(ours, d, q, v, a), pin.rnea(reference, dr, q, v, a)
        np.testing.assert_allclose(tau, taur, rtol=0, atol=rtol * np.abs(taur).max())
        g, gr = (pin.computeGeneralizedGravity(m, x, q) for m, x in ((ours, d), (reference, dr)))
        np.testing.assert_allclose(g, gr, rtol=0, atol=rtol * np.abs(gr).max())


# --- the description ---------------------------------------------------------------------------

def test_fixed_is_the_default_and_unchanged():
    robot = krondyn.load("planar2r")
    assert robot.base == Base() and not robot.floating
    assert (robot.nq, robot.nv) == (2, 2)
    assert "base=" not in robot.canonical()             # cache keys of fixed robots do not move


def test_robot_file_floating_base():
    robot = robot_from_mapping(FLOATING_FILE, source="hopper.yaml")
    assert robot.floating and robot.base.type is BaseType.FLOATING and robot.base.name == "body"
    assert (robot.n, robot.nq, robot.nv) == (2, 9, 8)
    assert float(robot.base.inertial.mass.subs({__import__("symengine").Symbol("mb"): 4.0})) == 4.0
    assert "floating base" in repr(robot)
    assert "base.mass" in robot.where_used("mb")
    changed = robot.with_parameters(mb=5.0)
    assert changed.canonical() != robot.canonical()
    # a Pinocchio free-flyer model built by hand from the same numbers
    ref = pin.Model()
    root = ref.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    ref.appendBodyToJoint(root, pin.Inertia(4.0, np.array([0, 0, 0.05]), np.diag([0.1, 0.2, 0.15])), pin.SE3.Identity())
    j1 = ref.addJoint(root, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0, 0.1, 0])), "thigh")
    ref.appendBodyToJoint(j1, pin.Inertia(1.0, np.array([0, 0, -0.2]), np.diag([0.01, 0.01, 0.001])), pin.SE3.Identity())
    j2 = ref.addJoint(j1, pin.JointModelPZ(), pin.SE3(np.eye(3), np.array([0, 0, -0.4])), "shin")
    ref.appendBodyToJoint(j2, pin.Inertia(0.5, np.array([0, 0, -0.1]), np.diag([0.004, 0.004, 0.0005])), pin.SE3.Identity())
    ref.gravity.linear = np.array([0, 0, -9.81])
    compare_dynamics(robot, ref, states=5)
    # the YAML round trip keeps the base
    from krondyn.io.convert import robot_to_yaml
    import yaml
    back = robot_from_mapping(yaml.safe_load(robot_to_yaml(robot)), source="hopper.yaml")
    assert back.base == robot.base


@pytest.mark.filterwarnings("ignore::krondyn.errors.ParameterWarning")
@pytest.mark.parametrize("base, field, message", [
    ("wobbly", "base", "unknown base type 'wobbly' (fixed, floating)"),
    ({"type": "fixed", "mass": 1}, "base", "a fixed base takes no mass"),
    ({"type": "floating", "com": [0, 0, 0]}, "base.mass", "missing"),
    ({"type": "floating", "mass": -1}, "base.mass", "negative mass"),
    ({"type": "floating", "mass": 1, "inertia": [1, 1, 1, 0, 0, 5]}, "base.inertia", "negative eigenvalue"),
    ({"type": "floating", "colour": "red"}, "base.colour", "unknown key"),
    ([1, 2], "base", "expected fixed, floating or a mapping"),
])
def test_robot_file_bad_base(base, field, message):
    data = dict(FLOATING_FILE, base=base)
    with pytest.raises(RobotFileError) as info:
        robot_from_mapping(data, source="hopper.yaml")
    assert info.value.field == field and message in info.value.message
    assert "\n" not in str(info.value)


def test_urdf_floating_base_body_and_joints():
    """The root link and the link fixed to it form the base body, exactly as Pinocchio merges them."""
    robot = robot_from_urdf_string(ARM, source="float2.urdf", floating=True)
    ref = pinocchio_urdf_model(ARM, text=True)
    assert (robot.nq, robot.nv) == (2 + 7, 2 + 6)
    assert (ref.nq, ref.nv) == (10, 8)                   # the continuous elbow: nq 2 in Pinocchio
    assert [link.name for link in robot.links] == body_names(ref)
    b = krondyn.substitute(robot).base
    assert b.name == "trunk"
    ours = pin.Inertia(float(b.inertial.mass), np.array([float(e) for e in b.inertial.com]),
                       np.array([[float(b.inertial.tensor[r][c]) for c in range(3)] for r in range(3)]))
    np.testing.assert_allclose(ours.mass, ref.inertias[1].mass, rtol=1e-15)
    np.testing.assert_allclose(ours.lever, ref.inertias[1].lever, atol=1e-15)
    np.testing.assert_allclose(ours.inertia, ref.inertias[1].inertia, atol=1e-15)
    # the fixed-base reading of the same file has no base body and the same joints
    fixed = robot_from_urdf_string(ARM, source="float2.urdf")
    assert not fixed.floating and [k.name for k in fixed.links] == [k.name for k in robot.links]
    assert robot.gravity == fixed.gravity                # (0, 0, -g): the root frame is the world's


def test_urdf_floating_dynamics_description():
    """M, τ, g of a revolute-elbow copy of ARM (continuous → revolute: one coordinate in both)."""
    text = ARM.replace('type="continuous"', 'type="revolute"').replace(
        '<axis xyz="1 0 0"/></joint>', '<axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>')
    robot = robot_from_urdf_string(text, source="float2.urdf", floating=True)
    compare_dynamics(robot, pinocchio_urdf_model(text, text=True), states=10)


def test_urdf_floating_options():
    with pytest.raises(RobotFileError, match=r"--base: a floating robot floats from its root link 'trunk'"):
        robot_from_urdf_string(ARM, source="float2.urdf", floating=True, base="upper")
    massless = ARM.replace('<inertial><origin xyz="0.01 -0.02 0.03" rpy="0.1 0.2 0.3"/><mass value="3"/>\n'
                           '      <inertia ixx="0.2" iyy="0.3" izz="0.4" ixy="0.01" ixz="-0.02" iyz="0.03"/></inertial>', "")
    massless = re.sub(r'<link name="imu">.*?</link>', '<link name="imu"/>', massless, flags=re.S)
    robot = robot_from_urdf_string(massless, source="float2.urdf", floating=True)
    assert robot.base.inertial is None
    assert any("floating base body 'trunk' has no <inertial>" in n for n in robot.notes)


def test_load_floating_flag_on_robot_files(tmp_path):
    with pytest.raises(RobotFileError, match=r"planar2r: --floating: a robot file gives its base itself"):
        krondyn.load("planar2r", floating=True)
    import yaml
    path = tmp_path / "hopper.yaml"
    path.write_text(yaml.safe_dump(FLOATING_FILE))
    assert krondyn.load(path, floating=True).floating and krondyn.load(path).floating


# --- the stages that do not take a floating base yet -----------------------------------------------

def test_dynamics_refuse_a_floating_robot():
    robot = robot_from_mapping(FLOATING_FILE, source="hopper.yaml")
    calls = [("krondyn.regressor", lambda: krondyn.regressor(robot)),
             ("krondyn.excite", lambda: krondyn.excite(robot, duration=1.0))]
    for what, call in calls:
        with pytest.raises(FloatingBaseError) as info:
            call()
        text = str(info.value)
        assert text.startswith(f"hopper.yaml: base: floating bases: {what} does not take one yet"), text
        assert "\n" not in text and isinstance(info.value, KrondynError)


# --- the command line -------------------------------------------------------------------------------

def run_cli(*args):
    import os
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "krondyn", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=300)


def test_cli_floating(tmp_path):
    path = tmp_path / "float2.urdf"
    path.write_text(ARM)
    out = run_cli("info", path, "--floating")
    assert out.returncode == 0, out.stderr
    assert "base: floating (trunk, mass 3.5 kg; Pinocchio's free-flyer): nq = 9, nv = 8" in out.stdout
    fixed = run_cli("info", path)
    assert "base: fixed to the world (frame 0)" in fixed.stdout
    # eval: q = [p, quaternion, joints], v of nv; M is nv x nv (tests/test_floating_compiled.py has the numbers)
    out = run_cli("eval", path, "--floating", "--q", "0,0,1,0,0,0,1,0.3,0.2", "--qd", "0,0,0,0,0,1,0,0",
                  "--qdd", "0,0,0,0,0,0,0,0", "--format", "json", "--backend", "numpy")
    assert out.returncode == 0, out.stderr
    import json
    assert np.asarray(json.loads(out.stdout)["M"]).shape == (8, 8)
    out = run_cli("eval", path, "--floating", "--q", "0,0,1,0,0,0,1,0.3,0.2", "--qd", "0,0,0,0,0,1,0,0",
                  "--qdd", "0,0,0,0,0,0,0,0", "--format", "json", "--backend", "numpy", "--include",
                  "derivatives,fk,jacobian")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert np.asarray(result["dtau_dq"]).shape == (8, 8) and np.asarray(result["jacobian"]).shape == (6, 8)
    for command, message in ((["--q", "0,0"], "--q: expected 9 comma-separated values, got 2"),
                             (["--q", "0,0,1,0,0,0,2,0.3,0.2"], "the base quaternion (entries 4..7, x y z w) has norm 2"),
 ):
        out = run_cli("eval", path, "--floating", "--qd", "0,0,0,0,0,1,0,0", "--qdd", "0,0,0,0,0,0,0,0",
                      "--backend", "numpy", *command)
        assert out.returncode == 2 and message in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr
    out = run_cli("check", path, "--floating")
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "floating bases:" in lines[0] and "does not take one yet" in lines[0], out.stderr
    for command in (["simulate", path, "--floating", "--controller", "pd-gravity", "--output", tmp_path / "s"],
                    ["regressor", path, "--floating", "--q", "0,0,0,0,0,0,1,0,0"]):
        out = run_cli(*command)
        assert out.returncode == 2 and "does not take one yet" in out.stderr, out.stderr
        assert len(out.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "s").exists()
    assert "Traceback" not in out.stderr
    # export: kernels of q = [p, quaternion, joints] (tests/test_floating_compiled.py runs them)
    out = run_cli("export", path, "--floating", "--lang", "c", "--output", tmp_path / "x")
    assert out.returncode == 0, out.stderr
    assert "q has 9 entries" in (tmp_path / "x" / "float2.h").read_text()
    out = run_cli("export", path, "--floating", "--lang", "casadi", "--output", tmp_path / "y")
    assert out.returncode == 0 and "NQ = 9" in (tmp_path / "y" / "float2_casadi.py").read_text(), out.stderr
    out = run_cli("info", "planar2r", "--floating")
    assert out.returncode == 2 and "--floating: a robot file gives its base itself" in out.stderr
    out = run_cli("convert", path, "--floating", "--to", "yaml", "--output", tmp_path / "f.yaml")
    assert out.returncode == 0, out.stderr
    back = krondyn.load(tmp_path / "f.yaml")
    assert back.floating and back.base.name == "trunk" and back.n == 2


# --- real robots (example-robot-data) ---------------------------------------------------------------

def load_real(relative):
    """Load a floating robot as a whole tree; Talos's gripper <mimic> elements removed (both readers
    then model those joints as independent ones — Pinocchio does by default)."""
    path = example_robot_data(relative)
    text = path.read_text()
    text = re.sub(r"<mimic[^>]*/>", "", text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = robot_from_urdf_string(text, source=str(path), tree=True, floating=True, massless_ok=True)
    ref = pinocchio_urdf_model(text, text=True)
    return robot, ref


@pytest.mark.parametrize("relative, joints", REAL, ids=[Path(r).stem for r, _ in REAL])
def test_real_robots_floating(relative, joints):
    robot, ref = load_real(relative)
    assert robot.n == joints
    assert (robot.nq, robot.nv) == (ref.nq, ref.nv) == (joints + 7, joints + 6)
    assert ref.names[1] == "root_joint"
    assert [link.name for link in robot.links] == body_names(ref)
    b = robot.base.inertial
    np.testing.assert_allclose(float(b.mass), ref.inertias[1].mass, rtol=1e-14)
    compare_dynamics(robot, ref, states=2)


def test_convert_round_trips_keep_the_floating_base():
    """Robot → URDF → Robot (floating=True) and → YAML → Robot keep the base body's numbers and the
    dynamics of the description (Pinocchio models of both agree)."""
    from krondyn.io.convert import robot_to_urdf, robot_to_yaml
    import yaml
    robot = robot_from_urdf_string(ARM, source="float2.urdf", floating=True)
    urdf = robot_to_urdf(robot)
    assert "floating=True" in urdf
    back = robot_from_urdf_string(urdf, source="back.urdf", floating=True)
    again = robot_from_mapping(yaml.safe_load(robot_to_yaml(robot)), source="back.yaml")
    for other in (back, again):
        assert other.floating and (other.nq, other.nv) == (robot.nq, robot.nv)
        b0, b1 = krondyn.substitute(robot).base.inertial, krondyn.substitute(other).base.inertial
        np.testing.assert_allclose([float(b1.mass), *map(float, b1.com), *map(float, b1.inertia)],
                                   [float(b0.mass), *map(float, b0.com), *map(float, b0.inertia)], atol=1e-15)
        compare_dynamics(other, robot_model(robot), states=3)
    # gravity not along -z cannot be a floating URDF (URDF readers assume -z in the world)
    import dataclasses
    import symengine as se
    tilted = dataclasses.replace(robot, gravity=(se.Integer(1), se.Integer(0), -se.Symbol("g")))
    with pytest.raises(RobotFileError, match="gravity.*must point along -z"):
        robot_to_urdf(tilted)


def test_base_type_checks():
    from krondyn.robot import Inertial
    import symengine as se
    zero = se.Integer(0)
    with pytest.raises(KrondynError, match="a fixed base has no inertial data"):
        Base(BaseType.FIXED, "base", Inertial(se.Integer(1), (zero,) * 3, (zero,) * 6))
    with pytest.raises(KrondynError, match="base.type: expected a BaseType"):
        Base("floating")
    assert Base(BaseType.FLOATING).floating and not Base().floating


def test_info_of_a_floating_robot_file(tmp_path):
    import yaml
    path = tmp_path / "hopper.yaml"
    path.write_text(yaml.safe_dump(FLOATING_FILE))
    out = run_cli("info", path)
    assert out.returncode == 0, out.stderr
    assert "base: floating (body, mass 4 kg; Pinocchio's free-flyer): nq = 9, nv = 8" in out.stdout
    assert "q = (x, y, z, qx, qy, qz, qw, q1..q2)" in out.stdout


def test_a_urdf_floating_joint_from_a_massless_world():
    """A file that already floats (a massless ``world`` root and one ``floating`` joint): with
    floating=True krondyn floats from the joint's child, as Pinocchio's reader makes that joint a
    free-flyer; without it the error points to --floating."""
    text = ARM.replace('<robot name="float2">', '<robot name="float2">\n  <link name="world"/>\n'
                       '  <joint name="float" type="floating"><parent link="world"/><child link="trunk"/></joint>')
    robot = robot_from_urdf_string(text, source="w.urdf", floating=True)
    ref = pin.buildModelFromXML(text)                   # the file's own floating joint: a free-flyer
    ref.gravity.linear = np.array([0.0, 0.0, -9.80665])
    assert ref.joints[1].shortname() == "JointModelFreeFlyer" and robot.base.name == "trunk"
    assert (robot.nv, robot.nq) == (ref.nv, ref.nq - 1)  # the continuous elbow: nq 2 in Pinocchio
    assert not any("links above the base" in n for n in robot.notes)
    same = robot_from_urdf_string(ARM, source="w.urdf", floating=True)
    assert same.base == robot.base and same.links == robot.links and same.gravity == robot.gravity
    with pytest.raises(RobotFileError, match=r"floating joints are not supported.*--floating"):
        robot_from_urdf_string(text, source="w.urdf")
    moved = text.replace('<child link="trunk"/></joint>', '<child link="trunk"/><origin xyz="0 0 1"/></joint>')
    with pytest.raises(RobotFileError, match=r"joint 'float' <origin>: the floating joint .* identity origin"):
        robot_from_urdf_string(moved, source="w.urdf", floating=True)


def test_floating_must_be_true_or_false():
    with pytest.raises(krondyn.OptionError, match="floating: expected True or False, got a str"):
        krondyn.load("planar2r", floating="no")


# --- drawing a floating robot at its base's pose -------------------------------------------------------

def test_show_draws_a_floating_robot_at_its_base_pose(tmp_path):
    """``robot_pose`` of Solo12 floating, q = [p, quaternion, joints]: every link frame equals
    Pinocchio's (free-flyer model of the same description) in the world; ``krondyn show
    --floating`` draws it (the default pose and a given one, whose typed quaternion is
    normalised), a zero quaternion is a one-line error."""
    from krondyn.viz.draw import robot_pose
    robot, ref = load_real("solo_description/robots/solo12.urdf")
    space = ConfigurationSpace.of(robot)
    rng = np.random.default_rng(4)
    data = ref.createData()
    for q in space.random_configuration(rng, size=3):
        pose = robot_pose(robot, q)
        pin.forwardKinematics(ref, data, q)
        for i in range(robot.n):
            np.testing.assert_allclose(pose.T_0_i[i], data.oMi[i + 2].homogeneous, rtol=0, atol=1e-12)
        np.testing.assert_allclose(pose.origin, q[:3], rtol=0, atol=0)
    with pytest.raises(krondyn.StateError, match="quaternion"):
        robot_pose(robot, np.concatenate([[0, 0, 0, 0, 0, 0, 2.0], np.zeros(robot.n)]))
    path = example_robot_data("solo_description/robots/solo12.urdf")
    for extra in ([], ["--q", "0.5,0.2,0.3,0,0,0.3826834,0.9238795," + ",".join(["0.3"] * 12)]):
        out = run_cli("show", path, "--floating", "--output", tmp_path / "solo.png", "--quiet", *extra)
        assert out.returncode == 0, out.stderr
        assert (tmp_path / "solo.png").read_bytes()[:4] == b"\x89PNG"
    out = run_cli("show", path, "--floating", "--output", tmp_path / "bad.png", "--q", ",".join(["0"] * 19))
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1 and "quaternion" in out.stderr
    assert not (tmp_path / "bad.png").exists()
