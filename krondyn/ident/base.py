r"""Base parameters θ_b = K θ: the minimal set of parameter combinations that τ = Y θ depends on.

:func:`base_parameters` stacks Y over seeded random states, finds the rank by QR with column
pivoting and keeps, in a preference order, each column not in the span of the columns kept
before it; every other parameter regroups into them: θ_b = θ_indep + β θ_dep with
Y_dep = Y_indep β, so that τ = Y_b θ_b at every state (see ``docs/identification.md``).

>>> import krondyn
>>> base = krondyn.regressor(krondyn.load("planar2r")).base_parameters()
>>> base.count, base.expressions[0]
(6, 'h1x + m1 + m2')
"""
from __future__ import annotations

from dataclasses import dataclass, field
import numpy as np

from ..errors import KrondynError, OptionError

# ``Regressor`` in the annotations is krondyn.ident.regressor.Regressor, which imports this
# module (Regressor.base_parameters); this one reads only its attributes.

__all__ = ["BaseParameters", "base_parameters", "random_state_batch", "preference_order"]


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters θ_b = K θ: a minimal set that Y θ depends on.

    Attributes
    ----------
    regressor : Regressor
    independent : tuple of int
        Indices (into θ) of the standard parameters kept, in θ order; base parameter k is
        θ[independent[k]] plus the regrouped parameters.
    dependent : tuple of int
        Parameters regrouped into the kept ones (their columns are combinations of them).
    unidentifiable : tuple of int
        Parameters with no effect on τ at all (zero columns); part of *dependent*, with
        zero coefficients.
    K : ndarray, shape (count, p)
        θ_b = K θ; K[:, independent] = 1, K[:, dependent] = β.
    expressions : tuple of str
        Base parameter k as a linear combination of the standard parameters, e.g.
        ``"IO1yy + 3920.15*Jm1 + IO2xx + ..."``.
    rtol, samples, seed
        The settings used; ``gap`` = (smallest |R_ii| counted, largest not counted) of the
        pivoted QR, both relative to |R_00| (a clear gap means a clear rank).
    """
    regressor: Regressor
    independent: tuple[int, ...]
    dependent: tuple[int, ...]
    unidentifiable: tuple[int, ...]
    K: np.ndarray = field(repr=False)
    expressions: tuple[str, ...]
    rtol: float
    samples: int
    seed: int
    gap: tuple[float, float]

    @property
    def count(self) -> int:
        """Number of base parameters (the numerical rank of the stacked regressor)."""
        return len(self.independent)

    @property
    def names(self) -> tuple[str, ...]:
        """The name of the standard parameter each base parameter is built on."""
        return tuple(self.regressor.names[k] for k in self.independent)

    def theta(self, theta=None) -> np.ndarray:
        """θ_b = K θ (default θ: the robot file's values)."""
        th = self.regressor.theta_array if theta is None else np.asarray(theta, dtype=float)
        return self.K @ th

    def Y(self, q, qd, qdd) -> np.ndarray:
        """The base regressor Y[:, independent]: τ = Y_b θ_b. Shape (n, count) or (N, n, count)."""
        return self.regressor.Y(q, qd, qdd)[..., list(self.independent)]


def random_state_batch(n: int, count: int, seed: int):
    """Seeded random states: q in [−π, π], q̇ in [−2, 2], q̈ in [−3, 3], each shape (count, n)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (count, n)), rng.uniform(-2, 2, (count, n)), rng.uniform(-3, 3, (count, n))


def base_parameters(reg: Regressor, *, samples: int = 300, seed: int = 0, rtol: float = 1e-8) -> BaseParameters:
    """See :meth:`~krondyn.ident.regressor.Regressor.base_parameters`."""
    from scipy.linalg import qr

    if samples < 1:
        raise OptionError(f"samples: expected a positive number, got {samples}")
    if not 0 < rtol < 1:
        raise OptionError(f"rtol: expected a number in (0, 1), got {rtol}")
    W = reg.Y(*random_state_batch(reg.n, samples, seed)).reshape(-1, reg.p)
    norms = np.linalg.norm(W, axis=0)
    zero = norms <= 1e-10 * norms.max(initial=0.0)
    live = np.flatnonzero(~zero)
    Wn = W[:, live] / norms[live]
    # the rank, by QR with column pivoting of the unit-norm columns
    _, Rp, _ = qr(Wn, mode="economic", pivoting=True)
    diag = np.abs(np.diag(Rp))
    rank = int(np.sum(diag > rtol * diag[0])) if diag.size else 0
    gap = (float(diag[rank - 1] / diag[0]) if rank else 0.0,
           float(diag[rank] / diag[0]) if rank < diag.size else 0.0)
    # which parameters: scanning in the preference order, keep a column unless it lies in
    # the span of those kept before it
    column_of = {int(k): c for c, k in enumerate(live)}
    basis = np.zeros((Wn.shape[0], 0))
    keep = []
    for k in preference_order(reg):
        if k not in column_of:
            continue
        v = Wn[:, column_of[k]]
        for _ in range(2):                                  # Gram–Schmidt, twice for round-off
            v = v - basis @ (basis.T @ v)
        r = np.linalg.norm(v)
        if r > rtol:
            keep.append(k)
            basis = np.column_stack([basis, v / r])
    keep.sort()
    if len(keep) != rank:
        raise KrondynError(f"base parameters: the rank is not clear at rtol={rtol:g} (pivoted QR "
                           f"gives {rank}, the ordered selection {len(keep)}); try other samples or rtol")
    indep = np.array(keep, dtype=int)
    dep = np.array([k for k in range(reg.p) if k not in set(keep)], dtype=int)
    # Y_dep = Y_indep β, from the unit-norm columns (β_n) and scaled back
    K = np.zeros((rank, reg.p))
    K[np.arange(rank), indep] = 1.0
    live_dep = np.array([k for k in dep if not zero[k]], dtype=int)
    if live_dep.size:
        Wi = W[:, indep] / norms[indep]
        Wd = W[:, live_dep] / norms[live_dep]
        beta_n, *_ = np.linalg.lstsq(Wi, Wd, rcond=None)
        beta_n[np.abs(beta_n) < 1e-10] = 0.0
        beta = beta_n / norms[indep][:, None] * norms[live_dep][None, :]
        K[:, live_dep] = _snap(beta)
    exprs = tuple(_expression(K[k], indep[k], reg.names) for k in range(rank))
    K.flags.writeable = False
    return BaseParameters(regressor=reg, independent=tuple(int(k) for k in indep),
                          dependent=tuple(int(k) for k in dep),
                          unidentifiable=tuple(int(k) for k in np.flatnonzero(zero)),
                          K=K, expressions=exprs, rtol=rtol, samples=samples, seed=seed, gap=gap)


def preference_order(reg: Regressor) -> list[int]:
    """The order in which columns are offered to the base set: links 1..n, and within a link
    the inertia entries (xx yy zz xy xz yz), the first moments (x y z), the mass, then the
    motor parameters (Jm B Tc⁺ Tc⁻, the sigmoid's Fs). Earlier parameters absorb later ones they are combined
    with, as in the classical regrouping (e.g. ZZ1R = ZZ1 + Ia1 + …)."""
    rank = {"IO": 0, "h": 1, "m": 2, "Jm": 3, "B": 3, "Tcp": 3, "Tcn": 3, "Fs": 3}
    order = []
    for i in range(len(reg.robot.links)):               # every link (a mimic joint's too)
        idx = [k for k in range(reg.p) if reg.link_of[k] == i]
        order += sorted(idx, key=lambda k: (rank[_kind(reg.names[k])], k))
    return order


def _kind(name: str) -> str:
    from ..robot import split_name
    return split_name(name)[0]


def _snap(beta: np.ndarray) -> np.ndarray:
    """Coefficients within 1e-10 (relative) of an integer become that integer."""
    r = np.round(beta)
    near = (r != 0) & (np.abs(beta - r) <= 1e-10 * np.maximum(1.0, np.abs(beta)))
    return np.where(near, r, beta)


def _coefficient(x: float, tol: float) -> str:
    """The shortest decimal (at most 12 significant digits) within *tol* of *x*: the
    least-squares coefficients carry round-off of about 1e-15 of their row's largest entry,
    which must not show (``0.00041209``, not ``0.000412090000001``), while every digit the
    coefficient really has does (a gear ratio squared, ``3920.14984321``).

    >>> _coefficient(0.000412090000001, 1e-12), _coefficient(3920.14984321, 3.9e-9)
    ('0.00041209', '3920.14984321')
    """
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    for digits in range(1, 13):
        text = f"{x:.{digits}g}"
        if abs(float(text) - x) <= tol:
            return text
    return f"{x:.12g}"


def _expression(row: np.ndarray, lead: int, names) -> str:
    """``"IO1yy + 3920.15*Jm1 - 0.5*m2"``: the leading parameter first, the rest in θ order."""
    text = names[lead]
    for k in np.flatnonzero(row):
        if k == lead:
            continue
        c = float(row[k])
        sign = "-" if c < 0 else "+"
        mag = _coefficient(abs(c), 1e-12 * float(np.abs(row).max()))
        text += f" {sign} {names[k]}" if mag == "1" else f" {sign} {mag}*{names[k]}"
    return text
