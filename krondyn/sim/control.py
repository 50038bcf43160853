r"""References and controllers for :func:`krondyn.simulate`.

A *reference* gives the desired joint trajectory: ``ref(t) -> (q_r, qd_r, qdd_r)``.

* :class:`SineReference` — :math:`q_{r,i} = a_i (1 - \cos 2\pi f t)`; with the
  paper's amplitudes (1, 0.75, 0.5) rad and f = 1 Hz it is eq. (73)
  (:meth:`SineReference.paper`). It starts at rest, q_r(0) = q̇_r(0) = 0.
* :class:`CsvReference` — samples read from a run file (:mod:`krondyn.io.runs`), interpolated (cubic
  spline of q; cubic Hermite if q̇ is given; quintic Hermite if q̈ is too).

A *controller* is a small frozen object with ``__call__(t, q, qd) -> tau``,
built on a NumericModel (``model.M``, ``model.C``, ``model.g``); with
:math:`\mathbf e = \mathbf q_r - \mathbf q`:

* :class:`Feedforward` — eq. (72), open loop:
  :math:`\boldsymbol\tau = \mathbf M(\mathbf q_r)\ddot{\mathbf q}_r + \mathbf C(\mathbf q_r, \dot{\mathbf q}_r)\dot{\mathbf q}_r + \mathbf g(\mathbf q_r)`
* :class:`ComputedTorque` —
  :math:`\boldsymbol\tau = \mathbf M(\mathbf q)(\ddot{\mathbf q}_r + K_d\dot{\mathbf e} + K_p\mathbf e) + \mathbf C(\mathbf q, \dot{\mathbf q})\dot{\mathbf q} + \mathbf g(\mathbf q)`
* :class:`PDGravity` — :math:`\boldsymbol\tau = K_p\mathbf e + K_d\dot{\mathbf e} + \mathbf g(\mathbf q)`
* :class:`SlotineLi` — passivity based (Slotine & Li 1987): with
  :math:`\dot{\mathbf q}_v = \dot{\mathbf q}_r + \Lambda\mathbf e`, :math:`\mathbf s = \dot{\mathbf q}_v - \dot{\mathbf q}`,
  :math:`\boldsymbol\tau = \mathbf M(\mathbf q)\ddot{\mathbf q}_v + \mathbf C(\mathbf q, \dot{\mathbf q})\dot{\mathbf q}_v + \mathbf g(\mathbf q) + K\mathbf s`.
  It needs the C *matrix* (it multiplies q̇_v, not q̇). With an exact model the
  closed loop is :math:`\mathbf M\dot{\mathbf s} + \mathbf C\mathbf s + K\mathbf s = 0`, and
  :math:`V = \tfrac12\mathbf s^T\mathbf M\mathbf s` has
  :math:`\dot V = -\mathbf s^T K\mathbf s + \tfrac12\mathbf s^T(\dot{\mathbf M} - 2\mathbf C)\mathbf s = -\mathbf s^T K\mathbf s`
  exactly because Ṁ − 2C is skew (eq. 55).

Gains are a number, a vector (a diagonal matrix) or an n × n matrix.
``friction=True`` adds the model's joint friction ``model.friction`` (at q̇_r
for feedforward, at the measured q̇ otherwise) for robots with actuators; the
paper's laws have none, and the independent plants have no friction.

>>> import numpy as np
>>> ref = SineReference.paper()
>>> [round(float(x), 6) for x in ref(0.5)[0]]     # q_r at t = 0.5 s: 2 a_i
[2.0, 1.5, 1.0]
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import KrondynError, OptionError
from ..io.runs import RunFileError as ReferenceFileError  # one error class for every run file
from .plant import DynamicsModel

__all__ = ["Reference", "SineReference", "CsvReference", "ReferenceFileError", "read_reference_csv",
           "Controller", "Feedforward", "ComputedTorque", "PDGravity", "SlotineLi", "CONTROLLERS"]


class Reference:
    """A desired trajectory: ``ref(t)`` returns (q_r, qd_r, qdd_r), each shape (n,)."""
    n: int

    def __call__(self, t: float):
        raise NotImplementedError

    def q_r(self, t):
        return self(t)[0]

    def qd_r(self, t):
        return self(t)[1]

    def qdd_r(self, t):
        return self(t)[2]

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_r, qd_r, qdd_r at the times *t*, each shape (N, n)."""
        rows = [self(float(x)) for x in np.asarray(t, dtype=float).ravel()]
        return tuple(np.array([r[k] for r in rows]).reshape(-1, self.n) for k in range(3))


