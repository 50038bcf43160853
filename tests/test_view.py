"""The 3-D viewer (``krondyn view``, ``krondyn.view``): its poses against Pinocchio, safe mesh
paths, the page as a headless Chromium renders it, and ``show`` without the extra."""
from __future__ import annotations

import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import krondyn
from krondyn.chain import chain_numbers
from krondyn.errors import KrondynError
from krondyn.viz.draw import robot_pose
from krondyn.viz.scene import (MeshPathError, MeshWarning, build_scene, load_mesh, resolve_mesh_path,
                               urdf_bodies)

ROOT = Path(__file__).resolve().parent.parent


def _panda_urdf() -> str:
    import pinocchio  # noqa: F401  (example-robot-data comes with the test extra)
    found = glob.glob(os.path.join(sys.prefix, "lib", "python3*", "site-packages", "cmeel.prefix", "share",
                                   "example-robot-data", "robots", "panda_description", "urdf", "panda.urdf"))
    if not found:
        pytest.fail("example-robot-data's panda.urdf is not installed (the test extra)")
    return found[0]


def _share(urdf: str) -> str:
    return urdf.split(os.sep + "example-robot-data" + os.sep)[0]


# ---------------------------------------------------------------------------
# poses against Pinocchio


def _pin_full(urdf):
    import pinocchio as pin
    model = pin.buildModelFromUrdf(urdf)
    return pin, model, model.createData()


def _pin_q(pin, model, values: dict[str, float]):
    q = pin.neutral(model)
    for name, v in values.items():
        q[model.joints[model.getJointId(name)].idx_q] = v
    return q


@pytest.mark.parametrize("base", [None, "panda_link2"])
def test_every_urdf_link_frame_matches_pinocchio(base):
    """Every URDF link's frame (fixed and held joints merged by the reader) = Pinocchio's
    framesForwardKinematics on the full URDF model, expressed in the chain's base frame."""
    urdf = _panda_urdf()
    robot = krondyn.load(urdf, base=base, tip="panda_hand")
    chain = chain_numbers(robot)
    from krondyn.io.urdf import read_urdf_tree
    tree = read_urdf_tree(Path(urdf).read_bytes(), source=urdf)
    bodies = urdf_bodies(tree, chain)
    assert set(bodies) == set(tree.links)
    pin, model, data = _pin_full(urdf)
    rng = np.random.default_rng(18)
    scene = build_scene(robot, geometry="links")            # body transforms only (no meshes read)
    for _ in range(4):
        q = rng.uniform(-1.5, 1.5, robot.n)
        joint_of = {tree.parent_joint(link.name).name: qi for link, qi in zip(robot.links, q)}
        qp = _pin_q(pin, model, joint_of)
        pin.framesForwardKinematics(model, data, qp)
        oMbase = data.oMf[model.getFrameId(base or "panda_link0")].homogeneous
        T = scene.body_transforms(q)
        for name, (body, X) in bodies.items():
            expected = np.linalg.solve(oMbase, data.oMf[model.getFrameId(name)].homogeneous)
            np.testing.assert_allclose(T[body] @ X, expected, atol=1e-12, err_msg=name)
    # the fingers hang off link 7 (held at zero), the hand off link 7 through fixed joints
    assert bodies["panda_leftfinger"][0] == bodies["panda_hand"][0] == robot.n
    assert bodies["panda_link0"][0] == 0


