r"""Identification of the base parameters from measured runs.

A *run* is a run file (:mod:`krondyn.io.runs`): t, q, τ and, where measured, q̇ and q̈. Where q̇
or q̈ is missing, :func:`krondyn.ident.filtering.prepare_run` estimates them by zero-phase
filtering and filters τ the same way (parallel filtering).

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

import math
import os
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import KrondynError, OptionError
from ..io.runs import Run, RunFileError, check_run, read_run, write_run
from .base import BaseParameters
from .filtering import Filtering, noise_correlation, prepare_run
from .regressor import Regressor, regressor

__all__ = ["Run", "DataError", "read_run", "write_run", "Identification", "Validation", "FrictionEstimate",
           "identify", "prediction_error", "observation", "link_lmi", "PRIOR_WEIGHT"]

#: Weight of the pull towards the prior in the consistent fit (relative to χ² units).
PRIOR_WEIGHT = 1e-6
#: The consistent fit counts the torque noise as at least this fraction of each joint's RMS torque.
NOISE_FLOOR = 1e-6

#: The largest |τ| in a run must lie in [TORQUE_MIN, TORQUE_MAX] (N m or N): outside, the log is in
#: the wrong units for any real arm, and inside every step of the fit stays far within double range.
TORQUE_MIN, TORQUE_MAX = 1e-12, 1e12
#: The largest |q|, |q̇|, |q̈| in a run (rad, m, and per s, s²).
STATE_MAX = 1e6

#: A run file is malformed or does not fit the robot (the one error class of :mod:`krondyn.io.runs`).
DataError = RunFileError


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
        σ_j, the torque noise level per joint of the log's own samples, estimated from the
        residuals; for a filtered run, the white noise on τ that the filters turn into the
        residuals' noise (s_j = σ_j √ρ(0), ``docs/identification.md``).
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
    ls_cov : ndarray, shape (count, count)
        Covariance of the least-squares estimate: (W_bᵀ Σ⁻¹ W_b)⁻¹ with Σ from the residuals for
        independent samples; for a filtered run the sandwich with the filtered noise's own
        correlation between samples (:class:`_NoiseModel`).
    relative_std : ndarray, shape (count,)
        ls_std / |ls| (inf where the estimate is 0): above ~0.1 a base parameter is poorly excited.
    residual_rms : ndarray, shape (n,)
        RMS of τ − Y_b θ̂_b per joint on the identification run (N m or N).
    run : Run
        The samples the fit used (after filtering and decimation).
    fitted : ndarray, shape (N, n)
        Y_b θ̂_b on *run*.
    filtering : Filtering or None
        What was done to the run (None: used as given).
    friction : tuple of FrictionEstimate
        One per joint with an actuator.
    validation : Validation or None
        The prediction on the ``validate`` run.
    regressor_noise : ndarray or None, shape (n,)
        For a run whose q̇, q̈ were estimated: the share of each joint's residual noise whose
        correlation is that of q's noise through q̈ (errors in variables) rather than τ's. Above
        ~0.5 the standard deviations are conservative and ``noise_std`` overstates τ's noise.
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
    ls_cov: np.ndarray | None = field(default=None, repr=False)
    relative_std: np.ndarray | None = None
    residual_rms: np.ndarray | None = None
    run: Run | None = field(default=None, repr=False)
    fitted: np.ndarray | None = field(default=None, repr=False)
    filtering: Filtering | None = None
    friction: tuple = ()
    validation: "Validation | None" = field(default=None, repr=False)
    regressor_noise: np.ndarray | None = None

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
        raise OptionError(f"estimate: expected 'ls' or 'consistent', got {estimate!r}")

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


@dataclass(frozen=True)
class Validation:
    """Torques predicted on a validation run.

    Attributes
    ----------
    source : str
    run : Run
        Its samples (filtered like the identification run where q̇ or q̈ was missing).
    predicted : dict
        Estimate (``"ls"``, ``"consistent"``) → predicted τ, shape (N, n).
    errors : dict
        Estimate → :func:`prediction_error`'s ``rms``, ``relative``, ``overall``.
    """
    source: str
    run: Run = field(repr=False)
    predicted: dict = field(repr=False)
    errors: dict


@dataclass(frozen=True)
class FrictionEstimate:
    """Joint-side friction of one joint with an actuator, from the base parameters B, Tc⁺, Tc⁻.

    τ_f = viscous q̇ + coulomb sign(q̇) + offset (q̇ ≠ 0), i.e. viscous = G² B,
    coulomb = |G| (Tc⁺ − Tc⁻)/2, offset = |G| (Tc⁺ + Tc⁻)/2; NaN where a term is not a base
    parameter of its own (regrouped or without effect). *identified* names those that are.
    """
    joint: int
    identified: tuple[str, ...]
    viscous: float
    viscous_std: float
    coulomb: float
    coulomb_std: float
    offset: float
    offset_std: float


def prediction_error(ident: Identification, run: Run, *, estimate: str = "ls") -> dict:
    """RMS torque prediction error on *run*.

    Returns
    -------
    dict
        ``rms`` (n,) in N m, ``relative`` (n,) = RMS error / RMS torque per joint,
        ``overall`` = ‖τ̂ − τ‖ / ‖τ‖ over all joints and samples, and ``predicted`` (N, n).
    """
    _check_run(ident.base.regressor, run)
    pred = observation(ident.base, run) @ ident._estimate(estimate)
    diff = pred - run.tau
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        rms = np.sqrt(np.mean(diff ** 2, axis=0))
        ref = np.sqrt(np.mean(run.tau ** 2, axis=0))
        rel = np.where(ref > 0, rms / ref, np.nan)
        top = max(float(np.max(np.abs(run.tau))), 1e-300)           # norms of scaled arrays: no overflow
        overall = float(np.linalg.norm(diff / top) / np.linalg.norm(run.tau / top))
    if not (np.all(np.isfinite(pred)) and np.all(np.isfinite(rms)) and math.isfinite(overall)):
        raise DataError(f"{run.source}: the predicted torques or their error overflow (or every torque is zero)")
    return {"rms": rms, "relative": rel, "overall": overall, "predicted": pred}


def _check_run(reg: Regressor, run: Run) -> None:
    check_run(run, reg.robot)
    missing = [b for b in ("qd", "qdd", "tau") if getattr(run, b) is None]
    if missing:
        raise DataError(f"{run.source}: no {', '.join(missing)} columns (filter it first: "
                        "krondyn.ident.filtering.prepare_run)")


def identify(model, data, *, validate=None, base: BaseParameters | None = None, weighted: bool = True,
             consistent: bool = True, constraint: str = "pd", prior: str = "generic",
             cutoff: float | None = None, decimate: int | None = None, columns=None) -> Identification:
    """Estimate the base parameters (and the friction terms, for joints with actuators) from a run.

    Parameters
    ----------
    model : Robot or Regressor
    data : Run or path-like
        The identification run: a run file (:func:`krondyn.io.runs.read_run`) or a :class:`Run`
        with t, q, tau and, where measured, qd and qdd. It must be of this robot (joint
        count, and the ``# robot:``/``# joints:`` lines where given).
    validate : Run or path-like, optional, keyword-only
        A second run to report the torque prediction on (:attr:`Identification.validation`).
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
    cutoff : float, optional, keyword-only
        Cut-off of the zero-phase low-pass in Hz (:mod:`krondyn.ident.filtering`). Runs without
        qd or qdd are always filtered (default cut-off: 5 × the trajectory's bandwidth); runs
        with both only when *cutoff* is given.
    decimate : int, optional, keyword-only
        Keep every k-th filtered sample (default ⌊f_s / (20 f_c)⌋).
    columns : mapping, optional, keyword-only
        Run-file column → run column or ``"-"``, for files with other column names.

    Returns
    -------
    Identification

    Examples
    --------
    >>> import krondyn, numpy as np
    >>> from krondyn.io.runs import run_for
    >>> robot = krondyn.load("planar2r")
    >>> t = np.linspace(0, 4, 400)
    >>> q = np.column_stack([np.sin(t), np.cos(2 * t)])
    >>> qd = np.column_stack([np.cos(t), -2 * np.sin(2 * t)])
    >>> qdd = np.column_stack([-np.sin(t), -4 * np.cos(2 * t)])
    >>> reg = krondyn.regressor(robot)
    >>> run = run_for(robot, t, q, qd, qdd, reg.tau(q, qd, qdd))
    >>> result = krondyn.identify(robot, run, consistent=False)
    >>> bool(np.allclose(result.ls, result.truth))
    True
    """
    if not isinstance(model, Regressor):
        from ..robot import require_robot
        reg = regressor(require_robot(model, "model"))
    else:
        reg = model
    if prior not in ("generic", "robot"):
        raise OptionError(f"prior: expected 'generic' or 'robot', got {prior!r}")
    if constraint not in ("pd", "density"):
        raise OptionError(f"constraint: expected 'pd' or 'density', got {constraint!r}")
    raw = _load(reg, data, columns)
    base = reg.base_parameters() if base is None else base
    if raw.samples * reg.n <= base.count:
        raise DataError(f"{raw.source}: {raw.samples} samples give {raw.samples * reg.n} equations for "
                        f"{base.count} base parameters")
    _check_values(raw)

    def regress(q, qd, qdd, signs):
        return _observe(base, q, qd, qdd, signs)

    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        run, filtering = prepare_run(raw, cutoff=cutoff, decimate=decimate, regressor=regress)
        n, r, N = reg.n, base.count, run.samples
        if N * n <= r:
            raise DataError(f"{run.source}: {N} samples give {N * n} equations for {r} base parameters")
        W = observation(base, run)                               # (N, n, r)
    tau = run.tau
    Wf = W.reshape(-1, r)
    if not (np.all(np.isfinite(Wf)) and np.all(np.isfinite(tau))):
        raise DataError(f"{run.source}: the regressor or the torques of the run overflow (values too large?)")
    scale = np.linalg.norm(Wf, axis=0)
    scale[scale == 0] = 1.0
    # the run must excite every base parameter: a rank-deficient regressor (all zeros, q
    # constant, a joint that never moves) has no least-squares solution
    sv_data = np.linalg.svd(Wf / scale, compute_uv=False)
    rank = int(np.sum(sv_data > 1e-10 * max(float(sv_data[0]), 1e-300))) if sv_data.size else 0
    if rank < r:
        raise DataError(f"{run.source}: the run excites only {rank} of the {r} base parameters (is q constant, "
                        "or does a joint not move?): use a richer excitation")
    # the noise of the kept samples: white noise on the log's torques, through the filter and the
    # decimation, has the autocorrelation ρ (krondyn.ident.filtering.noise_correlation); a run
    # used as given has independent samples (ρ = [1])
    rho = noise_correlation(filtering, N - 1) if filtering is not None else np.ones(1)
    rho_q = noise_correlation(filtering, N - 1, source="q") if filtering is not None and filtering.estimated else None
    noise = _NoiseModel(rho, N, n, rho_q)

    def solve(w):
        Q, R = np.linalg.qr((W * w[None, :, None]).reshape(-1, r) / scale)
        theta = np.linalg.solve(R, Q.T @ (tau * w[None, :]).reshape(-1)) / scale
        G = noise.gram(Q.reshape(N, n, r))                  # G_j = Q_jᵀ R_ρ Q_j
        return theta, R, G, Q.reshape(N, n, r), np.sum((tau - W @ theta) ** 2, axis=0)

    floor = 1e-12 * max(float(np.sqrt(np.mean(tau ** 2))), 1e-300)
    w = np.ones(n)
    theta_ls, Rw, G, Qj, rss = solve(w)                     # ordinary least squares
    var = noise.variances(Qj, G, rss, w, pooled=not weighted)   # s_j², the noise of the equations
    if weighted:
        # weighted by 1/s_j, s_j re-estimated from the weighted fit's residuals until it settles
        # (the ordinary fit lets the large joints' noise leak into the small joints' residuals)
        for _ in range(10):
            w = 1.0 / np.maximum(np.sqrt(var), floor)
            theta_ls, Rw, G, Qj, rss = solve(w)
            new = noise.variances(Qj, G, rss, w)
            settled = np.all(np.abs(np.sqrt(new) - np.sqrt(var)) <= 1e-3 * np.sqrt(var))
            var = new
            if settled:
                break
    if noise.c_q is not None:
        # the noise in the regressor (q's noise through q̈) has another correlation than τ's: its
        # share is reported; the covariance keeps τ's correlation, which for a given residual
        # variance puts the most noise at the low frequencies where the regressor lives (an
        # upper bound when q's noise is a part of it)
        noise.fit_shares(tau - W @ theta_ls)
    var = np.maximum(var, floor ** 2)                        # an exact fit: the floor, not zero
    sigma_eq = np.sqrt(var)
    sigma = sigma_eq / math.sqrt(rho[0])                      # on the log's own samples
    # covariance of θ̂ = R⁻¹ Qᵀ (w τ) / scale: R⁻¹ (Σ_j w_j² s_j² G_j) R⁻ᵀ / scale scaleᵀ (the sandwich)
    Bmat = np.tensordot(w ** 2 * var, G, axes=1)
    Bmat = 0.5 * (Bmat + Bmat.T)
    Rinv = np.linalg.inv(Rw)
    cov = (Rinv @ Bmat @ Rinv.T) / np.outer(scale, scale)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    sv = np.linalg.svd(Rw, compute_uv=False)
    condition = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    truth = _truth(base)
    cons_b = cons_std = None
    fit = {}
    if consistent:
        # ‖Lw (θ_b − θ̂)‖² = (θ_b − θ̂)ᵀ cov⁻¹ (θ_b − θ̂): LwᵀLw = scale Rᵀ B⁻¹ R scale
        try:
            Lw = np.linalg.solve(np.linalg.cholesky(Bmat), Rw) * scale[None, :]
        except np.linalg.LinAlgError:                        # B numerically singular: its square root
            ev, V = np.linalg.eigh(Bmat)
            ev = np.maximum(ev, 1e-300 + 1e-15 * max(float(ev.max()), 0.0))
            Lw = ((V / np.sqrt(ev)).T @ Rw) * scale[None, :]
        # near noise-free data (simulations) the χ² units are so large that the interior point's
        # Newton steps lose all precision: count the noise as at least 1e-6 of each joint's RMS torque
        rel = sigma_eq / np.maximum(np.sqrt(np.mean(tau ** 2, axis=0)), 1e-300)
        if rel.max() < NOISE_FLOOR:
            Lw = Lw * (rel.max() / NOISE_FLOOR)
        cons_std, fit = _consistent(reg, base, Lw, theta_ls, prior, constraint)
        cons_b = base.K @ cons_std
    fitted = W @ theta_ls
    residual_rms = np.sqrt(np.mean((tau - fitted) ** 2, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel_std = np.where(theta_ls != 0, std / np.abs(theta_ls), np.inf)
    friction = _friction(reg, base, theta_ls, cov)
    for a in (theta_ls, std, sigma, cons_b, cons_std, truth, cov, fitted, residual_rms, rel_std):
        if a is not None:
            a.flags.writeable = False                         # the result is frozen
    ident = Identification(base=base, ls=theta_ls, ls_std=std, noise_std=sigma, consistent=cons_b,
                           consistent_standard=cons_std, truth=truth, samples=N, condition=condition,
                           weighted=weighted, constraint=constraint, fit=fit, ls_cov=cov, relative_std=rel_std,
                           residual_rms=residual_rms, run=run, fitted=fitted, filtering=filtering,
                           friction=friction, regressor_noise=None if noise.c_q is None else noise.beta.copy())
    if validate is not None:
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):
            vraw = _load(reg, validate, columns)
            _check_values(vraw)
            vrun, _ = prepare_run(vraw,
                                  cutoff=filtering.cutoff if filtering is not None else cutoff, decimate=decimate,
                                  regressor=regress)
        ident = replace(ident, validation=_validation(ident, vrun))
    return ident


class _NoiseModel:
    r"""The noise of the fit's equations: per joint j, stationary with variance s_j² and the
    correlation c(L) = ρ(L k)/ρ(0) between samples L apart (:func:`noise_correlation`), the
    joints independent of each other.

    With Q_j the rows of joint j of the weighted, column-scaled regressor's Q (W̃ = Q R) and
    R_c the Toeplitz matrix of c, G_j = Q_jᵀ R_c Q_j (r × r) gives both

    * the covariance of θ̂ = R⁻¹Qᵀ(w τ): R⁻¹ (Σ_j w_j² s_j² G_j) R⁻ᵀ (scaled back), and
    * the expected residual sums: E‖w_j e_j‖² = u_j (N − 2 tr G_j) + Σ_i u_i tr(G_i Q_jᵀQ_j),
      u_i = w_i² s_i², whose n × n linear system gives unbiased s_j² from the residuals.

    For independent samples (c = [1]) G_j = Q_jᵀQ_j, Σ_j G_j = 1 and these are the usual
    (W_bᵀΣ⁻¹W_b)⁻¹ and the residual sums over N − (leverage of joint j) degrees of freedom.
    """

    def __init__(self, rho, N: int, n: int, rho_q=None):
        def trimmed(r):
            r = np.asarray(r, dtype=float)
            nz = np.flatnonzero(r)
            r = r[: nz[-1] + 1] if nz.size else r[:1]
            return r / r[0]
        self.c = trimmed(rho)
        self.c_q = None if rho_q is None else trimmed(rho_q)
        if self.c_q is not None:
            size = max(self.c.size, self.c_q.size)
            self.c = np.pad(self.c, (0, size - self.c.size))
            self.c_q = np.pad(self.c_q, (0, size - self.c_q.size))
        self.N, self.n = N, n
        self.beta = np.zeros(n)                                  # share of q's noise per joint

    def fit_shares(self, e) -> None:
        """β_j, the share of joint j's equation noise with the shape of q's noise (errors in
        variables), from the residuals' autocovariance: γ̂(L) ≈ a c_τ(L) + b c_q(L), a, b ≥ 0
        (non-negative least squares over the lags where either shape is above 1e-3), β = b/(a + b)."""
        if self.c_q is None:
            return
        from scipy.optimize import nnls
        N = e.shape[0]
        big = np.flatnonzero(np.maximum(np.abs(self.c), np.abs(self.c_q)) > 1e-3)
        L = int(min(big[-1] if big.size else 0, N // 4))
        if L < 2:
            return
        A = np.column_stack([self.c[:L + 1], self.c_q[:L + 1]])
        for j in range(self.n):
            x = e[:, j]
            gamma = np.array([x[:N - m] @ x[m:] / N for m in range(L + 1)])
            (a, b), _ = nnls(A, gamma)
            self.beta[j] = b / (a + b) if a + b > 0 else 0.0

    def kernel(self, j: int) -> np.ndarray:
        return np.concatenate([self.c[:0:-1], self.c])[:, None]

    def gram(self, Q) -> np.ndarray:
        """G_j for Q of shape (N, n, r): shape (n, r, r)."""
        if self.c.size == 1:
            return np.einsum("tjr,tjs->jrs", Q, Q)
        from scipy.signal import fftconvolve
        out = np.empty((self.n, Q.shape[2], Q.shape[2]))
        for j in range(self.n):
            RQ = fftconvolve(Q[:, j, :], self.kernel(j), mode="same", axes=0)
            G = Q[:, j, :].T @ RQ
            out[j] = 0.5 * (G + G.T)
        return out

    def variances(self, Q, G, rss, w, *, pooled: bool = False) -> np.ndarray:
        """s_j² from the residual sums of squares *rss* (n,) of the fit with weights *w* (n,)."""
        N, n = self.N, self.n
        M = np.einsum("tjr,tjs->jrs", Q, Q)                    # Q_jᵀ Q_j
        T = np.einsum("irs,jrs->ji", G, M)                     # T_ji = tr(G_i Q_jᵀQ_j)
        A = np.diag(N - 2.0 * np.einsum("jrr->j", G)) + T
        b = w ** 2 * rss
        naive = rss / max(N - Q.shape[2] / n, 1.0)
        if pooled:
            total = float(A.sum())
            s2 = float(b.sum()) / total if total > 0 else float(naive.mean())
            return np.full(n, s2) / w ** 2
        try:
            u = np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            u = np.full(n, -1.0)
        s2 = u / w ** 2
        bad = ~(np.isfinite(s2) & (s2 > 0))
        s2[bad] = naive[bad]                                   # too few samples for the exact count
        return s2


def observation(base: BaseParameters, run: Run) -> np.ndarray:
    """The base regressor over the samples of *run*, shape (N, n, count).

    For a run filtered in two stages (:func:`krondyn.ident.filtering.prepare_run` with a
    regressor) the filtered regressor it holds (``run.extra["W"]``); for a filtered run
    (``run.extra["coulomb"]``) the Coulomb columns |G| [q̇_i > 0], |G| [q̇_i < 0] are the
    filtered ones.
    """
    W = run.extra.get("W")
    if W is not None:
        return np.array(W)
    return _observe(base, run.q, run.qd, run.qdd, run.extra.get("coulomb"))


def _observe(base: BaseParameters, q, qd, qdd, signs) -> np.ndarray:
    W = base.Y(q, qd, qdd)
    if signs is not None:
        reg = base.regressor
        position = {idx: k for k, idx in enumerate(base.independent)}
        for i, G in enumerate(reg.gear_ratios):
            if G is None:
                continue
            for s, name in enumerate((f"Tcp{i + 1}", f"Tcn{i + 1}")):
                k = position.get(reg.names.index(name))
                if k is not None and np.count_nonzero(base.K[k]) == 1:
                    W[:, i, k] = abs(G) * signs[:, i, s]
    return W


def _load(reg: Regressor, data, columns) -> Run:
    if isinstance(data, Run):
        check_run(data, reg.robot)
        if data.tau is None:
            raise DataError(f"{data.source}: no tau columns")
        run = data
    elif isinstance(data, (str, os.PathLike)):
        run = read_run(data, reg.robot, require=("tau",), columns=columns)
    else:
        raise OptionError(f"data: expected a Run or the path of a run file, got {type(data).__name__}")
    return run


def _check_values(run: Run) -> None:
    """One-line errors for runs no fit can use: non-finite values, torques all zero or outside
    [TORQUE_MIN, TORQUE_MAX], positions, rates or accelerations beyond STATE_MAX."""
    for name in ("t", "q", "qd", "qdd", "tau"):
        a = getattr(run, name)
        if a is not None and not np.all(np.isfinite(a)):
            raise DataError(f"{run.source}: {name}: not every value is a finite number")
    for name, unit in (("q", "rad or m"), ("qd", "rad/s or m/s"), ("qdd", "rad/s² or m/s²")):
        a = getattr(run, name)
        if a is not None and a.size and float(np.max(np.abs(a))) > STATE_MAX:
            raise DataError(f"{run.source}: {name}: |{name}| up to {float(np.max(np.abs(a))):.3g} {unit}, "
                            f"beyond the {STATE_MAX:g} a fit accepts")
    top = float(np.max(np.abs(run.tau))) if run.tau.size else 0.0
    if top == 0.0:
        raise DataError(f"{run.source}: tau: every torque is zero: there is nothing to identify from")
    if not TORQUE_MIN <= top <= TORQUE_MAX:
        raise DataError(f"{run.source}: tau: the largest |tau| is {top:.3g}, outside [{TORQUE_MIN:g}, {TORQUE_MAX:g}] "
                        "(N m or N): the log is in other units or not torques")


def _validation(ident: "Identification", run: Run) -> "Validation":
    estimates = ("ls", "consistent") if ident.consistent is not None else ("ls",)
    predicted, errors = {}, {}
    for est in estimates:
        pe = prediction_error(ident, run, estimate=est)
        predicted[est] = pe.pop("predicted")
        errors[est] = pe
    for a in (*predicted.values(),):
        a.flags.writeable = False
    return Validation(source=run.source, run=run, predicted=predicted, errors=errors)


def _friction(reg: Regressor, base: BaseParameters, theta, cov) -> tuple["FrictionEstimate", ...]:
    """Joint-side friction of each joint with an actuator, where its B, Tc⁺, Tc⁻ are base parameters of their own."""
    out = []
    col = {}
    for k, idx in enumerate(base.independent):
        row = base.K[k]
        if np.count_nonzero(row) == 1:
            col[idx] = k
    for i, G in enumerate(reg.gear_ratios):
        if G is None:
            continue
        names = [f"B{i + 1}", f"Tcp{i + 1}", f"Tcn{i + 1}"]
        ks = [col.get(reg.names.index(nm)) for nm in names]
        identified = tuple(nm for nm, k in zip(names, ks) if k is not None)
        vals = {}
        # joint side: viscous G² B, Coulomb |G| (Tc⁺ − Tc⁻)/2, offset |G| (Tc⁺ + Tc⁻)/2
        for what, weights in (("viscous", {0: G * G}), ("coulomb", {1: abs(G) / 2, 2: -abs(G) / 2}),
                              ("offset", {1: abs(G) / 2, 2: abs(G) / 2})):
            if all(ks[j] is not None for j in weights):
                a = np.zeros(len(theta))
                for j, c in weights.items():
                    a[ks[j]] = c
                vals[what] = (float(a @ theta), float(math.sqrt(max(a @ cov @ a, 0.0))))
            else:
                vals[what] = (math.nan, math.nan)
        out.append(FrictionEstimate(joint=i + 1, identified=identified, viscous=vals["viscous"][0],
                                    viscous_std=vals["viscous"][1], coulomb=vals["coulomb"][0],
                                    coulomb_std=vals["coulomb"][1], offset=vals["offset"][0],
                                    offset_std=vals["offset"][1]))
    return tuple(out)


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
    from ..robot import split_name
    typical = {"m": 1.0, "h": 0.1, "Jm": 1e-4, "B": 1e-3, "Tcp": 0.1, "Tcn": 0.1, "Fs": 0.1}
    theta0 = np.zeros(reg.p)
    scale = np.empty(reg.p)
    for k, name in enumerate(reg.names):
        key, _, axes = split_name(name)
        if key == "IO":
            scale[k] = 0.01
            theta0[k] = 0.01 if axes in ("xx", "yy", "zz") else 0.0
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
            if not np.all(np.isfinite(S)):
                return math.inf, None, None
            try:
                L = np.linalg.cholesky(S)
                Sinv = np.linalg.inv(S) if derivatives else None
            except np.linalg.LinAlgError:
                return math.inf, None, None
            val -= 2 * np.sum(np.log(np.diag(L)))
            if derivatives:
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
    t, newton, stalled = 1.0, 0, False
    while True:
        for _ in range(200):                          # Newton on t f + barrier
            phi, gb, Hb = barrier(x)
            if gb is None:                              # x left the feasible set (round-off)
                stalled = True
                break
            r = A @ x - b
            gf = A.T @ r + Dw * (x - theta0)
            grad = t * gf + gb
            step = _newton_step(math.sqrt(t) * A, math.sqrt(t) * r, t * Dw, t * Dw * (x - theta0) + gb, Hb)
            if step is None or not np.all(np.isfinite(step)):
                stalled = True
                break
            dec = -grad @ step                          # Newton decrement²
            newton += 1
            if dec / 2 <= 1e-10:
                break
            # backtracking; the change of t f is exact (f quadratic), so that round-off in the
            # large value t f cannot hide the decrease
            As = A @ step
            gs, sHs = r @ As + (Dw * (x - theta0)) @ step, As @ As + Dw @ step ** 2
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
        if degree / t < 1e-7 or stalled:
            break
        t *= 10.0
    misfit = float(np.sum((A @ x - b) ** 2))
    violated = _violations(reg, blocks, bounds, x)
    problems = (["a line search stalled"] if stalled else []) + violated
    return x, {"success": not problems and math.isfinite(misfit),
               "message": f"interior point ({constraint}): gap bound {degree / t:.1e}"
                          + (f" (FAILED: {'; '.join(problems)})" if problems else ""),
               "newton_steps": newton, "misfit": misfit, "seconds": time.monotonic() - t_start}


def _newton_step(A, r, D, gd, Hb):
    """The Newton step s solving (AᵀA + diag(D) + Hb) s = −(Aᵀr + gd).

    First as the least-squares problem min ‖[A; R] s + [r; R⁻ᵀ gd]‖ with RᵀR = diag(D) + Hb (QR
    of the stacked factor): its condition number is the square root of the normal matrix's, so
    the step keeps its precision where forming AᵀA would lose it (t ≥ 1e7 on noise-free logs).
    Where round-off leaves diag(D) + Hb without a Cholesky factor (a barrier Hessian near the
    boundary), the diagonally scaled normal equations. None when neither gives a step."""
    M = Hb + np.diag(D)
    if not np.all(np.diag(M) > 0) or not np.all(np.isfinite(M)):
        return None
    d = 1.0 / np.sqrt(np.diag(M))                    # symmetric diagonal scaling, for round-off
    try:
        L = np.linalg.cholesky(M * np.outer(d, d))    # M = diag(1/d) L Lᵀ diag(1/d)
    except np.linalg.LinAlgError:
        H = A.T @ A + M
        h = 1.0 / np.sqrt(np.diag(H))
        try:
            return -h * np.linalg.solve(H * np.outer(h, h), h * (A.T @ r + gd))
        except np.linalg.LinAlgError:
            return None
    R = L.T / d[None, :]                              # RᵀR = M
    c = np.linalg.solve(L, d * gd)                    # R⁻ᵀ gd
    return -np.linalg.lstsq(np.vstack([A, R]), np.concatenate([r, c]), rcond=None)[0]


def _violations(reg: Regressor, blocks, bounds, x) -> list[str]:
    """The constraints the consistent estimate *x* does not satisfy (its own check of the result):
    each link's LMI positive definite, its mass positive and I_C positive semi-definite beyond
    round-off, the motor parameters of the right sign, everything finite."""
    from .regressor import inertial_from_standard

    if not np.all(np.isfinite(x)):
        return ["the estimate is not finite"]
    out = []
    for i, (idx, basis) in enumerate(blocks, start=1):
        if not _is_pd(np.tensordot(x[idx], basis, 1)):
            out.append(f"link {i}: the consistency matrix is not positive definite")
            continue
        try:
            m, _, IC = inertial_from_standard(x[idx[:10]])
        except (ValueError, ZeroDivisionError):
            out.append(f"link {i}: no positive mass")
            continue
        eig = np.linalg.eigvalsh(IC)
        if not m > 0 or eig[0] < -1e-9 * max(float(np.abs(eig).max()), 1e-300):
            out.append(f"link {i}: I_C has the negative eigenvalue {eig[0]:.3g}")
    for k, sign in bounds:
        if not sign * x[k] > 0:
            out.append(f"{reg.names[k]} has the wrong sign")
    return out


def _is_pd(S) -> bool:
    try:
        np.linalg.cholesky(S)
        return True
    except np.linalg.LinAlgError:
        return False
