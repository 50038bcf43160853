"""Pictures: the drawn chain against Pinocchio's forward kinematics, the files
`krondyn show` and `krondyn simulate --animate` write, and Jupyter's displays.

What was drawn is read back from the matplotlib artists (each carries a
``gid``) and compared with Pinocchio — for both sources of the link frames, the
compiled model's ``fk`` and the core's numeric chain:

* built-in robots: Pinocchio models built from the description
  (``krondyn.validate.pinocchio.build_model``) with an operational frame at
  ``tip_i`` on joint i — link frame i — and ``framesForwardKinematics``;
  joint frames ``oMi``, joint axes the columns of ``computeJointJacobians``
  (angular part for a revolute joint, linear for a prismatic one), centres of
  mass ``oMi · lever`` (of the links with mass);
* the Panda and UR5 URDF files: Pinocchio's own URDF parser, link frame i the
  body frame of the URDF link krondyn's link i is named after.
"""
from __future__ import annotations

import io
import json
import warnings

import numpy as np
import pytest
import sympy as sp

import krondyn
from krondyn.chain import chain_numbers
from krondyn.errors import KrondynError, StateError
from krondyn.viz import animate_result, draw_robot, robot_pose
from krondyn.viz.animate import frame_indices

pin = pytest.importorskip("pinocchio")
Image = pytest.importorskip("PIL.Image")

from engines import assert_close  # noqa: E402
from test_cli import run  # noqa: E402
from test_urdf import PANDA_ARM, example_robot_data, pin_config, pinocchio_model  # noqa: E402

BUILTINS = ("planar2r", "paper-3link", "puma560", "stanford", "panda")


def load(name, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name, **kw)


def drawn(fig) -> dict:
    """gid → the drawn 3D data: points (m, 3) of lines, segments (m, 2, 3) of collections."""
    ax = fig.axes[0]
    out = {}
    for line in ax.lines:
        if line.get_gid():
            out[line.get_gid()] = np.array(line.get_data_3d(), dtype=float).T
    for coll in ax.collections:
        if coll.get_gid():
            out[coll.get_gid()] = np.array(coll._segments3d, dtype=float).reshape(-1, 2, 3)
    return out


def pinocchio_of_description(robot):
    """Pinocchio model of the description with frame 'link i' = link frame i (at tip_i on joint i)."""
    from krondyn.validate.pinocchio import build_model
    chain = chain_numbers(robot)
    model = build_model(chain)
    for i, link in enumerate(chain.links, start=1):
        model.addFrame(pin.Frame(f"link {i}", i, pin.SE3(link.tip[:3, :3].copy(), link.tip[:3, 3].copy()),
                                 pin.FrameType.OP_FRAME))
    return model, [model.getFrameId(f"link {i}") for i in range(1, chain.n + 1)]


