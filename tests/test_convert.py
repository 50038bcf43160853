"""Conversion both ways (krondyn.io.convert, ``krondyn convert``).

* every built-in DH robot → URDF → krondyn.load gives the same M, C, g at 20
  seeded random states, and Pinocchio's buildModelFromXML of that URDF text
  (its own parser, its own algorithms) gives them too, to 1e-10 relative;
* URDF → robot file (YAML) → load gives the same description and model;
* DH robot → robot file → load gives the identical description.
"""
from __future__ import annotations

import dataclasses
import os
import warnings

import numpy as np
import pytest
import symengine as se
import yaml

import krondyn
from krondyn.io.convert import robot_to_mapping, robot_to_urdf, robot_to_yaml, rpy_from_rotation
from krondyn.io.robotfile import robot_from_mapping
from krondyn.io.urdf import robot_from_urdf_string
from krondyn.symbolic.transforms import rpy_transform
from engines import PinocchioRef, assert_close, random_states
from test_urdf import DATA, evaluator, example_robot_data, pin_config

import pinocchio as pin  # a test dependency (pyproject [test]): never skipped


def quiet_load(name, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name, **kw)


def gravity_magnitude(robot) -> float:
    values = {se.Symbol(k): v for k, v in robot.parameters}
    return float(np.linalg.norm([float(e.subs(values)) for e in robot.gravity]))


def without_actuators(robot):
    return dataclasses.replace(robot, links=tuple(dataclasses.replace(link, actuator=None) for link in robot.links))


def numbers(t):
    return np.array([[float(e) for e in row] for row in t])


@pytest.mark.parametrize("name", krondyn.builtin_names())
def test_dh_robot_to_urdf_and_back_and_pinocchio(name):
    robot = without_actuators(quiet_load(name))       # URDF cannot hold actuator data
    text = robot_to_urdf(robot)
    g = gravity_magnitude(robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)   # the built-ins' own warnings, again
        back = robot_from_urdf_string(text, source=f"{name}.urdf")
    assert back.values["g"] == g                       # from <krondyn:gravity>, exactly
    assert back.n == robot.n
    assert [link.joint for link in back.links] == [link.joint for link in robot.links]
    assert [link.name for link in back.links] == [link.name for link in robot.links]
    model = pin.buildModelFromXML(text)
    model.gravity.linear = np.array([0.0, 0.0, -g])
    ref = PinocchioRef(model)
    ours, theirs = evaluator(robot), evaluator(back)
    for q, qd, qdd in random_states(robot.n, 20, seed=7):
        M0, C0, g0 = ours(q, qd)
        M1, C1, g1 = theirs(q, qd)
        floor_c = float(np.abs(M0).max() * np.abs(qd).max())
        assert_close(M1, M0, what=f"{name} M (URDF)")
        assert_close(C1, C0, what=f"{name} C (URDF)", floor=floor_c)
        assert_close(g1, g0, what=f"{name} g (URDF)")
        qp = pin_config(model, q)
        assert_close(ref.M(qp), M0, what=f"{name} M (Pinocchio)")
        assert_close(ref.C(qp, qd), C0, what=f"{name} C (Pinocchio)", floor=floor_c)
        assert_close(ref.g(qp), g0, what=f"{name} g (Pinocchio)")
        assert_close(ref.tau(qp, qd, qdd), M0 @ qdd + C0 @ qd + g0, what=f"{name} tau (Pinocchio)")


def test_standard_dh_layout_keeps_inertial_data_verbatim():
    robot = quiet_load("paper-3link")
    text = robot_to_urdf(robot)
    # link1 is the joint frame; the fixed joint1_tip = Rz(0) Tz(l0) Tx(0) Rx(-pi/2) leads to DH frame 1
    assert '<joint name="joint1_tip" type="fixed">' in text
    assert '<origin xyz="0 0 0.294" rpy="-1.5707963267948966 0 0"/>' in text
    assert '<inertia ixx="0.0835" ixy="0" ixz="0" iyy="0.0304" iyz="0" izz="0.0835"/>' in text
    assert "<link name=\"world\"/>" not in text        # gravity is already along -z


def test_gravity_not_along_minus_z_turns_the_base():
    robot = quiet_load("planar2r")                     # gravity (0, -g, 0)
    text = robot_to_urdf(robot)
    assert '<link name="world"/>' in text and 'rpy="1.5707963267948966 0 0"' in text
    assert '<krondyn:gravity g="9.81"/>' in text
    # an arbitrary direction too: gravity (1, 2, -3)
    tilted = dataclasses.replace(robot, gravity=(se.Integer(1), se.Integer(2), se.Integer(-3)))
    back = robot_from_urdf_string(robot_to_urdf(tilted))
    assert back.values["g"] == float(np.sqrt(14))
    ours, theirs = evaluator(tilted), evaluator(back)
    for q, qd, _ in random_states(2, 5, seed=3):
        assert_close(theirs(q, qd)[2], ours(q, qd)[2], what="g, tilted gravity")


