"""The robot as a Pinocchio model (an independent plant).

Built from the generic description (see :mod:`krondyn.validate`): joint i is
placed at ``tip_{i-1} · origin_i`` (on a tree, ``tip_λ(i) · origin_i`` in the frame of its
parent's joint λ(i)), moves about / along ``axis_i``
(``JointModelRX/RY/RZ`` or ``RevoluteUnaligned``, likewise prismatic), and
carries ``SE3(tip_i).act(Inertia(m_i, r_Ci, I_i))``; ``G² Jm`` goes into
``model.armature``. Forward dynamics is Pinocchio's ABA. Mimic joints: the full robot's
model projected onto the coordinates (q_full = G q + b, M = Gᵀ M_full G, τ = Gᵀ τ_full, q̈ by
a solve with the projected M).

>>> import krondyn, numpy as np
>>> from krondyn.validate import pinocchio_plant
>>> plant = pinocchio_plant(krondyn.load("paper-3link"))   # doctest: +SKIP
>>> plant.qdd(np.zeros(3), np.zeros(3), plant.g(np.zeros(3)))  # doctest: +SKIP
array([0., 0., 0.])
"""
from __future__ import annotations

import numpy as np

from ..chain import depth_first_order
from . import batch as _batch, chain_numbers, joint_placement, require

__all__ = ["PinocchioPlant", "build_model", "robot_model"]

_AXES = {(1.0, 0.0, 0.0): "X", (0.0, 1.0, 0.0): "Y", (0.0, 0.0, 1.0): "Z"}


def build_model(chain, *, floating_base=None):
    """A ``pinocchio.Model`` of a :class:`~krondyn.validate.ChainNumbers`.

    *floating_base*: ``(mass, com (3,), inertia (3, 3))`` of a floating base body, which becomes a
    ``JointModelFreeFlyer`` root (named ``root_joint``, as ``buildModelFromUrdf`` names it) that
    every link hangs from; the gravity is then in the world frame.

    The joints are added depth first (:func:`krondyn.chain.depth_first_order`: Pinocchio's
    algorithms need each subtree's velocities contiguous), which is the links' order for a chain
    and a URDF's tree; a robot file's tree numbered otherwise has its joints permuted (joint i
    keeps the name ``joint{i+1}``; :class:`PinocchioPlant` maps the coordinates)."""
    pin = require("pinocchio", "Pinocchio (PyPI package 'pin')")
    model = pin.Model()
    root = 0
    if floating_base is not None:
        root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
        m, c, inertia = floating_base
        model.appendBodyToJoint(root, pin.Inertia(float(m), np.array(c, dtype=float), np.array(inertia, dtype=float)),
                                pin.SE3.Identity())
    parent = root
    order = depth_first_order(chain)          # Pinocchio needs each subtree's velocities contiguous
    joint_id = {i: k + 1 + root for k, i in enumerate(order)}
    for i in order:
        link = chain.links[i]
        placement = joint_placement(chain, i)
        if chain.parents:                      # a tree: joint i hangs from its parent's joint
            p = chain.parents[i]
            parent = root if p is None else joint_id[p]
            placement = (np.eye(4) if p is None else chain.links[p].tip) @ link.origin
        key = tuple(float(a) for a in link.axis)
        letter = _AXES.get(key)
        if link.kind == "revolute":
            jm = getattr(pin, f"JointModelR{letter}")() if letter else pin.JointModelRevoluteUnaligned(link.axis.copy())
        else:
            jm = getattr(pin, f"JointModelP{letter}")() if letter else pin.JointModelPrismaticUnaligned(link.axis.copy())
        jid = model.addJoint(parent, jm, pin.SE3(placement[:3, :3].copy(), placement[:3, 3].copy()), f"joint{i + 1}")
        inertia = pin.Inertia(link.mass, link.com.copy(), link.inertia.copy())
        tip = pin.SE3(link.tip[:3, :3].copy(), link.tip[:3, 3].copy())
        model.appendBodyToJoint(jid, tip.act(inertia), pin.SE3.Identity())
        model.armature[model.joints[jid].idx_v] = link.armature
        parent = jid
    model.gravity.linear = chain.gravity.copy()
    return model


