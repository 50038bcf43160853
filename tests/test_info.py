"""``krondyn info``, the candidate tips of branching URDFs, what the held-joints note says, and
the xacro message.

The expected tree, parents and limits are read from the files here with the standard library's
XML parser and PyYAML (independent of krondyn's readers); the claim that the links of joints held
above the chain "play no part" is checked against Pinocchio's reduced model (Baxter's left arm).
"""
from __future__ import annotations

import contextlib
import re
import xml.etree.ElementTree as ET

import pytest
import yaml

import krondyn
from krondyn.cli import main
from krondyn.robots import builtin_path
from test_urdf import DATA, compare_with_pinocchio, example_robot_data, pinocchio_model


def _info(capsys, *argv):
    code = main(["info", *map(str, argv)])
    out, err = capsys.readouterr()
    assert code == 0, err
    return out, err


def _joints(path):
    root = ET.parse(path).getroot()
    return {j.get("name"): j for j in root.findall("joint")}


def test_info_draws_the_whole_urdf_tree_and_marks_the_chain(capsys):
    path = DATA / "branched.urdf"
    out, _ = _info(capsys, path, "--tip", "a_tip", "--quiet")
    joints = _joints(path)
    lines = out.splitlines()
    for name, el in joints.items():
        child = el.find("child").get("link")
        (line,) = [ln for ln in lines if re.search(rf"[├└]── {name} \[", ln)]
        assert line.split("→ ")[1].split()[0] == child
        assert f"[{el.get('type')}" in line
        # depth in the drawing = depth in the file's tree
        depth, link = 0, el.find("parent").get("link")
        parents = {j.find("child").get("link"): j.find("parent").get("link") for j in joints.values()}
        while link in parents:
            depth, link = depth + 1, parents[link]
        assert line.index("── ") == 4 * depth + 1, line
    marks = {ln.split(" [")[0].split("── ")[1]: ln for ln in lines if "── " in ln}
    assert "◀ q1" in marks["j1"] and "◀ q2" in marks["j2a"] and "◀ q3" in marks["j3a"]
    assert "held at 0, merged into turret" in marks["j2b"] and "held at 0, merged into turret" in marks["b_finger"]
    assert "mimics j2b" in marks["b_finger"]
    # the coordinate table: one row per chain joint, in order, limits as the file gives them
    rows = [ln for ln in lines if re.match(r"^q\d+\s", ln)]
    assert [r.split()[0] for r in rows] == ["q1", "q2", "q3"] and [r.split()[1] for r in rows] == ["j1", "j2a", "j3a"]
    for r in rows:
        lim = joints[r.split()[1]].find("limit")
        lo, hi = re.search(r"(\S+) … (\S+) rad", r).groups()
        assert float(lo) == float(lim.get("lower")) and float(hi) == float(lim.get("upper"))
        assert f"{float(lim.get('velocity')):g} rad/s" in r
    assert "tool frame (a_tip): fixed to frame 3 (a2)" in out
    xyz = joints["a_tip_joint"].find("origin").get("xyz").split()
    assert "offset xyz = (" + ", ".join(f"{float(x):g}" for x in xyz) + ")" in out


def test_info_of_a_branching_urdf_without_tip_lists_every_leaf(capsys):
    out, _ = _info(capsys, DATA / "branched.urdf")
    # (the whole tree is what --tip-less loading models; this file's mimic joint keeps it from
    # loading today, which the line below the drawing says: the leaves are listed either way)
    assert "no chain is modelled: " in out or "coordinates, in this order" in out
    root = ET.parse(DATA / "branched.urdf").getroot()
    parents = {j.find("parent").get("link") for j in root.findall("joint")}
    leaves = [el.get("name") for el in root.findall("link") if el.get("name") not in parents]
    listed = [ln.split()[0] for ln in out.split("candidate tips")[1].splitlines()[1:] if ln.startswith("  ")]
    assert sorted(listed) == sorted(leaves)
    assert re.search(r"b_finger_link \(3 moving\) \*", out)          # behind a mimic joint: not a chain
    assert re.search(r"a_tip \(3 moving\)$", out, re.M)


def test_info_of_a_builtin_lists_its_limits_in_coordinate_order(capsys):
    out, _ = _info(capsys, "panda", "--quiet")
    data = yaml.safe_load(builtin_path("panda").read_text(encoding="utf-8"))
    rows = [ln for ln in out.splitlines() if re.match(r"^q\d+\s", ln)]
    assert [r.split()[0] for r in rows] == [f"q{i}" for i in range(1, 8)]
    assert out.count("└── joint ") == 7 and "└── [fixed] → tool" in out
    for r, link in zip(rows, data["links"]):
        lo, hi = link["limits"]["position"]
        got = re.search(r"(\S+) … (\S+) rad", r).groups()
        assert tuple(map(float, got)) == pytest.approx((float(lo), float(hi)), abs=5e-5)


def test_info_errors_are_one_line(capsys):
    assert main(["info", "nope.urdf"]) == 2
    _, err = capsys.readouterr()
    assert err.startswith("krondyn: error: nope.urdf") and err.count("\n") == 1


def test_info_indentation_is_bounded(tmp_path, capsys):
    n = 120
    parts = ['<robot name="long"><link name="l0"/>']
    for i in range(1, n + 1):
        parts.append(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
                     f'<axis xyz="0 0 1"/></joint><link name="l{i}"><inertial><mass value="1"/>'
                     '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>')
    (tmp_path / "long.urdf").write_text("".join(parts) + "</robot>")
    out, _ = _info(capsys, tmp_path / "long.urdf", "--quiet")
    tree = [ln for ln in out.splitlines() if "── j" in ln]
    assert len(tree) == n
    assert max(len(ln) for ln in tree) < 4 * 40 + 120
    assert "[depth 120]" in tree[-1] and "◀ q120" in tree[-1]


