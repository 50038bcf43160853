"""URDF reading (krondyn.io.urdf) against Pinocchio's own URDF parser.

Real files shipped by PyPI packages: example-robot-data's Panda (fingers held at
zero: Pinocchio's buildReducedModel with the finger joints locked), UR5, UR10,
xArm 7, Kinova, Unitree Z1, and two files with questionable inertial data that
warn but load (TALOS left arm, FingerEdu); KUKA's KR 16-2 from rtb-data (the data package of roboticstoolbox-python; its
LBR iiwa URDF has no inertial data, so it serves the "no inertial" case). M, C,
C qd, g and tau from krondyn's closed form are compared with Pinocchio's
buildModelFromUrdf (crba, computeCoriolisMatrix, computeGeneralizedGravity,
rnea) at 20 seeded random states each, to 1e-10 relative. Then hand-written
files in tests/data/urdf: every feature the reader merges or transforms, a tree
with held joints, and bad files, each with its error.
"""
from __future__ import annotations

import importlib.metadata
import zlib
import warnings
from pathlib import Path

import numpy as np
import pytest
import symengine as se

import krondyn
from krondyn.io.urdf import STANDARD_GRAVITY, load_urdf, robot_from_urdf_string
from engines import PinocchioRef, assert_close, random_states

import pinocchio as pin  # a test dependency (pyproject [test]): never skipped

DATA = Path(__file__).parent / "data" / "urdf"
STATES = 20


# ---------------------------------------------------------------------------
# helpers

def example_robot_data(relative: str) -> Path:
    """A file of the example-robot-data package (its data lives under cmeel.prefix/share)."""
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if str(f).endswith(relative):
            return Path(dist.locate_file(f))
    raise FileNotFoundError(f"example-robot-data does not ship {relative}")


def rtb_data(relative: str) -> Path:
    """A file of the rtb-data package (roboticstoolbox-python's robot files)."""
    import rtbdata
    path = Path(rtbdata.__file__).parent / relative
    assert path.exists(), path
    return path


def evaluator(robot):
    """M, C, g of krondyn's symbolic model at numeric states: a SymEngine Lambdify of
    the derived matrices themselves (independent of krondyn's codegen)."""
    dyn = krondyn.derive(robot, numeric=True).dynamics
    n = robot.n
    f = se.Lambdify(list(robot.q) + list(robot.qd), [e for m in (dyn.M, dyn.C, dyn.g) for e in m],
                    cse=True, backend="lambda")

    def ev(q, qd):
        out = np.asarray(f(np.concatenate([q, qd])), dtype=float).ravel()
        return out[:n * n].reshape(n, n), out[n * n:2 * n * n].reshape(n, n), out[2 * n * n:]
    return ev


def pin_config(model, q):
    """Pinocchio's configuration vector for joint angles q (continuous joints take cos, sin)."""
    parts = []
    for joint, qi in zip(list(model.joints)[1:], q):
        parts += [np.cos(qi), np.sin(qi)] if joint.nq == 2 else [qi]
    return np.array(parts)


def pinocchio_model(urdf: Path | str, *, keep=None, from_xml=False):
    """Pinocchio's model of a URDF, with every joint not in *keep* locked at zero."""
    model = pin.buildModelFromXML(urdf) if from_xml else pin.buildModelFromUrdf(str(urdf))
    if keep is not None:
        lock = [model.getJointId(name) for name in list(model.names)[1:] if name not in keep]
        if lock:
            model = pin.buildReducedModel(model, lock, pin.neutral(model))
    model.gravity.linear = np.array([0.0, 0.0, -STANDARD_GRAVITY])
    return model


def compare_with_pinocchio(robot, model, *, states=STATES, seed=0, rtol=1e-10):
    """Assert M, C, C qd, g, tau agree; return the largest relative error of each."""
    ev, ref = evaluator(robot), PinocchioRef(model)
    assert model.nv == robot.n
    worst = {}
    for q, qd, qdd in random_states(robot.n, states, seed=seed):
        M, C, g = ev(q, qd)
        qp = pin_config(model, q)
        pairs = {"M": (M, ref.M(qp)), "C": (C, ref.C(qp, qd)), "C qd": (C @ qd, ref.C(qp, qd) @ qd),
                 "g": (g, ref.g(qp)), "tau": (M @ qdd + C @ qd + g, ref.tau(qp, qd, qdd))}
        # where C is zero (e.g. one joint) its round-off is judged against |M| |qd| (|M| |qd|² for C qd)
        m, v = float(np.abs(M).max()), float(np.abs(qd).max())
        floors = {"C": m * v, "C qd": m * v * v}
        for what, (ours, theirs) in pairs.items():
            assert_close(ours, theirs, rtol=rtol, what=f"{robot.name} {what}", floor=floors.get(what, 0.0))
            scale = max(float(np.abs(theirs).max()), floors.get(what, 0.0), 1e-300)
            worst[what] = max(worst.get(what, 0.0), float(np.abs(ours - theirs).max()) / scale)
    return worst