def test_visual_placements_match_pinocchio_geometry():
    """Each visual's frame = Pinocchio's GeometryModel placement (buildGeomFromUrdf, VISUAL)."""
    urdf = _panda_urdf()
    robot = krondyn.load(urdf, tip="panda_hand")
    scene = build_scene(robot)
    assert scene.origin == "urdf visuals" and scene.warnings == ()
    pin, model, data = _pin_full(urdf)
    geom = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.VISUAL, package_dirs=[_share(urdf)])
    gdata = pin.GeometryData(geom)
    q = np.array([0.3, -0.4, 0.2, -2.0, 0.1, 1.4, 0.6])
    from krondyn.io.urdf import read_urdf_tree
    tree = read_urdf_tree(Path(urdf).read_bytes(), source=urdf)
    qp = _pin_q(pin, model, {tree.parent_joint(link.name).name: qi for link, qi in zip(robot.links, q)})
    pin.forwardKinematics(model, data, qp)
    pin.updateGeometryPlacements(model, data, geom, gdata)
    placed = dict(zip((s.name for s in scene.shapes), scene.shape_transforms(q)))
    seen = 0
    for k, obj in enumerate(geom.geometryObjects):
        link, index = obj.name.rsplit("_", 1)
        mine = [T for name, T in placed.items() if name == f"{link}/visual{index}" or name.startswith(f"{link}/visual{index}/")]
        assert mine, obj.name
        for T in mine:
            np.testing.assert_allclose(T, gdata.oMg[k].homogeneous, atol=1e-12, err_msg=obj.name)
        seen += 1
    assert seen == 11                     # link0..7, hand, two fingers
    # the meshes were read: the hand's DAE in metres, about 0.2 m across (Franka's hand)
    hand = np.vstack([s.vertices for s in scene.shapes if s.link == "panda_hand"])
    assert 0.15 < np.ptp(hand[:, 1]) < 0.25


