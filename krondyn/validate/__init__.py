r"""Independent plants: the same arm as a Pinocchio model and as a MuJoCo model.

Both are built from a :class:`~krondyn.robot.Robot`'s generic description —
per link the fixed ``origin`` transform, the joint ``axis``, the fixed ``tip``
transform and the inertial data, evaluated numerically here — and never from
krondyn's derivation, so agreement with krondyn's M, C q̇, g means something.

Frames. krondyn's link frame i is :math:`T_{0,i} = T_{0,i-1}\,O_i\,\mathrm{motion}_i(q_i)\,P_i`
(origin O, tip P). The engines' joint/body frame i is the frame right after
``origin_i`` (the joint moves it about / along ``axis_i`` through its origin),
so

* joint i is placed at :math:`P_{i-1} O_i` in joint frame i-1 (:math:`P_0 = 1`);
* link i's inertia, given in link frame i, is moved into joint frame i by
  :math:`P_i` (Pinocchio: ``SE3(P_i).act(Inertia(m, r_C, I))``).

Rotor inertia: an :class:`~krondyn.robot.Actuator` adds :math:`G^2 J_m` to M's
diagonal (krondyn's M includes it); Pinocchio takes it as ``model.armature``,
MuJoCo as the joint's ``armature``. Friction is not part of either plant.

Both engines are optional (``pip install 'krondyn[validate]'``) and imported
only inside the functions that use them.

The numbers come from :func:`krondyn.chain.chain_numbers` (the core).
"""
from __future__ import annotations

import numpy as np

from ..chain import ChainNumbers, LinkNumbers, chain_numbers, link_transforms, potential_energy
from ..errors import KrondynError, PlantError

__all__ = ["PlantError", "LinkNumbers", "ChainNumbers", "chain_numbers", "potential_energy",
           "link_transforms", "pinocchio_plant", "mujoco_plant", "require"]

INSTALL_HINT = "install with pip install 'krondyn[validate]'"


def require(module: str, package: str):
    """Import an optional engine, or raise a :class:`KrondynError` saying how to install it."""
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise KrondynError(f"{package} is not installed ({exc}); {INSTALL_HINT}") from None


def joint_placement(chain: ChainNumbers, i: int) -> np.ndarray:
    """Joint frame i in joint frame i-1: P_{i-1} O_i (module docstring)."""
    prev_tip = np.eye(4) if i == 0 else chain.links[i - 1].tip
    return prev_tip @ chain.links[i].origin


def batch(f):
    """Let a plant method of (q, ...) with q of shape (n,) also take (N, n)."""
    import functools

    @functools.wraps(f)
    def wrapper(self, *args):
        arrs = [np.asarray(a, dtype=float) for a in args]
        if arrs[0].ndim == 2:
            return np.array([f(self, *row) for row in zip(*arrs)])
        return f(self, *arrs)
    return wrapper


def pinocchio_plant(robot, **kwargs):
    """The robot as a Pinocchio model: see :class:`krondyn.validate.pinocchio.PinocchioPlant`."""
    from .pinocchio import PinocchioPlant
    return PinocchioPlant(robot, **kwargs)


def mujoco_plant(robot, **kwargs):
    """The robot as a MuJoCo model: see :class:`krondyn.validate.mujoco.MujocoPlant`."""
    from .mujoco import MujocoPlant
    return MujocoPlant(robot, **kwargs)
