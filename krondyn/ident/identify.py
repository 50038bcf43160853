r"""Identification of the base parameters from measured runs.

A *run* is a CSV file with a header naming the columns ``t, q1..qn, qd1..qdn, qdd1..qddn,
tau1..taun`` (any order; other columns are ignored) and one sample per line, numbers only.

Two estimates (see ``docs/identification.md``):

* **least squares** on the base regressor stacked over the samples,
  :math:`\hat{\boldsymbol\theta}_b = \arg\min \|\boldsymbol\Sigma^{-1/2}(\mathbf W_b\boldsymbol\theta_b - \boldsymbol\tau)\|^2`,
  weighted by the per-joint noise level σ_j estimated from an unweighted first pass
  (Gautier's weighted least squares); standard deviations from
  :math:`(\mathbf W_b^T\boldsymbol\Sigma^{-1}\mathbf W_b)^{-1}`;
* **physically consistent**: standard parameters θ with, for every link, mass > 0 and the
  inertia about the centre of mass positive definite — the linear matrix inequality
  [[I_O, S(h)ᵀ], [S(h), m 1]] ≻ 0 (its Schur complement is I_C = I_O − S(h)ᵀS(h)/m) — or,
  with ``constraint="density"``, the stronger pseudo-inertia LMI of Wensing et al. (2017)
  (a positive mass density exists, triangle inequalities included); and motor parameters
  Jm ≥ 0, B ≥ 0, Tc⁺ ≥ 0, Tc⁻ ≤ 0. The data misfit is written exactly through the least-squares
  solution, χ²(θ) − χ²_min = ‖L_w (K θ − θ̂_b)‖² with L_wᵀL_w the information matrix, and
  minimised over that convex set by a log-barrier interior-point method (Newton steps), so
  the optimum found is the global one. A weak pull (weight 1e-6 in χ² units) towards a
  generic prior (m = 1 kg, h = 0, I_O = 0.01 kg m² · 1, motor parameters 0) fixes the
  directions the data cannot see; the robot file's values are used only if asked
  (``prior="robot"``) and otherwise only to report errors.
"""
from __future__ import annotations

import csv
import math
import os
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import KrondynError
from ..io.files import write_atomic
from .base import BaseParameters
from .regressor import Regressor, regressor

__all__ = ["Run", "DataError", "read_run", "write_run", "fourier_trajectory", "Identification",
           "identify", "prediction_error", "link_lmi", "PRIOR_WEIGHT"]

#: Weight of the pull towards the prior in the consistent fit (relative to χ² units).
PRIOR_WEIGHT = 1e-6


class DataError(KrondynError, ValueError):
    """A run file is malformed (the message names the file, line and column)."""


@dataclass(frozen=True)
class Run:
    """Samples of a run: t (N,), q, qd, qdd, tau (N, n)."""
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    source: str = "<run>"

    @property
    def n(self) -> int:
        return self.q.shape[1]

    @property
    def samples(self) -> int:
        return self.q.shape[0]


def _columns(n: int) -> list[str]:
    return (["t"] + [f"q{i}" for i in range(1, n + 1)] + [f"qd{i}" for i in range(1, n + 1)]
            + [f"qdd{i}" for i in range(1, n + 1)] + [f"tau{i}" for i in range(1, n + 1)])


