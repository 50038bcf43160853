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

>>> import krondyn
>>> from krondyn.validate import chain_numbers
>>> chain = chain_numbers(krondyn.load("paper-3link"))
>>> chain.n, chain.links[0].kind, round(chain.links[0].mass, 3)
(3, 'revolute', 5.248)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import KrondynError

__all__ = ["PlantError", "LinkNumbers", "ChainNumbers", "chain_numbers", "potential_energy",
           "link_transforms", "pinocchio_plant", "mujoco_plant", "require"]

INSTALL_HINT = "install with pip install 'krondyn[validate]'"


class PlantError(KrondynError, ValueError):
    """An engine cannot take the robot as it is (the message says which link and why)."""


def require(module: str, package: str):
    """Import an optional engine, or raise a :class:`KrondynError` saying how to install it."""
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise KrondynError(f"{package} is not installed ({exc}); {INSTALL_HINT}") from None


@dataclass(frozen=True, eq=False)
class LinkNumbers:
    """One link's description as floats (arrays are read-only)."""
    name: str
    kind: str                 # "revolute" | "prismatic"
    origin: np.ndarray        # (4, 4)
    axis: np.ndarray          # (3,), unit
    tip: np.ndarray           # (4, 4)
    mass: float
    com: np.ndarray           # (3,), link frame i
    inertia: np.ndarray       # (3, 3), about the com, axes of link frame i
    armature: float           # G² Jm (0 without an actuator)


@dataclass(frozen=True, eq=False)
class ChainNumbers:
    """A robot's chain with every parameter value folded in, as floats."""
    name: str
    links: tuple[LinkNumbers, ...]
    gravity: np.ndarray       # (3,), base frame

    @property
    def n(self) -> int:
        return len(self.links)


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def chain_numbers(robot) -> ChainNumbers:
    """Evaluate *robot*'s description (its parameter values folded in) as floats.

    Raises
    ------
    KrondynError
        If a parameter has no value or a value is not finite.
    """
    from ..robot import substitute

    work = substitute(robot)

    def num(e, where):
        if e.free_symbols:
            names = ", ".join(sorted(str(s) for s in e.free_symbols))
            raise KrondynError(f"{robot.source}: {where}: no value for {names}")
        value = float(e)
        if not math.isfinite(value):
            raise KrondynError(f"{robot.source}: {where}: non-finite value {value}")
        return value

    links = []
    for i, link in enumerate(work.links):
        where = f"links[{i}]"
        origin = [[num(e, f"{where}.origin") for e in row] for row in link.origin]
        tip = [[num(e, f"{where}.tip") for e in row] for row in link.tip]
        axis = np.array([num(e, f"{where}.axis") for e in link.axis])
        axis = axis / np.linalg.norm(axis)
        xx, yy, zz, xy, xz, yz = (num(e, f"{where}.inertia") for e in link.inertial.inertia)
        arm = 0.0
        if link.actuator is not None:
            arm = num(link.actuator.gear_ratio, f"{where}.actuator.gear_ratio") ** 2 * \
                num(link.actuator.rotor_inertia, f"{where}.actuator.rotor_inertia")
        links.append(LinkNumbers(
            name=link.name, kind=link.joint.value, origin=_frozen(origin), axis=_frozen(axis),
            tip=_frozen(tip), mass=num(link.inertial.mass, f"{where}.mass"),
            com=_frozen([num(e, f"{where}.com") for e in link.inertial.com]),
            inertia=_frozen([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]), armature=arm))
    gravity = _frozen([num(e, "gravity") for e in work.gravity])
    return ChainNumbers(name=robot.name, links=tuple(links), gravity=gravity)


def _motion(link: LinkNumbers, q: float) -> np.ndarray:
    T = np.eye(4)
    if link.kind == "revolute":
        x, y, z = link.axis
        c, s = math.cos(q), math.sin(q)
        v = 1.0 - c
        T[:3, :3] = [[c + x * x * v, x * y * v - z * s, x * z * v + y * s],
                     [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
                     [z * x * v - y * s, z * y * v + x * s, c + z * z * v]]
    else:
        T[:3, 3] = link.axis * q
    return T


def link_transforms(chain: ChainNumbers, q) -> list[np.ndarray]:
    """T_0_i of every link at one numeric q (paper eq. 15), as 4×4 arrays."""
    T = np.eye(4)
    out = []
    for link, qi in zip(chain.links, np.asarray(q, dtype=float)):
        T = T @ link.origin @ _motion(link, float(qi)) @ link.tip
        out.append(T)
    return out


def potential_energy(chain: ChainNumbers, q) -> np.ndarray:
    r"""P(q) = −Σ m_i (g⁰)ᵀ p⁰_{C_i} (paper eq. 17) by numeric forward kinematics.

    q : array_like, shape (n,) or (N, n). Returns a float or shape (N,).
    """
    q = np.asarray(q, dtype=float)
    if q.ndim == 2:
        return np.array([potential_energy(chain, row) for row in q])
    P = 0.0
    for link, T in zip(chain.links, link_transforms(chain, q)):
        p = T[:3, :3] @ link.com + T[:3, 3]
        P -= link.mass * float(chain.gravity @ p)
    return P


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