@dataclass(frozen=True)
class SineReference(Reference):
    r""":math:`q_{r,i}(t) = a_i (1 - \cos 2\pi f t)`: starts at rest, period 1/f.

    Parameters
    ----------
    amplitude : tuple of float
        a_i per joint (rad or m).
    frequency : float
        f in Hz.
    """
    amplitude: tuple[float, ...]
    frequency: float = 1.0

    def __post_init__(self):
        amp = tuple(float(a) for a in np.atleast_1d(np.asarray(self.amplitude, dtype=float)))
        if not amp or not all(math.isfinite(a) for a in amp):
            raise OptionError("amplitude: expected finite numbers, one per joint")
        if not (math.isfinite(self.frequency) and self.frequency > 0):
            raise OptionError(f"frequency: must be positive, got {self.frequency!r}")
        object.__setattr__(self, "amplitude", amp)
        object.__setattr__(self, "frequency", float(self.frequency))

    @property
    def n(self) -> int:
        return len(self.amplitude)

    @classmethod
    def paper(cls) -> "SineReference":
        """Eq. (73): amplitudes (1, 0.75, 0.5) rad at 1 Hz."""
        return cls((1.0, 0.75, 0.5), 1.0)

    @classmethod
    def default(cls, robot) -> "SineReference":
        """The pattern of eq. (73) for any robot: revolute joints 1, 0.75, 0.5, 0.5, … rad,
        prismatic joints a tenth of that in m, at 1 Hz."""
        amps = []
        for i, link in enumerate(robot.coordinate_links):
            a = (1.0, 0.75)[i] if i < 2 else 0.5
            amps.append(a if link.joint.value == "revolute" else a / 10)
        return cls(tuple(amps), 1.0)

    def __call__(self, t):
        a = np.asarray(self.amplitude)
        w = 2 * math.pi * self.frequency
        c, s = math.cos(w * t), math.sin(w * t)
        return a * (1 - c), a * w * s, a * w * w * c


#: largest |t|, |q|, |qd|, |qdd| in a reference (rad, m, s): beyond it the spline's
#: derivatives and the controller's torques overflow (docs/security.md)
MAX_REFERENCE_VALUE = 1e6


