"""Named frames (``Robot.frames``: URDF links merged through fixed joints, the robot file's
``frames:``) and the centre of mass, on every backend.

Independent sources: Pinocchio built from the same URDF (its frames: ``computeFrameJacobian``
LOCAL_WORLD_ALIGNED, ``getFrameClassicalAcceleration``; ``centerOfMass``,
``jacobianCenterOfMass``), and for a robot file central finite differences of the frame's
position and of J q̇ (step 1e-6: error O(h²) ≈ 1e-12, so 1e-8 is a real check).
"""
from __future__ import annotations

import importlib.util
import warnings

import numpy as np
import pytest

import krondyn
from krondyn.io.robotfile import robot_from_mapping
from krondyn.io.urdf import load_urdf, robot_from_urdf_string

from test_urdf import example_robot_data

pin = pytest.importorskip("pinocchio")

BACKENDS = ("c", "numpy", "jax", "casadi")

#: a 3-joint chain with a fixed flange after the last link, a sensor on link 2 (behind two fixed
#: joints), a camera fixed to the base, and rotated joint origins
CHAIN_URDF = """<robot name="flanged">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.1 0.02 0.3" rpy="0.1 0.2 0.3"/><mass value="2.5"/>
    <inertia ixx="0.04" ixy="0.001" ixz="-0.002" iyy="0.05" iyz="0.003" izz="0.03"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.2 -0.01 0.05"/><mass value="1.7"/>
    <inertia ixx="0.02" ixy="0" ixz="0.001" iyy="0.03" iyz="0" izz="0.025"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.0 0.05 0.1" rpy="-0.3 0 0.2"/><mass value="0.9"/>
    <inertia ixx="0.01" ixy="0.0005" ixz="0" iyy="0.012" iyz="0" izz="0.008"/></inertial></link>
  <link name="mount"/>
  <link name="sensor"><inertial><origin xyz="0 0 0.01"/><mass value="0.2"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <link name="flange"/>
  <link name="camera"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.4"/><axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.1 0 0.4" rpy="1.2 0.1 0"/><axis xyz="0 1 0"/><limit effort="1" velocity="1" lower="-3" upper="3"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 0.1 0" rpy="0 -0.5 0.2"/><axis xyz="1 0 0"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>
  <joint name="to_mount" type="fixed"><parent link="l2"/><child link="mount"/><origin xyz="0.05 0.1 -0.02" rpy="0.3 0 1.0"/></joint>
  <joint name="to_sensor" type="fixed"><parent link="mount"/><child link="sensor"/><origin xyz="0 0 0.07" rpy="0 0.6 0"/></joint>
  <joint name="to_flange" type="fixed"><parent link="l3"/><child link="flange"/><origin xyz="0.02 0 0.15" rpy="0.2 -0.1 0.7"/></joint>
  <joint name="to_camera" type="fixed"><parent link="base"/><child link="camera"/><origin xyz="1.0 -0.5 1.5" rpy="0 0.9 3.0"/></joint>
</robot>
"""


def _jax_x64():
    import jax
    jax.config.update("jax_enable_x64", True)


def compiled(robot, backend, tmp_path_factory):
    if importlib.util.find_spec(backend if backend in ("jax", "casadi") else "numpy") is None:
        pytest.fail(f"backend {backend} is not installed (CI must check it)")
    if backend == "jax":
        _jax_x64()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.CompilerWarning)
        model = krondyn.compile(robot, backend, quiet=True, cache_dir=tmp_path_factory.getbasetemp() / "frames-cache")
    if backend == "c":
        assert model.backend == "c", "no C compiler: the C backend cannot be checked"
    return model


def pinocchio_frames(model, data, q, v, name):
    """(T, J, J̇q̇) of Pinocchio's frame *name* at (q, v)."""
    fid = model.getFrameId(name)
    assert fid < model.nframes, name
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, q)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    a = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    return data.oMf[fid].homogeneous.copy(), J.copy(), np.concatenate([a.linear, a.angular])