@pytest.mark.parametrize("name", krondyn.builtin_names())
def test_link_geometry_joins_the_joint_frames(name):
    """Without visuals the cylinders run from frame i-1 to joint i at q_i = 0 and from joint i to
    frame i — for revolute chains the steps of show's polyline (base, joint 1, frame 1, ...,
    frame n), which tests/test_viz.py checks against Pinocchio; each joint's marker lies along
    its axis, through the joint."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load(name)
    scene = build_scene(robot)
    assert scene.origin == "link geometry"
    q = np.random.default_rng(7).uniform(-1, 1, robot.n)
    pose = robot_pose(robot, q)
    markers = [(s, T) for s, T in zip(scene.shapes, scene.shape_transforms(q)) if s.name.startswith("joint")]
    assert len(markers) == robot.n
    for (s, T), J, axis, kind in zip(markers, pose.joint_frames, pose.joint_axes, pose.kinds):
        np.testing.assert_allclose(T[:3, 3], J[:3, 3], atol=1e-12)
        np.testing.assert_allclose(T[:3, 2], axis, atol=1e-12)
        assert s.kind == ("cylinder" if kind == "revolute" else "box")
    # expected: frame i-1 → the joint at q_i = 0 (T_0_{i-1} origin_i), joint i → frame i
    T = [np.eye(4), *pose.T_0_i]
    expected = []
    for i, link in enumerate(chain_numbers(robot).links, start=1):
        expected += [(T[i - 1][:3, 3], (T[i - 1] @ link.origin)[:3, 3]), (pose.joint_frames[i - 1][:3, 3], T[i][:3, 3])]
    expected = [(a, b) for a, b in expected if np.linalg.norm(b - a) > 1e-9]
    drawn = []
    for s, X in zip(scene.shapes, scene.shape_transforms(q)):
        if "segment" in s.name:
            h = np.ptp(s.vertices[:, 2]) / 2
            drawn.append(((X @ [0, 0, -h, 1])[:3], (X @ [0, 0, h, 1])[:3]))
    assert len(drawn) == len(expected)
    for a, b in expected:
        assert any(np.allclose(a, d0, atol=1e-9) and np.allclose(b, d1, atol=1e-9) for d0, d1 in drawn), (a, b)
    if "prismatic" not in pose.kinds:            # then the segments are the steps of show's polyline
        pts = pose.points
        assert len(drawn) == sum(np.linalg.norm(pts[k + 1] - pts[k]) > 1e-9 for k in range(len(pts) - 1))


# ---------------------------------------------------------------------------
# mesh files: safe paths, bounded reads, missing meshes


def _box_stl(path: Path, extents=(0.1, 0.2, 0.3)):
    import trimesh
    path.write_bytes(trimesh.creation.box(extents=extents).export(file_type="stl"))


def _package(tmp_path: Path) -> Path:
    pkg = tmp_path / "ws" / "my_robot"
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "package.xml").write_text("<package><name>my_robot</name></package>")
    _box_stl(pkg / "meshes" / "box.stl")
    return pkg


def _urdf(pkg: Path, mesh: str, scale="1 1 1") -> Path:
    text = f"""<robot name="one">
      <link name="base"><visual><geometry><box size="0.2 0.2 0.05"/></geometry></visual></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
        <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="arm">
        <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
        <visual><origin xyz="0.5 0 0"/><geometry><mesh filename="{mesh}" scale="{scale}"/></geometry>
          <material name="m"><color rgba="0.2 0.4 0.6 1"/></material></visual>
      </link>
    </robot>"""
    path = pkg / "urdf" / "one.urdf"
    path.write_text(text)
    return path


@pytest.mark.parametrize("name", ["package://my_robot/meshes/box.stl", "../meshes/box.stl", "MESHABS"])
def test_mesh_found_inside_the_package(tmp_path, name):
    pkg = _package(tmp_path)
    name = name.replace("MESHABS", "file://" + str(pkg / "meshes" / "box.stl"))
    urdf = _urdf(pkg, name, scale="2 1 -1")
    with warnings.catch_warnings():
        warnings.simplefilter("error", MeshWarning)
        scene = build_scene(krondyn.load(str(urdf)))
    mesh = [s for s in scene.shapes if s.kind == "mesh"]
    assert len(mesh) == 1 and mesh[0].body == 1 and mesh[0].rgba == (0.2, 0.4, 0.6, 1.0)
    np.testing.assert_allclose(np.ptp(mesh[0].vertices, axis=0), [0.2, 0.2, 0.3], atol=1e-12)   # scaled
    np.testing.assert_allclose(mesh[0].X[:3, 3], [0.5, 0, 0])
    box = [s for s in scene.shapes if s.kind == "box"]
    assert len(box) == 1 and box[0].body == 0
    np.testing.assert_allclose(np.ptp(box[0].vertices, axis=0), [0.2, 0.2, 0.05])


@pytest.mark.parametrize("name, why", [
    ("package://my_robot/../outside.stl", "outside"),
    ("package://my_robot/meshes/../../outside.stl", "outside"),
    ("../../outside.stl", "outside"),
    ("OUTSIDEABS", "outside"),
    ("package://my_robot/meshes/link.stl", "symlink"),
    ("package://my_robot/" + "/" + "OUTSIDEABS", "outside"),
    ("package://../outside.stl", "expected package://PACKAGE/PATH"),
    ("package://other/box.stl", "no package 'other'"),
    ("package://my_robot/meshes/nope.stl", "no such file"),
    ("package://my_robot/meshes/box.obj", "unknown mesh format"),
])
def test_mesh_paths_cannot_escape_the_package(tmp_path, name, why):
    pkg = _package(tmp_path)
    outside = tmp_path / "ws" / "outside.stl"
    _box_stl(outside)
    (pkg / "meshes" / "link.stl").symlink_to(outside)
    (pkg / "meshes" / "box.obj").write_text("v 0 0 0\n")
    name = name.replace("/OUTSIDEABS", str(outside)).replace("OUTSIDEABS", str(outside))
    urdf = _urdf(pkg, name)
    with pytest.raises(MeshPathError) as err:
        load_mesh(resolve_mesh_path(name, urdf))
    message = str(err.value)
    assert ("outside" in message if why in ("outside", "symlink") else why in message), message
    # in a scene: a warning naming the file and link, a primitive drawn instead
    with pytest.warns(MeshWarning, match=r"one\.urdf: link 'arm' <visual> 1: .*drawn as a primitive"):
        scene = build_scene(krondyn.load(str(urdf)))
    kinds = {s.kind for s in scene.shapes if s.body == 1}
    assert "sphere" in kinds and "cylinder" in kinds and "mesh" not in kinds


def test_package_dirs_and_size_limit(tmp_path, monkeypatch):
    pkg = _package(tmp_path)
    urdf = _urdf(pkg, "package://elsewhere/box.stl")
    other = tmp_path / "shared" / "elsewhere"
    other.mkdir(parents=True)
    _box_stl(other / "box.stl", extents=(1, 1, 1))
    with pytest.raises(MeshPathError, match="no package 'elsewhere'"):
        resolve_mesh_path("package://elsewhere/box.stl", urdf)
    for d in (other, other.parent):                      # the package itself, or a folder of packages
        assert resolve_mesh_path("package://elsewhere/box.stl", urdf, [d]) == (other / "box.stl").resolve()
    size = (other / "box.stl").stat().st_size
    with pytest.raises(MeshPathError, match=f"larger than {size - 1} bytes"):
        load_mesh(other / "box.stl", max_bytes=size - 1)
    with pytest.warns(MeshWarning, match="more than 5 triangles"):
        scene = build_scene(krondyn.load(str(urdf)), package_dirs=[other], max_triangles=5)
    assert not any(s.kind == "mesh" for s in scene.shapes)
    with pytest.warns(MeshWarning, match=f"would exceed {size - 1} bytes"):
        build_scene(krondyn.load(str(urdf)), package_dirs=[other], max_scene_bytes=size - 1)
    with pytest.warns(MeshWarning, match="vertices beyond 1e\\+06 m once scaled"):
        build_scene(krondyn.load(str(_urdf(pkg, "package://my_robot/meshes/box.stl", scale="1e8 1 1"))))


def test_hostile_collada_is_not_parsed(tmp_path):
    bomb = tmp_path / "bomb.dae"
    bomb.write_text('<?xml version="1.0"?><!DOCTYPE c [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>'
                    '<COLLADA>&b;</COLLADA>')
    with pytest.raises(MeshPathError, match="not a safe, well-formed COLLADA file"):
        load_mesh(bomb)
    junk = tmp_path / "junk.stl"
    junk.write_bytes(b"\x00" * 10)
    with pytest.raises(MeshPathError, match="junk.stl"):
        load_mesh(junk)


def test_bad_visual_elements_are_one_line_errors(tmp_path):
    from krondyn.io.visuals import read_visuals
    from krondyn.errors import RobotFileError
    for body, message in [('<geometry><box size="1 2"/></geometry>', "expected 3 numbers"),
                          ('<geometry><cylinder radius="-1" length="1"/></geometry>', "must be positive"),
                          ('<geometry><capsule radius="1"/></geometry>', "expected exactly one of"),
                          ('<geometry><mesh/></geometry>', "missing attribute filename"),
                          ('<geometry><sphere radius="1"/></geometry><material><color rgba="2 0 0 1"/></material>',
                           "in \\[0, 1\\]")]:
        text = f'<robot name="r"><link name="a"><visual>{body}</visual></link></robot>'
        with pytest.raises(RobotFileError, match=message) as err:
            read_visuals(text, source="r.urdf")
        assert "\n" not in str(err.value) and "r.urdf: link 'a' <visual> 1" in str(err.value)


# ---------------------------------------------------------------------------
# the viewer without a browser: playback, options, the extra


def _run(tmp_path, robot, t, q):
    from krondyn.io.runs import Run, write_run
    path = tmp_path / "run.csv"
    write_run(path, Run(t=np.asarray(t, float), q=np.asarray(q, float), robot=robot.name,
                        joints=tuple(link.name for link in robot.links)))
    return path


def test_playback_interpolates_the_run(tmp_path):
    robot = krondyn.load("planar2r")
    t = np.linspace(0, 2, 21)
    q = np.c_[np.sin(t), np.cos(3 * t)]
    with krondyn.view(robot, _run(tmp_path, robot, t, q), port=0, quiet=True) as v:
        np.testing.assert_allclose(v.q, q[0])
        for tt in (0.0, 0.37, 1.05, 2.0, 5.0):
            v.set_time(tt)
            expected = [np.interp(min(tt, 2.0), t, q[:, j]) for j in range(2)]
            np.testing.assert_allclose(v.q, expected, atol=1e-15)
            np.testing.assert_allclose(v.scene.body_transforms(v.q)[2], robot_pose(robot, expected).T_0_i[1],
                                       atol=1e-12)
        v.set_time(0.0)
        v.play()
        deadline = time.monotonic() + 30
        while v.time < 0.1 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert v.playing
        v.pause()
        assert 0.1 <= v.time < 2.0 and v.playing is False
        np.testing.assert_allclose(v.q, [np.interp(v.time, t, q[:, j]) for j in range(2)], atol=1e-15)
        with pytest.raises(KrondynError, match=r"q: expected shape \(2,\)"):
            v.set_q([1.0])
    assert v.closed


def test_plays_what_simulate_writes(tmp_path):
    """``krondyn simulate ... --output DIR`` then ``krondyn.view(robot, DIR/run.csv)``: the run's
    q (with simulate's extra columns q_r, e, energy ignored) at the sample times."""
    from krondyn.cli import main
    from krondyn.io.runs import read_run
    assert main(["simulate", "planar2r", "--controller", "computed-torque", "--duration", "0.2", "--sample", "0.01",
                 "--output", str(tmp_path), "--quiet"]) == 0
    robot = krondyn.load("planar2r")
    run = read_run(tmp_path / "run.csv", robot)
    with krondyn.view(robot, tmp_path / "run.csv", port=0, quiet=True) as v:
        assert v.run.samples == run.samples == 21
        for k in (0, 7, 20):
            v.set_time(run.t[k])
            np.testing.assert_allclose(v.q, run.q[k], atol=1e-15)
    with pytest.raises(KrondynError, match="no URDF visuals"):
        krondyn.view(robot, port=0, geometry="visuals")


def test_view_options_and_missing_extra(monkeypatch):
    with pytest.raises(KrondynError, match="port: expected an integer from 0 to 65535"):
        krondyn.view("planar2r", port=70000)
    with pytest.raises(KrondynError, match="host: expected a host name"):
        krondyn.view("planar2r", host="a b")
    with pytest.raises(KrondynError, match=r"q: values must lie within ±1e\+06"):
        krondyn.view("planar2r", q=[1e7, 0], port=0)
    with pytest.raises(KrondynError, match="host: cannot serve on 192.0.2.1"):     # TEST-NET-1, no machine's own
        krondyn.view("planar2r", host="192.0.2.1", port=0)
    monkeypatch.setitem(sys.modules, "viser", None)
    with pytest.raises(KrondynError, match=r"pip install 'krondyn\[view\]'"):
        krondyn.view("planar2r", port=0)


def _krondyn(*args, timeout=120, **kw):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "krondyn", *args], capture_output=True, text=True,
                          timeout=timeout, env=env, **kw)


