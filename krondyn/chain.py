r"""A robot's chain as numbers: the description with every parameter value folded
in (floats), its link transforms T_0_i (paper eq. 15) and potential energy
(eq. 17), by plain numeric forward kinematics — independent of the symbolic
stages and the generated code.

Used by the simulation (energy balance) and by the independent plants of
:mod:`krondyn.validate`, which build Pinocchio and MuJoCo models from it.

>>> import krondyn
>>> from krondyn.chain import chain_numbers
>>> chain = chain_numbers(krondyn.load("paper-3link"))
>>> chain.n, chain.links[0].kind, round(chain.links[0].mass, 3)
(3, 'revolute', 5.248)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import KrondynError

__all__ = ["LinkNumbers", "ChainNumbers", "chain_numbers", "link_transforms", "potential_energy", "base_numbers",
           "floating_potential_energy", "depth_first_order"]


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
    #: each link's parent index (None: the base); empty for a serial chain. Only
    #: ``chain_numbers(robot, tree=True)`` fills it, for the consumers that handle trees.
    parents: tuple = ()
    #: mimic joints: (G, b) of q_full = G q + b (:meth:`krondyn.robot.Robot.mimic_map`); empty without
    mimic: tuple = ()

    @property
    def n(self) -> int:
        """Number of links (joints); with mimic joints more than the coordinates."""
        return len(self.links)

    def full_q(self, q) -> np.ndarray:
        """Every joint's value from the coordinates q (shape (n_coordinates,) or (N, ·)): G q + b
        with mimic joints, q itself without."""
        q = np.asarray(q, dtype=float)
        if not self.mimic:
            return q
        G, b = self.mimic
        return q @ G.T + b


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def chain_numbers(robot, *, tree: bool = False) -> ChainNumbers:
    """Evaluate *robot*'s description (its parameter values folded in) as floats.

    *tree*: accept a kinematic tree (its parents in :attr:`ChainNumbers.parents`), for a
    consumer that handles trees (the Pinocchio and MuJoCo plants).

    Raises
    ------
    KrondynError
        If the robot is a tree (not a serial chain) and *tree* is false, a parameter has no
        value or a value is not finite.
    """
    from .robot import substitute

    if not robot.is_chain and not tree:
        raise KrondynError(f"{robot.source}: the numeric chain (the 3-D view) takes serial chains only; "
                           "kinematic trees take the compiled models and the Pinocchio and MuJoCo plants")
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
    mimic = ()
    if robot.has_mimic:
        G, b = robot.mimic_map()
        mimic = (_frozen(G), _frozen(b))
    return ChainNumbers(name=robot.name, links=tuple(links), gravity=gravity,
                        parents=() if robot.is_chain else robot.parents, mimic=mimic)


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
    """T_0_i of every link at one numeric q (paper eq. 15; on a tree
    T_0_i = T_0_{λ(i)} · origin_i · motion_i · tip_i), as 4×4 arrays (q: the coordinates; a
    mimic joint's value is a·q_l + b, :meth:`ChainNumbers.full_q`)."""
    out = []
    q = chain.full_q(q)
    for i, (link, qi) in enumerate(zip(chain.links, q)):
        p = chain.parents[i] if chain.parents else (i - 1 if i else None)
        T = np.eye(4) if p is None else out[p]
        out.append(T @ link.origin @ _motion(link, float(qi)) @ link.tip)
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


def base_numbers(robot) -> tuple[float, np.ndarray, np.ndarray]:
    """A floating robot's base body as floats: (mass, centre of mass (3,), inertia about it (3, 3)),
    in the base frame (:attr:`krondyn.robot.Base.inertial`); zeros for a massless base.

    Raises
    ------
    KrondynError
        A parameter of the base body without a value.
    """
    from .robot import substitute

    if robot.base.inertial is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    work = substitute(robot).base.inertial
    try:
        m = float(work.mass)
        c = np.array([float(e) for e in work.com])
        xx, yy, zz, xy, xz, yz = (float(e) for e in work.inertia)
    except (TypeError, RuntimeError) as exc:
        raise KrondynError(f"{robot.source}: base: no value for a parameter of the base body ({exc})") from None
    return m, c, np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def floating_potential_energy(chain: ChainNumbers, base, q) -> np.ndarray:
    r"""P(q) of a floating robot: :math:`-g_W^T \sum_l m_l\,p_{W,C_l}` over every body, the base
    body (*base*: :func:`base_numbers`) included, with
    :math:`p_{W,C_l} = p_{WB} + R_{WB}\,p^0_{C_l}` (``chain.gravity`` is in the world frame).

    q : array_like, shape (7 + n,) or (N, 7 + n): [p_WB, quaternion (x, y, z, w), joints].
    Returns a float or shape (N,).
    """
    from .lie import quat_to_matrix

    q = np.asarray(q, dtype=float)
    if q.ndim == 2:
        return np.array([floating_potential_energy(chain, base, row) for row in q])
    m_b, c_b = float(base[0]), np.asarray(base[1], dtype=float)
    moment = m_b * c_b                        # Σ m_l p⁰_C_l, base frame
    for link, T in zip(chain.links, link_transforms(chain, q[7:])):
        moment = moment + link.mass * (T[:3, :3] @ link.com + T[:3, 3])
    mass = m_b + sum(link.mass for link in chain.links)
    R = quat_to_matrix(q[3:7])
    return -float(chain.gravity @ (mass * q[:3] + R @ moment))


def depth_first_order(chain: ChainNumbers) -> tuple[int, ...]:
    """The link indices depth first, children in link order — the order in which Pinocchio and
    MuJoCo number a tree's joints (both need each subtree's velocities contiguous). The identity
    for a chain and for a tree read from a URDF (krondyn numbers it as Pinocchio does); a robot
    file's tree may differ (links 1 and 2 on the base, link 3 on link 1: (0, 2, 1))."""
    if not chain.parents:
        return tuple(range(chain.n))
    children: dict = {}
    for i, p in enumerate(chain.parents):
        children.setdefault(p, []).append(i)
    out: list[int] = []
    stack = list(reversed(children.get(None, [])))
    while stack:
        i = stack.pop()
        out.append(i)
        stack.extend(reversed(children.get(i, [])))
    return tuple(out)