# ---------------------------------------------------------------------------
# candidate tips and the held-joints note on real trees

@pytest.mark.parametrize("relative, arms", [
    ("baxter_description/urdf/baxter.urdf", 2),
    ("talos_data/robots/talos_full_v2.urdf", 2),
    ("tiago_description/robots/tiago.urdf", 1),
])
def test_candidate_tips_name_arm_tips_first(relative, arms):
    path = example_robot_data(relative)
    with pytest.raises(krondyn.RobotFileError) as err:
        krondyn.load(path, tree=False)                   # one chain asked for without --tip
    message = err.value.message
    assert not message.endswith("..."), message           # the message is not cut
    listed = re.findall(r"'([^']+)'", message.split("Candidate tips: ")[1])
    assert len(listed) >= arms
    # the first tips are arm tips: each is a usable chain of at least 7 moving joints
    for tip in listed[:arms]:
        with pytest.warns(krondyn.PhysicalWarning) if "talos" in relative else contextlib.nullcontext():
            robot = krondyn.load(path, tip=tip)
        assert robot.n >= 7, (tip, robot.n)


def test_baxter_note_says_what_happens_to_the_held_joints(capsys):
    import warnings
    path = example_robot_data("baxter_description/urdf/baxter.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)      # the gripper: a point mass
        robot = krondyn.load(path, tip="left_wrist")
    (note,) = robot.notes
    world, merged = note.split("; joints ")[0], note.split("; joints ")[1]
    assert "'head_pan'" in world and "'right_s0'" in world and "fixed to the world" in world
    assert "'l_gripper_l_finger_joint'" in merged and "merged into 'left_wrist'" in merged
    assert "'head_pan'" not in merged and "'right_s0'" not in merged
    # info's tree says the same per joint
    assert main(["info", str(path), "--tip", "left_wrist", "--quiet"]) == 0
    lines = {ln.split(" [")[0].split("── ")[-1]: ln for ln in capsys.readouterr().out.splitlines() if "── " in ln}
    assert lines["head_pan"].endswith("held at 0, fixed to the world with the base")
    assert lines["right_w2"].endswith("held at 0, fixed to the world with the base")
    assert "held at 0, merged into left_wrist" in lines["l_gripper_l_finger_joint"]
    assert lines["left_s0"].endswith("◀ q1") and lines["left_w2"].endswith("◀ q7")
    # and it is true: the model equals Pinocchio's with everything but the left arm locked
    keep = {f"left_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")}
    compare_with_pinocchio(robot, pinocchio_model(path, keep=keep), seed=18)


def test_xacro_file_says_run_xacro_first(tmp_path, capsys):
    path = tmp_path / "arm.urdf.xacro"
    path.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="arm"><xacro:property '
                    'name="l" value="1"/></robot>')
    with pytest.raises(krondyn.RobotFileError, match=r"run xacro first: xacro .*arm\.urdf\.xacro > robot\.urdf"):
        krondyn.load(path)
    assert main(["eval", str(path), "--q", "0"]) == 2
    _, err = capsys.readouterr()
    assert err.count("\n") == 1 and "run xacro first: xacro " in err and "mapping" not in err


_XACRO = '''<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="arm">
  <xacro:property name="length" value="0.4"/>
  <xacro:macro name="rod" params="name mass">
    <link name="${name}"><inertial><origin xyz="${length/2} 0 0"/><mass value="${mass}"/>
      <inertia ixx="0.01" iyy="${mass*length*length/12}" izz="${mass*length*length/12}" ixy="0" ixz="0" iyz="0"/>
    </inertial></link>
  </xacro:macro>
  <link name="base"/>
  <xacro:rod name="l1" mass="2"/>
  <xacro:rod name="l2" mass="1.5"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="${length} 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>'''


def test_xacro_opt_in_expands_the_file_like_the_xacro_tool(tmp_path, capsys):
    import subprocess
    import sys
    path = tmp_path / "arm.urdf.xacro"
    path.write_text(_XACRO)
    robot = krondyn.load(path, xacro=True)
    # the same as the URDF the xacro tool itself prints, read by Pinocchio
    urdf = subprocess.run([sys.executable, "-c", "import sys, xacro; sys.argv = ['xacro', sys.argv[1]]; xacro.main()",
                           str(path)], capture_output=True, text=True, check=True).stdout
    (tmp_path / "arm.urdf").write_text(urdf)
    assert [link.name for link in robot.links] == ["l1", "l2"]
    compare_with_pinocchio(robot, pinocchio_model(tmp_path / "arm.urdf"), seed=5)
    assert main(["info", str(path), "--xacro", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "◀ q1" in out and "◀ q2" in out
    # a xacro error is one line naming the file and --xacro; so is the file without the opt-in
    bad = tmp_path / "bad.xacro"
    bad.write_text(_XACRO.replace("${length}", "${lenght}"))
    assert main(["eval", str(bad), "--xacro", "--q", "0,0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{bad}: --xacro: xacro failed" in err and "lenght" in err
    assert main(["eval", str(path), "--q", "0,0"]) == 2
    err = capsys.readouterr().err
    assert "run xacro first" in err and "--xacro" in err and "only for files you trust" in err
