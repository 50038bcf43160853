"""``krondyn.derive`` of a floating-base robot (issue 21 item 6): M (28), g (45) and C (52) plus the
base's Boltzmann–Hamel term over v = [ν, q̇], in closed form (``krondyn.symbolic.floating``).

The independent source: Pinocchio 4.1's free-flyer model of the same description
(``krondyn.validate.pinocchio.robot_model``) — ``crba`` (symmetrised), ``computeGeneralizedGravity``,
``computeCoriolisMatrix``, ``nonLinearEffects`` — at random states (random unit quaternions, joints,
base positions, velocities), computed in the test; and Solo12's real URDF read by Pinocchio itself.
"""
from __future__ import annotations

import json
import re

import numpy as np
import pinocchio as pin
import pytest
import symengine as se

import krondyn
from krondyn.configuration import ConfigurationSpace
from krondyn.errors import KrondynError
from krondyn.io.robotfile import robot_from_mapping
from krondyn.io.urdf import robot_from_urdf_string
from krondyn.symbolic.floating import BASE_POSITION, BASE_QUATERNION, BASE_VELOCITY
from krondyn.validate.pinocchio import robot_model
from test_floating import FLOATING_FILE, load_real, run_cli

#: a base with mass, a sensor fixed to it (merged into the base body) and two 2-link legs with
#: tilted joint axes and offsets: a floating tree
LEGS = """<robot name="biped">
  <link name="pelvis">
    <inertial><origin xyz="0.02 -0.01 0.05" rpy="0.1 -0.2 0.3"/><mass value="5"/>
      <inertia ixx="0.3" iyy="0.25" izz="0.2" ixy="0.01" ixz="-0.02" iyz="0.015"/></inertial>
  </link>
  <joint name="imu_mount" type="fixed"><parent link="pelvis"/><child link="imu"/>
    <origin xyz="0.05 0 0.1" rpy="0 0.2 0"/></joint>
  <link name="imu">
    <inertial><origin xyz="0 0.01 0"/><mass value="0.3"/>
      <inertia ixx="0.001" iyy="0.002" izz="0.0015" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="l_hip" type="revolute"><parent link="pelvis"/><child link="l_thigh"/>
    <origin xyz="0 0.1 -0.05" rpy="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="3"/></joint>
  <link name="l_thigh">
    <inertial><origin xyz="0.01 0 -0.2" rpy="0 0.1 0"/><mass value="1.2"/>
      <inertia ixx="0.02" iyy="0.021" izz="0.003" ixy="0.001" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="l_knee" type="revolute"><parent link="l_thigh"/><child link="l_shin"/>
    <origin xyz="0 0 -0.4"/><axis xyz="0.6 0.8 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="3"/></joint>
  <link name="l_shin">
    <inertial><origin xyz="0 0.02 -0.18"/><mass value="0.7"/>
      <inertia ixx="0.01" iyy="0.011" izz="0.002" ixy="0" ixz="0.0005" iyz="0"/></inertial>
  </link>
  <joint name="r_hip" type="revolute"><parent link="pelvis"/><child link="r_thigh"/>
    <origin xyz="0 -0.1 -0.05" rpy="-0.1 0 0.2"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="3"/></joint>
  <link name="r_thigh">
    <inertial><origin xyz="0 0 -0.2"/><mass value="1.1"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.003" ixy="0" ixz="0" iyz="0.001"/></inertial>
  </link>
  <joint name="r_slide" type="prismatic"><parent link="r_thigh"/><child link="r_shin"/>
    <origin xyz="0 0 -0.4" rpy="0 0.3 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.1" effort="1" velocity="3"/></joint>
  <link name="r_shin">
    <inertial><origin xyz="0.01 0 -0.15"/><mass value="0.6"/>
      <inertia ixx="0.008" iyy="0.009" izz="0.0015" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>
"""


def legs():
    return robot_from_urdf_string(LEGS, source="biped.urdf", floating=True)


def evaluator(model):
    """M, g, C, U (= Ṁ) of *model* as NumPy functions of (q, v) in Pinocchio's layout."""
    d = model.dynamics
    robot = model.work_robot
    args = list(BASE_POSITION) + list(BASE_QUATERNION) + list(robot.q) + list(BASE_VELOCITY) + list(robot.qd)
    nv = robot.nv
    f = se.Lambdify(args, [e for m in (d.M, d.g, d.C, d.U) for e in m], cse=True)

    def at(q, v):
        x = np.asarray(f(np.concatenate([q, v]))).ravel()
        M, g, C, U = np.split(x, np.cumsum([nv * nv, nv, nv * nv]))
        return M.reshape(nv, nv), g, C.reshape(nv, nv), U.reshape(nv, nv)
    return at


