r"""Excitation trajectories for identification: finite Fourier series (Swevers et al. 1997).

Joint j follows

.. math:: q_j(t) = q_{0j} + \sum_{l=1}^{K} \frac{a_{jl}}{\omega_f l}\sin(\omega_f l t)
          - \frac{b_{jl}}{\omega_f l}\cos(\omega_f l t),\qquad \omega_f = 2\pi f,

periodic with period 1/f (default f = 1/T: one period over the duration T), band-limited
to K f Hz. With ``boundary="rest"`` (the default) q̇ and q̈ are zero at t = 0 and t = T —
linear equality constraints on (a, b), eliminated exactly through their null space — so the
robot can start and stop on it; ``"periodic"`` needs T to be a whole number of periods and
leaves the ends free.

:func:`excite` chooses (a, b, q0) to minimise the condition number of the base regressor
stacked over the trajectory (columns scaled to unit norm, so that the units of the
parameters do not matter), subject to the joint limits on a grid of times (50 per period of the highest harmonic, each
limit tightened by the most a signal can exceed its grid values between two grid points,
max|ẍ| Δ²/8): q_min ≤ q ≤ q_max, |q̇| ≤ q̇_max, |q̈| ≤ q̈_max — linear in (a, b, q0). It uses
``scipy.optimize.minimize(method="SLSQP")`` from the best of *random* feasible trajectories
(random directions scaled to the largest feasible amplitude), within a time limit, and
reports both condition numbers.

Limits come from the robot (:class:`krondyn.robot.Limits`: a URDF's ``<limit>``, a robot file's
``limits:``); where a value is missing, :data:`DEFAULT_LIMITS` is used.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import KrondynError, LimitError, OptionError

__all__ = ["FourierTrajectory", "Excitation", "JointLimits", "joint_limits", "excite", "fourier_trajectory",
           "condition_number", "DEFAULT_LIMITS", "BOUNDARIES", "BOUNDS", "MAX_CONSTRAINT_ENTRIES", "check_option"]

#: Used where the robot gives no limit: revolute (rad, rad/s, rad/s²) and prismatic (m, m/s, m/s²).
DEFAULT_LIMITS = {"revolute": ((-math.pi, math.pi), 2.0, 10.0), "prismatic": ((-0.5, 0.5), 0.5, 2.0)}
BOUNDARIES = ("rest", "periodic")

#: the range of each option of :func:`excite` (and ``krondyn excite``): (lowest, highest, unit);
#: a trajectory of 1e-300 s or 1e300 Hz overflows, 20000 harmonics or 1e9 samples do not fit in memory
BOUNDS = {
    "duration": (1e-3, 1e6, "s"),
    "base_frequency": (1e-6, 1e4, "Hz"),
    "bandwidth": (1e-6, 1e4, "Hz"),            # harmonics × base frequency, the highest frequency
    "harmonics": (1, 100, ""),
    "random": (1, 100_000, ""),
    "seed": (0, 2**32 - 1, ""),
    "samples": (1, 100_000, ""),
    "check_samples": (1, 100_000, ""),
    "time_limit": (1e-3, 86_400.0, "s"),
    "max_iterations": (1, 100_000, ""),
    "rate": (1e-3, 1e6, "Hz"),
}
#: most entries of the constraint matrix (the joint limits on the grid: 6 n (grid points) rows,
#: n (2K - 3) columns), about 80 MB; SLSQP's workspace is of the same size
MAX_CONSTRAINT_ENTRIES = 10_000_000
#: a condition number above this (or infinite) means some base parameter is not excited
MAX_CONDITION = 1e12


def check_option(name: str, value, *, option: str | None = None, integer: bool = False):
    """*value* checked against :data:`BOUNDS` [*name*]; an :class:`~krondyn.errors.OptionError`
    naming *option* (default *name*) otherwise. Returns it as an int or float.

    >>> check_option("harmonics", 5, integer=True)
    5
    >>> check_option("rate", 1e9, option="--rate")
    Traceback (most recent call last):
    ...
    krondyn.errors.OptionError: --rate: must be from 0.001 to 1e+06 Hz, got 1e+09
    """
    lo, hi, unit = BOUNDS[name]
    option = option or name
    if integer:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            if not (isinstance(value, (float, np.floating)) and float(value).is_integer()):
                raise OptionError(f"{option}: expected a whole number, got {value!r}")
        value = int(value)
        if not lo <= value <= hi:
            raise OptionError(f"{option}: must be from {lo} to {hi}, got {value}")
        return value
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise OptionError(f"{option}: expected a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise OptionError(f"{option}: must be positive, got {value!r}")
    if not lo <= v <= hi:
        raise OptionError(f"{option}: must be from {lo:g} to {hi:g} {unit}, got {v:g}".replace(" ,", ","))
    return v


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits used for the excitation, arrays of shape (n,), and where each came from."""
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    defaulted: tuple[str, ...] = ()

    def describe(self) -> list[str]:
        return [f"joint {j + 1}: q in [{self.lower[j]:.4g}, {self.upper[j]:.4g}], |qd| <= {self.velocity[j]:.4g}, "
                f"|qdd| <= {self.acceleration[j]:.4g}" for j in range(len(self.lower))]


