r"""The two typed interfaces of the simulation stage (:class:`typing.Protocol`).

* A :class:`Plant` is what :func:`krondyn.simulate` integrates: forward dynamics
  q̈ = M(q)⁻¹(τ − C(q, q̇) q̇ − g(q) − τ_f) and M(q) for the kinetic energy
  K = ½ q̇ᵀ M q̇ (eq. 16). A compiled :class:`~krondyn.codegen.NumericModel`, a
  :class:`~krondyn.validate.pinocchio.PinocchioPlant` and a
  :class:`~krondyn.validate.mujoco.MujocoPlant` are plants.
* A :class:`DynamicsModel` is what a controller of :mod:`krondyn.sim.control`
  computes its torques from: M (28), the Coriolis *matrix* C (52) — Slotine–Li
  multiplies it by q̇_v, not by q̇ — g (45) and the joint friction. A compiled
  model and a Pinocchio plant are dynamics models; a MuJoCo plant is not (it has
  the bias C q̇ + g only).

Both are ``runtime_checkable``: ``isinstance(model, Plant)`` checks that the
attributes exist, not their signatures.

**Floating bases.** A plant of a floating robot (Pinocchio's free-flyer, ``docs/conventions.md``)
also has ``nq`` and ``nv``, the sizes of its configuration q = [p_WB, quaternion (x, y, z, w),
joints] and velocity v = [v_B, ω_B, joint rates]: ``nq = n + 7``, ``nv = n + 6``, where ``n``
stays the number of joints. Its ``M(q)`` is nv × nv and ``qdd(q, v, tau)`` returns v̇ (nv entries)
for the generalized force τ (nv: the wrench on the base, in the base frame, then the joint
torques). A plant without ``nq``/``nv`` is a fixed-base one (nq = nv = n); :func:`plant_sizes`
reads the three numbers, and :func:`krondyn.simulate` integrates on the manifold exactly when
``nq != nv`` — whatever the plant's type.

>>> import krondyn
>>> from krondyn.sim.plant import DynamicsModel, Plant
>>> model = krondyn.compile(krondyn.load("planar2r"), backend="numpy", cache=False)
>>> isinstance(model, Plant), isinstance(model, DynamicsModel)
(True, True)
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Plant", "DynamicsModel", "plant_sizes"]


@runtime_checkable
class Plant(Protocol):
    """What :func:`krondyn.simulate` integrates.

    The potential energy P(q) (eq. 17) of the energy balance comes from a
    ``potential(q)`` method where the plant has one, else from its ``robot``
    (the description); neither is part of the protocol.

    Attributes
    ----------
    n : int
        Number of joints.
    nq, nv : int, optional
        A floating robot's configuration and velocity sizes (n + 7, n + 6); absent (or both n) on
        a fixed base. Not part of the runtime check, so every fixed-base plant stays a plant.
    """
    n: int

    def M(self, q) -> np.ndarray:
        """Inertia matrix, shape (nv, nv) or (N, nv, nv) (nv = n on a fixed base)."""

    def qdd(self, q, qd, tau) -> np.ndarray:
        """Forward dynamics: q̈ (on a floating base v̇), shape (nv,) or (N, nv)."""


def plant_sizes(plant) -> tuple[int, int, int]:
    """(n, nq, nv) of *plant*: its ``n`` and its ``nq``, ``nv`` where it has them (else n, n).

    Raises
    ------
    SimulationError
        Sizes that are not those of a fixed base (nq = nv = n) or of a free-flyer
        (nq = n + 7, nv = n + 6).

    >>> import krondyn
    >>> plant_sizes(krondyn.compile(krondyn.load("planar2r"), backend="numpy", cache=False))
    (2, 2, 2)
    """
    from ..errors import SimulationError
    n = int(plant.n)
    nq, nv = int(getattr(plant, "nq", n)), int(getattr(plant, "nv", n))
    if (nq, nv) not in ((n, n), (n + 7, n + 6)):
        raise SimulationError(f"model: nq = {nq}, nv = {nv} with n = {n} joints: expected nq = nv = n (a fixed "
                              "base) or nq = n + 7, nv = n + 6 (a floating base, Pinocchio's free-flyer)")
    return n, nq, nv


@runtime_checkable
class DynamicsModel(Protocol):
    """What a controller computes its torques from (M, C, g, friction)."""
    n: int

    def M(self, q) -> np.ndarray:
        """Inertia matrix M(q), eq. (28)."""

    def C(self, q, qd) -> np.ndarray:
        """Coriolis/centrifugal matrix C(q, q̇), eq. (52)."""

    def g(self, q) -> np.ndarray:
        """Gravity vector g(q), eq. (45)."""

    def friction(self, qd) -> np.ndarray:
        """Joint friction τ_f(q̇) (zero without actuators)."""
