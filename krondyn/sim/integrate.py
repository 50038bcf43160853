r"""Simulation: integrate M(q) q̈ + C(q, q̇) q̇ + g(q) = τ with scipy's ``solve_ivp`` integrators.

:func:`simulate` integrates the first-order system y = (q, q̇),
ẏ = (q̇, q̈(q, q̇, τ(t, q, q̇))), where q̈ comes from the *plant*'s forward
dynamics ``plant.qdd(q, qd, tau)`` — a krondyn NumericModel
(``krondyn.compile``) or one of the independent plants of
:mod:`krondyn.validate` — and τ from a controller (:mod:`krondyn.sim.control`)
or any function ``tau(t, q, qd)``.

At every sample the result holds q, q̇, q̈, τ and the energies
:math:`K = \tfrac12\dot{\mathbf q}^T\mathbf M\dot{\mathbf q}` (eq. 27) and P (eq. 17), so
that the power balance :math:`\tfrac{d}{dt}(K + P) = \dot{\mathbf q}^T\boldsymbol\tau`
can be checked along a run (it holds because Ṁ − 2C is skew, eq. 55).

A run that cannot go on — a non-finite torque or acceleration, a state that
diverges, a solver that gives up (too small a step, too many evaluations) —
ends with ``success=False`` and a message saying what happened and when; the
arrays then hold the samples up to the last good step, never NaN.

>>> import numpy as np
>>> from krondyn.sim.integrate import simulate
>>> class Pendulum:                      # any object with n, M, qdd (and g or potential)
...     n = 1
...     def M(self, q): return np.ones(np.shape(q) + (1,))
...     def qdd(self, q, qd, tau): return tau - 9.81 * np.sin(q)
...     def potential(self, q): return 9.81 * (1 - np.cos(np.asarray(q)[..., 0]))
>>> res = simulate(Pendulum(), lambda t, q, qd: np.zeros(1), (0, 1), [0.1], [0.0])
>>> res.success, res.q.shape
(True, (1001, 1))
>>> bool(np.ptp(res.energy) < 1e-9)
True
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..errors import KrondynError, SimulationError, StateError
from .plant import Plant, plant_sizes

__all__ = ["simulate", "SimulationResult", "METHODS", "energies", "SimulationError"]

#: integrators accepted by ``method`` (those of ``scipy.integrate.solve_ivp``)
METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """Samples of a simulated run (arrays of shape (N,) or (N, n)).

    Attributes
    ----------
    t : (N,) sample times
    q, qd, qdd, tau : (N, n) joint positions, rates, accelerations, torques; on a floating base
        q is (N, nq) (unit quaternions) and qd, qdd, tau are v, v̇, τ of shape (N, nv)
    kinetic, potential : (N,) K = ½ q̇ᵀ M q̇ (½ vᵀ M v) and P
    energy : (N,) K + P
    power : (N,) q̇ᵀ τ, the rate of work of the torques
    success : bool, status : int, message : str
        As ``scipy.integrate.solve_ivp``: status 0 reached the end, −1 failed.
    nfev : int — evaluations of the right-hand side
    plant : str — what computed q̈ (e.g. "krondyn", "pinocchio")
    method : str — the integrator, with its tolerances or step
    """
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    energy: np.ndarray
    power: np.ndarray
    success: bool
    status: int
    message: str
    nfev: int = 0
    plant: str = ""
    method: str = ""
    wall_time: float = field(default=0.0, compare=False)

    @property
    def floating(self) -> bool:
        """Whether the run is of a floating base (q and v of different sizes)."""
        return self.q.shape[1] != self.qd.shape[1]

    @property
    def n(self) -> int:
        """Number of joints (on a fixed base the columns of q)."""
        return self.q.shape[1] - (7 if self.floating else 0)

    @property
    def nq(self) -> int:
        """Columns of q: n, or n + 7 on a floating base."""
        return self.q.shape[1]

    @property
    def nv(self) -> int:
        """Columns of qd (v): n, or n + 6 on a floating base."""
        return self.qd.shape[1]

    def __repr__(self):
        return (f"SimulationResult(plant={self.plant!r}, method={self.method!r}, samples={len(self.t)}, "
                f"success={self.success}, message={self.message!r})")


def _potential(model, q) -> np.ndarray:
    if hasattr(model, "potential"):
        return np.asarray(model.potential(q), dtype=float).reshape(len(q))
    robot = getattr(model, "robot", None)
    if robot is None:
        raise SimulationError("model: has neither potential(q) nor robot, so P cannot be computed")
    from ..chain import base_numbers, chain_numbers, floating_potential_energy, potential_energy
    chain = getattr(model, "_krondyn_chain", None)
    if chain is None:
        chain = chain_numbers(robot, tree=True)
        try:
            model._krondyn_chain = chain
        except (AttributeError, TypeError):
            pass
    if getattr(robot, "floating", False):
        return np.asarray(floating_potential_energy(chain, base_numbers(robot), q), dtype=float).reshape(len(q))
    return np.asarray(potential_energy(chain, q), dtype=float).reshape(len(q))


def energies(model, q, qd) -> tuple[np.ndarray, np.ndarray]:
    """K = ½ q̇ᵀ M(q) q̇ (eq. 27) and P(q) (eq. 17) at samples of shape (N, n).

    P is ``model.potential(q)`` where the model has it (the plants of
    :mod:`krondyn.validate`), else −Σ mᵢ g⁰ᵀ p⁰_Cᵢ from numeric forward
    kinematics of ``model.robot``. On a floating base q is (N, nq), q̇ is v (N, nv), K = ½ vᵀ M v
    and P = −g_Wᵀ Σ m_l p_W,C_l over every body, the base body included.
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    qd = np.atleast_2d(np.asarray(qd, dtype=float))
    M = np.asarray(model.M(q), dtype=float).reshape(len(q), qd.shape[1], qd.shape[1])
    K = 0.5 * np.einsum("ni,nij,nj->n", qd, M, qd)
    return K, _potential(model, q)


