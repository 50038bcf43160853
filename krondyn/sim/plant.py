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

>>> import krondyn
>>> from krondyn.sim.plant import DynamicsModel, Plant
>>> model = krondyn.compile(krondyn.load("planar2r"), backend="numpy", cache=False)
>>> isinstance(model, Plant), isinstance(model, DynamicsModel)
(True, True)
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Plant", "DynamicsModel"]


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
    """
    n: int

    def M(self, q) -> np.ndarray:
        """Inertia matrix, shape (n, n) or (N, n, n)."""

    def qdd(self, q, qd, tau) -> np.ndarray:
        """Forward dynamics, shape (n,) or (N, n)."""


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