def read_run(path, n: int) -> Run:
    """Read a run CSV for a robot with *n* joints.

    Lines that are blank or start with ``#`` are skipped; the first other line is the
    header. Every value must be a finite number (parsed with ``float``).

    Raises
    ------
    DataError
        With the file, line and column of the first problem.
    """
    name = os.fspath(path)
    try:
        with open(name, newline="", encoding="utf-8-sig") as fh:
            lines = list(csv.reader(fh))
    except OSError as exc:
        raise DataError(f"{name}: cannot read: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise DataError(f"{name}: not a CSV text file: {exc}") from None
    wanted = _columns(n)
    header, rows = None, []
    for lineno, cells in enumerate(lines, start=1):
        if not cells or all(not c.strip() for c in cells) or cells[0].lstrip().startswith("#"):
            continue
        if header is None:
            header = [c.strip() for c in cells]
            seen = set()
            for c in header:
                if c in seen:
                    raise DataError(f"{name}: line {lineno}: column {c!r} appears twice")
                seen.add(c)
            missing = [c for c in wanted if c not in seen]
            if missing:
                raise DataError(f"{name}: line {lineno}: header lacks column(s) {', '.join(missing)} "
                                f"(expected {', '.join(wanted[:2])}, ... for a robot with {n} joints)")
            index = [header.index(c) for c in wanted]
            continue
        if len(cells) != len(header):
            raise DataError(f"{name}: line {lineno}: {len(cells)} values, the header has {len(header)}")
        row = []
        for k in index:
            text = cells[k].strip()
            try:
                x = float(text)
            except ValueError:
                raise DataError(f"{name}: line {lineno}, column {header[k]}: not a number: {text[:40]!r}") from None
            if not math.isfinite(x):
                raise DataError(f"{name}: line {lineno}, column {header[k]}: not finite: {text[:40]!r}")
            row.append(x)
        rows.append(row)
    if header is None:
        raise DataError(f"{name}: no header line (expected {', '.join(wanted[:3])}, ...)")
    if not rows:
        raise DataError(f"{name}: no samples after the header")
    a = np.array(rows)
    return Run(t=a[:, 0], q=a[:, 1:1 + n], qd=a[:, 1 + n:1 + 2 * n], qdd=a[:, 1 + 2 * n:1 + 3 * n],
               tau=a[:, 1 + 3 * n:], source=name)


def write_run(path, run: Run) -> None:
    """Write *run* as CSV (full double precision), atomically (a temporary file then rename)."""
    n = run.n
    data = np.column_stack([run.t, run.q, run.qd, run.qdd, run.tau])
    lines = [",".join(_columns(n))] + [",".join(repr(float(x)) for x in row) for row in data]
    write_atomic(path, "\n".join(lines) + "\n")




def fourier_trajectory(n: int, *, duration: float = 20.0, rate: float = 100.0, period: float = 10.0,
                       harmonics: int = 5, speed: float = 1.0, q0=None, seed: int = 0):
    r"""A band-limited periodic trajectory for excitation (finite Fourier series, Swevers et al. 1997).

    .. math:: q_j(t) = q_{0j} + \sum_{l=1}^{L} \frac{a_{jl}}{\omega_f l}\sin(\omega_f l t)
              - \frac{b_{jl}}{\omega_f l}\cos(\omega_f l t),\qquad \omega_f = 2\pi/T

    with a, b drawn uniformly so that |q̇_j| ≤ *speed*. q̇ and q̈ are exact derivatives.

    Returns
    -------
    t : ndarray, shape (N,)
    q, qd, qdd : ndarray, shape (N, n)
    """
    rng = np.random.default_rng(seed)
    wf = 2 * np.pi / period
    t = np.arange(0.0, duration, 1.0 / rate)
    a = rng.uniform(-1, 1, (n, harmonics)) * speed / (2 * harmonics)
    b = rng.uniform(-1, 1, (n, harmonics)) * speed / (2 * harmonics)
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float)
    l = np.arange(1, harmonics + 1)
    s, c = np.sin(wf * np.outer(t, l)), np.cos(wf * np.outer(t, l))        # (N, L)
    q = q0 + s @ (a / (wf * l)).T - c @ (b / (wf * l)).T
    qd = c @ a.T + s @ b.T
    qdd = -s @ (a * wf * l).T + c @ (b * wf * l).T
    return t, q, qd, qdd


# ---- the estimates ------------------------------------------------------------------------

