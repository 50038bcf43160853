r"""Task-space control: a Cartesian reference and a task-space inverse-dynamics controller.

A *Cartesian reference* gives the desired tool position:
``ref(t) -> (x_d, xd_d, xdd_d)``, each shape (3,), in the base frame.

* :class:`CartesianCircle` — a circle of radius r about a centre c in the plane
  spanned by the unit vectors u, v:
  :math:`\mathbf x_d = \mathbf c + r(\cos\theta\,\mathbf u + \sin\theta\,\mathbf v)`,
  with the phase θ(t) starting at rest and reaching the speed 2π/T smoothly
  within the ramp time (its rate follows the quintic smoothstep
  :math:`10s^3 - 15s^4 + 6s^5`, s = t / t_ramp), so that x_d, ẋ_d, ẍ_d are
  continuous and ẋ_d(0) = 0.

The controller (:class:`TaskSpaceInverseDynamics`, CLI name ``task-space``)
has the interface of :mod:`krondyn.sim.control`'s controllers,
``tau = controller(t, q, qd)``, and uses the model's M, C, g and its tool
kinematics: the position x(q) (``fk(q, link)[:3, 3]``), the position rows of
the geometric Jacobian J(q) (``jacobian(q, link)[:3]``, base frame) and of
J̇ q̇ (``jacobian_dot_qd``). With e = x_d − x, ė = ẋ_d − J q̇:

.. math::

    \mathbf a = \ddot{\mathbf x}_d + K_d\dot{\mathbf e} + K_p\mathbf e - \dot J\dot{\mathbf q},\qquad
    \ddot{\mathbf q}^* = J^+\mathbf a + (I - J^+J)\,\ddot{\mathbf q}_0,\qquad
    \boldsymbol\tau = \mathbf M(\mathbf q)\ddot{\mathbf q}^* + \mathbf C(\mathbf q, \dot{\mathbf q})\dot{\mathbf q} + \mathbf g(\mathbf q)

with :math:`J^+ = J^T(JJ^T)^{-1}` and, in the null space of the task (the
Panda's 4 redundant degrees of freedom for a position task),
:math:`\ddot{\mathbf q}_0 = -D\dot{\mathbf q} + K_n(\mathbf q_n - \mathbf q)`
(joint damping, optionally a posture). With an exact model the plant's q̈
equals q̈*, so :math:`\ddot{\mathbf x} = J\ddot{\mathbf q} + \dot J\dot{\mathbf q} = \mathbf a + \dot J\dot{\mathbf q}`
and the error obeys the linear, decoupled
:math:`\ddot{\mathbf e} + K_d\dot{\mathbf e} + K_p\mathbf e = 0` — independent of the
null-space motion, because :math:`J(I - J^+J) = 0`. Only the position is
tracked (3 rows); the orientation is left free (it moves with the null-space
motion). Near a singularity of J, ``damping`` λ > 0 uses the damped
least-squares inverse :math:`J^T(JJ^T + \lambda^2 I)^{-1}` instead (the
task error dynamics are then no longer exact).

>>> import numpy as np
>>> ref = CartesianCircle.through([0.5, 0.0, 0.4], radius=0.1, period=2.0, ramp=0.5)
>>> x, xd, xdd = ref(0.0)
>>> x.tolist(), xd.tolist()
([0.5, 0.0, 0.4], [0.0, 0.0, 0.0])
>>> round(float(np.linalg.norm(ref(3.0)[0] - ref.centre)), 12)     # on the circle
0.1
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import KrondynError, OptionError
from .control import Controller, _gain, _mv
from .plant import DynamicsModel

__all__ = ["CartesianReference", "CartesianCircle", "TaskSpaceInverseDynamics", "tool_positions",
           "require_tool_kinematics"]


class CartesianReference:
    """A desired tool position: ``ref(t)`` returns (x_d, xd_d, xdd_d), each shape (3,)."""
    dim = 3

    def __call__(self, t: float):
        raise NotImplementedError

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x_d, xd_d, xdd_d at the times *t*, each shape (N, 3)."""
        rows = [self(float(x)) for x in np.asarray(t, dtype=float).ravel()]
        return tuple(np.array([r[k] for r in rows]).reshape(-1, 3) for k in range(3))


def _vector3(value, name) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise KrondynError(f"{name}: expected 3 numbers") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise KrondynError(f"{name}: expected 3 finite numbers, got {np.shape(value)}")
    return v


