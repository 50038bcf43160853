"""Task-space control (krondyn.sim.taskspace): the Cartesian circle reference, and the
task-space inverse-dynamics controller on the Pinocchio plant.

The controller's claim — with an exact model the tool error obeys
ë + Kd ė + Kp e = 0 — is checked against the closed-form solution of that ODE,
with the tool position measured by Pinocchio (a frame on its model of the same
robot), not by krondyn's fk.
"""
from __future__ import annotations

import numpy as np
import pytest

from krondyn.errors import KrondynError
from krondyn.sim.taskspace import CartesianCircle, TaskSpaceInverseDynamics


def test_circle_derivatives_against_central_differences():
    ref = CartesianCircle.through([0.4, -0.1, 0.5], radius=0.12, normal=[0.3, -0.2, 1.0], period=1.7, ramp=0.6)
    h = 1e-5
    for t in np.linspace(0.05, 3.0, 23):
        x, xd, xdd = ref(t)
        xd_fd = (ref(t + h)[0] - ref(t - h)[0]) / (2 * h)
        xdd_fd = (ref(t + h)[1] - ref(t - h)[1]) / (2 * h)
        assert np.allclose(xd, xd_fd, atol=1e-8, rtol=0), t
        assert np.allclose(xdd, xdd_fd, atol=1e-7, rtol=0), t


def test_circle_geometry_and_start_at_rest():
    normal = np.array([0.3, -0.2, 1.0])
    ref = CartesianCircle.through([0.4, -0.1, 0.5], radius=0.12, normal=normal, period=1.7, ramp=0.6)
    x0, xd0, _ = ref(0.0)
    assert np.allclose(x0, [0.4, -0.1, 0.5], atol=1e-15) and np.all(xd0 == 0)
    c = np.asarray(ref.centre)
    for t in np.linspace(0, 4, 41):
        x, xd, _ = ref(t)
        assert abs(np.linalg.norm(x - c) - 0.12) < 1e-14                   # on the circle
        assert abs((x - c) @ normal) < 1e-14                                # in the plane
    # at full speed: |ẋ| = r 2π/T, centripetal |ẍ| = r (2π/T)²
    w = 2 * np.pi / 1.7
    _, xd, xdd = ref(2.0)
    assert abs(np.linalg.norm(xd) - 0.12 * w) < 1e-13 and abs(np.linalg.norm(xdd) - 0.12 * w * w) < 1e-12
    # continuous through the end of the ramp
    for k in range(3):
        assert np.allclose(ref(0.6 - 1e-9)[k], ref(0.6 + 1e-9)[k], atol=1e-7)


@pytest.mark.parametrize("kwargs, message", [
    ({"radius": 0.0}, "radius: must be positive"),
    ({"period": -1.0}, "period: must be positive"),
    ({"ramp": float("nan")}, "ramp: must be ≥ 0"),
    ({"normal": (0, 0, 0)}, "normal: must not be zero"),
])
def test_circle_bad_input(kwargs, message):
    with pytest.raises(KrondynError, match=message):
        CartesianCircle.through([0, 0, 0], **kwargs)


def test_controller_needs_the_tool_kinematics():
    class MCgOnly:
        n = 3
    with pytest.raises(KrondynError, match=r"model: has no fk\(\)"):
        TaskSpaceInverseDynamics(MCgOnly(), CartesianCircle.through([0, 0, 0]))


# ------------------------------------------------------------ on the Pinocchio plant

Q_READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])


def _panda():
    import warnings
    import krondyn
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = krondyn.load("panda")
    return robot, krondyn.compile(robot, quiet=True)


def _pinocchio_tool(robot):
    """Pinocchio's model of the robot with a frame at the tool (tip_n · tool), and a function q → position."""
    import pinocchio as pin
    from krondyn.chain import chain_numbers
    from krondyn.validate.pinocchio import build_model
    from krondyn.viz.draw import tool_transform
    chain = chain_numbers(robot)
    model = build_model(chain)
    T = chain.links[-1].tip @ tool_transform(robot)
    fid = model.addFrame(pin.Frame("tool", robot.n, pin.SE3(T[:3, :3].copy(), T[:3, 3].copy()),
                                   pin.FrameType.OP_FRAME))
    data = model.createData()

    def position(q):
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[fid].translation.copy()
    return position


@pytest.mark.parametrize("null_kp", [0.0, 25.0])
def test_tool_error_follows_the_closed_form_on_pinocchio(null_kp):
    """Exact model: ë + Kd ė + Kp e = 0, so from rest 2 cm off the circle
    e(t) = e(0)(1 + 10 t) exp(−10 t) (Kp = 100, Kd = 20) — with or without a posture
    task in the null space (J (I − J⁺J) = 0). The tool is measured by Pinocchio."""
    import krondyn
    from krondyn.validate import pinocchio_plant
    robot, fast = _panda()
    tool = _pinocchio_tool(robot)
    x0 = fast.fk(Q_READY, link="tool")[:3, 3]
    assert np.allclose(x0, tool(Q_READY), atol=1e-14, rtol=0)
    offset = np.array([0.0, 0.0, 0.02])
    ref = CartesianCircle.through(x0 + offset, radius=0.1, period=2.0, ramp=0.5)
    ctrl = TaskSpaceInverseDynamics(fast, ref, kp=100.0, kd=20.0, null_kd=10.0, null_kp=null_kp,
                                    posture=Q_READY + 0.3)
    t = np.linspace(0.0, 1.5, 151)
    res = krondyn.simulate(pinocchio_plant(robot), ctrl, (0.0, 1.5), Q_READY, np.zeros(7), rtol=1e-10,
                           atol=1e-10, t_eval=t)
    assert res.success, res.message
    x = np.array([tool(q) for q in res.q])
    closed_form = ref.sample(res.t)[0] - np.outer((1 + 10 * res.t) * np.exp(-10 * res.t), offset)
    # measured 2.7e-12 m (DOP853 at rtol = atol = 1e-10); the bound leaves room for the tolerance's reach
    assert np.abs(x - closed_form).max() < 1e-9
    assert np.linalg.norm(x[-1] - ref(1.5)[0]) < 1e-4             # 0.02 · 16 · e^−15 = 9.8e-8 predicted
    # the null-space motion is real (the posture task moves the joints) yet leaves the tool alone
    if null_kp:
        assert np.abs(res.q[-1] - Q_READY).max() > 0.05


def test_simulate_task_space_cli(tmp_path):
    import json
    from test_cli import run
    code, out, err = run(["simulate", "panda", "--controller", "task-space", "--plant", "pinocchio", "--duration",
                          "1.5", "--sample", "0.01", "--quiet", "--output", str(tmp_path)])
    assert code == 0, err
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["success"] and summary["controller"] == "task-space"
    # starts on the circle at rest: the error is the integrator's (measured 3.5e-12 m after the ramp)
    assert summary["max_error_m"] < 1e-8
    circle = summary["reference"]["circle"]
    assert circle["radius"] == 0.1 and circle["period"] == 2.0
    for name in ("tool.png", "error.png", "torque.png", "run.csv"):
        assert (tmp_path / name).stat().st_size > 0
    header = [line for line in (tmp_path / "run.csv").read_text().splitlines() if not line.startswith("#")][0]
    assert header.split(",")[-10:] == [f"tool{k}_{j}" for k in ("_ref", "", "_e") for j in "xyz"] + ["energy"]
    code, _, err = run(["simulate", "panda", "--controller", "task-space", "--radius", "0", "--output",
                        str(tmp_path)])
    assert code == 2 and "--radius: must be positive" in err and err.count("\n") == 1