def check_against_pinocchio(model, pmodel, q_of, names, *, seed):
    """Every frame of *names*, one state and a batch of three, against Pinocchio (q_of maps the
    model's q to Pinocchio's)."""
    data = pmodel.createData()
    rng = np.random.default_rng(seed)
    n = model.n
    Q, QD = rng.uniform(-1.2, 1.2, (3, n)), rng.uniform(-1.5, 1.5, (3, n))
    for name in names:
        T_b = np.asarray(model.fk(Q, link=name))
        J_b = np.asarray(model.jacobian(Q, link=name))
        A_b = np.asarray(model.jacobian_dot_qd(Q, QD, link=name))
        assert T_b.shape == (3, 4, 4) and J_b.shape == (3, 6, n) and A_b.shape == (3, 6), name
        for k in range(3):
            qp, vp = q_of(Q[k], QD[k])
            T, J, A = pinocchio_frames(pmodel, data, qp, vp, name)
            np.testing.assert_allclose(np.asarray(model.fk(Q[k], link=name)), T, rtol=0, atol=1e-12, err_msg=name)
            np.testing.assert_allclose(np.asarray(model.jacobian(Q[k], link=name)), J[:, :n], rtol=0, atol=1e-12,
                                       err_msg=name)
            np.testing.assert_allclose(np.asarray(model.jacobian_dot_qd(Q[k], QD[k], link=name)), A, rtol=0,
                                       atol=1e-11, err_msg=name)
            np.testing.assert_allclose(T_b[k], T, rtol=0, atol=1e-12, err_msg=name)
            np.testing.assert_allclose(J_b[k], J[:, :n], rtol=0, atol=1e-12, err_msg=name)
            np.testing.assert_allclose(A_b[k], A, rtol=0, atol=1e-11, err_msg=name)


def test_merged_urdf_links_are_named_frames():
    robot = robot_from_urdf_string(CHAIN_URDF, source="flanged.urdf")
    frames = {fr.name: fr.link for fr in robot.frames}
    assert frames == {"base": None, "camera": None, "mount": 1, "sensor": 1, "flange": 2}
    assert robot.frame("l2").link == 1 and robot.frame("tool").link == 2
    with pytest.raises(krondyn.KrondynError, match="no link or frame named 'nope'"):
        robot.frame("nope")


@pytest.mark.parametrize("backend", BACKENDS)
def test_frames_of_a_flanged_chain_equal_pinocchio(backend, tmp_path_factory, tmp_path):
    robot = robot_from_urdf_string(CHAIN_URDF, source="flanged.urdf")
    model = compiled(robot, backend, tmp_path_factory)
    path = tmp_path / "flanged.urdf"
    path.write_text(CHAIN_URDF)
    pmodel = pin.buildModelFromUrdf(str(path))
    assert pmodel.nq == 3
    check_against_pinocchio(model, pmodel, lambda q, v: (q, v),
                            ["flange", "sensor", "mount", "camera", "base", "l1", "l2", "l3"], seed=1)
    # the tool frame is the flange (the end of the fixed run below the last link), by name too
    q = np.array([0.3, -0.4, 0.2])
    np.testing.assert_allclose(np.asarray(model.fk(q, link="flange")), np.asarray(model.fk(q, link="tool")),
                               rtol=0, atol=1e-14)
    # a link's name is that link's frame, bit for bit
    assert np.array_equal(np.asarray(model.jacobian(q, link="l2")), np.asarray(model.jacobian(q, link=2)))


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
def test_panda_hand_and_link8_read_as_a_chain_equal_pinocchio(backend, tmp_path_factory):
    path = example_robot_data("panda_description/urdf/panda.urdf")
    robot = load_urdf(path, tip="panda_link8")
    assert {"panda_hand", "panda_hand_tcp", "panda_link8", "panda_leftfinger"} <= {f.name for f in robot.frames}
    model = compiled(robot, backend, tmp_path_factory)
    pmodel = pin.buildModelFromUrdf(str(path))          # 9 joints: the fingers held at zero here
    check_against_pinocchio(model, pmodel, lambda q, v: (np.concatenate([q, [0.0, 0.0]]),
                                                         np.concatenate([v, [0.0, 0.0]])),
                            ["panda_hand", "panda_hand_tcp", "panda_link8", "panda_leftfinger", "panda_link0"], seed=2)