def result_from_samples(model, torque, t, q, qd, *, success, status, message, nfev, plant, method, wall):
    """A :class:`SimulationResult` from sampled states: τ and q̈ recomputed at each sample (q of
    shape (N, nq), q̇ of shape (N, nv))."""
    n = plant_sizes(model)[2]
    N = len(t)
    tau = np.empty((N, n))
    for k in range(N):
        tau[k] = torque(float(t[k]), q[k], qd[k])
    qdd = np.asarray(model.qdd(q, qd, tau), dtype=float).reshape(N, n) if N else np.empty((0, n))
    if N:
        K, P = energies(model, q, qd)
    else:
        K = P = np.empty(0)
    power = np.einsum("ni,ni->n", qd, tau)
    arrays = [np.asarray(a) for a in (t, q, qd, qdd, tau, K, P, K + P, power)]
    for a in arrays:
        a.setflags(write=False)
    return SimulationResult(*arrays, success=success, status=status, message=message, nfev=nfev,
                            plant=plant, method=method, wall_time=wall)


def _plant_name(model) -> str:
    name = getattr(model, "name", None)
    if isinstance(name, str) and name:
        return name
    return "krondyn" if hasattr(model, "robot") else type(model).__name__


def _check_number(name, value, *, positive=True):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SimulationError(f"{name}: expected a number, got {value!r}") from None
    if not math.isfinite(v) and not (name == "max_step" and v == math.inf):
        raise SimulationError(f"{name}: must be finite, got {value!r}")
    if positive and not v > 0:
        raise SimulationError(f"{name}: must be positive, got {value!r}")
    return v


class _Stop:
    """Why the right-hand side refused to go on (set once)."""
    def __init__(self):
        self.reason: str | None = None