def joint_limits(robot) -> JointLimits:
    """The limits of *robot*'s joints, :data:`DEFAULT_LIMITS` where a value is missing."""
    lo, hi, vel, acc, defaulted = [], [], [], [], []
    for i, link in enumerate(robot.coordinate_links, 1):     # a mimic joint's limits: not yet (docs/urdf.md)
        pos_d, vel_d, acc_d = DEFAULT_LIMITS[link.joint.value]
        lim = link.limits
        pos = lim.position if lim is not None and lim.position is not None else None
        v = lim.velocity if lim is not None and lim.velocity is not None else None
        a = lim.acceleration if lim is not None and lim.acceleration is not None else None
        for what, value in (("position", pos), ("velocity", v), ("acceleration", a)):
            if value is None:
                defaulted.append(f"{what}{i}")
        lo.append((pos or pos_d)[0])
        hi.append((pos or pos_d)[1])
        vel.append(v or vel_d)
        acc.append(a or acc_d)
    return JointLimits(np.array(lo), np.array(hi), np.array(vel), np.array(acc), tuple(defaulted))


@dataclass(frozen=True)
class FourierTrajectory:
    """q_j(t) of the module docstring: coefficients a, b (n, K) in rad/s (m/s), offsets q0 (n,)."""
    a: np.ndarray
    b: np.ndarray
    q0: np.ndarray
    base_frequency: float
    duration: float

    @property
    def harmonics(self) -> int:
        return self.a.shape[1]

    @property
    def bandwidth(self) -> float:
        """The highest frequency, K f, in Hz."""
        return self.harmonics * self.base_frequency

    def sample(self, t):
        """q, qd, qdd at the times *t*, each shape (N, n)."""
        t = np.asarray(t, dtype=float).reshape(-1)
        Bq, Bd, Ba = _basis(t, self.harmonics, self.base_frequency)
        x = np.hstack([self.a, self.b, self.q0[:, None]])            # (n, 2K+1)
        return Bq @ x.T, Bd @ x.T, Ba @ x.T


def _basis(t, K, f):
    """Rows of the per-joint linear maps from (a_1..a_K, b_1..b_K, q0) to q, qd, qdd at times t."""
    wl = 2 * math.pi * f * np.arange(1, K + 1)
    s, c = np.sin(np.outer(t, wl)), np.cos(np.outer(t, wl))
    one, zero = np.ones((len(t), 1)), np.zeros((len(t), 1))
    Bq = np.hstack([s / wl, -c / wl, one])
    Bd = np.hstack([c, s, zero])
    Ba = np.hstack([-s * wl, c * wl, zero])
    return Bq, Bd, Ba


def fourier_trajectory(n: int, *, duration: float = 20.0, rate: float = 100.0, period: float = 10.0,
                       harmonics: int = 5, speed: float = 1.0, q0=None, seed: int = 0):
    r"""A random band-limited periodic trajectory (the series of the module docstring, f = 1/*period*).

    a, b are drawn uniformly so that |q̇_j| ≤ *speed*; q̇ and q̈ are exact derivatives.

    Returns
    -------
    t : ndarray, shape (N,)
    q, qd, qdd : ndarray, shape (N, n)

    >>> t, q, qd, qdd = fourier_trajectory(2, duration=1.0, rate=10.0)
    >>> q.shape, bool(abs(qd).max() <= 1.0)
    ((10, 2), True)
    """
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 1.0 / rate)
    a = rng.uniform(-1, 1, (n, harmonics)) * speed / (2 * harmonics)
    b = rng.uniform(-1, 1, (n, harmonics)) * speed / (2 * harmonics)
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float)
    traj = FourierTrajectory(a, b, q0, 1.0 / period, duration)
    return (t, *traj.sample(t))