def pinocchio_pose(model, frame_ids, kinds, qp):
    """Link-frame origins, joint origins, joint axes and centres of mass by Pinocchio."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, qp)
    J = pin.computeJointJacobians(model, data, qp)          # WORLD frame, 6 × nv: [linear; angular]
    links = np.array([data.oMf[f].translation for f in frame_ids])
    joints = np.array([data.oMi[k].translation for k in range(1, model.njoints)])
    axes = np.array([J[3:, k] if kind == "revolute" else J[:3, k] for k, kind in enumerate(kinds)])
    coms = np.array([data.oMi[k].act(model.inertias[k].lever) for k in range(1, model.njoints)
                     if model.inertias[k].mass > 0])          # a massless body has no centre of mass
    return links, joints, axes, coms


def check_drawing(fig, robot, expected, scale):
    links, joints, axes, coms = expected
    got = drawn(fig)
    n = robot.n
    assert_close(got["link frames"], links, rtol=1e-12, what="link frame origins", floor=scale)
    assert_close(got["joints"], joints, rtol=1e-12, what="joint origins", floor=scale)
    assert_close(got["centres of mass"], coms, rtol=1e-12, what="centres of mass", floor=scale)
    # the links' polyline: base, then joint i and link frame i in turn
    poly = got["links"]
    assert_close(poly[0], np.zeros(3), what="base")
    assert_close(poly[1:2 * n + 1:2], joints, rtol=1e-12, what="polyline joints", floor=scale)
    assert_close(poly[2:2 * n + 1:2], links, rtol=1e-12, what="polyline frames", floor=scale)
    # the joint axes: segments through the joint origins along the axes
    segs = np.concatenate([got["joint axes"], got["joint axes (prismatic)"]])
    order = [k for k, l in enumerate(robot.links) if l.joint.value == "revolute"] + \
            [k for k, l in enumerate(robot.links) if l.joint.value != "revolute"]
    direction = segs[:, 1] - segs[:, 0]
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    assert_close(direction, axes[order], rtol=1e-12, what="joint axes")
    assert_close(segs.mean(axis=1), joints[order], rtol=1e-12, what="joint axes' centres", floor=scale)
    # the link frames' triads: x, y, z along the columns of R_0_i, from the frame origins
    for letter in "xyz":
        triad = got[f"frame {letter}"]
        assert triad.shape == (n + 1, 2, 3)
        assert_close(triad[1:, 0], links, rtol=1e-12, what=f"triad {letter}", floor=scale)
    return got


@pytest.mark.parametrize("name", BUILTINS)
def test_drawn_chain_equals_pinocchio_forward_kinematics(name):
    """Both sources of T_0_i — the compiled model's fk and the core's chain — draw what Pinocchio computes."""
    robot = load(name)
    model, frame_ids = pinocchio_of_description(robot)
    kinds = [l.joint.value for l in robot.links]
    fast = krondyn.compile(robot, quiet=True)
    rng = np.random.default_rng(7)
    scale = float(sum(np.abs(l.origin[:3, 3]).sum() + np.abs(l.tip[:3, 3]).sum()
                      for l in chain_numbers(robot).links))
    data = model.createData()
    for _ in range(3):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        expected = pinocchio_pose(model, frame_ids, kinds, q)
        for source, fig in (("krondyn.chain", draw_robot(robot, q)), ("compiled fk", draw_robot(robot, q, model=fast))):
            check_drawing(fig, robot, expected, scale)
            pin.framesForwardKinematics(model, data, q)
            check_tool(fig, data.oMf[frame_ids[-1]].homogeneous, scale)     # no tool key: link frame n
        assert robot_pose(robot, q, model=fast).source == "compiled fk"
        # the compiled path draws fk's own numbers
        assert np.array_equal(drawn(fig)["link frames"], fast.fk(q)[:, :3, 3])


def check_tool(fig, T_tool, scale):
    """The tool triad starts at the tool frame's origin along its axes."""
    got = drawn(fig)
    for k, letter in enumerate("xyz"):
        seg = got[f"tool {letter}"].reshape(2, 3)
        assert_close(seg[0], T_tool[:3, 3], rtol=1e-12, what=f"tool origin ({letter})", floor=scale)
        d = (seg[1] - seg[0]) / np.linalg.norm(seg[1] - seg[0])
        assert_close(d, T_tool[:3, k], rtol=1e-12, what=f"tool axis {letter}")


def test_drawn_tool_frame_of_a_robot_file_equals_pinocchio(tmp_path):
    """A robot file's tool key (xyz, rpy from link frame n): Pinocchio's frame at tip_n · tool,
    the rotation from Pinocchio's own rpyToMatrix."""
    from importlib.resources import files
    text = (files("krondyn.robots") / "paper-3link.yaml").read_text()
    path = tmp_path / "arm.yaml"
    path.write_text(text + "\ntool: {xyz: [0.05, -0.02, 0.03], rpy: [0.1, 0.2, 0.3]}\n")
    robot = load(str(path))
    model, frame_ids = pinocchio_of_description(robot)
    tip = chain_numbers(robot).links[-1].tip
    tool = pin.SE3(tip[:3, :3].copy(), tip[:3, 3].copy()) * pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3),
                                                                     np.array([0.05, -0.02, 0.03]))
    fid = model.addFrame(pin.Frame("tool", robot.n, tool, pin.FrameType.OP_FRAME))
    data = model.createData()
    q = np.array([0.4, -1.1, 2.0])
    pin.framesForwardKinematics(model, data, q)
    for fig in (draw_robot(robot, q), draw_robot(robot, q, model=krondyn.compile(robot, quiet=True))):
        check_tool(fig, data.oMf[fid].homogeneous, 1.0)
        check_drawing(fig, robot, pinocchio_pose(model, frame_ids, ["revolute"] * 3, q), 1.0)