def _com_reference(pmodel, qp):
    data = pmodel.createData()
    c = pin.centerOfMass(pmodel, data, qp)
    Jc = pin.jacobianCenterOfMass(pmodel, data, qp)
    return c.copy(), Jc.copy(), data.mass[0]


@pytest.mark.parametrize("backend", BACKENDS)
def test_centre_of_mass_equals_pinocchio(backend, tmp_path_factory, tmp_path):
    robot = robot_from_urdf_string(CHAIN_URDF, source="flanged.urdf")
    model = compiled(robot, backend, tmp_path_factory)
    path = tmp_path / "flanged.urdf"
    path.write_text(CHAIN_URDF)
    pmodel = pin.buildModelFromUrdf(str(path))
    rng = np.random.default_rng(5)
    Q = rng.uniform(-1.2, 1.2, (4, 3))
    C_b, J_b = np.asarray(model.com(Q)), np.asarray(model.com_jacobian(Q))
    assert C_b.shape == (4, 3) and J_b.shape == (4, 3, 3)
    for k in range(4):
        c, Jc, mass = _com_reference(pmodel, Q[k])
        assert model.mass() == pytest.approx(mass, rel=1e-15) and model.mass() == pytest.approx(2.5 + 1.7 + 0.9 + 0.2)
        np.testing.assert_allclose(np.asarray(model.com(Q[k])), c, rtol=0, atol=1e-13)
        np.testing.assert_allclose(np.asarray(model.com_jacobian(Q[k])), Jc, rtol=0, atol=1e-13)
        np.testing.assert_allclose(C_b[k], c, rtol=0, atol=1e-13)
        np.testing.assert_allclose(J_b[k], Jc, rtol=0, atol=1e-13)


@pytest.mark.slow
@pytest.mark.parametrize("backend", ("c", "jax"))
def test_centre_of_mass_of_the_puma_equals_pinocchio(backend, tmp_path_factory):
    """A DH robot (standard DH, built in), Pinocchio built from the same numbers (tests/engines.py)."""
    from engines import dh_numbers, pinocchio_from_dh
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load("puma560")
    model = compiled(robot, backend, tmp_path_factory)
    conv, rows, kinds, inertials, gravity, _ = dh_numbers(robot)
    pmodel = pinocchio_from_dh(conv, rows, kinds, inertials, gravity)
    for q in np.random.default_rng(6).uniform(-2, 2, (3, 6)):
        c, Jc, mass = _com_reference(pmodel, q)
        assert model.mass() == pytest.approx(mass, rel=1e-14)
        np.testing.assert_allclose(np.asarray(model.com(q)), c, rtol=0, atol=1e-13)
        np.testing.assert_allclose(np.asarray(model.com_jacobian(q)), Jc, rtol=0, atol=1e-13)


def _robot_file():
    return robot_from_mapping(dict(
        name="framed", convention="modified", gravity=[0, 0, -9.81],
        links=[dict(joint="revolute", a=0.0, d=0.3, mass=2.0, com=[0.1, 0, 0.05], inertia=[0.02, 0.03, 0.04]),
               dict(joint="revolute", name="upper", a=0.4, alpha="pi/2", mass=1.5, com=[0.2, 0, 0],
                    inertia=[0.01, 0.02, 0.02]),
               dict(joint="prismatic", name="slide", a=0.3, mass=0.5, com=[0, 0, 0.1], inertia=[0.004, 0.004, 0.002])],
        tool=dict(xyz=[0, 0, 0.12]),
        frames={"elbow_cam": dict(link="upper", xyz=[0.1, 0.05, -0.02], rpy=[0.3, -0.2, 1.1]),
                "floor_mark": dict(link=None, xyz=[0.5, 0.5, 0], rpy=[0, 0, 0.7])}))