@dataclass(frozen=True)
class CsvReference(Reference):
    """A reference from samples: times t (strictly increasing) and q (and
    optionally q̇, q̈) per joint, interpolated piecewise polynomially.

    Build it with :func:`read_reference_csv` or directly from tuples.
    """
    t: tuple[float, ...]
    q: tuple[tuple[float, ...], ...]
    qd: tuple[tuple[float, ...], ...] | None = None
    qdd: tuple[tuple[float, ...], ...] | None = None
    source: str = "<reference>"
    _splines: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self):
        from scipy.interpolate import BPoly, CubicSpline

        t = np.asarray(self.t, dtype=float)
        q = np.asarray(self.q, dtype=float)
        if t.ndim != 1 or len(t) < 2 or q.shape[0] != len(t):
            raise ReferenceFileError(f"{self.source}: need at least two samples of t and q")
        if np.any(np.diff(t) <= 0):
            raise ReferenceFileError(f"{self.source}: the times must increase strictly")
        derivs = [q] + [np.asarray(x, dtype=float) for x in (self.qd, self.qdd) if x is not None]
        if self.qdd is not None and self.qd is None:
            raise ReferenceFileError(f"{self.source}: qdd columns need qd columns")
        if len(derivs) == 1:
            base = CubicSpline(t, q, axis=0)
        else:
            per_joint = [BPoly.from_derivatives(t, np.stack([d[:, j] for d in derivs], axis=1))
                         for j in range(q.shape[1])]
            base = _Stack(per_joint)
        object.__setattr__(self, "_splines", (base, base.derivative(1), base.derivative(2)))

    @property
    def n(self) -> int:
        return len(self.q[0])

    @property
    def t_end(self) -> float:
        return float(self.t[-1])

    def __call__(self, t):
        t0, t1 = self.t[0], self.t[-1]
        if not (t0 - 1e-9 <= t <= t1 + 1e-9):
            raise KrondynError(f"{self.source}: the reference covers t = {t0:g} … {t1:g} s, not t = {t:g}")
        s0, s1, s2 = self._splines
        return np.asarray(s0(t), float), np.asarray(s1(t), float), np.asarray(s2(t), float)


class _Stack:
    """Per-joint piecewise polynomials evaluated as one vector."""
    def __init__(self, polys):
        self.polys = polys

    def __call__(self, t):
        return np.array([float(p(t)) for p in self.polys])

    def derivative(self, k):
        return _Stack([p.derivative(k) for p in self.polys])


def read_reference_csv(path, n: int | None = None, *, robot=None) -> CsvReference:
    """Read a reference trajectory from a run file (:mod:`krondyn.io.runs`).

    The columns ``t, q1..qn`` and, if present, ``qd1..qdn`` and ``qdd1..qddn`` are used
    (other run columns, e.g. ``tau``, are read and ignored); ``qdd`` needs ``qd``. With
    *robot* the run's ``# robot:`` and ``# joints:`` lines must name it.

    Raises
    ------
    ReferenceFileError
        Naming the file, line and column of the first problem.
    """
    from ..io.runs import read_run
    run = read_run(path, robot, n=n)
    if run.qdd is not None and run.qd is None:
        raise ReferenceFileError(f"{run.source}: qdd columns need qd columns")
    for name in ("t", "q", "qd", "qdd"):
        a = getattr(run, name)
        if a is not None and a.size and float(np.max(np.abs(a))) > MAX_REFERENCE_VALUE:
            raise ReferenceFileError(f"{run.source}: {name}: a value is out of range (|value| <= "
                                     f"{MAX_REFERENCE_VALUE:g}; the spline's derivatives and the torques "
                                     "would overflow)")
    def tuples(a):
        return None if a is None else tuple(map(tuple, a))
    return CsvReference(t=tuple(run.t), q=tuples(run.q), qd=tuples(run.qd), qdd=tuples(run.qdd), source=run.source)


# ---------------------------------------------------------------- controllers

