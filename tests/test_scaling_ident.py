"""The identification side on long chains: the regressor from the compiled model's τ (Y = ∂τ/∂θ,
τ linear in θ), checked against the symbolic regressor and Pinocchio's computeJointTorqueRegressor,
and the early, one-line refusals past the documented limits (docs/security.md)."""
from __future__ import annotations

import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

import krondyn
from krondyn.errors import LimitError
from krondyn.ident.regressor import MAX_REGRESSOR_JOINTS, MAX_SYMBOLIC_JOINTS, MAX_Y_ENTRIES

from engines import assert_close, random_states
from test_scaling import random_dh_chain, random_dh_mapping

# Pinocchio's dynamic parameters (m, mc, Ixx, Ixy, Iyy, Ixz, Iyz, Izz) in krondyn's order
TO_PIN = [0, 1, 2, 3, 4, 7, 5, 8, 9, 6]


def _load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name)


def urdf_chain(n: int, seed: int) -> str:
    """A seeded random URDF chain of n revolute joints: random origins (xyz, rpy), unit axes,
    masses, centres of mass and positive definite inertias."""
    rng = np.random.default_rng(seed)
    parts = ['<robot name="chain"><link name="l0"/>']
    for i in range(1, n + 1):
        a, b = rng.uniform(0.01, 0.1, 2)
        c = rng.uniform(abs(a - b) + 0.002, a + b - 0.001)
        xyz = " ".join(f"{x:.3f}" for x in rng.uniform(-0.2, 0.2, 3))
        rpy = " ".join(f"{x:.3f}" for x in rng.uniform(-3, 3, 3))
        com = " ".join(f"{x:.3f}" for x in rng.uniform(-0.1, 0.1, 3))
        axis = rng.normal(size=3)
        axis = " ".join(repr(float(x)) for x in axis / np.linalg.norm(axis))
        parts.append(f'<link name="l{i}"><inertial><origin xyz="{com}"/><mass value="{rng.uniform(0.2, 3):.3f}"/>'
                     f'<inertia ixx="{a:.4f}" iyy="{b:.4f}" izz="{c:.4f}" ixy="0" ixz="0" iyz="0"/></inertial></link>')
        parts.append(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
                     f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
                     f'<limit lower="-3" upper="3" effort="10" velocity="2"/></joint>')
    return "".join(parts) + "</robot>"


def _pinocchio_Y(robot, states):
    pin = pytest.importorskip("pinocchio")
    from krondyn.chain import chain_numbers
    from krondyn.validate.pinocchio import build_model
    model = build_model(chain_numbers(robot))
    data = model.createData()
    order = np.argsort(TO_PIN)
    out = []
    for q, qd, qdd in states:
        Yp = np.array(pin.computeJointTorqueRegressor(model, data, q, qd, qdd)).reshape(robot.n, -1)
        out.append(np.hstack([Yp[:, 10 * i:10 * i + 10][:, order] for i in range(robot.n)]))
    return np.array(out)


@pytest.mark.parametrize("name", ["planar2r", "paper-3link", "puma560"])
def test_compiled_regressor_equals_the_symbolic_one(name, tmp_path, monkeypatch):
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path))
    robot = _load(name)
    a = krondyn.regressor(robot, method="compiled")
    b = krondyn.regressor(robot, method="symbolic")
    assert a.method == "compiled" and b.method == "symbolic"
    assert a.names == b.names and a.link_of == b.link_of
    np.testing.assert_array_equal(a.theta_array, b.theta_array)
    states = list(random_states(robot.n, 12, seed=4))
    Q, QD, QDD = (np.array(x) for x in zip(*states))
    Ya, Yb = a.Y(Q, QD, QDD), b.Y(Q, QD, QDD)
    assert_close(Ya, Yb, rtol=1e-12, floor=float(np.abs(Yb).max()), what=f"{name}: compiled vs symbolic Y")
    # and the base parameters they give
    ba, bb = a.base_parameters(), b.base_parameters()
    assert ba.independent == bb.independent and ba.dependent == bb.dependent
    assert_close(ba.K, bb.K, rtol=1e-10, floor=1.0, what=f"{name}: compiled vs symbolic K")
    assert ba.expressions == bb.expressions


def test_a_14_joint_urdf_chain_regressor_matches_pinocchio(tmp_path, monkeypatch):
    """The 3.8 KB 14-joint URDF chain class that took > 100 s: the compiled path, checked
    against Pinocchio's regressor at random states."""
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path))
    path = tmp_path / "chain14.urdf"
    path.write_text(urdf_chain(14, seed=14))
    robot = krondyn.load(str(path))
    assert robot.n == 14
    reg = krondyn.regressor(robot)
    assert reg.method == "compiled" and reg.p == 140
    states = list(random_states(14, 5, seed=3))
    Y = reg.Y(*(np.array(x) for x in zip(*states)))
    Yp = _pinocchio_Y(robot, states)
    assert_close(Y, Yp, rtol=1e-11, floor=float(np.abs(Yp).max()), what="14-joint Y vs Pinocchio")
    # Y θ is the compiled τ of the robot's own numbers
    fast = krondyn.compile(robot, quiet=True)
    Q, QD, QDD = (np.array(x) for x in zip(*states))
    assert_close(Y @ reg.theta_array, fast.tau(Q, QD, QDD), rtol=1e-11, what="Y theta vs tau")
    t0 = time.monotonic()
    base = reg.base_parameters()
    assert time.monotonic() - t0 < 60
    assert 0 < base.count < reg.p