def test_cli_bad_input_is_one_line(tmp_path):
    robot = krondyn.load("planar2r")
    bad_run = _run(tmp_path, krondyn.load("paper-3link"), [0, 1], [[0, 0, 0], [1, 1, 1]])
    (tmp_path / "one").mkdir()
    one_sample = _run(tmp_path / "one", robot, [0], [[0, 0]])
    cases = [(["--port", "70000"], "--port"), (["--timeout", "-1"], "--timeout"),
             (["--package-dir", str(tmp_path / "nope")], "--package-dir"),
             (["--run", str(bad_run)], "run.csv"), (["--q", "1"], "--q"), (["--q", "1e7,0"], "--q"),
             (["--run", str(one_sample)], "at least two samples"), (["--host", "192.0.2.1"], "--host: cannot serve"),
             (["--columns", "a=t"], "--columns")]
    for extra, where in cases:
        r = _krondyn("view", "planar2r", *extra)
        assert r.returncode == 2, (extra, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("krondyn: error:") and where in lines[0], (extra, r.stderr)
    del robot


def test_cli_serves_until_ctrl_c():
    import signal
    import urllib.request
    proc = subprocess.Popen([sys.executable, "-m", "krondyn", "view", "planar2r", "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)),
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        line = proc.stdout.readline()
        match = re.search(r"the view of planar2r is at (http://127\.0\.0\.1:\d+); Ctrl-C stops it", line)
        assert match, (line, proc.stderr.read() if proc.poll() is not None else "")
        with urllib.request.urlopen(match.group(1), timeout=30) as response:
            assert response.status == 200
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0 and "the view is closed" in out, (out, err)
    assert "Traceback" not in err


def test_show_and_import_do_not_need_the_extra(tmp_path):
    code = textwrap.dedent(f"""
        import sys
        sys.modules["viser"] = None          # not installed
        sys.modules["trimesh"] = None
        import krondyn
        from krondyn.cli import main
        assert main(["show", "planar2r", "--output", {str(tmp_path / 'arm.png')!r}]) == 0
        loaded = [m for m in sys.modules if m.split('.')[0] in ("viser", "trimesh") and sys.modules[m] is not None]
        assert loaded == [], loaded
        print("ok")
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), r.stderr
    assert (tmp_path / "arm.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_frames_and_centres_of_mass_hang_off_the_link_frames():
    robot = krondyn.load("paper-3link")
    chain = chain_numbers(robot)
    with krondyn.view(robot, port=0, quiet=True, frames=True, com=True) as v:
        assert sorted(v.markers) == ["com", "frames", "tool"]
        assert [b for b, _ in v.markers["frames"]] == list(range(robot.n + 1))
        coms = v.markers["com"]
        assert [b for b, _ in coms] == [i for i, link in enumerate(chain.links, start=1) if link.mass > 0]
        for b, handle in coms:
            np.testing.assert_allclose(handle.position, chain.links[b - 1].com)
    with krondyn.view(robot, port=0, quiet=True) as v:
        assert v.markers == {}


def test_jupyter_html_is_an_iframe_of_the_url():
    with krondyn.view("planar2r", port=0, quiet=True) as v:
        page = v._repr_html_()
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+", v.url)
        assert f'<iframe src="{v.url}"' in page
        import urllib.request
        with urllib.request.urlopen(v.url, timeout=30) as response:      # the page is served
            assert response.status == 200 and b"<html" in response.read().lower()


# ---------------------------------------------------------------------------
# the page as a user sees it: headless Chromium screenshots

def _chromium() -> str:
    for name in ("/usr/lib/chromium/chromium", "chromium", "chromium-browser", "google-chrome"):
        path = name if os.path.isabs(name) and os.access(name, os.X_OK) else shutil.which(name)
        if path:
            return path
    pytest.skip("chromium is not installed (apt-get install -y chromium)")


SIZE = (1400, 900)


def _settled(img) -> bool:
    """The page has drawn its scene: coloured (max - min channel > 40) or dark (min < 150)
    pixels in the canvas away from the notification, the controls panel and the axes gizmo.
    While viser connects and fades the scene in, the picture is near-white."""
    H, W = img.shape[:2]
    strong = (img.max(axis=2) - img.min(axis=2) > 40) | (img.min(axis=2) < 150)
    strong[:170, :330] = False             # the software-rendering notification
    strong[:, W - 370:] = False            # the controls panel
    strong[H - 90:, :90] = False           # the axes gizmo
    return int(strong.sum()) > 300


def _screenshot(url: str, out: Path) -> np.ndarray:
    """A headless Chromium picture of the page, retaken with a longer virtual-time budget while
    the scene has not settled (a loaded machine may be slow to connect and fade it in)."""
    from PIL import Image
    hung = 0
    for budget in (8000, 20000, 40000, 80000):   # the last for a machine under heavy load (seen: two CI runs at once)
        out.unlink(missing_ok=True)
        with tempfile.TemporaryDirectory(ignore_cleanup_errors=True) as profile:
            cmd = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                   "--disable-background-networking", "--disable-component-update", "--disable-sync",
                   f"--user-data-dir={profile}", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                   "--hide-scrollbars", f"--screenshot={out}", f"--window-size={SIZE[0]},{SIZE[1]}",
                   f"--virtual-time-budget={budget}", url]
            try:
                r = subprocess.run(cmd, capture_output=True, text=True, timeout=150)
            except subprocess.TimeoutExpired:
                # a headless Chromium that hangs (seen once in 20 runs, on a loaded machine) is the
                # browser's failure, not the page's: a fresh browser takes the next picture
                hung += 1
                continue
        assert out.is_file(), r.stderr[-2000:]
        img = np.asarray(Image.open(out).convert("RGB"), dtype=int)
        if _settled(img):
            return img
    pytest.fail(f"the page at {url} did not draw its scene within {budget} ms of virtual time ({out}; "
                f"{hung} of the browsers hung)")


def _project(camera, points) -> np.ndarray:
    """Pixel (column, row) of base-frame points seen by the page's perspective camera."""
    pos, f = camera["position"], camera["look_at"] - camera["position"]
    f = f / np.linalg.norm(f)
    r = np.cross(f, camera["up"])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = np.asarray(points) - pos
    x, y, z = d @ r, d @ u, d @ f
    t = np.tan(camera["fov"] / 2)
    W, H = SIZE
    return np.c_[(x / (z * t * W / H) + 1) / 2 * W, (1 - y / (z * t)) / 2 * H]


def _blue(img) -> np.ndarray:
    """The link geometry's blue (0.15, 0.38, 0.8) under the page's lights: blue well above red
    (the white background, the grey grid and the orange joints have blue <= red)."""
    return (img[..., 2] - img[..., 0] > 30)


def _hit(mask, px, radius=6) -> bool:
    c, r = int(round(px[0])), int(round(px[1]))
    return bool(mask[max(r - radius, 0):r + radius + 1, max(c - radius, 0):c + radius + 1].any())


def _in_view(px) -> bool:
    """Inside the window and clear of the controls panel (right) and the notification (top left)."""
    c, r = px
    return 20 < c < SIZE[0] - 370 and 20 < r < SIZE[1] - 20 and not (c < 330 and r < 170)


@pytest.mark.slow
def test_screenshot_shows_the_robot_and_follows_set_q(tmp_path):
    _chromium()
    robot = krondyn.load("planar2r")
    qa, qb = np.array([0.0, 0.0]), np.array([np.pi, 1.5])
    with krondyn.view(robot, q=qa, port=0, quiet=True) as v:
        def midpoints(q):
            p = robot_pose(robot, q).points
            return np.array([(p[k] + p[k + 1]) / 2 for k in range(len(p) - 1) if np.linalg.norm(p[k + 1] - p[k]) > 1e-9])
        A = _project(v.camera, midpoints(qa))
        B = _project(v.camera, midpoints(qb))
        assert all(_in_view(p) for p in np.vstack([A, B])), (A, B)
        img_a = _blue(_screenshot(v.url, tmp_path / "a.png"))
        v.set_q(qb)
        img_b = _blue(_screenshot(v.url, tmp_path / "b.png"))
    # the links are where the camera model puts them, in each pose
    assert all(_hit(img_a, p) for p in A), A
    assert all(_hit(img_b, p) for p in B), B
    # link 2 moved: at pose B its pose-A midpoint shows the background
    assert not _hit(img_b, A[-1], radius=2) and not _hit(img_a, B[-1], radius=2)
    # blue pixels only near the robot: none in the window's bottom corners
    assert not img_a[-60:, -80:].any() and not img_b[-60:, -80:].any()
    assert img_a.sum() > 500 and abs(int(img_a.sum()) - int(img_b.sum())) < 0.8 * img_a.sum()


@pytest.mark.slow
def test_screenshot_of_the_panda_meshes_follows_set_q(tmp_path):
    """The Panda's DAE meshes drawn: where link frames 4..7 project at pose A the page changes
    when the arm turns about joint 1 (pose B), and where they project at pose B too."""
    _chromium()
    urdf = _panda_urdf()
    robot = krondyn.load(urdf, tip="panda_hand")
    from krondyn.viz.view import home_pose
    qa = home_pose(robot)
    qb = qa.copy()
    qb[0] += 1.2
    with krondyn.view(robot, q=qa, port=0, quiet=True) as v:
        assert v.scene.origin == "urdf visuals" and v.scene.triangles() > 100_000
        A, B = v.scene.body_transforms(qa)[1:, :3, 3], v.scene.body_transforms(qb)[1:, :3, 3]
        moved = np.linalg.norm(A - B, axis=1) > 0.05         # links 4..7 (1..3 sit on joint 1's axis)
        assert moved.sum() == 4
        pa, pb = _project(v.camera, A[moved]), _project(v.camera, B[moved])
        img_a = _screenshot(v.url, tmp_path / "a.png")
        v.set_q(qb)
        img_b = _screenshot(v.url, tmp_path / "b.png")
    changed = np.abs(img_a - img_b).sum(axis=2) > 60
    shown = [p for p in np.vstack([pa, pb]) if _in_view(p)]
    assert len(shown) == 8, (pa, pb)
    assert all(_hit(changed, p, radius=10) for p in shown), (pa, pb)
    # the change is the arm's: nothing changes in the bottom-right corner, and the arm covers
    # a good part of the picture
    assert not changed[-100:, -300:].any()
    assert changed.sum() > 3000


@pytest.mark.slow
def test_screenshot_from_the_command_line_with_a_run(tmp_path):
    """``krondyn view planar2r --run run.csv`` in a subprocess, as a user starts it: the page
    shows the arm at the run's first sample."""
    _chromium()
    robot = krondyn.load("planar2r")
    t = np.linspace(0, 1, 11)
    q = np.c_[np.pi - 0.5 * t, 1.5 - t]
    run = _run(tmp_path, robot, t, q)
    proc = subprocess.Popen([sys.executable, "-m", "krondyn", "view", "planar2r", "--run", str(run), "--port", "0",
                             "--timeout", "400", "--frames", "--com"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=str(ROOT)))
    try:
        line = proc.stdout.readline()
        match = re.search(r"the view of planar2r is at (http://127\.0\.0\.1:\d+) for 400 s", line)
        assert match, (line, proc.stderr.read() if proc.poll() is not None else "")
        img = _blue(_screenshot(match.group(1), tmp_path / "cli.png"))
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    from krondyn.viz.view import initial_camera
    scene = build_scene(robot)
    p = robot_pose(robot, q[0]).points
    mids = [(p[k] + p[k + 1]) / 2 for k in range(len(p) - 1) if np.linalg.norm(p[k + 1] - p[k]) > 1e-9]
    px = _project(initial_camera(scene, q[0]), mids)
    assert all(_in_view(x) for x in px), px
    assert all(_hit(img, x) for x in px), px
    assert not img[-60:, -80:].any()
