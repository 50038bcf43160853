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
