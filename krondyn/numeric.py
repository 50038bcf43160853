"""Numeric evaluation at one state, for ``krondyn eval``."""
from __future__ import annotations

import numpy as np

__all__ = ["evaluate_once"]


def evaluate_once(robot, q, qd, qdd, *, backend=None, quiet=False) -> dict:
    """M, C, g, τ (and friction where the robot has actuators) at one state."""
    import symengine as se

    from .dynamics import dynamics
    from .kinematics import kinematics
    from .robot import substitute

    dyn = dynamics(kinematics(substitute(robot)))
    n = robot.n
    flat = [e for m in (dyn.M, dyn.C, dyn.g) for e in m]
    f = se.Lambdify(list(robot.q) + list(robot.qd), flat, cse=True)
    out = np.asarray(f(np.concatenate([q, qd]))).ravel()
    M = out[: n * n].reshape(n, n)
    C = out[n * n: 2 * n * n].reshape(n, n)
    g = out[2 * n * n:]
    return {"M": M, "C": C, "g": g, "tau": M @ qdd + C @ qd + g}
