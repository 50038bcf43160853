"""Small things a new user meets: eval --tau prints the forward dynamics, MuJoCo's log file stays
out of the working directory, show's default pose is inside the limits, the task-space plot's
panels are not scaled up to noise, export says what it wrote and its C header lists the
functions together, a Robot prints in one line (and as LaTeX), the README writes nothing over
tracked files."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

import krondyn
from krondyn.cli import main
from krondyn.robots import builtin_path
from engines import PinocchioRef, dh_numbers, pinocchio_from_dh

ROOT = Path(__file__).resolve().parents[1]


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("name", ["stanford", "planar2r"])
def test_eval_tau_prints_the_forward_dynamics_as_pinocchio_aba(name, capsys):
    import pinocchio as pin
    robot = krondyn.load(name)
    rng = np.random.default_rng(3)
    q, qd, tau = rng.uniform(-1, 1, robot.n), rng.uniform(-1, 1, robot.n), rng.uniform(-5, 5, robot.n)
    fmt = lambda v: ",".join(f"{x:.17g}" for x in v)  # noqa: E731
    code, out, err = _run(capsys, ["eval", name, "--q", fmt(q), "--qd", fmt(qd), "--tau", fmt(tau), "--format",
                                   "json", "--backend", "numpy", "--quiet"])
    assert code == 0, err
    got = np.array(json.loads(out)["qdd_from_tau"])
    model = pinocchio_from_dh(*dh_numbers(robot))       # built from the DH numbers, with G² Jm armature
    data = model.createData()
    want = pin.aba(model, data, q, qd, tau)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(PinocchioRef(model).tau(q, qd, got), tau, rtol=1e-9, atol=1e-9)
    code, out, _ = _run(capsys, ["eval", name, "--q", fmt(q), "--tau", fmt(tau), "--backend", "numpy", "--quiet"])
    friction = " - friction" if any(link.actuator is not None for link in robot.links) else ""
    assert code == 0 and f"qdd_from_tau = M^-1 (tau - C qd - g{friction}), tau from --tau =" in out
    code, out, _ = _run(capsys, ["eval", name, "--q", fmt(q), "--backend", "numpy", "--quiet"])
    assert code == 0 and "qdd_from_tau" not in out


_EQUAL_LIMITS = ('<robot name="a"><link name="b"/><joint name="joint3" type="prismatic"><parent link="b"/>'
                 '<child link="c"/><limit lower="0" upper="0" effort="0" velocity="1"/></joint><link name="c">'
                 '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>'
                 '</inertial></link></robot>')


def test_mujoco_warnings_do_not_write_a_log_into_the_working_directory(tmp_path, monkeypatch):
    import mujoco

    from krondyn.validate.mujoco import route_mujoco_warnings
    assert not (ROOT / "MUJOCO_LOG.TXT").exists()
    assert "MUJOCO_LOG.TXT" in (ROOT / ".gitignore").read_text().split()
    monkeypatch.chdir(tmp_path)
    import conftest
    conftest._route_mujoco_warnings()               # an in-process CLI test may have set the CLI's handler
    # the URDF krondyn convert writes for a prismatic joint without limits (lower = upper = 0)
    with pytest.warns(RuntimeWarning, match="MuJoCo: joint 'joint3' has equal lower and upper limits"):
        mujoco.MjModel.from_xml_string(_EQUAL_LIMITS)              # the test session's handler (conftest)
    said = []
    route_mujoco_warnings(said.append)                              # what the CLI installs
    try:
        mujoco.MjModel.from_xml_string(_EQUAL_LIMITS)
    finally:
        conftest._route_mujoco_warnings()
    assert said == ["joint 'joint3' has equal lower and upper limits, limit ignored"]
    assert list(tmp_path.iterdir()) == []


def test_show_defaults_to_the_middle_of_the_limits(tmp_path, capsys):
    from krondyn.cli.show import middle_pose
    data = yaml.safe_load(builtin_path("panda").read_text(encoding="utf-8"))
    robot = krondyn.load("panda")
    q = middle_pose(robot)
    for qi, link in zip(q, data["links"]):
        lo, hi = (krondyn.io.expr.to_expression(str(v)) for v in link["limits"]["position"])
        assert qi == pytest.approx((float(lo) + float(hi)) / 2, abs=1e-12) and float(lo) < qi < float(hi)
    assert middle_pose(krondyn.load("planar2r")).tolist() == [0.0, 0.0]          # no limits: 0
    code, out, err = _run(capsys, ["show", "panda", "--output", str(tmp_path / "arm.png"), "--quiet"])
    assert code == 0, err
    assert (tmp_path / "arm.png").stat().st_size > 1000


def test_task_space_panels_are_not_scaled_to_noise():
    from krondyn.cli.simulate import panel_range
    z = 0.4 + 1e-12 * np.sin(np.arange(100))
    lo, hi = panel_range(z, z + 1e-13, min_span=0.2)
    assert hi - lo == pytest.approx(0.2) and lo < 0.4 < hi
    x = 0.1 * np.cos(np.linspace(0, 6, 100))
    lo, hi = panel_range(x, x, min_span=0.2)
    assert lo <= x.min() and hi >= x.max() and hi - lo == pytest.approx(1.1 * np.ptp(x))        # 5 % margins


def test_export_says_what_it_wrote_and_the_c_header_lists_functions_then_build(tmp_path, capsys):
    code, out, err = _run(capsys, ["export", "planar2r", "--lang", "c", "--output", str(tmp_path), "--quiet"])
    assert code == 0, err
    assert out.splitlines() == [f"wrote {tmp_path / 'planar2r.h'}", f"wrote {tmp_path / 'planar2r.c'}"]
    head = (tmp_path / "planar2r.h").read_text().split("*/")[0].splitlines()
    k = next(i for i, ln in enumerate(head) if ln.strip() == "* Functions:")
    protos = [ln for ln in head if re.match(r"^ \*   void planar2r_", ln)]
    assert head[k + 1:k + 1 + len(protos)] == protos and len(protos) == 4     # the list, uninterrupted
    assert head.index(next(ln for ln in head if "Build:" in ln)) > k + len(protos)


def test_a_robot_prints_in_one_line_and_as_a_latex_table():
    robot = krondyn.load("panda")
    text = repr(robot)
    assert text == "Robot('panda', n=7, joints='RRRRRRR', modified DH, 1 parameter, source='panda')"
    assert str(robot) == text
    latex = robot._repr_latex_()
    rows = [ln for ln in latex.splitlines() if re.match(r"^\d+ & ", ln)]
    assert len(rows) == 7
    data = yaml.safe_load(builtin_path("panda").read_text(encoding="utf-8"))
    for i, (row, link) in enumerate(zip(rows, data["links"]), start=1):
        cells = [c.strip().rstrip("\\").strip() for c in row.split(" & ")]
        assert cells[0] == str(i) and cells[2] == f"q_{{{i}}}"                  # theta_i + q_i, theta = 0
        assert float(cells[3]) == pytest.approx(float(link.get("d", 0)))
        assert float(cells[6]) == pytest.approx(float(link["mass"]))
    assert latex.startswith(r"$$\text{panda: } n = 7") and latex.endswith(r"\end{array}$$")


def test_readme_commands_write_no_tracked_file():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    commands = [ln for block in re.findall(r"```bash\n(.*?)```", text, re.S) for ln in block.splitlines()]
    assert commands and not [c for c in commands if re.search(r"--output\s+(docs|krondyn|tests)/", c)]