@pytest.mark.slow
def test_a_30_joint_chain_regressor_and_base_parameters(tmp_path, monkeypatch):
    """30 joints (a MemoryError before): Y against Pinocchio, the base parameters in bounded memory."""
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path))
    robot = random_dh_chain(30, seed=30)
    reg = krondyn.regressor(robot)
    from test_regressor import Reference
    ref = Reference(robot)
    for q, qd, qdd in random_states(30, 2, seed=1):
        Y = reg.Y(q, qd, qdd)
        Yr = ref.Y(q, qd, qdd)
        assert_close(Y, Yr, rtol=1e-10, floor=float(np.abs(Yr).max()), what="30-joint Y vs Pinocchio")
    base = reg.base_parameters(samples=60)
    assert 0 < base.count < reg.p


def test_symbolic_regressor_is_refused_past_its_limit_at_once():
    robot = random_dh_chain(MAX_SYMBOLIC_JOINTS + 1, seed=1)
    t0 = time.monotonic()
    with pytest.raises(LimitError, match=rf"symbolic regressor takes at most {MAX_SYMBOLIC_JOINTS} joints.*"
                                         rf"has {MAX_SYMBOLIC_JOINTS + 1}.*method='compiled'"):
        krondyn.regressor(robot, method="symbolic")
    assert time.monotonic() - t0 < 1.0
    with pytest.raises(krondyn.KrondynError, match="method: expected 'auto', 'compiled' or 'symbolic'"):
        krondyn.regressor(robot, method="fast")


def test_long_chains_are_refused_before_any_work(monkeypatch):
    n = MAX_REGRESSOR_JOINTS + 1
    robot = random_dh_chain(n, seed=2)

    def never(*args, **kwargs):
        raise AssertionError("compiled before refusing")
    monkeypatch.setattr("krondyn.codegen.compile", never)
    t0 = time.monotonic()
    with pytest.raises(LimitError, match=rf"at most {MAX_REGRESSOR_JOINTS} joints, the robot has {n}"):
        krondyn.regressor(robot)
    with pytest.raises(LimitError, match=rf"at most {MAX_REGRESSOR_JOINTS} joints"):
        krondyn.excite(robot, duration=5, harmonics=2)
    assert time.monotonic() - t0 < 2.0


def test_y_of_too_many_entries_is_refused(tmp_path, monkeypatch):
    monkeypatch.setenv("KRONDYN_CACHE_DIR", str(tmp_path))
    reg = krondyn.regressor(_load("planar2r"))
    N = MAX_Y_ENTRIES // (reg.n * reg.p) + 1
    with pytest.raises(LimitError, match=f"{N} states × 2 joints × 20 parameters is more than {MAX_Y_ENTRIES}"):
        reg.Y(np.zeros((N, 2)), np.zeros((N, 2)), np.zeros((N, 2)))


@pytest.mark.parametrize("command", [["regressor", "--q", "0"], ["excite", "--duration", "5", "--output", "x.csv"],
                                     ["check"]])
def test_cli_refuses_long_chains_in_one_line(tmp_path, command):
    import yaml
    n = MAX_REGRESSOR_JOINTS + 1
    path = tmp_path / "long.yaml"
    path.write_text(yaml.safe_dump(random_dh_mapping(n, seed=3)))
    args = [command[0], str(path), *command[1:]]
    if command[0] == "regressor":
        args = [command[0], str(path), "--q", ",".join(["0"] * n)]
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "krondyn", *args], capture_output=True, text=True, cwd=tmp_path,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "at most" in lines[0] and f"{n}" in lines[0], lines[0]
    assert time.monotonic() - t0 < 60
    assert not (tmp_path / "x.csv").exists()


def test_check_model_is_refused_past_its_limit_before_deriving():
    from krondyn.symbolic.checks import MAX_CHECK_JOINTS, check_model
    robot = random_dh_chain(MAX_CHECK_JOINTS + 1, seed=5)
    model = krondyn.derive(robot)
    with pytest.raises(LimitError, match=rf"at most {MAX_CHECK_JOINTS} joints; the robot has {MAX_CHECK_JOINTS + 1}"):
        check_model(model)
    # refused before any of check's symbolic work: none of M, C, g, ∂M/∂q, U was built
    built = sorted({"M", "C", "g", "dM_dq", "U"} & set(vars(model)))
    assert built == []