def test_actuators_need_drop():
    robot = quiet_load("puma560")
    with pytest.raises(krondyn.RobotFileError, match="--drop-actuators"):
        robot_to_urdf(robot)
    assert "<robot" in robot_to_urdf(robot, drop_actuators=True)


def test_symbolic_parameters_need_values():
    robot = quiet_load("planar2r").without_values(["m1"])
    with pytest.raises(krondyn.RobotFileError, match="URDF needs numbers: no value for m1"):
        robot_to_urdf(robot)


def test_urdf_to_robot_file_and_back():
    path = DATA / "testarm.urdf"
    robot = krondyn.load(path)
    data = yaml.safe_load(robot_to_yaml(robot))
    assert data == yaml.safe_load(yaml.safe_dump(robot_to_mapping(robot)))      # the text is the mapping
    assert all("origin" in link and "axis" in link for link in data["links"])
    again = robot_from_mapping(data, source="testarm.yaml")
    assert again.n == robot.n and again.values == robot.values and again.gravity == robot.gravity
    for a, b in zip(robot.links, again.links):
        assert (a.name, a.joint, a.axis, a.inertial) == (b.name, b.joint, b.axis, b.inertial)
        np.testing.assert_allclose(numbers(b.origin), numbers(a.origin), rtol=0, atol=4e-16)
    ours, theirs = evaluator(robot), evaluator(again)
    for q, qd, _ in random_states(robot.n, 20, seed=9):
        for x, y, what in zip(theirs(q, qd), ours(q, qd), "MCg"):
            assert_close(x, y, what=f"testarm {what} (YAML)", floor=1.0)


def test_real_urdf_to_robot_file_keeps_the_numbers():
    robot = krondyn.load(example_robot_data("ur_description/urdf/ur5_robot.urdf"))
    again = robot_from_mapping(yaml.safe_load(robot_to_yaml(robot)))
    for a, b in zip(robot.links, again.links):
        assert a.inertial == b.inertial and a.axis == b.axis
        np.testing.assert_allclose(numbers(b.origin), numbers(a.origin), rtol=0, atol=4e-16)
    text = robot_to_yaml(robot)
    assert "origin: {xyz: [0, 0.13585, 0], rpy: [0, 1.57079632679, 0]}" in text