def pinocchio_at(model, data, q, v):
    M = pin.crba(model, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    C = pin.computeCoriolisMatrix(model, data, q, v).copy()
    nle = pin.nonLinearEffects(model, data, q, v).copy()
    return M, g, C, nle


def close(a, b, rtol=1e-10):
    scale = max(np.abs(b).max(), 1e-300)
    assert np.abs(a - b).max() <= rtol * scale, (np.abs(a - b).max(), scale)


def compare(robot, states=5, seed=0):
    """The closed form against Pinocchio's free-flyer model of *robot* at random states."""
    model = krondyn.derive(robot, numeric=True)
    at = evaluator(model)
    ref = robot_model(robot)
    data = ref.createData()
    rng = np.random.default_rng(seed)
    for q in ConfigurationSpace.of(robot).random_configuration(rng, states, position_box=(-3.0, 3.0)):
        v = rng.standard_normal(robot.nv)
        M, g, C, U = at(q, v)
        Mp, gp, Cp, nle = pinocchio_at(ref, data, q, v)
        close(M, Mp)
        close(g, gp)
        close(C, Cp)                             # entry by entry, not only C v
        close(C @ v + g, nle)
        S = U - 2 * C                            # (55): Ṁ − 2C skew-symmetric along v
        assert np.abs(S + S.T).max() <= 1e-12 * np.abs(U).max()
    return model


def test_small_floating_tree_against_pinocchio():
    robot = legs()
    assert (robot.n, robot.nv) == (4, 10)
    model = compare(robot, states=8)
    assert model.M.shape == (10, 10) and model.C.shape == (10, 10) and model.g.shape == (10, 1)
    assert model.nv == 10 and [str(s) for s in model.v] == ["vx", "vy", "vz", "wx", "wy", "wz",
                                                            "qd1", "qd2", "qd3", "qd4"]


def test_M_depends_on_the_joints_only_and_g_on_the_orientation():
    model = krondyn.derive(legs(), numeric=True)
    joints = {str(s) for s in model.work_robot.q}
    d = model.dynamics
    assert {str(s) for e in d.M for s in e.free_symbols} <= joints
    assert {str(s) for e in d.g for s in e.free_symbols} <= joints | {"qx", "qy", "qz", "qw"}
    assert {"qx", "qy", "qz", "qw"} <= {str(s) for e in d.g for s in e.free_symbols}
    # numerically: the same M at two base poses of Pinocchio's, and the closed form's at both
    robot = legs()
    ref = robot_model(robot)
    data = ref.createData()
    at = evaluator(model)
    rng = np.random.default_rng(3)
    space = ConfigurationSpace.of(robot)
    q0 = space.random_configuration(rng, position_box=(-3.0, 3.0))
    v = rng.standard_normal(robot.nv)
    for q in space.random_configuration(rng, 3, position_box=(-3.0, 3.0)):
        q[7:] = q0[7:]
        close(at(q, v)[0], at(q0, v)[0], rtol=0)
        close(pinocchio_at(ref, data, q, v)[0], at(q0, v)[0])


def test_robot_file_with_symbolic_base_mass_and_a_prismatic_joint():
    """The hopper of test_floating (base mass a parameter), kept symbolic then given values."""
    robot = robot_from_mapping(FLOATING_FILE, source="hopper.yaml")
    model = krondyn.derive(robot)
    assert "mb" in {str(s) for e in model.dynamics.M for s in e.free_symbols}
    compare(robot, states=5)
    compare(robot.with_parameters(mb=7.5), states=3, seed=1)


def test_a_massless_base_body_and_rotor_inertias():
    data = dict(FLOATING_FILE, base={"type": "floating", "name": "body"}, parameters={"g": 9.81})
    links = [dict(link) for link in FLOATING_FILE["links"]]
    links[0]["actuator"] = {"gear_ratio": 20, "rotor_inertia": 3e-5}
    robot = robot_from_mapping(dict(data, links=links), source="hopper.yaml")
    assert robot.base.inertial is None and robot.links[0].actuator is not None
    compare(robot, states=4)


def test_kinematics_are_relative_to_the_base():
    """Frames and Jacobians of a floating robot are those of the same tree with its base fixed."""
    floating, fixed = legs(), robot_from_urdf_string(LEGS, source="biped.urdf")
    a, b = krondyn.kinematics(floating), krondyn.kinematics(fixed)
    assert a.T_0_i == b.T_0_i and a.J_T0_i == b.J_T0_i and a.J_R_i == b.J_R_i


#: a floating two-link tree with every number a parameter (exact arithmetic throughout)
SYMBOLIC = {
    "name": "symbolic-hopper",
    "gravity": [0, 0, "-g"],
    "parameters": {"g": 9.81, "mb": 4, "cb": 0.05, "Ib": 0.1, "m1": 1, "d1": 0.1, "c1": 0.2, "I1": 0.01,
                   "m2": 0.5, "l1": 0.4, "c2": 0.1, "I2": 0.004},
    "base": {"type": "floating", "name": "body", "mass": "mb", "com": [0, "cb", "cb"], "inertia": ["Ib", "Ib", "Ib"]},
    "links": [{"name": "thigh", "joint": "revolute", "origin": {"xyz": [0, "d1", 0]}, "axis": [0, 1, 0],
               "mass": "m1", "com": ["c1", 0, "-c1"], "inertia": ["I1", "I1", "I1"]},
              {"name": "shin", "joint": "revolute", "origin": {"xyz": [0, 0, "-l1"]}, "axis": [1, 0, 0],
               "mass": "m2", "com": [0, "c2", "-c2"], "inertia": ["I2", "I2", "I2"]}],
}


def test_compact_form_of_a_floating_base_is_the_model_exactly():
    robot = robot_from_mapping(SYMBOLIC, source="symbolic.yaml")
    compare(robot, states=3)
    model = krondyn.derive(robot)
    form = model.compact()
    assert form.floating and form.n == 8
    back = form.substituted()
    d = model.dynamics
    for (name, index), expr in back.items():
        exact = getattr(d, name)[index[0], index[1] if len(index) == 2 else 0]
        assert se.expand(expr - exact) == 0, (name, index)


def test_base_symbols_may_not_be_parameters():
    data = dict(FLOATING_FILE, parameters={"g": 9.81, "qx": 4.0},
                base={"type": "floating", "name": "body", "mass": "qx", "inertia": [0.1, 0.1, 0.1]})
    robot = robot_from_mapping(data, source="hopper.yaml")
    with pytest.raises(KrondynError) as info:
        krondyn.derive(robot)
    assert "parameter 'qx'" in str(info.value) and "\n" not in str(info.value)
    krondyn.derive(robot, numeric=True)          # the value substituted: no clash


def test_solo12_against_pinocchio_reading_the_urdf():
    """Solo12 (example-robot-data): derived in about a second; against Pinocchio's own reading of
    the URDF (buildModelFromUrdf with a free-flyer)."""
    robot, ref = load_real("solo_description/robots/solo12.urdf")
    model = krondyn.derive(robot, numeric=True)
    assert model.M.shape == (18, 18)
    at = evaluator(model)
    data = ref.createData()
    rng = np.random.default_rng(7)
    for q in ConfigurationSpace.of(robot).random_configuration(rng, 4, position_box=(-3.0, 3.0)):
        v = rng.standard_normal(robot.nv)
        M, g, C, U = at(q, v)
        Mp, gp, Cp, nle = pinocchio_at(ref, data, q, v)
        close(M, Mp)
        close(g, gp)
        close(C, Cp)
        close(C @ v + g, nle)
    compare(robot, states=2, seed=8)


# --- the command line ---------------------------------------------------------------------------

def test_cli_derive_of_a_floating_robot(tmp_path):
    path = tmp_path / "biped.urdf"
    path.write_text(LEGS)
    out = run_cli("derive", path, "--floating", "--quiet")          # over 200 k characters: compact
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
    assert "# compact form:" in out.stdout and "H[i,j]" in out.stdout and "\nC[10,10] = " in out.stdout
    out = run_cli("derive", path, "--floating", "--quiet", "--no-cse")
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("# biped: floating base (Pinocchio's free-flyer)") and "Boltzmann-Hamel" in lines[0]
    assert "in the world frame (a floating base)" in lines[1]
    assert any(line.startswith("M[10,10] = ") for line in lines) and any(line.startswith("g[10] = ") for line in lines)
    assert any(line.startswith("C[10,1] = ") for line in lines)
    g1 = next(line for line in lines if line.startswith("g[1] = "))
    assert re.search(r"\bq[xyzw]\b", g1)
    out = run_cli("derive", path, "--floating", "--quiet", "--format", "json", "--entries", "M[1,7],g,C[4,5]")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert set(data) == {"M[1,7]", "g", "C[4,5]"} and len(data["g"]) == 10
    out = run_cli("derive", path, "--floating", "--quiet", "--cse", "--format", "latex", "--entries", "C[4,5]")
    assert out.returncode == 0 and "Boltzmann--Hamel" in out.stdout, out.stderr
    out = run_cli("derive", path, "--floating", "--entries", "M[11,1]")
    assert out.returncode == 2 and out.stderr.strip().splitlines() == [
        "krondyn: error: --entries: 'M[11,1]' is out of range (M is 10x10, indices 1..10)"]