@dataclass(frozen=True)
class Identification:
    """The result of :func:`identify`.

    Attributes
    ----------
    base : BaseParameters
    ls, ls_std : ndarray, shape (count,)
        Least-squares base parameters and their standard deviations.
    noise_std : ndarray, shape (n,)
        σ_j, the torque noise level per joint estimated from the residuals.
    consistent : ndarray or None, shape (count,)
        Base parameters K θ̂ of the physically consistent estimate θ̂.
    consistent_standard : ndarray or None, shape (p,)
        θ̂ itself (masses > 0, inertias positive definite, Jm, B, Tc⁺ ≥ 0, Tc⁻ ≤ 0).
    constraint : str
        ``"pd"`` or ``"density"`` (see :func:`identify`).
    truth : ndarray, shape (count,)
        K θ of the robot file's values (NaN where a value is missing).
    condition : float
        Condition number of the (weighted, column-scaled) base regressor.
    fit : dict
        The consistent fit's ``success``, ``message``, ``newton_steps``, ``misfit``
        (χ² − χ²_min, the price of consistency) and ``seconds``.
    """
    base: BaseParameters
    ls: np.ndarray
    ls_std: np.ndarray
    noise_std: np.ndarray
    consistent: np.ndarray | None
    consistent_standard: np.ndarray | None
    truth: np.ndarray
    samples: int
    condition: float
    weighted: bool
    constraint: str = "pd"
    fit: dict = field(default_factory=dict)

    def predict(self, q, qd, qdd, *, estimate: str = "ls") -> np.ndarray:
        """Torques Y_b θ̂_b at states of shape (N, n) (or (n,)); *estimate* ``"ls"`` or ``"consistent"``."""
        return self.base.Y(q, qd, qdd) @ self._estimate(estimate)

    def _estimate(self, estimate: str) -> np.ndarray:
        if estimate == "ls":
            return self.ls
        if estimate == "consistent":
            if self.consistent is None:
                raise KrondynError("estimate: no consistent estimate was computed")
            return self.consistent
        raise KrondynError(f"estimate: expected 'ls' or 'consistent', got {estimate!r}")

    def errors(self, estimate: str = "ls") -> dict:
        """Parameter errors against the truth (where known).

        Returns ``error`` (θ̂_b − θ_b), ``relative`` (error / |θ_b|, NaN where θ_b is zero or
        unknown) and ``normalized`` (error / standard deviation).
        """
        err = self._estimate(estimate) - self.truth
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(np.abs(self.truth) > 0, err / np.abs(self.truth), np.nan)
            nrm = err / self.ls_std
        return {"error": err, "relative": rel, "normalized": nrm}