@pytest.mark.parametrize("name", krondyn.builtin_names())
def test_dh_robot_to_robot_file_is_identical(name):
    robot = quiet_load(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        again = robot_from_mapping(yaml.safe_load(robot_to_yaml(robot)), source=robot.source)
    assert again.canonical() == robot.canonical()


def test_rpy_from_rotation_round_trip_including_gimbal_lock():
    rng = np.random.default_rng(0)
    angles = [tuple(rng.uniform(-np.pi, np.pi, 3)) for _ in range(50)]
    angles += [(0.3, np.pi / 2, -0.2), (0.3, -np.pi / 2, 1.0), (0, 0, np.pi), (np.pi, 0, 0)]
    for rpy in angles:
        R = numbers(rpy_transform((0, 0, 0), tuple(se.RealDouble(a) for a in rpy)))[:3, :3]
        back = numbers(rpy_transform((0, 0, 0), tuple(se.RealDouble(a) for a in rpy_from_rotation(R))))[:3, :3]
        np.testing.assert_allclose(back, R, atol=1e-15)


# ---------------------------------------------------------------------------
# command line

def test_cli_convert_stdout_and_atomic_output(tmp_path, capsys):
    from krondyn.cli import main
    assert main(["convert", "paper-3link", "--to", "urdf"]) == 0
    printed = capsys.readouterr().out
    target = tmp_path / "paper.urdf"
    target.write_text("old contents")
    assert main(["convert", "paper-3link", "--to", "urdf", "--output", str(target)]) == 0
    assert target.read_text() == printed
    assert sorted(os.listdir(tmp_path)) == ["paper.urdf"]         # no temporary file left behind
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask        # a normal file's mode, not mkstemp's 0600
    out_yaml = tmp_path / "paper.yaml"
    assert main(["convert", str(target), "--to", "yaml", "-o", str(out_yaml)]) == 0
    assert krondyn.load(out_yaml).n == 3


def test_cli_convert_errors_and_notes(tmp_path, capsys):
    from krondyn.cli import main
    assert main(["convert", "puma560", "--to", "urdf"]) == 2
    assert "--drop-actuators" in capsys.readouterr().err
    assert main(["convert", "puma560", "--to", "urdf", "--drop-actuators"]) == 0
    assert "krondyn: note: actuator data" in capsys.readouterr().err
    assert main(["convert", str(DATA / "branched.urdf"), "--tip", "a_tip", "--to", "yaml"]) == 0
    captured = capsys.readouterr()
    assert "krondyn: note: held at zero" in captured.err
    assert "# held at zero" in captured.out                      # the note goes into the file as a comment
    missing = tmp_path / "no" / "such" / "dir" / "x.urdf"
    assert main(["convert", "planar2r", "--to", "urdf", "--output", str(missing)]) == 2
    assert "--output: cannot write" in capsys.readouterr().err


def test_panda_urdf_round_trip_through_krondyn_is_exact():
    """Vendor URDF → krondyn → URDF: Pinocchio sees the same (reduced) Panda."""
    path = example_robot_data("panda_description/urdf/panda.urdf")
    robot = krondyn.load(path, tip="panda_hand_tcp")
    text = robot_to_urdf(robot)
    mine = pin.buildModelFromXML(text)
    full = pin.buildModelFromUrdf(str(path))
    lock = [full.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    vendor = pin.buildReducedModel(full, lock, pin.neutral(full))
    a, b = PinocchioRef(mine), PinocchioRef(vendor)
    for q, qd, qdd in random_states(7, 20, seed=2):
        assert_close(a.tau(pin_config(mine, q), qd, qdd), b.tau(q, qd, qdd), what="Panda tau")
        assert_close(a.M(pin_config(mine, q)), b.M(q), what="Panda M")


@pytest.mark.parametrize("name", ["planar2r", "paper-3link", "panda"])
def test_gravity_survives_urdf_and_other_readers_ignore_the_extension(name):
    """g = 9.81 (planar2r, panda) and 9.807 (paper-3link) come back from the URDF exactly;
    Pinocchio and MuJoCo load the same text (the <krondyn:gravity> element is ignored by
    both) and Pinocchio's g(q) at krondyn's g agrees with krondyn's."""
    import mujoco
    robot = quiet_load(name)
    g = gravity_magnitude(robot)
    text = robot_to_urdf(robot, drop_actuators=True)      # the panda's friction has no URDF form
    back = robot_from_urdf_string(text)
    assert back.values["g"] == g
    model = pin.buildModelFromXML(text)
    assert model.nv == robot.n
    assert mujoco.MjModel.from_xml_string(text).nv == robot.n
    model.gravity.linear = np.array([0.0, 0.0, -g])
    ref, theirs = PinocchioRef(model), evaluator(back)
    for q, qd, _ in random_states(robot.n, 5, seed=11):
        assert_close(ref.g(pin_config(model, q)), theirs(q, qd)[2], what=f"{name} g")
    # the robot file written from the URDF keeps g too
    assert robot_from_mapping(yaml.safe_load(robot_to_yaml(back))).values["g"] == g


def test_urdf_without_the_extension_uses_standard_gravity_and_bad_values_are_errors():
    from krondyn.io.urdf import STANDARD_GRAVITY
    text = robot_to_urdf(quiet_load("planar2r"))
    plain = text.replace('  <krondyn:gravity g="9.81"/>\n', "")
    assert "krondyn:gravity" not in plain.replace("<krondyn:gravity>", "")
    assert robot_from_urdf_string(plain).values["g"] == STANDARD_GRAVITY == 9.80665
    for bad, msg in (('g="abc"', "not a number"), ('g="-1"', "must not be negative"), ('', "missing attribute g")):
        with pytest.raises(krondyn.RobotFileError, match=msg):
            robot_from_urdf_string(text.replace('g="9.81"', bad))


def test_cli_convert_keeps_a_gravity_set_on_the_command_line(tmp_path):
    from krondyn.cli import main
    urdf, back = tmp_path / "arm.urdf", tmp_path / "arm.yaml"
    assert main(["convert", "paper-3link", "--set", "g=9.81", "--to", "urdf", "-o", str(urdf), "--quiet"]) == 0
    assert krondyn.load(str(urdf)).values["g"] == 9.81
    assert main(["convert", str(urdf), "--to", "yaml", "-o", str(back), "--quiet"]) == 0
    assert krondyn.load(str(back)).values["g"] == 9.81


def test_joint_limits_survive_urdf_and_robot_file():
    """The Panda's limits (position, velocity, acceleration, from its robot file): the URDF
    holds position and velocity — Pinocchio reads them back as its lowerPositionLimit,
    upperPositionLimit and velocityLimit — and the robot file all three; a joint without
    limits stays continuous (revolute) or gets the placeholder lower = upper (prismatic)."""
    robot = without_actuators(quiet_load("panda"))
    limits = [link.limits for link in robot.links]
    assert all(lim is not None and lim.position and lim.velocity and lim.acceleration for lim in limits)
    text = robot_to_urdf(robot)
    model = pin.buildModelFromXML(text)
    assert model.nq == robot.n                        # revolute, not continuous (cos, sin) joints
    np.testing.assert_array_equal(model.lowerPositionLimit, [lim.position[0] for lim in limits])
    np.testing.assert_array_equal(model.upperPositionLimit, [lim.position[1] for lim in limits])
    np.testing.assert_array_equal(model.velocityLimit, [lim.velocity for lim in limits])
    import mujoco                                     # MuJoCo's importer enforces them (docs/urdf.md)
    mj = mujoco.MjModel.from_xml_string(text)
    assert mj.jnt_limited.all()
    np.testing.assert_array_equal(mj.jnt_range, [lim.position for lim in limits])
    back = robot_from_urdf_string(text)
    assert [(b.limits.position, b.limits.velocity, b.limits.acceleration) for b in back.links] == \
        [(lim.position, lim.velocity, None) for lim in limits]           # URDF has no acceleration limit
    again = robot_from_mapping(yaml.safe_load(robot_to_yaml(robot)))
    assert [link.limits for link in again.links] == limits
    # the same model either way
    ours, theirs = evaluator(robot), evaluator(back)
    for q, qd, _ in random_states(robot.n, 5, seed=3):
        for a, b in zip(ours(q, qd), theirs(q, qd)):
            assert_close(b, a, what="Panda from the URDF with limits")
    # no limits: continuous revolute joints, placeholder for a prismatic one
    plain = quiet_load("planar2r")
    assert all(link.limits is None for link in plain.links)
    assert 'type="continuous"' in robot_to_urdf(plain) and "<limit" not in robot_to_urdf(plain)
    stanford = without_actuators(quiet_load("stanford"))
    prism = [i for i, link in enumerate(stanford.links) if link.joint.value == "prismatic"]
    assert prism and all(stanford.links[i].limits is None for i in prism)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)   # the built-in's own warnings, again
        back = robot_from_urdf_string(robot_to_urdf(stanford))
    assert all(back.links[i].limits is None for i in prism)


def test_placeholder_velocity_and_a_lone_acceleration_limit_are_marked():
    """A revolute joint with a position limit only (puma560's) gets velocity="0", which
    Pinocchio takes as a velocity limit of 0: the line says it is a placeholder, and
    krondyn reads no velocity limit back; an acceleration limit alone (a continuous joint,
    no <limit>) is still left as a comment, as for a joint with other limits."""
    from dataclasses import replace
    from krondyn.robot import Limits
    puma = without_actuators(quiet_load("puma560"))
    assert all(l.limits.position and l.limits.velocity is None for l in puma.links)
    text = robot_to_urdf(puma)
    lines = [ln for ln in text.splitlines() if "<limit" in ln]
    assert len(lines) == puma.n and all('velocity="0"' in ln and "no velocity limit" in ln for ln in lines)
    assert all(l.limits.velocity is None for l in robot_from_urdf_string(text).links)
    plain = quiet_load("planar2r")
    links = (replace(plain.links[0], limits=Limits(acceleration=3.5)),) + plain.links[1:]
    text = robot_to_urdf(replace(plain, links=links))
    assert "<limit" not in text and "acceleration limit 3.5: URDF has no such field" in text


def test_rpy_of_a_rotation_gives_the_rotation_back_bit_for_bit():
    """URDF -> robot file -> URDF is exact: the (roll, pitch, yaw) written for a rotation that a
    reader built from angles rebuild it bit for bit (the closed-form angles alone do in about
    3 of 4 cases, a round trip's last bits then move)."""
    from krondyn.io.convert import _rotation_of_rpy, exact_rpy, rpy_from_rotation
    rng = np.random.default_rng(20261224)
    plain = 0
    for _ in range(300):
        rpy = (rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3))
        R = _rotation_of_rpy(rpy)
        assert np.array_equal(_rotation_of_rpy(exact_rpy(R)), R)
        plain += np.array_equal(_rotation_of_rpy(rpy_from_rotation(R)), R)
    assert plain < 300          # the search is needed: the closed form alone is not exact