@pytest.mark.parametrize("backend", BACKENDS)
def test_robot_file_frames_by_finite_differences(backend, tmp_path_factory):
    robot = _robot_file()
    assert [(f.name, f.link) for f in robot.frames] == [("elbow_cam", 1), ("floor_mark", None)]
    model = compiled(robot, backend, tmp_path_factory)
    rng = np.random.default_rng(9)
    q, qd = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    h = 1e-6
    T = np.asarray(model.fk(q, link="elbow_cam"))
    # the fixed transform from link 2, by hand: T_0_2 · Rz(1.1) Ry(-0.2) Rx(0.3) at (0.1, 0.05, -0.02)
    cx, sx, cy, sy, cz, sz = np.cos(0.3), np.sin(0.3), np.cos(-0.2), np.sin(-0.2), np.cos(1.1), np.sin(1.1)
    X = np.eye(4)
    X[:3, :3] = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]) \
        @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    X[:3, 3] = [0.1, 0.05, -0.02]
    np.testing.assert_allclose(T, np.asarray(model.fk(q, link=2)) @ X, rtol=0, atol=1e-14)
    J = np.asarray(model.jacobian(q, link="elbow_cam"))
    fd = np.stack([(np.asarray(model.fk(q + h * e, link="elbow_cam"))[:3, 3]
                    - np.asarray(model.fk(q - h * e, link="elbow_cam"))[:3, 3]) / (2 * h) for e in np.eye(3)], axis=1)
    np.testing.assert_allclose(J[:3], fd, rtol=0, atol=1e-8)
    Jdot_qd = (np.asarray(model.jacobian(q + h * qd, link="elbow_cam"))
               - np.asarray(model.jacobian(q - h * qd, link="elbow_cam"))) @ qd / (2 * h)
    np.testing.assert_allclose(np.asarray(model.jacobian_dot_qd(q, qd, link="elbow_cam")), Jdot_qd, rtol=0, atol=1e-8)
    assert not np.asarray(model.jacobian(q, link="floor_mark")).any()
    np.testing.assert_allclose(np.asarray(model.fk(q, link="floor_mark"))[:3, 3], [0.5, 0.5, 0], rtol=0, atol=0)


@pytest.mark.parametrize("frames, message", [
    ({"a": {"link": "nowhere"}}, r"frames\.a\.link: no link named 'nowhere'"),
    ({"upper": {"link": "slide"}}, r"frames\.upper: the name of the tool frame or of a link"),
    ({"tool": {"link": "slide"}}, r"frames\.tool: the name of the tool frame or of a link"),
    ({"a": {"xyz": [0, 0, 1]}}, r"frames\.a\.link: missing"),
    ({"a": {"link": "slide", "scale": 2}}, r"frames\.a"),
    ([1, 2], r"frames: expected a mapping"),
    ({"a": {"link": "slide", "xyz": [0, 0, "1/0"]}}, r"frames\.a\.xyz"),
])
def test_bad_frames_are_one_line_errors(frames, message):
    data = dict(name="x", convention="standard",
                links=[dict(joint="revolute", mass=1, inertia=[1, 1, 1]),
                       dict(joint="revolute", name="upper", mass=1, inertia=[1, 1, 1]),
                       dict(joint="prismatic", name="slide", mass=1, inertia=[1, 1, 1])], frames=frames)
    with pytest.raises(krondyn.RobotFileError, match=message) as info:
        robot_from_mapping(data, source="x.yaml")
    assert "\n" not in str(info.value) and str(info.value).startswith("x.yaml")


@pytest.mark.parametrize("backend", BACKENDS)
def test_unknown_frame_names_are_refused_alike(backend, tmp_path_factory):
    model = compiled(_robot_file(), backend, tmp_path_factory)
    for fn in ("fk", "jacobian"):
        with pytest.raises(krondyn.StateError, match=rf"{fn}: link: no frame 'hand'"):
            getattr(model, fn)(np.zeros(3), link="hand")
    with pytest.raises(krondyn.StateError, match=r"jacobian_dot_qd: link: no frame 'hand'"):
        model.jacobian_dot_qd(np.zeros(3), np.zeros(3), link="hand")
    with pytest.raises(krondyn.StateError, match=r"fk: q: expected shape \(3,\)"):
        model.fk(np.zeros(2), link="elbow_cam")