def _plane(normal) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors u, v with u × v along *normal* (u as close to the base x axis as possible)."""
    nrm = _vector3(normal, "normal")
    size = float(np.linalg.norm(nrm))
    if size == 0:
        raise OptionError("normal: must not be zero")
    nrm = nrm / size
    seed = np.array([1.0, 0.0, 0.0]) if abs(nrm[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = seed - nrm * float(seed @ nrm)
    u /= np.linalg.norm(u)
    return u, np.cross(nrm, u)


@dataclass(frozen=True)
class CartesianCircle(CartesianReference):
    """x_d(t) = c + r (cos θ u + sin θ v), θ reaching 2π/T rad/s within the ramp (module docstring).

    Parameters
    ----------
    centre : (3,) c, base frame (m)
    radius : float, r (m)
    u, v : (3,) orthonormal vectors spanning the plane
    period : float, T (s) once at speed
    ramp : float, t_ramp (s): the time to reach full speed from rest (0: at speed from t = 0)
    """
    centre: tuple[float, float, float]
    radius: float
    u: tuple[float, float, float] = (1.0, 0.0, 0.0)
    v: tuple[float, float, float] = (0.0, 1.0, 0.0)
    period: float = 2.0
    ramp: float = 0.5

    def __post_init__(self):
        c, u, v = (_vector3(x, name) for x, name in ((self.centre, "centre"), (self.u, "u"), (self.v, "v")))
        if abs(np.linalg.norm(u) - 1) > 1e-9 or abs(np.linalg.norm(v) - 1) > 1e-9 or abs(u @ v) > 1e-9:
            raise KrondynError("u, v: must be orthonormal")
        for name, value, low in (("radius", self.radius, 0.0), ("period", self.period, 0.0)):
            if not (math.isfinite(value) and value > low):
                raise KrondynError(f"{name}: must be positive, got {value!r}")
        if not (math.isfinite(self.ramp) and self.ramp >= 0):
            raise OptionError(f"ramp: must be ≥ 0, got {self.ramp!r}")
        for name, x in (("centre", c), ("u", u), ("v", v)):
            object.__setattr__(self, name, tuple(float(a) for a in x))
        for name in ("radius", "period", "ramp"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @classmethod
    def through(cls, start, *, radius: float = 0.1, normal=(0.0, 0.0, 1.0), period: float = 2.0,
                ramp: float = 0.5) -> "CartesianCircle":
        """The circle that starts (at rest) at *start*, in the plane normal to *normal*
        (default: horizontal), its centre *radius* from *start* along −u."""
        u, v = _plane(normal)
        start = _vector3(start, "start")
        return cls(centre=tuple(start - radius * u), radius=radius, u=tuple(u), v=tuple(v), period=period,
                   ramp=ramp)

    def phase(self, t: float) -> tuple[float, float, float]:
        """θ, θ̇, θ̈ at time t (θ(0) = θ̇(0) = 0)."""
        w = 2 * math.pi / self.period
        tr = self.ramp
        t = max(t, 0.0)
        if t < tr:
            s = t / tr
            return (w * tr * (2.5 * s**4 - 3 * s**5 + s**6), w * (10 * s**3 - 15 * s**4 + 6 * s**5),
                    w * (30 * s**2 - 60 * s**3 + 30 * s**4) / tr)
        return w * (0.5 * tr + (t - tr)), w, 0.0

    def __call__(self, t):
        th, thd, thdd = self.phase(float(t))
        c, u, v = np.asarray(self.centre), np.asarray(self.u), np.asarray(self.v)
        r = self.radius
        radial = math.cos(th) * u + math.sin(th) * v
        tangent = -math.sin(th) * u + math.cos(th) * v
        return c + r * radial, r * thd * tangent, r * thdd * tangent - r * thd * thd * radial


def require_tool_kinematics(model) -> None:
    """Raise a KrondynError unless *model* has ``fk``, ``jacobian`` and ``jacobian_dot_qd``."""
    for attr in ("fk", "jacobian", "jacobian_dot_qd"):
        if not callable(getattr(model, attr, None)):
            raise KrondynError(f"model: has no {attr}() (task-space control needs the compiled tool kinematics)")


def tool_positions(model, q, link="tool") -> np.ndarray:
    """The tool position x(q) = fk(q, link)[:3, 3] at each row of *q* (N, n) → (N, 3)."""
    require_tool_kinematics(model)
    q = np.atleast_2d(np.asarray(q, dtype=float))
    return np.array([np.asarray(model.fk(row, link=link), dtype=float)[:3, 3] for row in q]).reshape(-1, 3)


@dataclass(frozen=True, eq=False)
class TaskSpaceInverseDynamics(Controller):
    r"""Task-space inverse dynamics for the tool position (module docstring).

    Parameters
    ----------
    model : NumericModel
        Needs ``n, M, C, g`` and ``fk``, ``jacobian``, ``jacobian_dot_qd``.
    reference : CartesianReference
        x_d(t), ẋ_d(t), ẍ_d(t).
    kp, kd : float, (3,) or (3, 3)
        Task-space gains (default 100 and 20: critically damped at 10 rad/s).
    null_kd : float, (n,) or (n, n)
        Joint damping D in the task's null space (default 10).
    null_kp : float, (n,) or (n, n)
        Posture gain K_n in the null space (default 0: damping only).
    posture : (n,), optional
        q_n (default zeros; used only with ``null_kp``).
    link : int or "tool"
        The controlled frame (default the tool frame).
    damping : float
        λ of the damped least-squares inverse (default 0: the exact J⁺).
    friction : bool
        Add the model's joint friction at the measured q̇.
    """
    model: DynamicsModel
    reference: CartesianReference
    kp: object = 100.0
    kd: object = 20.0
    null_kd: object = 10.0
    null_kp: object = 0.0
    posture: object = None
    link: object = "tool"
    damping: float = 0.0
    friction: bool = False
    name = "task-space"

    def __post_init__(self):
        n = self.model.n
        require_tool_kinematics(self.model)
        object.__setattr__(self, "kp", _gain(self.kp, 3, "kp"))
        object.__setattr__(self, "kd", _gain(self.kd, 3, "kd"))
        object.__setattr__(self, "null_kd", _gain(self.null_kd, n, "null_kd"))
        object.__setattr__(self, "null_kp", _gain(self.null_kp, n, "null_kp"))
        posture = np.zeros(n) if self.posture is None else np.asarray(self.posture, dtype=float)
        if posture.shape != (n,) or not np.all(np.isfinite(posture)):
            raise OptionError(f"posture: expected {n} finite numbers, got shape {posture.shape}")
        object.__setattr__(self, "posture", tuple(float(x) for x in posture))
        if not (math.isfinite(self.damping) and self.damping >= 0):
            raise OptionError(f"damping: must be ≥ 0, got {self.damping!r}")

    def task(self, t, q, qd):
        """(x, ẋ, e, ė) at one state: tool position and velocity, errors to the reference."""
        m = self.model
        x = np.asarray(m.fk(q, link=self.link), dtype=float)[:3, 3]
        J = np.asarray(m.jacobian(q, link=self.link), dtype=float)[:3]
        x_d, xd_d, _ = self.reference(t)
        xd = J @ qd
        return x, xd, x_d - x, xd_d - xd

    def qdd_command(self, t, q, qd):
        """q̈* of the module docstring."""
        m, n = self.model, self.model.n
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        x = np.asarray(m.fk(q, link=self.link), dtype=float)[:3, 3]
        J = np.asarray(m.jacobian(q, link=self.link), dtype=float)[:3]
        Jdqd = np.asarray(m.jacobian_dot_qd(q, qd, link=self.link), dtype=float)[:3]
        x_d, xd_d, xdd_d = self.reference(t)
        a = xdd_d + _mv(self.kd, xd_d - J @ qd) + _mv(self.kp, x_d - x) - Jdqd
        JJt = J @ J.T + (self.damping ** 2) * np.eye(3)
        J_pinv = J.T @ np.linalg.solve(JJt, np.eye(3))          # J⁺ = Jᵀ (J Jᵀ)⁻¹, (n, 3)
        qdd0 = -_mv(self.null_kd, qd) + _mv(self.null_kp, np.asarray(self.posture) - q)
        return J_pinv @ a + qdd0 - J_pinv @ (J @ qdd0)

    def __call__(self, t, q, qd):
        m = self.model
        qdd = self.qdd_command(t, q, qd)
        tau = _mv(m.M(q), qdd) + _mv(m.C(q, qd), qd) + np.asarray(m.g(q), float)
        return tau + np.asarray(m.friction(qd), float) if self.friction else tau
