r"""Joint rates and accelerations from measured positions: zero-phase low-pass filtering.

A real log holds t, q and τ; q̇ and q̈ must be estimated, and encoder quantisation and
torque noise must be kept out of the regression. :func:`prepare_run`

1. checks the sampling is uniform (rate f_s = 1 / median Δt);
2. chooses the cut-off f_c: ``cutoff`` if given, else 5 × the trajectory's bandwidth f_b —
   the run file's ``# bandwidth:`` line (``krondyn excite`` writes it), or else the
   frequency below which 99.9 % of the power of q − mean(q) lies (periodogram);
3. filters q (and q̇, q̈, τ where given) with a Butterworth low-pass of order 4 run forwards
   and backwards (``scipy.signal.sosfiltfilt``: zero phase, magnitude |H|², no delay);
4. differentiates the filtered signals by central differences where q̇ or q̈ is absent
   (q̇ = d(H q)/dt, q̈ = d(H q̇)/dt);
5. filters τ with the **same** filter (*parallel filtering*, Gautier 1997), and with it the
   regressor's Coulomb columns [q̇_i > 0], [q̇_i < 0] (computed at the full rate from q̇_f):
   they jump at every velocity reversal, so that filtering τ alone would bias the fit there.
   The other columns are smooth functions of band-limited signals, which the filter passes
   unchanged; the regression H τ = H(Y θ) then sees the same filter on both sides;
6. drops f_s / f_c samples at each end (the filter's edge transient) and keeps every k-th
   sample, k = ⌊f_s / (20 f_c)⌋ unless ``decimate`` is given (the filter has removed what
   would alias: the new Nyquist frequency is 10 f_c).

A run with q̇ and q̈ and no ``cutoff`` is used as it is.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..io.runs import Run, RunFileError

__all__ = ["Filtering", "prepare_run", "bandwidth_of", "ORDER", "CUTOFF_FACTOR"]

#: Order of the Butterworth filter (run twice by filtfilt).
ORDER = 4
#: Default cut-off as a multiple of the trajectory's bandwidth.
CUTOFF_FACTOR = 5.0
#: Default rate after decimation as a multiple of the cut-off.
RATE_FACTOR = 20.0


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

    def describe(self) -> str:
        """One sentence for reports."""
        est = " and ".join({"qd": "q̇", "qdd": "q̈"}[e] for e in self.estimated)
        src = {"cutoff": "given", "file": f"5 × the run's bandwidth {self.bandwidth:.4g} Hz",
               "spectrum": f"5 × the bandwidth {self.bandwidth:.4g} Hz estimated from q's spectrum"}[self.cutoff_from]
        return (f"zero-phase Butterworth low-pass (order {self.order}, filtfilt) at {self.cutoff:.4g} Hz ({src}) "
                f"on q and τ" + (f"; {est} by central differences of the filtered signals" if est else "")
                + f"; {self.trimmed} samples dropped at each end, every {self.decimation}. sample kept "
                f"({self.samples_in} → {self.samples_out} samples at {self.rate:.6g} Hz in)")


def bandwidth_of(t, q, *, fraction: float = 0.999) -> float:
    """The frequency in Hz below which *fraction* of the power of q − mean(q) lies (all joints).

    >>> t = np.arange(0, 10, 0.01)
    >>> q = np.sin(2 * np.pi * 0.5 * t)[:, None] + 0.2 * np.sin(2 * np.pi * 2.0 * t)[:, None]
    >>> round(bandwidth_of(t, q), 2)
    2.0
    """
    q = np.asarray(q, dtype=float)
    dt = float(np.median(np.diff(t)))
    x = q - q.mean(axis=0)
    power = np.sum(np.abs(np.fft.rfft(x, axis=0)) ** 2, axis=1)
    freq = np.fft.rfftfreq(x.shape[0], dt)
    total = power.sum()
    if total <= 0:
        return float(freq[1]) if freq.size > 1 else 1.0
    k = int(np.searchsorted(np.cumsum(power) / total, fraction))
    return float(freq[min(max(k, 1), freq.size - 1)])


def prepare_run(run: Run, *, cutoff: float | None = None, decimate: int | None = None,
                order: int = ORDER) -> tuple[Run, Filtering | None]:
    """Filter, differentiate and decimate *run* (module docstring); ``(run, None)`` if nothing is needed.

    Parameters
    ----------
    run : Run
        t, q, tau and optionally qd, qdd.
    cutoff : float, optional, keyword-only
        f_c in Hz (default: 5 × the bandwidth).
    decimate : int, optional, keyword-only
        Keep every k-th sample (default ⌊f_s / (20 f_c)⌋, at least 1).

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
    if np.max(np.abs(dt - step)) > 0.01 * step:
        k = int(np.argmax(np.abs(dt - step)))
        raise RunFileError(f"{run.source}: not uniformly sampled (Δt = {dt[k]:.6g} s after t = {run.t[k]:.6g} s, "
                           f"median {step:.6g} s): resample it to a fixed rate to filter it")
    fs = 1.0 / step
    if cutoff is not None:
        fc, source, bw = float(cutoff), "cutoff", None
    else:
        bw, source = (run.bandwidth, "file") if run.bandwidth else (bandwidth_of(run.t, run.q), "spectrum")
        fc = CUTOFF_FACTOR * bw
    if fc >= 0.5 * fs:
        raise RunFileError(f"{run.source}: the cut-off {fc:.4g} Hz is not below the Nyquist frequency "
                           f"{0.5 * fs:.4g} Hz (give --cutoff)")
    trim = int(math.ceil(fs / fc))
    k = int(decimate) if decimate is not None else max(1, int(fs // (RATE_FACTOR * fc)))
    N = run.samples
    if N - 2 * trim < 3 * max(k, 1) or N <= 3 * (2 * order + 1):
        raise RunFileError(f"{run.source}: {N} samples are too few to filter at {fc:.4g} Hz "
                           f"({trim} are dropped at each end)")
    sos = butter(order, fc, fs=fs, output="sos")

    def lp(x):
        return sosfiltfilt(sos, x, axis=0)

    q = lp(run.q)
    qd = lp(run.qd) if run.qd is not None else np.gradient(q, step, axis=0)
    qdd = lp(run.qdd) if run.qdd is not None else np.gradient(qd, step, axis=0)
    tau = lp(run.tau)
    coulomb = lp(np.stack([(qd > 0).astype(float), (qd < 0).astype(float)], axis=2))    # (N, n, 2)
    keep = slice(trim, N - trim, k)
    out = run.with_(t=run.t[keep], q=q[keep], qd=qd[keep], qdd=qdd[keep], tau=tau[keep],
                    extra={**run.extra, "coulomb": coulomb[keep]})
    info = Filtering(cutoff=fc, cutoff_from=source, bandwidth=bw, rate=fs, order=order, decimation=k,
                     trimmed=trim, estimated=missing, samples_in=N, samples_out=out.samples)
    return out, info