def _project(plant) -> None:
    """Replace *plant*'s methods by their projections onto the coordinates (mimic joints)."""
    G, b = plant.chain.mimic
    full = {name: getattr(plant, name) for name in ("M", "C", "g", "Cqd", "tau", "Mdot", "potential")}

    def sandwich(X):
        return G.T @ X @ G

    def expand(q):
        return np.asarray(q, dtype=float) @ G.T + b

    def rate(v):
        return np.asarray(v, dtype=float) @ G.T

    def project(v):
        return np.asarray(v) @ G

    plant.M = lambda q: sandwich(full["M"](expand(q)))
    plant.C = lambda q, qd: sandwich(full["C"](expand(q), rate(qd)))
    plant.Mdot = lambda q, qd: sandwich(full["Mdot"](expand(q), rate(qd)))
    plant.g = lambda q: project(full["g"](expand(q)))
    plant.Cqd = lambda q, qd: project(full["Cqd"](expand(q), rate(qd)))
    plant.tau = lambda q, qd, qdd: project(full["tau"](expand(q), rate(qd), rate(qdd)))
    plant.potential = lambda q: full["potential"](expand(q))

    def qdd(q, qd, tau):
        """Forward dynamics: M q̈ = τ − Gᵀ τ_full(G q + b, G q̇, 0) (Cholesky)."""
        q, qd, tau = (np.asarray(a, dtype=float) for a in (q, qd, tau))
        M = plant.M(q)
        h = plant.tau(q, qd, np.zeros_like(qd))
        return np.linalg.solve(M, (tau - h)[..., None])[..., 0]
    plant.qdd = qdd


def _permute(plant, order, head) -> None:
    """Wrap *plant*'s methods for a model whose joints are in *order* (depth first, not the links'):
    x_pin = x[order] on the joint entries (after *head* base entries of q; head − 1 of v)."""
    def to_pin(x, h):
        x = np.asarray(x, dtype=float)
        return np.concatenate([x[..., :h], x[..., h:][..., order]], -1)

    index = np.argsort(order)

    def back(x, h):
        return np.asarray(x)[..., np.concatenate([np.arange(h), h + index])]

    hv = head - 1 if head else 0
    full = {name: getattr(plant, name) for name in ("M", "C", "g", "Cqd", "tau", "qdd", "Mdot", "potential")}
    cols = np.concatenate([np.arange(hv), hv + index])

    def matrix(f):
        return lambda q, *v: np.asarray(f(to_pin(q, head), *(to_pin(x, hv) for x in v)))[..., cols[:, None], cols]

    def vector(f):
        return lambda q, *v: back(f(to_pin(q, head), *(to_pin(x, hv) for x in v)), hv)

    for name in ("M", "C", "Mdot"):
        setattr(plant, name, matrix(full[name]))
    for name in ("g", "Cqd", "tau", "qdd"):
        setattr(plant, name, vector(full[name]))
    plant.potential = lambda q: full["potential"](to_pin(q, head))


def _checked_configuration(plant, method):
    """*method* with its first argument checked by the quaternion rule (a floating plant's q)."""
    import functools

    @functools.wraps(method)
    def wrapper(q, *rest):
        return method(plant.space.check(q, "q"), *rest)
    return wrapper


def robot_model(robot):
    """A ``pinocchio.Model`` of *robot*, fixed or floating (a free-flyer root carrying the base body's
    inertial data, :class:`~krondyn.robot.Base`): q, v in Pinocchio's layout, which is krondyn's
    (``docs/conventions.md``, "Floating bases"). Every parameter must have a value.

    Raises
    ------
    KrondynError
        A parameter without a value, a non-finite value.
    """
    chain = chain_numbers(robot, tree=True)
    floating_base = None
    if robot.floating:
        from ..chain import base_numbers
        floating_base = base_numbers(robot)
    return build_model(chain, floating_base=floating_base)