def prediction_error(ident: Identification, run: Run, *, estimate: str = "ls") -> dict:
    """RMS torque prediction error on *run*.

    Returns
    -------
    dict
        ``rms`` (n,) in N m, ``relative`` (n,) = RMS error / RMS torque per joint, and
        ``overall`` = ‖τ̂ − τ‖ / ‖τ‖ over all joints and samples.
    """
    _check_run(ident.base.regressor, run)
    pred = ident.predict(run.q, run.qd, run.qdd, estimate=estimate)
    diff = pred - run.tau
    rms = np.sqrt(np.mean(diff ** 2, axis=0))
    ref = np.sqrt(np.mean(run.tau ** 2, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(ref > 0, rms / ref, np.nan)
    return {"rms": rms, "relative": rel, "overall": float(np.linalg.norm(diff) / np.linalg.norm(run.tau))}


def _check_run(reg: Regressor, run: Run) -> None:
    if run.n != reg.n:
        raise DataError(f"{run.source}: {run.n} joints in the run, the robot has {reg.n}")


def identify(model, run: Run, *, base: BaseParameters | None = None, weighted: bool = True,
             consistent: bool = True, constraint: str = "pd", prior: str = "generic") -> Identification:
    """Estimate the base parameters from *run*.

    Parameters
    ----------
    model : Robot or Regressor
    run : Run
        From :func:`read_run` (or built in code).
    base : BaseParameters, optional, keyword-only
        Default: ``regressor.base_parameters()``.
    weighted : bool, keyword-only
        Weight each joint's equations by 1/σ_j (σ_j from a first, unweighted pass).
    consistent : bool, keyword-only
        Also compute the physically consistent estimate.
    constraint : {"pd", "density"}, keyword-only
        Consistency of the consistent estimate: mass > 0 and I_C positive definite
        (``"pd"``), or a positive pseudo-inertia (``"density"``, adds the triangle inequalities).
    prior : {"generic", "robot"}, keyword-only
        What the consistent fit is pulled towards in the directions the data cannot see:
        generic values, or the robot file's values (where they are consistent).

    Returns
    -------
    Identification
    """
    reg = model if isinstance(model, Regressor) else regressor(model)
    if prior not in ("generic", "robot"):
        raise KrondynError(f"prior: expected 'generic' or 'robot', got {prior!r}")
    if constraint not in ("pd", "density"):
        raise KrondynError(f"constraint: expected 'pd' or 'density', got {constraint!r}")
    _check_run(reg, run)
    base = reg.base_parameters() if base is None else base
    n, r, N = reg.n, base.count, run.samples
    if N * n <= r:
        raise DataError(f"{run.source}: {N} samples give {N * n} equations for {r} base parameters")
    W = base.Y(run.q, run.qd, run.qdd)                      # (N, n, r)
    tau = run.tau
    Wf = W.reshape(-1, r)
    scale = np.linalg.norm(Wf, axis=0)
    scale[scale == 0] = 1.0
    dof = max(N - r / n, 1.0)

    def solve(w):
        Q, R = np.linalg.qr((W * w[None, :, None]).reshape(-1, r) / scale)
        theta = np.linalg.solve(R, Q.T @ (tau * w[None, :]).reshape(-1)) / scale
        return theta, R, np.sqrt(np.sum((tau - W @ theta) ** 2, axis=0) / dof)

    floor = 1e-12 * max(float(np.sqrt(np.mean(tau ** 2))), 1e-300)
    w = np.ones(n)
    theta_ls, Rw, sigma = solve(w)                  # ordinary least squares
    if weighted:
        # weighted by 1/σ_j, σ_j re-estimated from the weighted fit's residuals until it settles
        # (the ordinary fit lets the large joints' noise leak into the small joints' residuals)
        for _ in range(10):
            w = 1.0 / np.maximum(sigma, floor)
            theta_ls, Rw, new = solve(w)
            settled = np.all(np.abs(new - sigma) <= 1e-3 * sigma)
            sigma = new
            if settled:
                break
    else:
        pooled = math.sqrt(float(np.sum(sigma ** 2 * dof)) / max(N * n - r, 1))
        sigma = np.full(n, max(pooled, 1e-300))
        w = 1.0 / sigma
        Rw = Rw * w[0]
    Rinv = np.linalg.inv(Rw)
    cov = (Rinv @ Rinv.T) / np.outer(scale, scale)
    std = np.sqrt(np.diag(cov))
    sv = np.linalg.svd(Rw, compute_uv=False)
    condition = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    truth = _truth(base)
    cons_b = cons_std = None
    fit = {}
    if consistent:
        Lw = Rw * scale[None, :]                             # ‖Lw (θ_b − θ̂)‖² = χ² − χ²_min
        cons_std, fit = _consistent(reg, base, Lw, theta_ls, prior, constraint)
        cons_b = base.K @ cons_std
    for a in (theta_ls, std, sigma, cons_b, cons_std, truth):
        if a is not None:
            a.flags.writeable = False                         # the result is frozen
    return Identification(base=base, ls=theta_ls, ls_std=std, noise_std=sigma, consistent=cons_b,
                          consistent_standard=cons_std, truth=truth, samples=N, condition=condition,
                          weighted=weighted, constraint=constraint, fit=fit)


def _truth(base: BaseParameters) -> np.ndarray:
    th = base.regressor.theta_array
    out = np.empty(base.count)
    for k in range(base.count):
        idx = np.flatnonzero(base.K[k])
        out[k] = math.nan if np.isnan(th[idx]).any() else float(base.K[k, idx] @ th[idx])
    return out


# ---- the physically consistent fit ---------------------------------------------------------

def link_lmi(theta10, constraint: str = "pd") -> np.ndarray:
    r"""The matrix that must be positive definite for a link's standard parameters to be consistent.

    ``"pd"``: :math:`\begin{bmatrix}\mathbf I_O & \mathbf S(\mathbf h)^T\\ \mathbf S(\mathbf h) & m\mathbf 1\end{bmatrix}`
    (6×6) — positive definite exactly when m > 0 and I_C = I_O − S(h)ᵀS(h)/m is.
    ``"density"``: the pseudo-inertia :math:`\begin{bmatrix}\tfrac12\operatorname{tr}(\mathbf I_O)\mathbf 1 - \mathbf I_O & \mathbf h\\ \mathbf h^T & m\end{bmatrix}`
    (4×4, Wensing et al. 2017) — positive definite exactly when a positive mass density
    has these moments (adds the triangle inequalities).
    Both are linear in θ.
    """
    th = np.asarray(theta10, dtype=float)
    m, hx, hy, hz, xx, yy, zz, xy, xz, yz = th
    IO = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    if constraint == "density":
        out = np.empty((4, 4))
        out[:3, :3] = 0.5 * np.trace(IO) * np.eye(3) - IO
        out[:3, 3] = out[3, :3] = (hx, hy, hz)
        out[3, 3] = m
        return out
    Sh = np.array([[0, -hz, hy], [hz, 0, -hx], [-hy, hx, 0]])
    out = np.empty((6, 6))
    out[:3, :3] = IO
    out[:3, 3:] = Sh.T
    out[3:, :3] = Sh
    out[3:, 3:] = m * np.eye(3)
    return out


def _generic_prior(reg: Regressor):
    """θ0 and the typical magnitudes of each parameter (m 1 kg, h 0.1 kg m, I 0.01 kg m², motors)."""
    typical = {"m": 1.0, "mx": 0.1, "my": 0.1, "mz": 0.1, "Jm": 1e-4, "B": 1e-3, "Tcp": 0.1, "Tcn": 0.1}
    theta0 = np.zeros(reg.p)
    scale = np.empty(reg.p)
    for k, name in enumerate(reg.names):
        key = name.rstrip("0123456789")
        if name.startswith("I") and name[1].isdigit():
            scale[k] = 0.01
            theta0[k] = 0.01 if name[-2] == name[-1] else 0.0
        else:
            scale[k] = typical[key]
            theta0[k] = 1.0 if key == "m" else 0.0
    return theta0, scale


def _consistent(reg: Regressor, base: BaseParameters, Lw, theta_ls, prior: str, constraint: str = "pd"):
    """Minimise ½‖Lw(Kθ − θ̂_b)‖² + ½ w ‖(θ − θ0)/s‖² over consistent θ by a log-barrier
    interior-point method (Newton steps on t·f + barrier, t ×10 until the gap bound is 1e-7)."""
    t_start = time.monotonic()
    link_of = np.array(reg.link_of)
    blocks, bounds = [], []                       # (indices, basis matrices), (index, sign)
    for i in range(reg.n):
        idx = np.flatnonzero(link_of == i)
        basis = np.array([link_lmi(e, constraint) for e in np.eye(10)])
        blocks.append((idx[:10], basis))
        for k in idx[10:]:
            bounds.append((k, -1.0 if reg.names[k].startswith("Tcn") else 1.0))
    theta0, scale = _generic_prior(reg)
    if prior == "robot":
        th = reg.theta_array
        for idx, basis in blocks:
            if not np.isnan(th[idx]).any() and _is_pd(np.tensordot(th[idx], basis, 1)):
                theta0[idx] = th[idx]
        for k, _ in bounds:
            if not math.isnan(th[k]):
                theta0[k] = th[k]
    A = Lw @ base.K
    b = Lw @ theta_ls
    Dw = PRIOR_WEIGHT / scale ** 2
    AtA, Atb = A.T @ A, A.T @ b

    # a strictly feasible start: the generic link values, motor parameters at their typical size
    x, _ = _generic_prior(reg)
    for k, sign in bounds:
        x[k] = sign * scale[k]

    def f(x):
        r = A @ x - b
        return 0.5 * r @ r + 0.5 * np.sum(Dw * (x - theta0) ** 2)

    def barrier(x, derivatives=True):
        val, g, H = 0.0, np.zeros(reg.p), np.zeros((reg.p, reg.p))
        for idx, basis in blocks:
            S = np.tensordot(x[idx], basis, 1)
            try:
                L = np.linalg.cholesky(S)
            except np.linalg.LinAlgError:
                return math.inf, None, None
            val -= 2 * np.sum(np.log(np.diag(L)))
            if derivatives:
                Sinv = np.linalg.inv(S)
                P = np.einsum("ab,kbc->kac", Sinv, basis)        # S⁻¹ S_k
                g[idx] -= np.einsum("kaa->k", P)
                H[np.ix_(idx, idx)] += np.einsum("kab,lba->kl", P, P)
        for k, sign in bounds:
            v = sign * x[k]
            if v <= 0:
                return math.inf, None, None
            val -= math.log(v)
            if derivatives:
                g[k] -= sign / v
                H[k, k] += 1.0 / v ** 2
        return val, g, H

    degree = sum(basis.shape[1] for _, basis in blocks) + len(bounds)
    Hf = AtA + np.diag(Dw)                            # f is quadratic: its Hessian is constant
    t, newton, stalled = 1.0, 0, False
    while True:
        for _ in range(200):                          # Newton on t f + barrier
            phi, gb, Hb = barrier(x)
            gf = AtA @ x - Atb + Dw * (x - theta0)
            grad = t * gf + gb
            H = t * Hf + Hb
            d = 1.0 / np.sqrt(np.diag(H))             # symmetric diagonal scaling, for round-off
            try:
                step = -d * np.linalg.solve(H * np.outer(d, d), d * grad)
            except np.linalg.LinAlgError:
                step = -d * np.linalg.lstsq(H * np.outer(d, d), d * grad, rcond=None)[0]
            dec = -grad @ step                          # Newton decrement²
            newton += 1
            if dec / 2 <= 1e-10:
                break
            # backtracking; the change of t f is exact (f quadratic), so that round-off in the
            # large value t f cannot hide the decrease
            gs, sHs = gf @ step, step @ Hf @ step
            alpha = 1.0
            while True:
                trial = x + alpha * step
                bv = barrier(trial, derivatives=False)[0]
                change = t * (alpha * gs + 0.5 * alpha ** 2 * sHs) + (bv - phi)
                if math.isfinite(bv) and change <= -0.25 * alpha * dec:
                    break
                alpha *= 0.5
                if alpha < 1e-12:
                    break
            if alpha < 1e-12:
                stalled = True
                break
            x = trial
        if degree / t < 1e-7:
            break
        t *= 10.0
    misfit = float(np.sum((A @ x - b) ** 2))
    return x, {"success": not stalled,
               "message": f"interior point ({constraint}): gap bound {degree / t:.1e}"
                          + (" (a line search stalled)" if stalled else ""),
               "newton_steps": newton, "misfit": misfit, "seconds": time.monotonic() - t_start}


def _is_pd(S) -> bool:
    try:
        np.linalg.cholesky(S)
        return True
    except np.linalg.LinAlgError:
        return False