def load_quiet(path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error", krondyn.PhysicalWarning)   # these files load without warnings
        return krondyn.load(path, **kw)


# ---------------------------------------------------------------------------
# real files against Pinocchio

PANDA_ARM = {f"panda_joint{i}" for i in range(1, 8)}
REAL = {
    "panda": (lambda: example_robot_data("panda_description/urdf/panda.urdf"), "panda_hand_tcp", PANDA_ARM),
    "ur5": (lambda: example_robot_data("ur_description/urdf/ur5_robot.urdf"), None, None),
    "ur10": (lambda: example_robot_data("ur_description/urdf/ur10_robot.urdf"), None, None),
    "kuka_kr16": (lambda: rtb_data("xacro/kuka_description/kuka_kr16/urdf/kr16_2.urdf"), None, None),
    "xarm7": (lambda: example_robot_data("xarm_description/urdf/xarm7.urdf"), None, None),
    "kinova": (lambda: example_robot_data("kinova_description/robots/kinova.urdf"), None, None),
    "z1": (lambda: example_robot_data("z1_description/urdf/z1.urdf"), None, None),
}
#: real files with physically questionable data: the warnings they give, and they still load
WARNING_REAL = {
    # force/torque sensor links given as point masses (0.1 kg, zero tensor), merged into the wrist
    "talos_left_arm": ("talos_data/robots/talos_left_arm.urdf",
                       ["link 'wrist_left_ft_link' <inertial>: inertia only positive semi-definite (eigenvalues 0, 0, 0)",
                        "link 'wrist_left_ft_tool_link' <inertial>: inertia only positive semi-definite"]),
    # a thin rod with izz = 0 (the file says the values are borrowed from another robot)
    "finger_edu": ("finger_edu_description/robots/finger_edu.urdf",
                   ["link 'finger_lower_link' <inertial>: inertia only positive semi-definite "
                    "(eigenvalues 0, 0.00012, 0.00012)"]),
}


@pytest.mark.parametrize("name", sorted(REAL))
def test_real_urdf_matches_pinocchio(name):
    path_of, tip, keep = REAL[name]
    path = path_of()
    robot = load_quiet(path, tip=tip)
    model = pinocchio_model(path, keep=keep)
    # the same chain: krondyn's link k is the body Pinocchio attaches to its joint k
    for k, link in enumerate(robot.links, start=1):
        assert model.frames[model.getFrameId(link.name)].parentJoint == k, link.name
    compare_with_pinocchio(robot, model, seed=zlib.crc32(name.encode()))


@pytest.mark.parametrize("name", sorted(WARNING_REAL))
def test_real_urdf_with_questionable_data_warns_and_loads(name):
    relative, expected = WARNING_REAL[name]
    path = example_robot_data(relative)
    with pytest.warns(krondyn.PhysicalWarning) as record:
        robot = krondyn.load(path)
    messages = [str(w.message) for w in record]
    assert len(messages) == len(expected), messages
    for text in expected:
        assert any(text in m for m in messages), (text, messages)
    with pytest.raises(krondyn.RobotFileError, match=r"\(strict\)"):
        krondyn.load(path, strict=True)
    compare_with_pinocchio(robot, pinocchio_model(path), seed=zlib.crc32(name.encode()))


def test_panda_fingers_held_and_said():
    path = example_robot_data("panda_description/urdf/panda.urdf")
    robot = load_quiet(path, tip="panda_hand_tcp")
    assert robot.n == 7
    assert [link.name for link in robot.links] == [f"panda_link{i}" for i in range(1, 8)]
    (note,) = robot.notes
    assert "held at zero" in note and "'panda_finger_joint1', 'panda_finger_joint2'" in note
    assert "merged into 'panda_link7'" in note
    # the tip may be any link after the last moving joint: the same chain and merged inertia
    assert load_quiet(path, tip="panda_link7").links == robot.links
    assert load_quiet(path, tip="panda_hand").links == robot.links


def test_panda_without_tip_lists_candidate_tips():
    path = example_robot_data("panda_description/urdf/panda.urdf")
    with pytest.raises(krondyn.RobotFileError) as err:
        krondyn.load(path, tree=False)                   # one chain asked for without --tip
    msg = str(err.value)
    assert "not a single chain" in msg and "at link 'panda_hand'" in msg
    assert "'panda_finger_joint1', 'panda_finger_joint2'" in msg
    for tip in ("panda_hand_tcp", "panda_leftfinger", "panda_rightfinger"):
        assert f"'{tip}'" in msg


def test_panda_finger_as_tip_is_a_mimic_error():
    path = example_robot_data("panda_description/urdf/panda.urdf")
    # the right finger mimics the left one: on the chain it is an error ...
    with pytest.raises(krondyn.RobotFileError) as err:
        krondyn.load(path, tip="panda_rightfinger")
    assert err.value.field == "joint 'panda_finger_joint2' <mimic>"
    assert "follows joint 'panda_finger_joint1', which is not on the loaded chain" in err.value.message
    # (with mimic=False the right finger is an independent joint, and the chain loads)
    assert krondyn.load(path, tip="panda_rightfinger", mimic=False).n == 8
    # ... and held while the left finger moves it would contradict the file: an error too
    with pytest.raises(krondyn.RobotFileError, match="follows joint 'panda_finger_joint1' on the chain"):
        krondyn.load(path, tip="panda_leftfinger")


def test_ur5_loads_as_a_chain_with_fixed_frames_merged():
    robot = load_quiet(example_robot_data("ur_description/urdf/ur5_robot.urdf"))
    assert robot.n == 6 and robot.notes == ()
    assert robot.gravity == (0, 0, -se.Symbol("g")) and robot.values == {"g": STANDARD_GRAVITY}
    # ee_link and tool0 are massless frames: merged without warnings, the inertia kept verbatim
    wrist3 = robot.links[-1].inertial
    assert float(wrist3.mass) == 0.1879 and [float(x) for x in wrist3.inertia[:3]] == [0.0171364731454,
                                                                                     0.0171364731454, 0.033822]


def test_kuka_iiwa_without_inertials():
    path = rtb_data("xacro/kuka_description/kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf")
    with pytest.raises(krondyn.RobotFileError) as err:
        krondyn.load(path)
    assert err.value.field == "link 'link_1' <inertial>"
    assert "joint 'joint_a1'" in err.value.message and "--massless-ok" in err.value.message
    robot = krondyn.load(path, massless_ok=True)
    assert robot.n == 7
    assert sum("taken as massless" in note for note in robot.notes) == 7
    assert all(link.inertial.mass == 0 for link in robot.links)


# ---------------------------------------------------------------------------
# hand-written files

def test_testarm_every_feature_matches_pinocchio():
    robot = load_quiet(DATA / "testarm.urdf")
    assert [link.name for link in robot.links] == ["l1", "l2", "l3", "l4"]
    assert [link.joint.value for link in robot.links] == ["revolute", "revolute", "prismatic", "revolute"]
    assert robot.links[1].axis == (0, se.RealDouble(0.6), se.RealDouble(0.8))
    worst = compare_with_pinocchio(robot, pinocchio_model(DATA / "testarm.urdf"), seed=11)
    assert max(worst.values()) < 1e-12


def test_testarm_merged_inertia_by_hand():
    """l2 + motor2 combined in l2's frame, computed here directly with NumPy."""
    def rpy(r, p, y):
        cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
        Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
        Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
        Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
        return Rz @ Ry @ Rx
    m1, c1 = 2.1, np.array([0.2, 0.01, -0.02])
    I1 = np.array([[0.004, 0, 0.0005], [0, 0.03, 0], [0.0005, 0, 0.031]])
    Rm, pm = rpy(0, 0.7, 0), np.array([0, 0.1, 0])
    Ri = rpy(0.2, 0, -0.4)
    m2, c2 = 0.9, pm + Rm @ np.array([0.01, 0, 0.03])
    I2 = (Rm @ Ri) @ np.array([[0.002, 0.0001, 0], [0.0001, 0.002, -0.0002], [0, -0.0002, 0.001]]) @ (Rm @ Ri).T
    m = m1 + m2
    c = (m1 * c1 + m2 * c2) / m

    def shift(mk, d):
        return mk * (d @ d * np.eye(3) - np.outer(d, d))
    I = I1 + shift(m1, c1 - c) + I2 + shift(m2, c2 - c)
    ours = load_quiet(DATA / "testarm.urdf").links[1].inertial
    assert float(ours.mass) == pytest.approx(m, rel=1e-15)
    np.testing.assert_allclose([float(x) for x in ours.com], c, rtol=1e-14, atol=1e-16)
    T = np.array([[float(x) for x in row] for row in ours.tensor])
    np.testing.assert_allclose(T, I, rtol=1e-13, atol=1e-17)


def test_branched_needs_a_tip_for_one_chain():
    with pytest.raises(krondyn.RobotFileError) as err:
        krondyn.load(DATA / "branched.urdf", tree=False)
    assert "at link 'turret' the joints 'j2a', 'j2b' branch" in err.value.message
    assert "Candidate tips: 'a_tip', 'b_finger_link'" in err.value.message


def test_branched_tip_holds_the_other_arm_like_buildReducedModel():
    robot = load_quiet(DATA / "branched.urdf", tip="a_tip")
    assert [link.name for link in robot.links] == ["turret", "a1", "a2"]
    (note,) = robot.notes
    assert "joints 'j2b', 'b_finger'" in note and "merged into 'turret'" in note
    compare_with_pinocchio(robot, pinocchio_model(DATA / "branched.urdf", keep={"j1", "j2a", "j3a"}), seed=4)


def test_branched_base_turns_gravity_into_the_base_frame():
    # base a1 is turned by rpy (pi/2, 0, 0): gravity in a1's frame is (0, -g, ~0)
    robot = load_quiet(DATA / "branched.urdf", base="a1", tip="a_tip")
    assert robot.n == 1
    assert any("above the base link 'a1'" in note for note in robot.notes)
    gravity = [float(e.subs({se.Symbol("g"): 1.0})) for e in robot.gravity]
    np.testing.assert_allclose(gravity, [0, -1, 0], atol=1e-15)
    compare_with_pinocchio(robot, pinocchio_model(DATA / "branched.urdf", keep={"j3a"}), seed=5)


def test_mimic_joint_following_the_chain_cannot_be_held():
    with pytest.raises(krondyn.RobotFileError, match="follows joint 'j2b' on the chain"):
        krondyn.load(DATA / "branched.urdf", tip="b1")


def test_gravity_parameter():
    robot = load_quiet(DATA / "testarm.urdf")
    heavier = robot.with_parameters(g=9.81)
    assert heavier.values["g"] == 9.81 and robot.values["g"] == STANDARD_GRAVITY


BAD = [
    ("bad_malformed.urdf", "", "malformed XML: mismatched tag: line 9"),
    ("bad_entity_bomb.urdf", "<!ENTITY>", "entity declarations are not allowed"),
    ("bad_external_entity.urdf", "<!ENTITY>", "entity declarations are not allowed"),
    ("bad_missing_parent.urdf", "joint 'j2' <parent>", "no link named 'l9'"),
    ("bad_cycle.urdf", "link 'l1'", "cycle: 'l1' -> 'l2' -> 'l3' -> 'l1'"),
    ("bad_closed_loop.urdf", "link 'coupler'", "child of two joints, 'j_c1' and 'j_c2' (a closed loop"),
    ("bad_zero_axis.urdf", "joint 'j2' <axis>", "zero axis"),
    ("bad_no_inertial.urdf", "link 'l2' <inertial>", "no inertial data; pass --massless-ok"),
    ("bad_floating.urdf", "joint 'free'", "floating joints are not supported"),
    ("bad_planar.urdf", "joint 'slide'", "planar joints are not supported"),
    ("bad_mimic.urdf", "joint 'j3' <mimic>", "follows joint 'j2', which is itself a mimic joint (of 'j1'); "
                                            "a mimic chain is not supported"),
    ("bad_number.urdf", "joint 'j2' <origin>", "xyz: 'abc' is not a number"),
    ("bad_xacro.urdf", "<xacro:property>", "run xacro"),
    ("bad_negative_mass.urdf", "link 'l1' <inertial>.mass", "negative mass -1.5"),
    ("bad_negative_inertia.urdf", "link 'l1' <inertial>.inertia", "negative eigenvalue -0.04"),
]


@pytest.mark.parametrize("name, field, message", BAD, ids=[b[0] for b in BAD])
def test_bad_files(name, field, message):
    """Each refused with its one-line message (entity files before any expansion: the
    message says so; how long a refusal takes is in benchmarks/timings.py)."""
    with pytest.raises(krondyn.RobotFileError) as err:
        krondyn.load(DATA / name)
    assert err.value.source == str(DATA / name)
    assert err.value.field == field
    assert message in err.value.message, err.value.message


def test_floating_base_hint_works():
    robot = load_quiet(DATA / "bad_floating.urdf", base="base")
    assert robot.n == 1 and robot.links[0].name == "l1"


def test_massless_ok():
    robot = krondyn.load(DATA / "bad_no_inertial.urdf", massless_ok=True)
    assert robot.n == 2 and robot.links[1].inertial.mass == 0
    assert robot.notes == ("link 'l2' (moved by joint 'j2') has no <inertial>: taken as massless",)


def test_physical_warnings_name_link_and_value_and_strict_makes_them_errors():
    with pytest.warns(krondyn.PhysicalWarning) as record:
        robot = krondyn.load(DATA / "warn_inertia.urdf")
    messages = [str(w.message) for w in record]
    assert any("link 'l1' <inertial>: inertia breaks the triangle inequality (0.001 + 0.002 < 0.01)" in m
               for m in messages)
    assert any("link 'l2' <inertial>: inertia only positive semi-definite (eigenvalues 0, 0, 0)" in m
               for m in messages)
    assert any("link 'l3' <inertial>: zero mass" in m for m in messages)
    assert any("joint 'j3' <axis>: axis xyz=\"0 1.0001 0\" is not a unit vector" in m for m in messages)
    assert robot.n == 3 and robot.links[2].axis == (0, 1, 0)           # loaded, axis normalised
    with pytest.raises(krondyn.RobotFileError, match=r"link 'l1' <inertial>: inertia breaks .*\(strict\)"):
        krondyn.load(DATA / "warn_inertia.urdf", strict=True)


def test_base_and_tip_errors():
    with pytest.raises(krondyn.RobotFileError, match="--base: no link named 'nope'"):
        krondyn.load(DATA / "testarm.urdf", base="nope")
    with pytest.raises(krondyn.RobotFileError, match="--tip: link 'l2' is not below the base link 'l3'"):
        krondyn.load(DATA / "testarm.urdf", base="l3", tip="l2")
    with pytest.raises(krondyn.RobotFileError, match="no moving joint between the base link 'l4' and 'tcp'"):
        krondyn.load(DATA / "testarm.urdf", base="l4", tip="tcp")
    with pytest.raises(krondyn.RobotFileError, match="only URDF files take a base or tip"):
        krondyn.load("planar2r", tip="link2")


@pytest.mark.parametrize("text, ok", [("1e-3", True), (".5", True), ("-0", True), ("+2.", True),
                                      ("1,2", False), ("nan", False), ("inf", False), ("1e400", False),
                                      ("0x10", False), ("1_000", False), ("__import__('os')", False)])
def test_numbers_are_checked_before_float(text, ok):
    urdf = f"""<robot name="n"><link name="b"/>
      <joint name="j" type="continuous"><parent link="b"/><child link="l"/><axis xyz="0 0 1"/></joint>
      <link name="l"><inertial><mass value="{text}"/>
        <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"""
    if ok:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", krondyn.PhysicalWarning)
            robot = robot_from_urdf_string(urdf)
        assert float(robot.links[0].inertial.mass) == abs(float(text))
    else:
        with pytest.raises(krondyn.RobotFileError) as err:
            robot_from_urdf_string(urdf)
        assert err.value.field == "link 'l' <inertial> <mass>"


def test_missing_file_and_directory():
    with pytest.raises(krondyn.RobotFileError, match="no such file"):
        load_urdf(DATA / "missing.urdf")
    with pytest.raises(krondyn.RobotFileError, match="not a URDF"):
        load_urdf(DATA)


# ---------------------------------------------------------------------------
# command line

def test_cli_says_which_joints_were_held(capsys):
    from krondyn.cli import main
    code = main(["eval", str(DATA / "branched.urdf"), "--tip", "a_tip", "--q", "0.1,0.2,0.3",
                 "--backend", "numpy", "--quiet", "--format", "json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "krondyn: note: held at zero" in err and "'j2b', 'b_finger'" in err
    assert '"M"' in out


def test_cli_reads_the_whole_tree_without_tip(tmp_path, capsys):
    """Without --tip the command line reads the whole tree (here branched.urdf with its <mimic>
    removed, so that both arms move independently); Pinocchio agrees with it."""
    import json
    import re
    from krondyn.cli import main
    text, count = re.subn(r"<mimic[^>]*/>", "", (DATA / "branched.urdf").read_text())
    assert count == 1
    path = tmp_path / "branched_free.urdf"
    path.write_text(text)
    code = main(["derive", str(path), "--quiet", "--numeric", "--format", "json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    robot = load_quiet(path)
    model = pinocchio_model(path)
    assert robot.n == model.nv == 5 and not robot.is_chain and len(json.loads(out)["M"]) == 5
    compare_with_pinocchio(robot, model, seed=6)