class PinocchioPlant:
    """M, C, g, τ and forward dynamics (ABA) of a robot, computed by Pinocchio.

    The same duck-typed protocol as krondyn's NumericModel (``n``, ``robot``,
    ``M``, ``C``, ``g``, ``tau``, ``qdd``, ``Mdot``), plus ``Cqd`` and
    ``potential``; every method takes q of shape (n,) or (N, n). Pass it to
    :func:`krondyn.simulate` as the plant.

    A floating robot becomes Pinocchio's free-flyer model (:func:`robot_model`): ``nq = n + 7``,
    ``nv = n + 6``; q of shape (nq,) or (N, nq) (its quaternion of unit norm within 1e-9, the
    quaternion rule), v, v̇ and τ of shape (nv,) (τ: the wrench on the base in the base frame,
    then the joint torques); M is nv × nv, ``qdd(q, v, tau)`` is ABA's v̇, ``potential`` sums
    over every body, the base body included.

    Parameters
    ----------
    robot : Robot
        Every parameter must have a value.

    Raises
    ------
    PlantError
        A floating robot with mimic joints (not taken yet).
    """
    name = "pinocchio"
    description = "Pinocchio ABA, integrated by scipy solve_ivp"

    def __init__(self, robot):
        self.pin = require("pinocchio", "Pinocchio (PyPI package 'pin')")
        self.robot = robot
        self.chain = chain_numbers(robot, tree=True)
        self.n = robot.n
        if robot.floating:
            if self.chain.mimic:
                from . import PlantError
                raise PlantError(f"{robot.source}: the Pinocchio plant does not take a floating base with "
                                 "mimic joints yet; load with --no-mimic (mimic=False)")
            from ..configuration import ConfigurationSpace
            self.model = robot_model(robot)
            self.nq, self.nv = robot.nq, robot.nv
            self.space = ConfigurationSpace.of(robot)
        else:
            self.model = build_model(self.chain)
        self.data = self.model.createData()
        order = depth_first_order(self.chain)
        if order != tuple(range(self.chain.n)):
            _permute(self, np.array(order), 7 if robot.floating else 0)
        if self.chain.mimic:
            # mimic joints: Pinocchio's model of the full robot (every joint independent), projected
            # by q_full = G q + b (virtual work: M = Gᵀ M_full G, τ = Gᵀ τ_full, …) — exact, where
            # Pinocchio's own mimic models lack ABA (and its Coriolis matrix is not Gᵀ C_full G)
            _project(self)
        if robot.floating:
            for name in ("M", "C", "g", "Cqd", "tau", "qdd", "Mdot", "potential"):
                setattr(self, name, _checked_configuration(self, getattr(self, name)))

    @_batch
    def M(self, q):
        """M(q) by CRBA, the full symmetric matrix."""
        M = self.pin.crba(self.model, self.data, q).copy()
        return np.triu(M) + np.triu(M, 1).T

    @_batch
    def C(self, q, qd):
        """Pinocchio's C(q, q̇) (Christoffel; Ṁ = C + Cᵀ)."""
        return self.pin.computeCoriolisMatrix(self.model, self.data, q, qd).copy()

    @_batch
    def g(self, q):
        """g(q) = ∂P/∂q."""
        return self.pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    @_batch
    def Cqd(self, q, qd):
        """C(q, q̇) q̇ = RNEA(q, q̇, 0) − g(q)."""
        z = np.zeros(self.model.nv)
        return self.pin.rnea(self.model, self.data, q, qd, z) - self.pin.computeGeneralizedGravity(
            self.model, self.data, q)

    @_batch
    def tau(self, q, qd, qdd):
        """Inverse dynamics by RNEA."""
        return self.pin.rnea(self.model, self.data, q, qd, qdd).copy()

    @_batch
    def qdd(self, q, qd, tau):
        """Forward dynamics by ABA."""
        return self.pin.aba(self.model, self.data, q, qd, tau).copy()

    @_batch
    def Mdot(self, q, qd):
        """Ṁ = C + Cᵀ (Pinocchio's C)."""
        C = self.pin.computeCoriolisMatrix(self.model, self.data, q, qd)
        return C + C.T

    @_batch
    def potential(self, q):
        """Potential energy −Σ m gᵀ c (Pinocchio's computePotentialEnergy)."""
        return float(self.pin.computePotentialEnergy(self.model, self.data, q))

    def friction(self, qd):
        """The plant has no friction: zeros."""
        return np.zeros_like(np.asarray(qd, dtype=float))
