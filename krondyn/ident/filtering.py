r"""Joint rates and accelerations from measured positions: zero-phase low-pass filtering.

A real log holds t, q and τ; q̇ and q̈ must be estimated, and encoder quantisation and
torque noise must be kept out of the regression. :func:`prepare_run`

1. checks the sampling is uniform (rate f_s = 1 / median Δt);
2. chooses the cut-off f_c: ``cutoff`` if given, else 5 × the trajectory's bandwidth f_b —
   the run file's ``# bandwidth:`` line (``krondyn excite`` writes it), or else the
   frequency below which 99.9 % of the power of q lies, in the spectrum of q less its
   end-matched quadratic (:func:`bandwidth_of`: a record that starts and ends in motion is not
   read as broad-band), and says why the cut-off may be wrong (:attr:`Filtering.doubts`);
3. filters q (and q̇, q̈ where given) with a Butterworth low-pass of order 4 run forwards
   and backwards (``scipy.signal.sosfiltfilt``: zero phase, magnitude |H|², no delay);
4. differentiates the filtered signals by central differences where q̇ or q̈ is absent
   (q̇ = d(H q)/dt, q̈ = d(H q̇)/dt);
5. *parallel filtering* (Gautier 1997), in two stages when given the ``regressor``: τ and the
   Coulomb indicators [q̇_i > 0], [q̇_i < 0] through an anti-alias low-pass at 0.4 × the kept
   rate, every k-th sample kept (k = ⌊f_s / (20 f_c)⌋ unless ``decimate`` is given), the
   regressor evaluated there, then τ and every regressor column through the same low-pass at
   f_c: the regression H τ = H(Y θ) sees exactly the same filter on both sides, also where the
   nonlinear dynamics put torque above f_c and at the edges (without a regressor: τ and the
   Coulomb columns through the first filter, as before);
6. drops 5 periods of the cut-off at each end (the filters' edge transients).

:func:`noise_correlation` gives the correlation that white noise on τ (or on q, through q̈)
has between the kept samples, from which :mod:`krondyn.ident.identify` computes honest
standard deviations.

A run with q̇ and q̈ and no ``cutoff`` is used as it is.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..io.runs import Run, RunFileError

__all__ = ["Filtering", "BandwidthEstimate", "prepare_run", "bandwidth_of", "bandwidth_estimate",
           "noise_correlation", "ORDER", "CUTOFF_FACTOR"]

#: Order of the Butterworth filter (run twice by filtfilt).
ORDER = 4
#: Default cut-off as a multiple of the trajectory's bandwidth.
CUTOFF_FACTOR = 5.0
#: Default rate after decimation as a multiple of the cut-off.
RATE_FACTOR = 20.0
#: The anti-alias stage of two-stage filtering cuts at this fraction of the kept rate.
ALIAS_FRACTION = 0.4
#: The kept rate must be at least this multiple of the cut-off.
MIN_RATE_FACTOR = 5.0
#: Periods of the cut-off dropped at each end (the filters' edge transients).
TRIM_PERIODS = 5.0
#: A spectrum-based bandwidth is doubtful when the record holds fewer periods of it than this.
MIN_CYCLES = 3.0
#: ... or when the end-matched and the Hann-windowed estimates differ by more than this factor.
WINDOW_AGREEMENT = 2.0
#: A cut-off is doubtful when more than this fraction of q's power lies above it.
MAX_ABOVE_CUTOFF = 1e-4


@dataclass(frozen=True)
class Filtering:
    """What :func:`prepare_run` did.

    Attributes
    ----------
    cutoff : float
        f_c in Hz.
    cutoff_from : str
        ``"cutoff"`` (given), ``"file"`` (5 × the run's bandwidth line) or ``"spectrum"``.
    bandwidth : float or None
        f_b in Hz, where it was used.
    rate : float
        f_s of the input in Hz.
    order : int
    decimation : int
        Every k-th sample kept.
    trimmed : int
        Samples dropped at each end.
    estimated : tuple of str
        ``"qd"``, ``"qdd"``: the quantities estimated by differentiation.
    samples_in, samples_out : int
    doubts : tuple of str
        Why the cut-off may be wrong (one sentence each; empty when nothing is doubtful): a
        record too short to resolve the bandwidth, two leakage defences that disagree, or much
        of q's power above the cut-off (``docs/identification.md``).
    """
    cutoff: float
    cutoff_from: str
    bandwidth: float | None
    rate: float
    order: int
    decimation: int
    trimmed: int
    estimated: tuple[str, ...]
    samples_in: int
    samples_out: int
    doubts: tuple[str, ...] = ()
    stages: int = 1

    def describe(self) -> str:
        """One sentence for reports."""
        est = " and ".join({"qd": "q̇", "qdd": "q̈"}[e] for e in self.estimated)
        if self.cutoff_from == "cutoff" or self.bandwidth is None:
            src = "given"
        elif self.cutoff_from == "file":
            src = f"5 × the run's bandwidth {self.bandwidth:.4g} Hz"
        else:
            src = f"5 × the bandwidth {self.bandwidth:.4g} Hz estimated from q's spectrum"
        where = ("on q, then on τ and on every column of the regressor at the kept samples (after an "
                 "anti-alias low-pass of τ: two-stage parallel filtering)") if self.stages == 2 else "on q and τ"
        return (f"zero-phase Butterworth low-pass (order {self.order}, filtfilt) at {self.cutoff:.4g} Hz ({src}) "
                f"{where}" + (f"; {est} by central differences of the filtered signals" if est else "")
                + f"; {self.trimmed} samples dropped at each end, every {self.decimation}. sample kept "
                f"({self.samples_in} → {self.samples_out} samples at {self.rate:.6g} Hz in)"
                + "".join(f"; DOUBTFUL: {d}" for d in self.doubts))

    @property
    def doubtful(self) -> bool:
        """Whether there is a reason to doubt the cut-off (:attr:`doubts`)."""
        return bool(self.doubts)


def _end_matched(t, q) -> np.ndarray:
    r"""q less the quadratic that removes the jump of its periodic extension in q and q̇.

    With s = (t − t₀)/T, the quadratic α s + β s² with β = T (q̇(T) − q̇(0))/2 and
    α = q(T) − q(0) − β has the same end-to-end differences of value and slope as q, so that
    q − α s − β s² continues periodically with a continuous value and slope: its spectrum
    falls like f⁻³ (power f⁻⁶) instead of the f⁻¹ of a jump. The end values and slopes are
    those of a quadratic fitted by least squares to the first and last 2 % of the samples
    (at least 5), which averages out encoder noise. For a periodic record the quadratic is
    about zero and the spectrum is unchanged. The mean is removed as well.
    """
    N = q.shape[0]
    m = min(N, max(5, N // 50))
    T = float(t[-1] - t[0])
    ends = []
    for idx, at in ((slice(0, m), t[0]), (slice(N - m, N), t[-1])):
        tt = (t[idx] - at) / T
        A = np.column_stack([np.ones_like(tt), tt, tt * tt])
        c = np.linalg.lstsq(A, q[idx], rcond=None)[0]
        ends.append((c[0], c[1]))                            # value, slope d/ds
    (q0, v0), (q1, v1) = ends
    beta = (v1 - v0) / 2
    alpha = (q1 - q0) - beta
    s = ((t - t[0]) / T)[:, None]
    x = q - alpha * s - beta * s * s
    return x - x.mean(axis=0)


def _fraction_point(power, freq, fraction) -> float:
    total = float(power.sum())
    if not total > 0:
        return float(freq[1]) if freq.size > 1 else 1.0
    k = int(np.searchsorted(np.cumsum(power) / total, fraction))
    return float(freq[min(max(k, 1), freq.size - 1)])


def _spectrum(x, dt):
    """Power summed over the joints, and the frequencies (Hz)."""
    return np.sum(np.abs(np.fft.rfft(x, axis=0)) ** 2, axis=1), np.fft.rfftfreq(x.shape[0], dt)


def bandwidth_of(t, q, *, fraction: float = 0.999) -> float:
    """The frequency in Hz below which *fraction* of the power of q lies (all joints), robust to leakage.

    The spectrum is that of q less the end-matched quadratic (:func:`_end_matched`): a record that
    starts and ends in motion, at other positions, with an offset, is not read as broad-band
    (its jump at the wrap-around would otherwise spread power over every frequency).

    >>> t = np.arange(0, 10, 0.01)
    >>> q = np.sin(2 * np.pi * 0.5 * t)[:, None] + 0.2 * np.sin(2 * np.pi * 2.0 * t)[:, None]
    >>> round(bandwidth_of(t, q), 2)
    2.0
    >>> t = np.arange(0, 9.3, 0.001)                  # not periodic, starts and ends in motion
    >>> q = 1.5 + np.sin(2 * np.pi * 0.8 * t + 0.4)[:, None]
    >>> round(bandwidth_of(t, q), 2)                  # the plain periodogram's: 3.0 Hz
    0.86
    """
    return bandwidth_estimate(t, q, fraction=fraction).bandwidth


@dataclass(frozen=True)
class BandwidthEstimate:
    """:func:`bandwidth_estimate`'s result.

    Attributes
    ----------
    bandwidth : float
        f_b in Hz, from the end-matched spectrum.
    windowed : float
        The same fraction point of the linearly detrended, Hann-windowed spectrum (Hz): a second
        estimate by another leakage defence, which should agree within a factor of two.
    cycles : float
        f_b × the record's duration.
    """
    bandwidth: float
    windowed: float
    cycles: float
    power: np.ndarray = field(repr=False, compare=False)
    freq: np.ndarray = field(repr=False, compare=False)

    def above(self, f: float) -> float:
        """The fraction of q's power (end-matched spectrum) above *f* Hz."""
        total = float(self.power.sum())
        return float(self.power[self.freq > f].sum() / total) if total > 0 else 0.0


def bandwidth_estimate(t, q, *, fraction: float = 0.999) -> BandwidthEstimate:
    """f_b of :func:`bandwidth_of`, with what is needed to judge it (:class:`BandwidthEstimate`)."""
    from scipy.signal import detrend

    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    dt = float(np.median(np.diff(t)))
    with np.errstate(over="ignore", invalid="ignore"):
        power, freq = _spectrum(_end_matched(t, q), dt)
        hann = detrend(q, axis=0) * np.hanning(q.shape[0])[:, None]
        p_w, f_w = _spectrum(hann, dt)
    if not (np.all(np.isfinite(power)) and np.all(np.isfinite(p_w))):
        raise RunFileError("q: the positions are too large to take their spectrum")
    bw = _fraction_point(power, freq, fraction)
    return BandwidthEstimate(bandwidth=bw, windowed=_fraction_point(p_w, f_w, fraction),
                             cycles=bw * float(t[-1] - t[0]), power=power, freq=freq)


def _doubts(est: BandwidthEstimate | None, fc: float, source: str) -> tuple[str, ...]:
    """Reasons to doubt the cut-off *fc*: each one sentence (empty: none)."""
    out = []
    if est is not None and source == "spectrum":
        if est.cycles < MIN_CYCLES:
            out.append(f"the record holds only {est.cycles:.3g} periods of the estimated bandwidth "
                       f"{est.bandwidth:.4g} Hz (fewer than {MIN_CYCLES:g}): the spectrum cannot resolve it")
        lo, hi = sorted((est.bandwidth, est.windowed))
        if hi > WINDOW_AGREEMENT * max(lo, 1e-300):
            out.append(f"two leakage defences disagree on the bandwidth (end-matched {est.bandwidth:.4g} Hz, "
                       f"Hann window {est.windowed:.4g} Hz): q's spectrum has no clear edge")
    if est is not None:
        frac = est.above(fc)
        if frac > MAX_ABOVE_CUTOFF:
            out.append(f"{100 * frac:.2g} % of q's power lies above the cut-off {fc:.4g} Hz: motion or noise "
                       "beyond it is removed (give --cutoff if the trajectory is faster)")
    return tuple(out)


def prepare_run(run: Run, *, cutoff: float | None = None, decimate: int | None = None,
                order: int = ORDER, regressor=None) -> tuple[Run, Filtering | None]:
    """Filter, differentiate and decimate *run* (module docstring); ``(run, None)`` if nothing is needed.

    Parameters
    ----------
    run : Run
        t, q, tau and optionally qd, qdd.
    cutoff : float, optional, keyword-only
        f_c in Hz (default: 5 × the bandwidth).
    decimate : int, optional, keyword-only
        Keep every k-th sample (default ⌊f_s / (20 f_c)⌋, at least 1).
    regressor : callable, optional, keyword-only
        ``regressor(q, qd, qdd, coulomb)`` → the regressor, shape (N, n, r), at decimated samples
        (``coulomb``: the anti-alias-filtered Coulomb indicators, (N, n, 2)). Given, its columns
        are filtered by the same second stage as τ and returned as ``run.extra["W"]``.

    Returns
    -------
    Run, Filtering or None
    """
    from scipy.signal import butter, sosfiltfilt

    missing = tuple(b for b in ("qd", "qdd") if getattr(run, b) is None)
    if not missing and cutoff is None:
        return run, None
    if run.tau is None:
        raise RunFileError(f"{run.source}: no tau columns")
    if cutoff is not None and not (math.isfinite(cutoff) and cutoff > 0):
        raise RunFileError(f"cutoff: expected a positive frequency in Hz, got {cutoff!r}")
    if decimate is not None and (int(decimate) != decimate or decimate < 1):
        raise RunFileError(f"decimate: expected a positive whole number, got {decimate!r}")
    dt = np.diff(run.t)
    step = float(np.median(dt))
    if not (math.isfinite(step) and step > 0) or np.max(np.abs(dt - step)) > 0.01 * step:
        k = int(np.argmax(np.abs(dt - step)))
        raise RunFileError(f"{run.source}: not uniformly sampled (Δt = {dt[k]:.6g} s after t = {run.t[k]:.6g} s, "
                           f"median {step:.6g} s): resample it to a fixed rate to filter it")
    fs = 1.0 / step
    if not math.isfinite(fs):
        raise RunFileError(f"{run.source}: the sampling interval {step:.3g} s is too small")
    estimate = bandwidth_estimate(run.t, run.q)
    if cutoff is not None:
        fc, source, bw = float(cutoff), "cutoff", None
    else:
        bw, source = (run.bandwidth, "file") if run.bandwidth else (estimate.bandwidth, "spectrum")
        fc = CUTOFF_FACTOR * bw
    if fc >= 0.5 * fs:
        raise RunFileError(f"{run.source}: the cut-off {fc:.4g} Hz is not below the Nyquist frequency "
                           f"{0.5 * fs:.4g} Hz (give --cutoff)")
    k = int(decimate) if decimate is not None else max(1, int(fs // (RATE_FACTOR * fc)))
    if k > 1 and fs / k < MIN_RATE_FACTOR * fc:
        raise RunFileError(f"decimate: keeping every {k}. sample leaves {fs / k:.4g} Hz, below {MIN_RATE_FACTOR:g} × "
                           f"the cut-off {fc:.4g} Hz")
    trim = int(math.ceil(TRIM_PERIODS * fs / fc))
    N = run.samples
    if N - 2 * trim < 3 * max(k, 1) * 8 or N <= 3 * (2 * order + 1):
        raise RunFileError(f"{run.source}: {N} samples are too few to filter at {fc:.4g} Hz "
                           f"({trim} are dropped at each end)")
    sos = butter(order, fc, fs=fs, output="sos")

    def lp(x):
        return sosfiltfilt(sos, x, axis=0)

    with np.errstate(over="ignore", invalid="ignore"):
        q = lp(run.q)
        qd = lp(run.qd) if run.qd is not None else np.gradient(q, step, axis=0)
        qdd = lp(run.qdd) if run.qdd is not None else np.gradient(qd, step, axis=0)
        signs = np.stack([(qd > 0).astype(float), (qd < 0).astype(float)], axis=2)     # (N, n, 2)
        if regressor is None:
            # one stage: τ and the Coulomb columns through the same filter as q
            tau, coulomb = lp(run.tau), lp(signs)
            keep = slice(trim, N - trim, k)
            out = run.with_(t=run.t[keep], q=q[keep], qd=qd[keep], qdd=qdd[keep], tau=tau[keep],
                            extra={**run.extra, "coulomb": coulomb[keep]})
            second = None
        else:
            # two stages: an anti-alias low-pass at 0.4 × the kept rate on τ and the Coulomb
            # indicators, every k-th sample kept, then the same low-pass at f_c on τ and on every
            # column of the regressor: both sides of τ = W θ see exactly the same filter
            if k > 1:
                aa = butter(order, ALIAS_FRACTION * fs / k, fs=fs, output="sos")
                tau_d = sosfiltfilt(aa, run.tau, axis=0)[::k]
                coul_d = sosfiltfilt(aa, signs, axis=0)[::k]
            else:
                tau_d, coul_d = run.tau, signs
            second = butter(order, fc, fs=fs / k, output="sos")
            sl = slice(None, None, k)
            W = regressor(q[sl], qd[sl], qdd[sl], coul_d)
            if not np.all(np.isfinite(W)):
                raise RunFileError(f"{run.source}: the regressor of the run overflows (values too large?)")
            Wf = sosfiltfilt(second, W, axis=0)
            tau_f = sosfiltfilt(second, tau_d, axis=0)
            tk = int(math.ceil(trim / k))
            keep = slice(tk, tau_f.shape[0] - tk)
            out = run.with_(t=run.t[sl][keep], q=q[sl][keep], qd=qd[sl][keep], qdd=qdd[sl][keep],
                            tau=tau_f[keep], extra={**run.extra, "coulomb": coul_d[keep], "W": Wf[keep]})
    info = Filtering(cutoff=fc, cutoff_from=source, bandwidth=bw, rate=fs, order=order, decimation=k,
                     trimmed=trim, estimated=missing, samples_in=N, samples_out=out.samples,
                     doubts=_doubts(estimate, fc, source), stages=1 if second is None else 2)
    return out, info


def noise_correlation(info: Filtering, lags: int, *, source: str = "tau") -> np.ndarray:
    r"""Autocovariance of white unit-variance noise after the filters and the decimation of *info*.

    ``source="tau"``: noise on τ. filtfilt applies H forwards and backwards, so white noise of
    variance 1 leaves with the power spectrum |H(e^{iω})|⁴ and the autocovariance
    ρ(m) = (1/2π) ∫ |H|⁴ e^{iωm} dω (m in input samples); the kept samples are k apart, so
    the equations of the fit see ρ(0), ρ(k), ρ(2k), … — for two-stage filtering, the anti-alias
    stage's ρ at those lags, then through the second stage's |H|⁴ at the kept rate. ρ(0) < 1 is
    the fraction of the noise power the filters pass, and ρ(L) ≠ 0 says the kept samples are
    not independent.

    ``source="q"``: noise on q, as it reaches q̈ (filtered by H, differentiated twice by central
    differences: |H|⁴ sin⁴ω / Δt⁴) and then the second stage — the shape of the equation error
    that the noise in the regressor (errors in variables) causes through M(q) q̈.

    Parameters
    ----------
    info : Filtering
    lags : int
        The most lags L wanted (at most the kept samples − 1).
    source : {"tau", "q"}, keyword-only

    Returns
    -------
    ndarray, shape (L + 1,)
        ρ(0), ρ(1), …, ρ(L) at the kept samples, cut where |ρ| stays below 1e-9 ρ(0) (the rest is zero).
    """
    from scipy.signal import butter

    k = info.decimation
    H1 = butter(info.order, info.cutoff, fs=info.rate, output="sos")
    if source == "q":
        span = 64 * info.rate / info.cutoff + 16
        first = _autocov(H1, span, weight=lambda w: np.sin(w) ** 4 * info.rate ** 4)[::k]
    elif source == "tau":
        if info.stages != 2:
            first = _autocov(H1, min(64 * info.rate / info.cutoff + 16, 2 * (lags + 1) * k + 16))[::k]
        elif k > 1:
            fs_k = info.rate / k
            first = _autocov(butter(info.order, ALIAS_FRACTION * fs_k, fs=info.rate, output="sos"),
                             64 * k / ALIAS_FRACTION + 16)[::k]
        else:
            first = np.ones(1)
    else:
        raise ValueError(f"source: expected 'tau' or 'q', got {source!r}")
    if info.stages == 2:
        # the decimated noise (autocovariance `first`) through the second stage at the kept rate
        fs_k = info.rate / k
        span = first.size + 64 * fs_k / info.cutoff + 16
        P = min(1 << max(int(math.ceil(math.log2(2 * span))), 4), 1 << 24)
        seq = np.zeros(P)
        m = min(first.size, P // 2)
        seq[:m] = first[:m]
        seq[P - m + 1:] = first[1:m][::-1]
        S = np.fft.rfft(seq).real                               # its spectrum on the grid
        H = _response(butter(info.order, info.cutoff, fs=fs_k, output="sos"), P)
        first = np.fft.irfft(S * np.abs(H) ** 4, n=P)[: P // 2 + 1]
    out = first[: min(lags, first.size - 1) + 1].copy()
    small = np.abs(out) < 1e-9 * out[0]
    if small.any() and (~small).any():
        out[np.flatnonzero(~small)[-1] + 1:] = 0.0
    return out


def _response(sos, P):
    """H(e^{iω}) at ω = 0, 2π/P, …, π (P // 2 + 1 points)."""
    from scipy.signal import sosfreqz
    return sosfreqz(sos, worN=np.linspace(0.0, math.pi, P // 2 + 1))[1]


def _autocov(sos, span, weight=None):
    """ρ(m), m = 0 … P/2, of white unit noise through filtfilt with *sos* (and a further power
    response *weight*(ω)): the inverse transform of |H|⁴ on a grid of P ≥ 2 *span* points (the
    correlation dies out well within *span*)."""
    P = min(1 << max(int(math.ceil(math.log2(2 * span))), 4), 1 << 24)
    power = np.abs(_response(sos, P)) ** 4
    if weight is not None:
        power = power * weight(np.linspace(0.0, math.pi, P // 2 + 1))
    return np.fft.irfft(power, n=P)[: P // 2 + 1]
