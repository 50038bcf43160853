r"""The configuration space of a robot: q ⊕ v, q₁ ⊖ q₀, the neutral and random configurations, and
their Jacobians — NumPy, one state or a batch.

On a fixed base q and v both have n entries and q ⊕ v = q + v. On a floating base
(:class:`~krondyn.robot.Base`; Pinocchio's free-flyer, ``docs/conventions.md``):

* q = [p_WB (3), quaternion of R_WB (x, y, z, w), q_1 … q_n], nq = n + 7;
* v = [v_B (3), ω_B (3), q̇_1 … q̇_n], nv = n + 6: the linear velocity of the base origin and the
  angular velocity, both in the base frame;
* q ⊕ v moves the base by the SE(3) exponential in its own (local) frame,
  :math:`M_{WB}' = M_{WB}\exp(\hat v_{base})` (Pinocchio's ``integrate``), the joints by addition;
  :func:`difference` is its inverse, :math:`\log(M_0^{-1} M_1)` (Pinocchio's ``difference``).

**The quaternion rule** (one rule, everywhere): a configuration given to krondyn must have a
quaternion of unit norm within :data:`QUATERNION_TOLERANCE` (1e-9); beyond that it is an error
(:class:`~krondyn.errors.StateError` naming the argument and the row) — krondyn never normalises
an input silently. Every quaternion krondyn returns is normalised (to the last bit), with the
sign Pinocchio gives (the one nearer the input's, for :func:`integrate`).

Arrays: q of shape (nq,) or (N, nq), v of shape (nv,) or (N, nv); a batch and one state broadcast.

>>> import numpy as np, krondyn
>>> from krondyn.configuration import ConfigurationSpace
>>> space = ConfigurationSpace(n=1, floating=True)
>>> q = space.neutral()
>>> q
array([0., 0., 0., 0., 0., 0., 1., 0.])
>>> v = np.array([1.0, 0, 0, 0, 0, np.pi, 0.5])    # 1 m/s along x while turning by pi about z
>>> print(np.round(space.integrate(q, v), 6) + 0.0)      # p = (0, 2/pi, 0), a half turn about z
[0.      0.63662 0.      0.      0.      1.      0.      0.5    ]
>>> np.allclose(space.difference(q, space.integrate(q, v)), v)
True
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import NonFiniteError, OptionError, StateError
from .lie import (quat_conjugate, quat_exp, quat_log, quat_multiply, quat_to_matrix, se3_adjoint,
                  se3_exp, se3_right_jacobian, _se3_log_w)

__all__ = ["ConfigurationSpace", "integrate", "difference", "neutral", "random_configuration", "d_integrate",
           "d_difference", "normalize", "QUATERNION_TOLERANCE", "DEFAULT_POSITION_BOX"]

#: |‖quaternion‖ − 1| above this is an error (the quaternion rule, ``docs/conventions.md``)
QUATERNION_TOLERANCE = 1e-9
#: the box (m) :func:`random_configuration` draws a floating base's position from by default
DEFAULT_POSITION_BOX = (-1.0, 1.0)
#: most states in one batch (as many as a run file's rows; docs/security.md)
MAX_BATCH = 1_000_000


@dataclass(frozen=True)
class ConfigurationSpace:
    """The configuration space of a robot with *n* joints, on a fixed or a floating base.

    Build it from a robot with :meth:`of` (``ConfigurationSpace.of(robot)``), or directly.

    Parameters
    ----------
    n : int
        Number of joints.
    floating : bool
        A floating base (7 configuration and 6 velocity entries before the joints).
    lower, upper : tuple of float, optional
        Joint position limits (rad or m), ``nan`` where a joint has none; used by
        :meth:`random_configuration` only.
    prismatic : tuple of bool, optional
        Which joints are prismatic (a prismatic joint without limits has no random configuration).

    Raises
    ------
    StateError
        A state of the wrong shape, not finite, a batch of more than :data:`MAX_BATCH` states, or a
        base quaternion not of unit norm within :data:`QUATERNION_TOLERANCE` (the quaternion rule).
    NonFiniteError
        A result that overflows.
    """
    n: int
    floating: bool = False
    lower: tuple[float, ...] | None = None
    upper: tuple[float, ...] | None = None
    prismatic: tuple[bool, ...] | None = None

    def __post_init__(self):
        if isinstance(self.n, bool) or not isinstance(self.n, int) or self.n < 0:
            raise OptionError(f"n: expected a number of joints >= 0, got {self.n!r}")
        for name in ("lower", "upper", "prismatic"):
            value = getattr(self, name)
            if value is not None:
                value = tuple(value)
                if len(value) != self.n:
                    raise OptionError(f"{name}: expected {self.n} entries, got {len(value)}")
                object.__setattr__(self, name, value)

    @classmethod
    def of(cls, robot) -> "ConfigurationSpace":
        """The configuration space of a :class:`~krondyn.robot.Robot` (its base, joints and limits)."""
        from .robot import require_robot
        robot = require_robot(robot)
        lo, hi = [], []
        for link in robot.links:
            pos = link.limits.position if link.limits is not None else None
            lo.append(float(pos[0]) if pos else math.nan)
            hi.append(float(pos[1]) if pos else math.nan)
        return cls(robot.n, robot.floating, tuple(lo), tuple(hi),
                   tuple(link.joint.value == "prismatic" for link in robot.links))

    @property
    def nq(self) -> int:
        """Size of q: n, or n + 7 on a floating base."""
        return self.n + (7 if self.floating else 0)

    @property
    def nv(self) -> int:
        """Size of v: n, or n + 6 on a floating base."""
        return self.n + (6 if self.floating else 0)

    # --- checks ----------------------------------------------------------------------------

    def _q(self, q, name: str) -> np.ndarray:
        return _state(q, self.nq, name, quaternion=self.floating)

    def check(self, q, name: str = "q") -> np.ndarray:
        """*q* as a float array, checked: shape (nq,) or (N, nq), finite, a unit base quaternion
        (the quaternion rule); a :class:`~krondyn.errors.StateError` naming *name* otherwise."""
        return self._q(q, name)

    def _v(self, v, name: str) -> np.ndarray:
        return _state(v, self.nv, name, quaternion=False)

    # --- the maps ----------------------------------------------------------------------------

    def integrate(self, q, v) -> np.ndarray:
        r"""q ⊕ v: the configuration reached from *q* by following the velocity *v* for unit time.

        Base: :math:`(p, R) \mapsto (p + R\,V(\omega)\,v_B,\ R\exp\hat\omega)` (SE(3) exponential in
        the base frame, :func:`krondyn.lie.se3_exp`); joints: q + v.

        Parameters
        ----------
        q : array_like, shape (nq,) or (N, nq)
        v : array_like, shape (nv,) or (N, nv)

        Returns
        -------
        ndarray, shape (nq,) or (N, nq)
            As ``pinocchio.integrate(model, q, v)`` with a ``JointModelFreeFlyer`` root.
        """
        q, v = self._q(q, "q"), self._v(v, "v")
        with np.errstate(all="ignore"):          # an overflow is checked for and raised below
            return self._integrate(q, v)

    def _integrate(self, q, v):
        shape = np.broadcast_shapes(q.shape[:-1], v.shape[:-1])
        q = np.broadcast_to(q, shape + (self.nq,))
        v = np.broadcast_to(v, shape + (self.nv,))
        if not self.floating:
            return _finite(q + v, "integrate")
        p, quat = q[..., :3], q[..., 3:7]
        R = quat_to_matrix(quat)
        dR, dp = se3_exp(v[..., :6])
        p1 = p + np.einsum("...ij,...j->...i", R, dp)
        quat1 = quat_multiply(quat, quat_exp(v[..., 3:6]))
        # the sign Pinocchio gives: the quaternion nearer the input's
        flip = np.einsum("...i,...i->...", quat1, quat) < 0
        quat1 = np.where(flip[..., None], -quat1, quat1)
        quat1 = quat1 / np.linalg.norm(quat1, axis=-1, keepdims=True)
        return _finite(np.concatenate([p1, quat1, q[..., 7:] + v[..., 6:]], -1), "integrate")

    def difference(self, q0, q1) -> np.ndarray:
        r"""q₁ ⊖ q₀: the velocity v with q₀ ⊕ v = q₁ (the base's rotation by at most π).

        Base: :math:`\log(M_0^{-1} M_1)` (:func:`krondyn.lie.se3_log`); joints: q₁ − q₀.

        Parameters
        ----------
        q0, q1 : array_like, shape (nq,) or (N, nq)

        Returns
        -------
        ndarray, shape (nv,) or (N, nv)
            As ``pinocchio.difference(model, q0, q1)``.
        """
        q0, q1 = self._q(q0, "q0"), self._q(q1, "q1")
        q0, q1 = np.broadcast_arrays(q0, q1)
        with np.errstate(all="ignore"):          # an overflow is checked for and raised
            if not self.floating:
                return _finite(q1 - q0, "difference")
            w, p = self._relative(q0, q1)
            return _finite(np.concatenate([_se3_log_w(w, p), q1[..., 7:] - q0[..., 7:]], -1), "difference")

    @staticmethod
    def _relative(q0, q1):
        """The rotation vector and translation of M_0⁻¹ M_1 (q0, q1 checked, broadcast)."""
        quat0, quat1 = q0[..., 3:7], q1[..., 3:7]
        rel = quat_multiply(quat_conjugate(quat0), quat1)
        R0 = quat_to_matrix(quat0)
        p = np.einsum("...ji,...j->...i", R0, q1[..., :3] - q0[..., :3])
        return quat_log(rel), p

    def neutral(self) -> np.ndarray:
        """The neutral configuration: the base at the origin with the identity rotation
        (quaternion (0, 0, 0, 1)), every joint at zero (``pinocchio.neutral``).

        Returns
        -------
        ndarray, shape (nq,)
        """
        q = np.zeros(self.nq)
        if self.floating:
            q[6] = 1.0
        return q

    def random_configuration(self, rng, size: int | None = None, *, position_box=DEFAULT_POSITION_BOX) -> np.ndarray:
        """A random configuration: each joint uniform within its position limits (a revolute joint
        without limits in [−π, π]), the base position uniform in *position_box* and its rotation
        uniform over SO(3) (a normalised Gaussian 4-vector).

        Parameters
        ----------
        rng : numpy.random.Generator or int
            The random source (an int seeds ``numpy.random.default_rng``).
        size : int, optional
            A batch of that many configurations; default one.
        position_box : (float, float) or (array_like (3,), array_like (3,)), keyword-only
            Lower and upper corner of the box of base positions (m).

        Returns
        -------
        ndarray, shape (nq,) or (size, nq)

        Raises
        ------
        OptionError
            A prismatic joint without position limits, a bad box or size.
        """
        if not isinstance(rng, np.random.Generator):
            if isinstance(rng, bool) or not isinstance(rng, (int, np.integer)):
                raise OptionError(f"rng: expected a numpy.random.Generator or an int seed, got {type(rng).__name__}")
            rng = np.random.default_rng(int(rng))
        if size is not None and (isinstance(size, bool) or not isinstance(size, (int, np.integer))
                                 or not 0 <= size <= MAX_BATCH):
            raise OptionError(f"size: expected None or an integer in 0..{MAX_BATCH}, got {size!r}")
        shape = () if size is None else (int(size),)
        lower = np.full(self.n, np.nan) if self.lower is None else np.array(self.lower, dtype=float)
        upper = np.full(self.n, np.nan) if self.upper is None else np.array(self.upper, dtype=float)
        prismatic = np.zeros(self.n, bool) if self.prismatic is None else np.array(self.prismatic, bool)
        none = np.isnan(lower) | np.isnan(upper)
        if np.any(none & prismatic):
            k = int(np.flatnonzero(none & prismatic)[0])
            raise OptionError(f"random_configuration: joint {k + 1} is prismatic and has no position limits")
        lower = np.where(none, -np.pi, lower)
        upper = np.where(none, np.pi, upper)
        joints = rng.uniform(lower, upper, size=shape + (self.n,))
        if not self.floating:
            return joints
        lo, hi = (np.broadcast_to(np.asarray(b, dtype=float), (3,)) for b in position_box)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
            raise OptionError(f"position_box: expected finite lower <= upper corners, got {position_box!r}")
        p = rng.uniform(lo, hi, size=shape + (3,))
        quat = rng.standard_normal(shape + (4,))
        norm = np.linalg.norm(quat, axis=-1, keepdims=True)
        quat = np.where(norm > 1e-6, quat, np.array([0.0, 0.0, 0.0, 1.0]))   # measure zero, but never 0/0
        quat = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
        return np.concatenate([p, quat, joints], -1)

    def d_integrate(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        r"""The Jacobians of q ⊕ v in the tangent space: ∂(q ⊕ v)/∂q and ∂(q ⊕ v)/∂v, each
        nv × nv (a perturbation δq of q is q ⊕ δq).

        Base block: :math:`\mathrm{Ad}_{\exp(v)}^{-1}` and the right Jacobian :math:`J_r(v)`
        of SE(3) (:func:`krondyn.lie.se3_right_jacobian`); the joints' block is the identity.
        *q* and *v* as in :meth:`integrate`.

        Returns
        -------
        dq, dv : ndarray, shape (nv, nv) or (N, nv, nv)
            As ``pinocchio.dIntegrate(model, q, v, ARG0)`` and ``(…, ARG1)``.
        """
        q, v = self._q(q, "q"), self._v(v, "v")
        shape = np.broadcast_shapes(q.shape[:-1], v.shape[:-1])
        v = np.broadcast_to(v, shape + (self.nv,))
        dq = np.broadcast_to(np.eye(self.nv), shape + (self.nv, self.nv)).copy()
        dv = dq.copy()
        if self.floating:
            with np.errstate(all="ignore"):
                R, p = se3_exp(v[..., :6])
                Rt = np.swapaxes(R, -1, -2)
                dq[..., :6, :6] = se3_adjoint(Rt, -np.einsum("...ij,...j->...i", Rt, p))
                dv[..., :6, :6] = se3_right_jacobian(v[..., :6])
        return _finite(dq, "d_integrate"), _finite(dv, "d_integrate")

    def d_difference(self, q0, q1) -> tuple[np.ndarray, np.ndarray]:
        r"""The Jacobians of q₁ ⊖ q₀ in the tangent space: with respect to q₀ and to q₁, each
        nv × nv: :math:`-J_r(d)^{-1}\mathrm{Ad}_{\exp(d)}^{-1}` and :math:`J_r(d)^{-1}`,
        d = q₁ ⊖ q₀ (the identity and minus it for the joints).

        Parameters
        ----------
        q0, q1 : array_like, shape (nq,) or (N, nq)

        Returns
        -------
        d0, d1 : ndarray, shape (nv, nv) or (N, nv, nv)
            As ``pinocchio.dDifference(model, q0, q1, ARG0)`` and ``(…, ARG1)``.
        """
        d = self.difference(q0, q1)
        eye = np.broadcast_to(np.eye(self.nv), d.shape[:-1] + (self.nv, self.nv))
        d1 = eye.copy()
        d0 = -eye
        if self.floating:
            with np.errstate(all="ignore"):
                Jinv = np.linalg.inv(se3_right_jacobian(d[..., :6]))
                R, p = se3_exp(d[..., :6])
                Rt = np.swapaxes(R, -1, -2)
                d1[..., :6, :6] = Jinv
                d0[..., :6, :6] = -Jinv @ se3_adjoint(Rt, -np.einsum("...ij,...j->...i", Rt, p))
        return _finite(d0, "d_difference"), _finite(d1, "d_difference")

    def normalize(self, q) -> np.ndarray:
        """*q* with its quaternion divided by its norm (the one place krondyn normalises, and only
        when asked: for a state from outside, e.g. a log rounded to few digits).

        Parameters
        ----------
        q : array_like, shape (nq,) or (N, nq)

        Raises
        ------
        StateError
            A quaternion of norm below 1e-6 (no rotation to recover) or non-finite entries.
        """
        q = _state(q, self.nq, "q", quaternion=False).copy()
        if self.floating:
            norm = np.linalg.norm(q[..., 3:7], axis=-1, keepdims=True)
            if np.any(norm < 1e-6):
                raise StateError("q: a quaternion of norm below 1e-6 cannot be normalised")
            q[..., 3:7] /= norm
        return q


def _finite(out: np.ndarray, what: str) -> np.ndarray:
    """*out* if every entry is finite; an overflow (|v| near 1e308) is an error, never inf or NaN."""
    if not np.all(np.isfinite(out)):
        raise NonFiniteError(f"{what}: the result overflows (inputs too large for float64)")
    return out


def _state(x, size: int, name: str, *, quaternion: bool) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise StateError(f"{name}: expected numbers, got {type(x).__name__}") from None
    if a.ndim not in (1, 2) or a.shape[-1] != size:
        raise StateError(f"{name}: expected shape ({size},) or (N, {size}), got {a.shape}")
    if a.ndim == 2 and a.shape[0] > MAX_BATCH:
        raise StateError(f"{name}: {a.shape[0]} states, more than {MAX_BATCH} in one batch")
    if not np.all(np.isfinite(a)):
        raise StateError(f"{name}: not finite (NaN or infinity)")
    if quaternion:
        norm = np.linalg.norm(a[..., 3:7], axis=-1)
        bad = np.abs(norm - 1) > QUATERNION_TOLERANCE
        if np.any(bad):
            k = int(np.flatnonzero(np.atleast_1d(bad))[0])
            where = f"row {k}: " if a.ndim == 2 else ""
            raise StateError(f"{name}: {where}the base quaternion (entries 4..7, x y z w) has norm "
                             f"{np.atleast_1d(norm)[k]:.12g}, not 1 within {QUATERNION_TOLERANCE:g} "
                             "(normalise it first: ConfigurationSpace.normalize)")
    return a


def _space(robot_or_space) -> ConfigurationSpace:
    if isinstance(robot_or_space, ConfigurationSpace):
        return robot_or_space
    return ConfigurationSpace.of(robot_or_space)


def integrate(robot, q, v) -> np.ndarray:
    """q ⊕ v for *robot* (a Robot or a :class:`ConfigurationSpace`): :meth:`ConfigurationSpace.integrate`."""
    return _space(robot).integrate(q, v)


def difference(robot, q0, q1) -> np.ndarray:
    """q₁ ⊖ q₀ for *robot*: :meth:`ConfigurationSpace.difference`."""
    return _space(robot).difference(q0, q1)


def neutral(robot) -> np.ndarray:
    """The neutral configuration of *robot*: :meth:`ConfigurationSpace.neutral`."""
    return _space(robot).neutral()


def random_configuration(robot, rng, size: int | None = None, *, position_box=DEFAULT_POSITION_BOX) -> np.ndarray:
    """A random configuration of *robot*: :meth:`ConfigurationSpace.random_configuration`."""
    return _space(robot).random_configuration(rng, size, position_box=position_box)


def d_integrate(robot, q, v) -> tuple[np.ndarray, np.ndarray]:
    """The Jacobians of q ⊕ v for *robot*: :meth:`ConfigurationSpace.d_integrate`."""
    return _space(robot).d_integrate(q, v)


def d_difference(robot, q0, q1) -> tuple[np.ndarray, np.ndarray]:
    """The Jacobians of q₁ ⊖ q₀ for *robot*: :meth:`ConfigurationSpace.d_difference`."""
    return _space(robot).d_difference(q0, q1)


def normalize(robot, q) -> np.ndarray:
    """*q* with its base quaternion normalised: :meth:`ConfigurationSpace.normalize`."""
    return _space(robot).normalize(q)