class _Halt(Exception):
    """Raised by the right-hand side to end a run that cannot go on."""


def simulate(model: Plant, torque: Callable, t_span, q0, qd0, *, method: str = "DOP853",
             rtol: float = 1e-10, atol: float = 1e-10, t_eval=None, max_step: float = math.inf,
             max_nfev: int = 2_000_000, max_state: float = 1e6, max_wall_time: float | None = None,
             progress: Callable[[float], None] | None = None) -> SimulationResult:
    r"""Simulate a robot driven by *torque* from (q0, qd0) over *t_span*.

    Parameters
    ----------
    model : Plant
        A :class:`~krondyn.sim.plant.Plant`: ``n``, ``qdd(q, qd, tau)``
        (forward dynamics) and ``M(q)``; P comes from ``potential(q)`` if it has
        one, else from ``robot``. A krondyn NumericModel, a
        :class:`~krondyn.validate.pinocchio.PinocchioPlant` or a
        :class:`~krondyn.validate.mujoco.MujocoPlant`.
    torque : callable
        ``torque(t, q, qd) -> tau`` of shape (n,): a controller of
        :mod:`krondyn.sim.control` or any function. On a floating base
        ``torque(t, q, v)`` of shape (nv,): the wrench on the base (in the base frame; zeros for a
        free-floating robot), then the joint torques.
    t_span : (t0, t1)
    q0, qd0 : array_like, shape (n,)
        On a floating base (a plant with ``nq != nv``, :func:`~krondyn.sim.plant.plant_sizes`)
        q0 of shape (nq,) = [p_WB, quaternion (x, y, z, w), joints] with a quaternion of unit norm
        within 1e-9 (the quaternion rule of :mod:`krondyn.configuration`: beyond it a
        :class:`~krondyn.errors.StateError`, never a silent normalisation) and qd0 = v0 of shape
        (nv,); the run is integrated on the manifold (``docs/simulation.md``, "Floating bases").
    method : {"DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA"}, keyword-only
        The ``solve_ivp`` integrator (default DOP853, 8th order).
    rtol, atol : float, keyword-only
        Tolerances of ``solve_ivp``.
    t_eval : array_like, optional
        Sample times within *t_span*; default every millisecond (and t1).
    max_step : float, keyword-only
        Largest step the integrator may take.
    max_nfev : int, keyword-only
        Give up after this many evaluations of the right-hand side (a stiff or
        chattering problem would otherwise run for hours).
    max_state : float, keyword-only
        Stop when any |q| or |q̇| exceeds this (a diverging run).
    max_wall_time : float, optional
        Give up after this many seconds.
    progress : callable, optional
        Called with the fraction of *t_span* done, as the integration goes.

    Returns
    -------
    SimulationResult
        ``success`` is False, with a message saying why and when, if the run
        stopped early; the arrays then end at the last good sample. On a floating
        base q is (N, nq) with unit quaternions, qd, qdd, tau are (N, nv).

    Raises
    ------
    StateError
        q0 or qd0 of the wrong shape, not finite, or a quaternion off unit norm.
    SimulationError
        A bad option (named), or a plant whose sizes are neither a fixed nor a floating base's.
    """
    if method not in METHODS:
        raise SimulationError(f"method: {method!r} is not one of {', '.join(METHODS)}")
    if not isinstance(model, Plant):
        raise SimulationError(f"model: expected a plant (n, M(q), qdd(q, qd, tau): a compiled model, "
                              f"a Pinocchio or MuJoCo plant), got {type(model).__name__}")
    rtol = _check_number("rtol", rtol)
    atol = _check_number("atol", atol)
    max_step = _check_number("max_step", max_step)
    max_state = _check_number("max_state", max_state)
    if isinstance(max_nfev, bool) or not isinstance(max_nfev, (int, np.integer)) or max_nfev < 1:
        raise SimulationError(f"max_nfev: expected a positive integer, got {max_nfev!r}")
    if max_wall_time is not None:
        max_wall_time = _check_number("max_wall_time", max_wall_time)
    if not callable(torque):
        raise SimulationError("torque: expected a controller or a function tau(t, q, qd)")
    try:
        t0, t1 = (float(x) for x in t_span)
    except (TypeError, ValueError):
        raise SimulationError(f"t_span: expected (t0, t1), got {t_span!r}") from None
    if not (math.isfinite(t0) and math.isfinite(t1) and t1 > t0):
        raise SimulationError(f"t_span: need finite t0 < t1, got ({t0}, {t1})")
    n, nq, nv = plant_sizes(model)
    chart = _Coordinates(n) if nq == nv else _Tangent(n)
    q0 = chart.first_configuration(q0)
    qd0 = _state(qd0, nv, "qd0")
    if t_eval is None:
        count = int(math.floor((t1 - t0) / 1e-3 + 1e-9))
        t_eval = t0 + 1e-3 * np.arange(count + 1)
        if t_eval[-1] < t1 - 1e-12:
            t_eval = np.append(t_eval, t1)
    else:
        t_eval = np.asarray(t_eval, dtype=float).ravel()
        if t_eval.size == 0 or not np.all(np.isfinite(t_eval)):
            raise SimulationError("t_eval: expected finite sample times")
        if np.any(np.diff(t_eval) <= 0) or t_eval[0] < t0 or t_eval[-1] > t1:
            raise SimulationError(f"t_eval: must be increasing and within t_span ({t0}, {t1})")

    import scipy.integrate as integrate

    stop = _Stop()
    counter = [0]
    start = time.monotonic()
    span = t1 - t0

    def halt(reason):
        stop.reason = reason
        raise _Halt

    def rhs(t, y):
        counter[0] += 1
        if counter[0] > max_nfev:
            halt(f"gave up after {max_nfev} evaluations at t = {t:.6g} "
                 f"(a stiff problem? try method='Radau' or looser tolerances)")
        if max_wall_time is not None and counter[0] % 256 == 0 and time.monotonic() - start > max_wall_time:
            halt(f"gave up after {max_wall_time:g} s of computing, at t = {t:.6g}")
        if not np.all(np.isfinite(y)):
            halt(f"the state is not finite at t = {t:.6g}")
        q, qd = chart.split(y, halt, t)
        tau = np.asarray(torque(t, q, qd), dtype=float)
        if tau.shape != (nv,):
            raise SimulationError(f"torque: returned shape {tau.shape}, expected ({nv},)")
        if not np.all(np.isfinite(tau)):
            halt(f"the torque is not finite at t = {t:.6g} (tau = {tau.tolist()})")
        qdd = np.asarray(model.qdd(q, qd, tau), dtype=float).reshape(nv)
        if not np.all(np.isfinite(qdd)):
            halt(f"the acceleration is not finite at t = {t:.6g} (a singular M(q)?) q = {q.tolist()}")
        return chart.derivative(y, qd, qdd)

    # solve_ivp's own loop over its solver classes, written out so that a run that
    # cannot go on keeps every sample up to its last good step (solve_ivp would lose
    # them when the right-hand side raises, as the implicit methods need it to).
    # On a floating base the loop runs over charts: a new solver from the re-centred
    # state whenever the chart's rotation grows past RECENTRE_ANGLE (_Tangent).
    y_start, t_start, first_step = chart.start(q0, qd0), t0, None
    T, Q, V = [], [], []
    k = 0
    status, reason = 0, None
    finished = False
    while not finished:
        options = {} if first_step is None else {"first_step": first_step}
        try:
            # the constructor evaluates the right-hand side (and the implicit methods its Jacobian)
            with np.errstate(all="ignore"):
                solver = getattr(integrate, method)(rhs, t_start, y_start, t1, rtol=rtol, atol=atol,
                                                    max_step=max_step, **options)
        except _Halt:
            solver, status, reason = None, -1, stop.reason
        except KrondynError:
            raise
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            solver, status, reason = None, -1, f"the integrator could not start: {_numeric_failure(exc)}"
        if solver is None:
            break
        if t_start == t0 and t_eval[0] == t0:
            T.append(t0)
            Q.append(q0)
            V.append(qd0)
            k = 1
        finished = True
        while k < len(t_eval):
            try:
                with np.errstate(all="ignore"):
                    msg = solver.step()
            except _Halt:
                status, reason = -1, stop.reason
                break
            except KrondynError:
                raise
            except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
                # e.g. Radau/BDF factorising a Jacobian with inf or NaN entries
                status, reason = -1, f"the integrator failed after t = {solver.t:.6g}: {_numeric_failure(exc)}"
                break
            if solver.status == "failed":
                status = -1
                reason = f"the integrator failed after t = {solver.t:.6g}: {msg}"
                break
            t_new = solver.t
            j = int(np.searchsorted(t_eval, t_new, side="right"))
            if solver.status == "finished":
                j = len(t_eval)
            if j > k:
                dense = solver.dense_output()
                ys = np.asarray(dense(t_eval[k:j])).reshape(2 * nv, j - k).T
                qs, vs = chart.samples(ys)
                T.extend(t_eval[k:j])
                Q.extend(qs)
                V.extend(vs)
                k = j
            if chart.size(solver.y) > max_state:
                status = -1
                reason = f"the state diverged (|q| or |qd| > {max_state:g}) at t = {t_new:.6g}"
                break
            if progress is not None:
                progress(min(1.0, (t_new - t0) / span))
            if solver.status == "finished":
                break
            recentred = chart.recentre(solver.y)
            if recentred is not None:
                y_start, t_start = recentred, t_new
                first_step = min(_next_step(solver), t1 - t_new)
                finished = False
                break
    wall = time.monotonic() - start
    T = np.asarray(T, dtype=float)
    Q = np.asarray(Q, dtype=float).reshape(-1, nq)
    V = np.asarray(V, dtype=float).reshape(-1, nv)
    good = np.all(np.isfinite(Q), axis=1) & np.all(np.isfinite(V), axis=1)
    if not np.all(good):                      # never hand out NaN samples
        first_bad = int(np.argmin(good))
        T, Q, V = T[:first_bad], Q[:first_bad], V[:first_bad]
    success = status == 0
    message = "reached the end of the run" if success else f"simulation stopped: {reason}"
    if progress is not None:
        progress(1.0 if success else min(1.0, ((T[-1] if len(T) else t0) - t0) / span))
    return result_from_samples(model, torque, T, Q, V, success=success, status=status, message=message,
                    nfev=counter[0], plant=_plant_name(model),
                    method=f"{method} (rtol={rtol:g}, atol={atol:g})", wall=wall)