def test_jax_frames_and_centre_of_mass_trace(tmp_path_factory):
    """The front's compositions run in jax.numpy: jit traces them, and jax.jacfwd of the traced
    com and frame position gives com_jacobian and the frame Jacobian's linear rows."""
    import jax
    model = compiled(robot_from_urdf_string(CHAIN_URDF, source="flanged.urdf"), "jax", tmp_path_factory)
    q = np.array([0.3, -0.2, 0.1])
    np.testing.assert_allclose(np.asarray(jax.jacfwd(jax.jit(model.com))(q)), np.asarray(model.com_jacobian(q)),
                               rtol=0, atol=1e-14)
    position = jax.jit(lambda x: model.fk(x, link="sensor")[:3, 3])
    np.testing.assert_allclose(np.asarray(jax.jacfwd(position)(q)), np.asarray(model.jacobian(q, link="sensor"))[:3],
                               rtol=0, atol=1e-14)


def test_frames_survive_convert_both_ways():
    """robot file → YAML → robot file, and → URDF → robot, give the same frames: names, links,
    transforms to 1e-15 (written as xyz, rpy like the tool frame, so the rotation may move by an
    ulp); the URDF's own helper links (its base) are frames too."""
    import yaml
    from krondyn.io.convert import robot_to_urdf, robot_to_yaml
    robot = _robot_file()
    again = robot_from_mapping(yaml.safe_load(robot_to_yaml(robot)), source=robot.source)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        back = robot_from_urdf_string(robot_to_urdf(robot), source="back.urdf")
    assert [fr.name for fr in again.frames] == ["elbow_cam", "floor_mark"]
    for other in (again, back):
        got = {fr.name: fr for fr in other.frames}
        for fr in robot.frames:
            assert got[fr.name].link == fr.link, fr.name
            want = np.array([[float(e) for e in row] for row in fr.transform])
            have = np.array([[float(e) for e in row] for row in got[fr.name].transform])
            np.testing.assert_allclose(have, want, rtol=0, atol=1e-15, err_msg=fr.name)


def test_centre_of_mass_of_the_planar_arm_in_closed_form_with_a_runtime_mass():
    """planar2r (standard DH, centres of mass at the middle of each link): with m1 a runtime
    parameter, com = (m1 l1/2 (c1, s1) + m2 (l1 (c1, s1) + l2/2 (c12, s12))) / (m1 + m2) and its
    Jacobian by hand."""
    robot = krondyn.load("planar2r")
    v = robot.values
    l1, l2, m2 = v["l1"], v["l2"], v["m2"]
    model = krondyn.compile(robot, "numpy", free=["m1"], cache=False, quiet=True)
    q = np.array([0.4, -1.1])
    for m1 in (1.0, 3.5):
        c1, s1, c12, s12 = np.cos(q[0]), np.sin(q[0]), np.cos(q.sum()), np.sin(q.sum())
        M = m1 + m2
        want = np.array([m1 * l1 / 2 * c1 + m2 * (l1 * c1 + l2 / 2 * c12),
                         m1 * l1 / 2 * s1 + m2 * (l1 * s1 + l2 / 2 * s12), 0.0]) / M
        J = np.array([[-(m1 * l1 / 2 + m2 * l1) * s1 - m2 * l2 / 2 * s12, -m2 * l2 / 2 * s12],
                      [(m1 * l1 / 2 + m2 * l1) * c1 + m2 * l2 / 2 * c12, m2 * l2 / 2 * c12],
                      [0.0, 0.0]]) / M
        np.testing.assert_allclose(model.com(q, params=[m1]), want, rtol=0, atol=1e-15)
        np.testing.assert_allclose(model.com_jacobian(q, params=[m1]), J, rtol=0, atol=1e-15)
        assert model.mass(params=[m1]) == pytest.approx(M, rel=1e-15)
    with pytest.raises(krondyn.StateError, match=r"com: params: expected 1 values"):
        model.com(q, params=[1.0, 2.0])