def condition_number(base, q, qd, qdd) -> float:
    """Condition number of the base regressor stacked over the states, columns scaled to unit norm."""
    W = base.Y(q, qd, qdd).reshape(-1, base.count)
    norms = np.linalg.norm(W, axis=0)
    if np.any(norms == 0):
        return math.inf
    Wn = W / norms
    lam = np.linalg.eigvalsh(Wn.T @ Wn)       # σ² of Wn (unit-norm columns: well scaled; fast for tall W)
    return float(math.sqrt(lam[-1] / lam[0])) if lam[0] > 0 else math.inf


@dataclass(frozen=True)
class Excitation:
    """The result of :func:`excite`.

    Attributes
    ----------
    trajectory : FourierTrajectory
    condition : float
        Its condition number (:func:`condition_number` over *check_samples* times).
    random_condition : float
        The best (lowest) of the random feasible trajectories of the same length.
    random_conditions : tuple of float
        All of them.
    start_condition : float
        Where the optimiser started (the best random one on its own grid).
    limits : JointLimits
    boundary : str
    success : bool
        The optimiser converged (otherwise: stopped at the time or iteration limit; the
        trajectory is still the best feasible one found).
    message : str
    iterations : int
    evaluations : int
    seconds : float
    """
    trajectory: FourierTrajectory
    condition: float
    random_condition: float
    random_conditions: tuple[float, ...]
    start_condition: float
    limits: JointLimits
    boundary: str
    success: bool
    message: str
    iterations: int
    evaluations: int
    seconds: float
    base_count: int = 0
    robot: object = field(default=None, repr=False, compare=False)

    def run(self, rate: float = 100.0):
        """The trajectory as a :class:`krondyn.io.runs.Run` (t, q, qd, qdd) sampled at *rate* Hz, ends included."""
        from ..io.runs import run_for
        from ..io.runs import MAX_ROWS
        rate = check_option("rate", rate)
        T = self.trajectory.duration
        if T * rate + 1 > MAX_ROWS:
            raise OptionError(f"rate: {T:g} s at {rate:g} Hz is more than {MAX_ROWS} samples (a run file's limit)")
        steps = int(round(T * rate))
        t = np.linspace(0.0, T, steps + 1)
        q, qd, qdd = self.trajectory.sample(t)
        return run_for(self.robot, t, q, qd, qdd, bandwidth=self.trajectory.bandwidth)


class _Stop(Exception):
    pass