@pytest.mark.parametrize("which", ["panda", "ur5"])
def test_drawn_urdf_chain_equals_pinocchio_urdf_parser(which):
    if which == "panda":
        path, tip, keep = example_robot_data("panda_description/urdf/panda.urdf"), "panda_hand_tcp", PANDA_ARM
    else:
        path, tip, keep = example_robot_data("ur_description/urdf/ur5_robot.urdf"), None, None
    robot = load(str(path), tip=tip)
    model = pinocchio_model(path, keep=keep)
    frame_ids = [model.getFrameId(link.name) for link in robot.links]
    kinds = [l.joint.value for l in robot.links]
    fast = krondyn.compile(robot, quiet=True)
    rng = np.random.default_rng(11)
    for _ in range(3):
        q = rng.uniform(-np.pi, np.pi, robot.n)
        qp = pin_config(model, q)
        for fig in (draw_robot(robot, q), draw_robot(robot, q, model=fast)):
            check_drawing(fig, robot, pinocchio_pose(model, frame_ids, kinds, qp), 1.0)
            if tip is not None:     # the tool frame: the --tip link behind fixed joints
                data = model.createData()
                pin.framesForwardKinematics(model, data, qp)
                check_tool(fig, data.oMf[model.getFrameId(tip)].homogeneous, 1.0)


def test_pose_checks_the_state():
    robot = load("paper-3link")
    with pytest.raises(StateError, match=r"q: expected shape \(3,\), got \(2,\)"):
        robot_pose(robot, [0.0, 1.0])
    with pytest.raises(StateError, match="q: contains non-finite values"):
        robot_pose(robot, [0.0, np.nan, 1.0])


def _image(path):
    im = Image.open(path)
    im.load()
    return im


def _ink(im) -> float:
    """The fraction of pixels that are not (near) white."""
    a = np.asarray(im.convert("RGB"), dtype=float)
    return float((a.min(axis=2) < 200).mean())


def test_show_writes_a_picture(tmp_path):
    out = tmp_path / "arm.png"
    code, stdout, err = run(["show", "paper-3link", "--q", "0.3,-0.5,pi/4", "--output", str(out)])
    assert code == 0, err
    im = _image(out)
    assert im.format == "PNG" and im.size == (605, 605)
    assert _ink(im) > 0.01
    svg = tmp_path / "arm.svg"
    code, _, err = run(["show", "puma560", "--output", str(svg)])
    assert code == 0, err
    assert svg.read_text().lstrip().startswith("<?xml") and "<svg" in svg.read_text()


@pytest.mark.parametrize("argv, message", [
    (["show", "paper-3link", "--output", "arm.jpg"], "--output: arm.jpg: unknown picture format '.jpg'"),
    (["show", "paper-3link", "--q", "1,2", "--output", "arm.png"], "--q: expected 3 comma-separated values, got 2"),
    (["show", "paper-3link", "--q", "1,2,x", "--output", "arm.png"], "--q: value 3 ('x') is not a number"),
])
def test_show_bad_input_is_one_line(argv, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(argv)
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "arm.png").exists()


def test_simulate_animate_writes_gif_and_html(tmp_path):
    argv = ["simulate", "paper-3link", "--controller", "computed-torque", "--duration", "0.2", "--sample", "0.02",
            "--quiet", "--output", str(tmp_path)]
    code, _, err = run(argv + ["--animate"])
    assert code == 0, err
    im = _image(tmp_path / "animation.gif")
    assert im.format == "GIF" and im.n_frames == 11          # every sample (11 ≤ the 120-frame bound)
    assert _ink(im) > 0.01
    code, _, err = run(argv + ["--animate", "html"])
    assert code == 0, err
    page = (tmp_path / "animation.html").read_text()
    assert page.startswith("<!DOCTYPE html>") and page.count("data:image/jpeg;base64") == 11
    assert json.loads((tmp_path / "summary.json").read_text())["success"]