def test_casadi_named_frames_take_symbols(tmp_path_factory, tmp_path):
    """On CasADi symbols a named frame's quantities are symbols (casadi.Function of q, qd), whose
    values are Pinocchio's."""
    import casadi as ca
    model = compiled(robot_from_urdf_string(CHAIN_URDF, source="flanged.urdf"), "casadi", tmp_path_factory)
    path = tmp_path / "flanged.urdf"
    path.write_text(CHAIN_URDF)
    pmodel = pin.buildModelFromUrdf(str(path))
    q, qd = ca.SX.sym("q", 3), ca.SX.sym("qd", 3)
    for name in ("sensor", "camera"):
        f = ca.Function("f", [q, qd], [model.fk(q, link=name), model.jacobian(q, link=name),
                                       model.jacobian_dot_qd(q, qd, link=name)])
        x, v = np.array([0.7, -0.3, 0.25]), np.array([0.4, 1.1, -0.6])
        T, J, A = pinocchio_frames(pmodel, pmodel.createData(), x, v, name)
        got = [np.asarray(o) for o in f(x, v)]
        np.testing.assert_allclose(got[0], T, rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(got[1], J, rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(got[2].reshape(-1), A, rtol=0, atol=1e-11, err_msg=name)


# ---------------------------------------------------------------------------
# several frames at once: the stacked (contact) Jacobians

SOLO_FEET = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]


def _solo12():
    """(path, robot) of example-robot-data's Solo12, its base fixed: the whole tree."""
    path = example_robot_data("solo_description/robots/solo12.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return path, krondyn.load(path, massless_ok=True)


@pytest.mark.parametrize("backend", BACKENDS)
def test_stacked_jacobians_of_the_feet_equal_pinocchio_and_jacobian(backend, tmp_path_factory):
    """Solo12 with a fixed base (the whole tree): the four feet (URDF links merged through fixed
    joints), a link frame, the tool and a link's name in one call, one state and a batch — against
    Pinocchio's frame Jacobians, and bit for bit against one ``jacobian`` call per frame."""
    path, robot = _solo12()
    model = compiled(robot, backend, tmp_path_factory)
    pmodel = pin.buildModelFromUrdf(str(path))
    data = pmodel.createData()
    links = SOLO_FEET + [3, "tool", robot.links[7].name]
    rng = np.random.default_rng(12)
    Q = rng.uniform(-1.2, 1.2, (3, robot.n))
    J_b = np.asarray(model.jacobians(Q, links))
    assert J_b.shape == (3, len(links), 6, robot.n)
    for k in range(3):
        J = np.asarray(model.jacobians(Q[k], links))
        assert J.shape == (len(links), 6, robot.n)
        for f, link in enumerate(links):
            one = np.asarray(model.jacobian(Q[k], link=link))
            assert np.array_equal(J[f], one) and np.array_equal(J_b[k, f], one), (backend, link)
        for f, name in enumerate(SOLO_FEET):
            _, Jp, _ = pinocchio_frames(pmodel, data, Q[k], np.zeros(robot.n), name)
            np.testing.assert_allclose(J[f], Jp, rtol=0, atol=1e-12, err_msg=name)


def test_stacked_jacobians_refuse_what_is_not_a_list_of_frames(tmp_path_factory):
    model = compiled(robot_from_urdf_string(CHAIN_URDF), "numpy", tmp_path_factory)
    q = np.zeros(model.n)
    for links, message in [("flange", "expected a list or tuple"), ([], "0 frames"),
                           ([1] * 4097, "4097 frames: expected 1 to 4096"), (["nowhere"], "no frame 'nowhere'"),
                           ([0], "0 is out of range"), ([1.5], "expected an integer")]:
        with pytest.raises(krondyn.StateError, match=message):
            model.jacobians(q, links)
    # a frame fixed to the base does not move: zeros, as jacobian gives
    J = model.jacobians(q, ["camera", "sensor"])
    assert np.array_equal(J[0], model.jacobian(q, link="camera")) and not J[0].any()
    assert np.array_equal(J[1], model.jacobian(q, link="sensor"))


def test_stacked_jacobians_trace_under_jax_jit(tmp_path_factory):
    """jit traces them (XLA then fuses the arithmetic differently: the last bit may move)."""
    import jax
    model = compiled(robot_from_urdf_string(CHAIN_URDF), "jax", tmp_path_factory)
    q = np.linspace(-0.5, 0.7, model.n)
    f = jax.jit(lambda q: model.jacobians(q, ["flange", "sensor", 2]))
    J = np.asarray(f(q))
    assert J.shape == (3, 6, model.n)
    np.testing.assert_allclose(J, np.asarray(model.jacobians(q, ["flange", "sensor", 2])), rtol=0, atol=1e-15)


def test_stacked_jacobians_of_casadi_symbols(tmp_path_factory):
    """On CasADi symbols the stack is the (6k × n) matrix, equal to the numbers' stack."""
    import casadi as ca
    model = compiled(robot_from_urdf_string(CHAIN_URDF), "casadi", tmp_path_factory)
    q = ca.SX.sym("q", model.n)
    J = model.jacobians(q, ["flange", 2])
    assert isinstance(J, ca.SX) and J.shape == (12, model.n)
    x = np.array([0.2, -0.4, 0.3])
    value = np.array(ca.Function("J", [q], [J])(x))
    np.testing.assert_allclose(value, np.asarray(model.jacobians(x, ["flange", 2])).reshape(12, model.n),
                               rtol=0, atol=1e-15)


# ---------------------------------------------------------------------------
# centroidal momentum on a fixed base: A_G and Ȧ_G v

def _centroidal_reference(pmodel, q, v):
    data = pmodel.createData()
    Ag = pin.computeCentroidalMap(pmodel, data, q).copy()
    data = pmodel.createData()
    dAg = pin.computeCentroidalMapTimeVariation(pmodel, data, q, v).copy()
    return Ag, dAg @ v


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("which", ["chain", "solo12"])
def test_centroidal_map_equals_pinocchio(backend, which, tmp_path_factory, tmp_path):
    """A_G (h_G = A_G q̇, [linear; angular about the centre of mass]) and Ȧ_G q̇ against
    Pinocchio's computeCentroidalMap / computeCentroidalMapTimeVariation: the flanged chain
    (rotated inertial frames, a prismatic joint) and Solo12's tree on a fixed base; one state
    and a batch; h_G = A_G q̇ is also the momentum of the links summed by hand."""
    if which == "chain":
        path = tmp_path / "flanged.urdf"
        path.write_text(CHAIN_URDF)
        robot = robot_from_urdf_string(CHAIN_URDF, source=str(path))
    else:
        path, robot = _solo12()
    model = compiled(robot, backend, tmp_path_factory)
    pmodel = pin.buildModelFromUrdf(str(path))
    n = robot.n
    rng = np.random.default_rng(17)
    Q, V = rng.uniform(-1.2, 1.2, (3, n)), rng.uniform(-1.5, 1.5, (3, n))
    A_b, a_b = np.asarray(model.centroidal_map(Q)), np.asarray(model.centroidal_map_dot_v(Q, V))
    assert A_b.shape == (3, 6, n) and a_b.shape == (3, 6)
    for k in range(3):
        Ag, dAgv = _centroidal_reference(pmodel, Q[k], V[k])
        A = np.asarray(model.centroidal_map(Q[k]))
        np.testing.assert_allclose(A, Ag, rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.asarray(model.centroidal_map_dot_v(Q[k], V[k])), dAgv, rtol=0, atol=1e-11)
        np.testing.assert_allclose(A_b[k], Ag, rtol=0, atol=1e-12)
        np.testing.assert_allclose(a_b[k], dAgv, rtol=0, atol=1e-11)
        # the linear rows are the total mass times the com Jacobian
        np.testing.assert_allclose(A[:3], model.mass() * np.asarray(model.com_jacobian(Q[k])), rtol=0, atol=1e-12)


def test_centroidal_map_dot_v_is_the_rate_of_the_map(tmp_path_factory):
    """Ȧ_G q̇ = d/dt (A_G(q(t))) q̇ at q̈ = 0: central differences along q̇ (step 1e-5)."""
    model = compiled(robot_from_urdf_string(CHAIN_URDF), "c", tmp_path_factory)
    q, v, h = np.array([0.4, -0.7, 0.2]), np.array([0.9, -1.3, 0.6]), 1e-5
    fd = (np.asarray(model.centroidal_map(q + h * v)) - np.asarray(model.centroidal_map(q - h * v))) / (2 * h) @ v
    np.testing.assert_allclose(np.asarray(model.centroidal_map_dot_v(q, v)), fd, rtol=0, atol=1e-8)


def test_a_parameter_used_only_by_a_frame_is_used_and_can_be_free(tmp_path, tmp_path_factory, recwarn):
    """``frames:`` expressions count as uses of a parameter (no 'not used' warning), and a frame's
    offset can be a runtime parameter: fk of the frame moves with it."""
    path = tmp_path / "arm.yaml"
    path.write_text("""
name: framed
parameters: {L: 0.3, P: 0.05}
links:
  - {name: upper, joint: revolute, origin: {xyz: [0, 0, 0.2]}, axis: [0, 0, 1], mass: 1.0, com: [0.1, 0, 0],
     inertia: [0.01, 0.01, 0.01]}
frames:
  mark: {link: upper, xyz: [P, 0, L]}
""")
    robot = krondyn.load(path)
    assert not [w for w in recwarn if issubclass(w.category, krondyn.ParameterWarning)]
    assert robot.where_used("P") == ("frames.mark",)
    model = krondyn.compile(robot, "numpy", free=("P",), quiet=True, cache_dir=tmp_path_factory.getbasetemp() / "fp")
    q = np.array([0.4])
    for P in (0.05, 0.2):
        T = model.fk(q, link="mark", params=[P])
        np.testing.assert_allclose(T[:3, 3], [P * np.cos(0.4), P * np.sin(0.4), 0.5], rtol=0, atol=1e-15)


HOSTILE_NAMES = ('cam "left" */ ??= %s', "back\\slash\\0", "ünïcødé ⚙", "tool2'; exit(1); //")


def test_hostile_frame_and_link_names_resolve_in_the_c_extension_as_in_python(tmp_path_factory):
    """The C extension resolves link and frame names itself, from a table printed into its glue
    through the one C escaping function: names with quotes, comment ends, trigraphs, format
    directives, backslashes and non-ASCII text compile, and every name gives the frame the NumPy
    model (which resolves names in Python) gives, bit for bit; a prefix of a name is not that name."""
    frames = {name: dict(link=f"link {k} \"{name}\"" if k < 2 else None, xyz=[0.1 * (k + 1), -0.05, 0.02 * k],
                         rpy=[0.2, -0.1 * k, 0.3]) for k, name in enumerate(HOSTILE_NAMES)}
    data = dict(name='arm "*/', convention="standard",
                links=[dict(joint="revolute", name=f"link {k} \"{HOSTILE_NAMES[k]}\"", a=0.3, alpha="pi/2", mass=1,
                            com=[0.1, 0, 0], inertia=[0.01, 0.02, 0.02]) for k in range(3)],
                frames=frames)
    robot = robot_from_mapping(data, source="hostile.yaml")
    c = compiled(robot, "c", tmp_path_factory)
    py = compiled(robot, "numpy", tmp_path_factory)
    rng = np.random.default_rng(4)
    q, qd = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    names = list(HOSTILE_NAMES) + [lk.name for lk in robot.links]
    for name in names:
        assert np.array_equal(c.fk(q, name), py.fk(q, name)), name
        assert np.array_equal(c.jacobian(q, name), py.jacobian(q, name)), name
        np.testing.assert_allclose(c.jacobian_dot_qd(q, qd, name), py.jacobian_dot_qd(q, qd, name), rtol=0, atol=1e-15)
    assert np.array_equal(c.jacobians(q, names), py.jacobians(q, names))
    for model in (c, py):
        with pytest.raises(krondyn.StateError, match="no frame"):
            model.fk(q, HOSTILE_NAMES[0][:-2])