def excite(robot, *, duration: float, harmonics: int = 5, base_frequency: float | None = None,
           boundary: str = "rest", random: int = 20, seed: int = 0, samples: int | None = None,
           check_samples: int = 400, time_limit: float = 60.0, max_iterations: int = 200,
           base=None) -> Excitation:
    """Design an excitation trajectory for *robot* (module docstring).

    Parameters
    ----------
    robot : Robot
        From :func:`krondyn.load`.
    duration : float, keyword-only
        T in s.
    harmonics : int, keyword-only
        K, the number of harmonics per joint.
    base_frequency : float, optional, keyword-only
        f in Hz (default 1/T).
    boundary : {"rest", "periodic"}, keyword-only
        Zero q̇, q̈ at both ends, or a periodic trajectory (T a whole number of periods).
    random : int, keyword-only
        How many random feasible trajectories to compare with (and start from the best of).
    seed : int, keyword-only
    samples : int, optional, keyword-only
        Times the condition number is optimised over (default max(40, 3 ⌈count / n⌉)).
    check_samples : int, keyword-only
        Times the reported condition numbers are computed over (both trajectories alike).
    time_limit : float, keyword-only
        Seconds the optimiser may take (it then returns the best feasible point found).
    max_iterations : int, keyword-only
    base : BaseParameters, optional, keyword-only
        Default: the robot's (``regressor(robot).base_parameters()``).

    Returns
    -------
    Excitation

    Examples
    --------
    >>> import krondyn
    >>> ex = krondyn.excite(krondyn.load("planar2r"), duration=4.0, harmonics=2, random=3, time_limit=5)
    >>> bool(ex.condition <= ex.random_condition)
    True
    """
    from scipy.optimize import minimize

    from ..robot import require_robot
    from .regressor import regressor

    robot = require_robot(robot)
    from ..robot import require_fixed_base
    require_fixed_base(robot, "krondyn.excite")
    duration = check_option("duration", duration)
    harmonics = check_option("harmonics", harmonics, integer=True)
    if boundary not in BOUNDARIES:
        raise OptionError(f"boundary: expected one of {', '.join(BOUNDARIES)}, got {boundary!r}")
    random = check_option("random", random, integer=True)
    seed = check_option("seed", seed, integer=True)
    check_samples = check_option("check_samples", check_samples, integer=True)
    max_iterations = check_option("max_iterations", max_iterations, integer=True)
    f = 1.0 / duration if base_frequency is None else check_option("base_frequency", base_frequency)
    check_option("bandwidth", harmonics * f, option=f"harmonics × base_frequency ({harmonics} × {f:g} Hz)")
    periods = duration * f
    if boundary == "periodic" and abs(periods - round(periods)) > 1e-9 * max(1.0, periods):
        raise KrondynError(f"base_frequency: a periodic trajectory needs a whole number of periods in the duration "
                           f"({duration:g} s × {f:g} Hz = {periods:g}); or use boundary 'rest'")
    time_limit = check_option("time_limit", time_limit)
    start = time.monotonic()
    K, n = int(harmonics), robot.n
    base = regressor(robot).base_parameters() if base is None else base
    limits = joint_limits(robot)
    m = 2 * K + 1                                            # coefficients per joint
    # the free directions of one joint's (a, b) under the boundary conditions, and q0
    if boundary == "rest":
        ends = np.array([0.0, duration])
        _, Bd_e, Ba_e = _basis(ends, K, f)
        E = np.vstack([Bd_e, Ba_e])[:, :2 * K]
        _, sv, Vt = np.linalg.svd(E)
        rank = int(np.sum(sv > 1e-10 * sv[0]))
        Nab = Vt[rank:].T
    else:
        Nab = np.eye(2 * K)
    if Nab.shape[1] == 0:
        raise KrondynError(f"harmonics: {K} harmonics leave no free motion at rest at both ends; use more")
    Nj = np.zeros((m, Nab.shape[1] + 1))
    Nj[:2 * K, :-1] = Nab
    Nj[-1, -1] = 1.0
    d = Nj.shape[1]                                          # free variables per joint

    def grid(count):
        return np.linspace(0.0, duration, count, endpoint=boundary == "rest")

    samples = (max(40, 3 * math.ceil(base.count / n)) if samples is None
               else check_option("samples", samples, integer=True))
    t_opt, t_chk = grid(samples), grid(check_samples)
    # q(t) is periodic with period 1/f whatever the boundary: the limits hold over [0, T] when they
    # hold over one period (or over [0, T] if that is shorter); 50 points per period of the
    # highest harmonic
    span = min(duration, 1.0 / f)
    intervals = max(200, int(50 * K * min(periods, 1.0)))
    entries = 6 * n * (intervals + 1) * n * d
    if entries > MAX_CONSTRAINT_ENTRIES:
        raise LimitError(f"harmonics: {K} harmonics for {n} joints give a constraint matrix of {entries:.3g} "
                         f"entries, more than {MAX_CONSTRAINT_ENTRIES:.0e} (see docs/security.md); use fewer")
    t_con = np.linspace(0.0, span, intervals + 1)
    Pq, Pd, Pa = (B @ Nj for B in _basis(t_con, K, f))       # (M, d)
    # between grid points a signal x exceeds its grid values by at most max|x''| Δ²/8: tighten by that
    delta2 = (span / intervals) ** 2 / 8
    wK2 = (2 * math.pi * K * f) ** 2
    # G z <= h over all joints: z = (z_1, ..., z_n), joint j's q = Pq z_j, ...
    blocks_G, blocks_h = [], []
    for j in range(n):
        amax = limits.acceleration[j]
        mq, mv, ma = amax * delta2, amax * delta2, wK2 * amax * delta2
        for P, lo, hi in ((Pq, limits.lower[j] + mq, limits.upper[j] - mq), (Pd, -limits.velocity[j] + mv,
                          limits.velocity[j] - mv), (Pa, -amax + ma, amax - ma)):
            for sign, bound in ((1.0, hi), (-1.0, -lo)):
                Gj = np.zeros((P.shape[0], n * d))
                Gj[:, j * d:(j + 1) * d] = sign * P
                blocks_G.append(Gj)
                blocks_h.append(np.full(P.shape[0], bound))
    G, h = np.vstack(blocks_G), np.concatenate(blocks_h)
    for j in range(n):
        amax = limits.acceleration[j]
        room = (limits.upper[j] - limits.lower[j]) - 2 * amax * delta2
        if not room > 0:
            raise OptionError(f"joint {j + 1}'s position limits [{limits.lower[j]:.6g}, {limits.upper[j]:.6g}] leave no "
                              f"room to move (less than the sampling margin {2 * amax * delta2:.3g})")

    def coefficients(z):
        x = (Nj @ z.reshape(n, d).T).T                       # (n, m)
        return x[:, :K], x[:, K:2 * K], x[:, -1]

    def trajectory(z):
        a, b, q0 = coefficients(z)
        return FourierTrajectory(a.copy(), b.copy(), q0.copy(), f, duration)

    def cond_at(z, t):
        return condition_number(base, *trajectory(z).sample(t))

    # random feasible trajectories: q0 mid-range, a random direction at the largest feasible amplitude
    rng = np.random.default_rng(seed)
    centre = np.zeros(n * d)
    centre[d - 1::d] = (limits.lower + limits.upper) / 2
    slack = h - G @ centre
    candidates = []
    for _ in range(int(random)):
        if candidates and time.monotonic() - start > time_limit:
            break                                            # the time limit covers the random ones too
        direction = rng.standard_normal(n * d)
        direction[d - 1::d] = 0.0
        Gd = G @ direction
        pos = Gd > 1e-15
        scale = 0.999 * float(np.min(slack[pos] / Gd[pos])) if pos.any() else 1.0
        z = centre + scale * direction
        candidates.append((cond_at(z, t_opt), cond_at(z, t_chk), z))
    random_conditions = tuple(c[1] for c in candidates)
    z0 = min(candidates, key=lambda c: c[0])[2]
    best = {"z": z0, "f": math.log(cond_at(z0, t_opt)), "evals": 0}

    def objective(z):
        if time.monotonic() - start > time_limit:
            raise _Stop
        best["evals"] += 1
        c = cond_at(z, t_opt)
        val = math.log(c) if math.isfinite(c) else 1e3
        if val < best["f"] and np.max(G @ z - h) <= 1e-9 * max(1.0, float(np.abs(h).max())):
            best.update(z=z.copy(), f=val)
        return val

    iterations = 0

    def count(_):
        nonlocal iterations
        iterations += 1

    try:
        # from inside the feasible set: at the largest amplitude many constraints are active at once
        res = minimize(objective, centre + 0.8 * (z0 - centre), method="SLSQP", callback=count,
                       constraints=[{"type": "ineq", "fun": lambda z: h - G @ z, "jac": lambda z: -G}],
                       options={"maxiter": int(max_iterations), "ftol": 1e-6})
        success = bool(res.success)
        message = ("converged" if success else
                   f"the optimiser stopped early ({str(res.message).rstrip('.')}); kept the best feasible point")
    except _Stop:
        success, message = False, f"stopped at the time limit ({time_limit:g} s); kept the best feasible point"
    z = best["z"]
    violation = float(np.max(G @ z - h))
    if not violation <= 1e-9 * max(1.0, float(np.abs(h).max())):   # never hand out a trajectory beyond the limits
        raise KrondynError(f"no feasible excitation found within the joint limits (worst excess {violation:.3g}); "
                           "check the robot's limits")
    condition = cond_at(z, t_chk)
    if not (math.isfinite(condition) and condition <= MAX_CONDITION):
        narrow = [j + 1 for j in range(n) if not limits.upper[j] - limits.lower[j] > 1e-9]
        hint = (f"joint {narrow[0]}'s position limits leave no room to move" if narrow else
                f"too slow a motion: base frequency {f:g} Hz over {duration:g} s" if periods < 1e-2 else
                "the joint limits leave too little motion")
        raise KrondynError(f"the best excitation found has condition number {condition:.3g} (> {MAX_CONDITION:g}): "
                           f"it does not excite every base parameter ({hint})")
    return Excitation(trajectory=trajectory(z), condition=condition, random_condition=min(random_conditions),
                      random_conditions=random_conditions, start_condition=cond_at(z0, t_chk), limits=limits,
                      boundary=boundary, success=success, message=message, iterations=iterations,
                      evaluations=best["evals"], seconds=time.monotonic() - start, base_count=base.count,
                      robot=robot)