def _next_step(solver) -> float:
    """The step a solver would take next (the explicit Runge–Kutta methods' ``h_abs``), else its last."""
    h = getattr(solver, "h_abs", None)
    if h is None or not h > 0:
        h = solver.step_size
    return float(h)


#: the rotation (rad) of the chart at which a floating-base run re-centres it (see :class:`_Tangent`)
RECENTRE_ANGLE = 0.5


class _Coordinates:
    """A fixed base: the integrator's state is y = (q, q̇) itself."""

    def __init__(self, n: int):
        self.n = n

    def first_configuration(self, q0):
        return _state(q0, self.n, "q0")

    def start(self, q0, qd0):
        return np.concatenate([q0, qd0])

    def split(self, y, halt, t):
        return y[:self.n], y[self.n:]

    def derivative(self, y, qd, qdd):
        return np.concatenate([qd, qdd])

    def samples(self, ys):
        return ys[:, :self.n], ys[:, self.n:]

    def size(self, y) -> float:
        return float(np.max(np.abs(y)))

    def recentre(self, y):
        return None


class _Tangent:
    r"""A floating base: the integrator's state is y = (ξ, v) in the tangent space of a reference
    configuration q̄, with q = q̄ ⊕ ξ (:meth:`~krondyn.configuration.ConfigurationSpace.integrate`: the base moves by
    the SE(3) exponential in its own frame, the joints by addition).

    With :math:`M_{WB}(t) = \bar M_{WB}\exp(\hat\xi_b(t))` the base's body twist is
    :math:`v_b = J_r(\xi_b)\,\dot\xi_b` (:func:`krondyn.lie.se3_right_jacobian`), so
    :math:`\dot\xi_b = J_r(\xi_b)^{-1} v_b`, :math:`\dot\xi_j = \dot q_j` and
    :math:`\dot v = ` ``plant.qdd(q, v, τ)``: an ODE on a vector space that scipy's
    integrators take as it is, every q they ever see exact on the manifold — the quaternion comes
    out of an exponential, unit without a projection. :math:`J_r` is invertible for rotations
    below 2π; after any step that turns the chart by more than :data:`RECENTRE_ANGLE` the run
    re-centres, q̄ ← q̄ ⊕ ξ, ξ ← 0, and starts a new solver there (its first step the one the old
    solver would have taken next).
    """

    def __init__(self, n: int):
        from ..configuration import ConfigurationSpace
        self.space = ConfigurationSpace(n, floating=True)
        self.nv = n + 6
        self.nq = n + 7
        self.qbar = None

    def first_configuration(self, q0):
        """q0 checked (shape, finite, the quaternion rule) and returned as q0 ⊕ 0: its quaternion
        normalised to the last bit, as every configuration krondyn returns."""
        q0 = _state(q0, self.nq, "q0")
        self.space.check(q0, "q0")
        return self.space.integrate(q0, np.zeros(self.nv))

    def start(self, q0, v0):
        self.qbar = q0
        return np.concatenate([np.zeros(self.nv), v0])

    def configuration(self, xi):
        return self.space.integrate(self.qbar, xi)

    def split(self, y, halt, t):
        from ..errors import NonFiniteError
        try:
            q = self.configuration(y[:self.nv])
        except NonFiniteError:
            halt(f"the configuration overflows at t = {t:.6g}")
        return q, y[self.nv:]

    def derivative(self, y, v, vdot):
        from ..lie import se3_right_jacobian
        xidot = v.copy()
        xidot[:6] = np.linalg.solve(se3_right_jacobian(y[:6]), v[:6])
        return np.concatenate([xidot, vdot])

    def samples(self, ys):
        from ..errors import NonFiniteError
        good = np.all(np.isfinite(ys), axis=1)
        q = np.full((len(ys), self.nq), np.nan)
        try:
            q[good] = self.space.integrate(self.qbar, ys[good, :self.nv])
        except NonFiniteError:
            pass                                  # NaN rows, cut off with the run's end
        return q, ys[:, self.nv:]

    def size(self, y) -> float:
        """The largest |q| or |v| entry (q's position and joints, the quaternion's are ≤ 1)."""
        from ..errors import NonFiniteError
        try:
            q = self.configuration(y[:self.nv])
        except NonFiniteError:
            return math.inf
        return float(max(np.max(np.abs(q)), np.max(np.abs(y[self.nv:]))))

    def recentre(self, y):
        if not np.linalg.norm(y[3:6]) > RECENTRE_ANGLE:
            return None
        self.qbar = self.configuration(y[:self.nv])
        return np.concatenate([np.zeros(self.nv), y[self.nv:]])


def _numeric_failure(exc: Exception) -> str:
    text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return f"{text} (a non-finite or overflowing state?)"


def _state(x, n, name):
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise StateError(f"{name}: not an array of numbers") from None
    if arr.shape != (n,):
        raise StateError(f"{name}: expected shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise StateError(f"{name}: contains non-finite values")
    return arr.copy()