def test_animation_frames_are_bounded_and_drawn_at_the_sampled_states(tmp_path):
    robot = load("paper-3link")
    from krondyn.validate import pinocchio_plant
    plant = pinocchio_plant(robot)
    res = krondyn.simulate(plant, lambda t, q, qd: np.zeros(3), (0.0, 1.0), np.array([0.3, -0.2, 0.5]),
                           np.zeros(3), rtol=1e-9, atol=1e-9)
    assert len(res.t) == 1001
    info = animate_result(robot, res, tmp_path / "fall.gif", max_frames=8)
    assert info["frames"] == 8 and _image(tmp_path / "fall.gif").n_frames == 8
    idx = info["indices"]
    assert idx[0] == 0 and idx[-1] == 1000 and np.all(np.diff(res.t[idx]) > 0.13)
    # after writing, the artists show the last frame: the state at t = 1 s
    model, frame_ids = pinocchio_of_description(robot)
    check_drawing(info["figure"], robot, pinocchio_pose(model, frame_ids, ["revolute"] * 3, res.q[idx[-1]]), 1.0)
    with pytest.raises(KrondynError, match=r"path: fall.mp4: unknown animation format '.mp4'"):
        animate_result(robot, res, tmp_path / "fall.mp4")


def test_frame_indices_keep_first_and_last():
    t = np.linspace(0.0, 2.0, 2001)
    idx = frame_indices(t, 120)
    assert len(idx) == 120 and idx[0] == 0 and idx[-1] == 2000
    spacing = np.diff(t[idx])
    assert spacing.max() - spacing.min() <= 1e-3 + 1e-12     # even to within one sample


# ------------------------------------------------------------------ Jupyter

def test_model_latex_shows_the_closed_form_of_the_planar_arm():
    """The LaTeX shown is that of M, C, g, and its M and g equal Spong's closed form
    (Robot Modeling and Control, 2006, §7.4.1) for this arm."""
    from krondyn.symbolic.simplify import simplify_matrix
    model = krondyn.derive(load("planar2r"))
    text = model._repr_latex_()
    M, C, g = (simplify_matrix(m, model.q) for m in (model.M, model.C, model.g))
    assert text == (r"$\mathbf{M} = " + sp.latex(M) + r",\quad \mathbf{C} = " + sp.latex(C)
                    + r",\quad \mathbf{g} = " + sp.latex(g) + "$")
    l1, l2, m1, m2, w, grav = sp.symbols("l1 l2 m1 m2 w g")
    q1, q2 = model.q
    lc1, lc2 = l1 / 2, l2 / 2
    I1, I2 = m1 * (l1**2 + w**2) / 12, m2 * (l2**2 + w**2) / 12
    M_spong = sp.Matrix([[m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * sp.cos(q2)) + I1 + I2,
                          m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2],
                         [m2 * (lc2**2 + l1 * lc2 * sp.cos(q2)) + I2, m2 * lc2**2 + I2]])
    g_spong = sp.Matrix([(m1 * lc1 + m2 * l1) * grav * sp.cos(q1) + m2 * lc2 * grav * sp.cos(q1 + q2),
                         m2 * lc2 * grav * sp.cos(q1 + q2)])
    assert sp.simplify(M - M_spong) == sp.zeros(2, 2)
    assert sp.simplify(g - g_spong) == sp.zeros(2, 1)


def test_model_latex_is_bounded():
    from krondyn.symbolic.model import LATEX_MAX_CHARS
    text = krondyn.derive(load("paper-3link"))._repr_latex_()
    assert text.startswith(r"$\mathbf{M} =") and len(text) <= LATEX_MAX_CHARS
    big = krondyn.derive(load("panda"))._repr_latex_()
    assert len(big) < 300 and r"\mathbb{R}^{7 \times 7}" in big and big.count("$") == 2


def test_robot_shows_its_drawing_in_jupyter():
    robot = load("paper-3link")
    png = robot._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    im = Image.open(io.BytesIO(png))
    assert im.size == (440, 440) and _ink(im) > 0.01
    assert robot.without_values(["l1"])._repr_png_() is None     # no numbers: the text repr instead