def _gain(value, n, name) -> tuple[tuple[float, ...], ...]:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.eye(n) * float(arr)
    elif arr.shape == (n,):
        arr = np.diag(arr)
    elif arr.shape != (n, n):
        raise KrondynError(f"{name}: expected a number, {n} numbers or an {n}×{n} matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise KrondynError(f"{name}: not finite")
    return tuple(map(tuple, arr))


def _check(model, reference):
    if reference.n != model.n:
        raise KrondynError(f"reference: has {reference.n} joints, the model {model.n}")


def _mv(A, x):
    return np.asarray(A, float) @ np.asarray(x, float)


class Controller:
    """Base of the controllers: ``tau = controller(t, q, qd)``.

    What the controllers share lives here, once: the check that the reference has the
    model's joints, the gains (the fields named in :attr:`GAINS`: a number, n numbers
    or an n×n matrix, stored as an n×n tuple), the model torque M a + C v + g, and the
    optional friction compensation (``friction=True`` adds the model's τ_f(q̇)).
    """
    name = "controller"
    #: the fields that are gains
    GAINS: tuple[str, ...] = ()

    def __post_init__(self):
        _check(self.model, self.reference)
        for gain in self.GAINS:
            object.__setattr__(self, gain, _gain(getattr(self, gain), self.model.n, gain))

    def _model_torque(self, q, qd, a, v) -> np.ndarray:
        """M(q) a + C(q, q̇) v + g(q)."""
        m = self.model
        return _mv(m.M(q), a) + _mv(m.C(q, qd), v) + np.asarray(m.g(q), float)

    def _with_friction(self, tau, qd) -> np.ndarray:
        """τ, plus the model's joint friction τ_f(q̇) when the controller compensates it."""
        return tau + np.asarray(self.model.friction(qd), float) if self.friction else tau


@dataclass(frozen=True, eq=False)
class Feedforward(Controller):
    """Eq. (72): τ = M(q_r) q̈_r + C(q_r, q̇_r) q̇_r + g(q_r), ignoring the measured state."""
    model: DynamicsModel
    reference: Reference
    friction: bool = False
    name = "feedforward"

    def __call__(self, t, q=None, qd=None):
        q_r, qd_r, qdd_r = self.reference(t)
        return self._with_friction(self._model_torque(q_r, qd_r, qdd_r, qd_r), qd_r)


@dataclass(frozen=True, eq=False)
class ComputedTorque(Controller):
    """τ = M(q)(q̈_r + Kd ė + Kp e) + C(q, q̇) q̇ + g(q), e = q_r − q."""
    model: DynamicsModel
    reference: Reference
    kp: object = 100.0
    kd: object = 20.0
    friction: bool = False
    name = "computed-torque"
    GAINS = ("kp", "kd")

    def __call__(self, t, q, qd):
        q_r, qd_r, qdd_r = self.reference(t)
        a = qdd_r + _mv(self.kd, qd_r - qd) + _mv(self.kp, q_r - q)
        return self._with_friction(self._model_torque(q, qd, a, qd), qd)


@dataclass(frozen=True, eq=False)
class PDGravity(Controller):
    """τ = Kp e + Kd ė + g(q), e = q_r − q (exact regulation to a constant q_r)."""
    model: DynamicsModel
    reference: Reference
    kp: object = 100.0
    kd: object = 20.0
    friction: bool = False
    name = "pd-gravity"
    GAINS = ("kp", "kd")

    def __call__(self, t, q, qd):
        q_r, qd_r, _ = self.reference(t)
        tau = _mv(self.kp, q_r - q) + _mv(self.kd, qd_r - qd) + np.asarray(self.model.g(q), float)
        return self._with_friction(tau, qd)


@dataclass(frozen=True, eq=False)
class SlotineLi(Controller):
    """Passivity-based tracking (Slotine & Li): τ = M q̈_v + C(q, q̇) q̇_v + g + K s (module docstring)."""
    model: DynamicsModel
    reference: Reference
    lam: object = 10.0
    k: object = 20.0
    friction: bool = False
    name = "slotine-li"
    GAINS = ("lam", "k")

    def sliding(self, t, q, qd):
        """(q̇_v, q̈_v, s) at one state."""
        q_r, qd_r, qdd_r = self.reference(t)
        e, ed = q_r - q, qd_r - qd
        v = qd_r + _mv(self.lam, e)
        a = qdd_r + _mv(self.lam, ed)
        return v, a, v - qd

    def __call__(self, t, q, qd):
        v, a, s = self.sliding(t, q, qd)
        return self._with_friction(self._model_torque(q, qd, a, v) + _mv(self.k, s), qd)


#: CLI name → controller class
CONTROLLERS = {"feedforward": Feedforward, "computed-torque": ComputedTorque,
               "pd-gravity": PDGravity, "slotine-li": SlotineLi}
