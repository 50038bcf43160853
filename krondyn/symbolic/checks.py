r"""Checks of the model's structural properties (paper eqs 28, 40, 52–55).

Checks that could fail if the derivation were wrong:

* M positive definite (eq. 28), for the file's values;
* M symmetric *before* mirroring: the sum of eq. (28), both triangles as computed;
* U = Ṁ (eq. 40), against central finite differences of M along q̇;
* (in ``krondyn check``) agreement with Pinocchio, when it is installed.

Checks that are true by construction (identities of the formulas; they test the
arithmetic, not the model):

* M symmetric — the upper triangle is mirrored;
* Ṁ − 2C skew (eq. 55) — with Ṁ := U and C = ½(U + V − Vᵀ), Ṁ − 2C = Vᵀ − V;
* (52) equals the Christoffel C, and C q̇ is the same for (52), Christoffel and
  C' = U − Vᵀ/2 (eq. 46) — the same ∂M/∂q with indices relabelled.

The identities are also checked symbolically (by expansion) where that is
affordable: n ≤ 4 and exact coefficients; otherwise :func:`symbolic_skip_reason`
says why not.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import symengine as se

from .model import Model

__all__ = ["CheckReport", "check_model", "symbolic_checks", "symbolic_skip_reason"]

#: entries of M or C whose expansion would exceed this many terms skip the symbolic checks
_MAX_CHECK_TERMS = 20_000


@dataclass(frozen=True)
class CheckReport:
    """Results of :func:`check_model`; worst values over the sampled states."""
    states: int
    symmetric_error: float          # max |M − Mᵀ| / max |M|
    min_eigenvalue: float           # smallest eigenvalue of M seen
    skew_error: float               # max |S + Sᵀ| / max |Ṁ|, S = Ṁ − 2C
    Cqd_error: float                # max relative spread of C q̇ over the three C's
    C_vs_christoffel: float         # max |C − C_christoffel| / max |C|
    factor_skew_error: float        # the same measure for C' (not skew in general)
    symbolic: dict                  # name → True/False/None (None: not attempted)
    nonfinite_states: int = 0       # states at which M, C or Mdot had a NaN or infinite entry
    raw_symmetric_error: float = 0.0   # max |M_raw − M_rawᵀ| / max |M|, eq. (28) before mirroring
    Mdot_fd_error: float = 0.0      # max |U − D(h)| / (max |U| + the quotient's own error / FD_TOL), D(h) = (M(q + h q̇) − M(q − h q̇)) / 2h
    symbolic_skipped: str | None = None   # why the symbolic identities were not checked

    @property
    def ok(self) -> bool:
        """Every check passed; a NaN or infinity anywhere fails (never "inf (ok)")."""
        tol = 1e-9
        sym_ok = all(v is not False for v in self.symbolic.values())
        values = (self.symmetric_error, self.min_eigenvalue, self.skew_error, self.Cqd_error,
                  self.C_vs_christoffel, self.raw_symmetric_error, self.Mdot_fd_error)
        return (self.nonfinite_states == 0 and all(np.isfinite(v) for v in values)
                and self.symmetric_error <= tol and self.min_eigenvalue > 0 and self.skew_error <= tol
                and self.Cqd_error <= tol and self.C_vs_christoffel <= tol and sym_ok
                and self.raw_symmetric_error <= tol and self.Mdot_fd_error <= FD_TOL)

    def lines(self, extra=()) -> list[str]:
        """The report as text: the checks that could fail first (*extra*: more such
        lines, e.g. agreement with Pinocchio), then the identities true by construction."""
        tol = 1e-9
        finite = self.nonfinite_states == 0

        def flag(b):
            return "ok" if b and finite else "FAILED"
        out = [
            f"{self.states} seeded random states; M, C, Mdot finite at {self.states - self.nonfinite_states} "
            f"({'ok' if finite else 'FAILED: overflow (huge parameter values?)'})",
            "",
            "Checks that could fail if the model were wrong:",
            f"  M positive definite (eq. 28): smallest eigenvalue {self.min_eigenvalue:.6g} "
            f"({flag(self.min_eigenvalue > 0 and np.isfinite(self.min_eigenvalue))})",
            f"  M symmetric before mirroring (the sum of eq. 28 as computed): "
            f"{self.raw_symmetric_error:.2e} ({flag(self.raw_symmetric_error <= tol)})",
            f"  U = Mdot (eq. 40) against central finite differences of M along qd: "
            f"{self.Mdot_fd_error:.2e} ({flag(self.Mdot_fd_error <= FD_TOL)})",
            *(f"  {line}" for line in extra),
            "",
            "True by construction (identities of the formulas; they check the arithmetic only):",
            f"  M symmetric (upper triangle mirrored): {self.symmetric_error:.2e} ({flag(self.symmetric_error <= tol)})",
            f"  Mdot - 2C skew (eq. 55; Mdot := U, C = (U + V - V^T)/2 gives V^T - V): "
            f"{self.skew_error:.2e} ({flag(self.skew_error <= tol)})",
            f"  (52) equals the Christoffel C (same dM/dq, indices relabelled): "
            f"{self.C_vs_christoffel:.2e} ({flag(self.C_vs_christoffel <= tol)})",
            f"  C qd the same for (52), Christoffel, U - V^T/2: {self.Cqd_error:.2e} ({flag(self.Cqd_error <= tol)})",
            f"  for comparison, Mdot - 2C' with C' = U - V^T/2: {self.factor_skew_error:.2e} (not skew in general)",
        ]
        if self.symbolic_skipped is not None:
            out.append(f"  symbolically: not checked: {self.symbolic_skipped}; numeric checks only")
        for name, value in self.symbolic.items():
            if value is not None:
                out.append(f"  symbolically (by expansion): {name}: {flag(value)}")
        return out


#: relative tolerance of U against central differences D(h) of M (h = 1e-5 · max(1, |q|)/|q̇|),
#: beyond the difference quotient's own error (estimated from D(h) − D(2h) and the rounding
#: eps |M| / h at each state, so that the check does not fail by chance on many states)
FD_TOL = 1e-6


def symbolic_skip_reason(model: Model, *, max_n: int = 4) -> str | None:
    """Why :func:`symbolic_checks` would not expand the identities (None: it would)."""
    dyn = model.dynamics
    if model.n > max_n:
        return f"n = {model.n} > {max_n} (the expansion grows too fast)"
    if _has_floats(dyn.M):
        return "floating-point coefficients (their round-off residues cannot cancel in an expansion)"
    from .simplify import expansion_terms
    if any(expansion_terms(e, _MAX_CHECK_TERMS) > _MAX_CHECK_TERMS for m in (dyn.M, dyn.C) for e in m):
        return f"entries too big to expand (over {_MAX_CHECK_TERMS} terms)"
    return None


def _is_zero(expr) -> bool:
    from .simplify import _check_terms
    _check_terms(expr, "symbolic check")
    return se.expand(expr) == 0


def symbolic_checks(model: Model, *, max_n: int = 4) -> dict:
    """The identities checked by expansion (for n ≤ *max_n*; larger arms: None)."""
    dyn = model.dynamics
    n = model.n
    names = ["M symmetric", "Mdot - 2C skew", "C equals Christoffel C", "C' qd equals C qd"]
    if symbolic_skip_reason(model, max_n=max_n) is not None:
        # n too large, floating-point coefficients (URDF numbers, substituted values: round-off
        # residues that expansion cannot cancel), or too big to expand: numeric checks only
        return dict.fromkeys(names, None)
    qd = se.DenseMatrix(n, 1, list(dyn.robot.qd))
    S = se.DenseMatrix(dyn.U) - 2 * se.DenseMatrix(dyn.C)
    res = {
        names[0]: all(_is_zero(dyn.M[i, j] - dyn.M[j, i]) for i in range(n) for j in range(n)),
        names[1]: all(_is_zero(S[i, j] + S[j, i]) for i in range(n) for j in range(i, n)),
        names[2]: all(_is_zero(dyn.C[i, j] - dyn.C_christoffel[i, j]) for i in range(n) for j in range(n)),
    }
    d = (se.DenseMatrix(dyn.C_factor) - se.DenseMatrix(dyn.C)) * qd
    res[names[3]] = all(_is_zero(d[i, 0]) for i in range(n))
    return res


#: ``check`` evaluates the symbolic M, C, U and the Christoffel C, whose expressions grow quickly
#: with the chain (a random 7-joint chain takes ~20 s, 8 joints ~80 s, 12 minutes, 256 ran out of
#: memory): longer chains are refused.
MAX_CHECK_JOINTS = 7


def check_size(robot) -> None:
    """Refuse (:class:`~krondyn.errors.LimitError`) a chain longer than :data:`MAX_CHECK_JOINTS`
    before any symbolic work, and a floating base (:class:`~krondyn.errors.FloatingBaseError`: the
    checks evaluate over q̇ = v; a floating base's closed form is checked against Pinocchio in
    ``tests/test_floating_symbolic.py``)."""
    from ..robot import require_fixed_base
    require_fixed_base(robot, "krondyn check")
    if robot.n > MAX_CHECK_JOINTS:
        from ..errors import LimitError
        raise LimitError(f"{robot.source}: check evaluates the symbolic model, at most {MAX_CHECK_JOINTS} joints; "
                         f"the robot has {robot.n} (compare a compiled model with Pinocchio instead: "
                         "krondyn.validate.pinocchio_plant; docs/security.md)")


def check_model(model: Model, *, states: int = 20, seed: int = 0, symbolic: bool = True,
                values: dict | None = None) -> CheckReport:
    """Check M, C of *model* symbolically and at *states* seeded random states.

    Parameters
    ----------
    model : Model
    states : int, keyword-only
        Number of random states (q uniform in [-π, π], q̇ in [-2, 2]).
    seed : int, keyword-only
    symbolic : bool, keyword-only
        Also check the identities by symbolic expansion (n ≤ 4).
    values : mapping, optional
        Values for parameters without one (default: the robot file's; a name
        with no value at all gets a random positive number, so that the
        structural checks still run — M is then SPD only if those numbers are
        physically consistent, so SPD is reported for the file's values only).

    Returns
    -------
    CheckReport

    Raises
    ------
    LimitError
        More than :data:`MAX_CHECK_JOINTS` joints.
    """
    check_size(model.robot)
    dyn = model.dynamics
    robot = dyn.robot
    n = robot.n
    rng = np.random.default_rng(seed)
    vals = dict(robot.values)
    if values:
        vals.update(values)
    names = [s for s in _free(dyn) if s not in {str(x) for x in (*robot.q, *robot.qd)}]
    for name in names:
        vals.setdefault(name, float(rng.uniform(0.5, 1.5)))
    sub_syms = [se.Symbol(k) for k in names]
    args = list(robot.q) + list(robot.qd) + sub_syms
    from .dynamics import inertia_matrix
    M_raw = inertia_matrix(dyn.kinematics, mirror=False)
    mats = [dyn.M, dyn.C, dyn.C_christoffel, dyn.C_factor, dyn.U, M_raw]
    f = se.Lambdify(args, [e for m in mats for e in m], cse=True, backend="lambda")
    f_M = se.Lambdify(args, list(dyn.M), cse=True, backend="lambda")
    pvals = [vals[k] for k in names]
    worst = dict(sym=0.0, eig=np.inf, skew=0.0, cqd=0.0, cc=0.0, fskew=0.0, raw=0.0, fd=0.0)
    nonfinite = 0
    with np.errstate(all="ignore"):   # an overflow is reported (nonfinite_states), not warned
        for _ in range(states):
            q = rng.uniform(-np.pi, np.pi, n)
            qd = rng.uniform(-2, 2, n)
            out = np.asarray(f(np.concatenate([q, qd, pvals]))).reshape(6, n, n)
            if not np.all(np.isfinite(out)):
                nonfinite += 1
                continue
            M, C, Cc, Cf, Md, Mr = out
            h = 1e-5 * max(1.0, float(np.abs(q).max())) / max(float(np.abs(qd).max()), 1e-300)
            Mp, Mm, Mp2, Mm2 = (np.asarray(f_M(np.concatenate([q + s * h * qd, qd, pvals]))).reshape(n, n)
                                for s in (1, -1, 2, -2))
            scale_m = max(np.abs(M).max(), 1e-300)
            scale_d = max(np.abs(Md).max(), np.abs(C).max(), 1e-300)
            worst["sym"] = max(worst["sym"], np.abs(M - M.T).max() / scale_m)
            worst["raw"] = max(worst["raw"], np.abs(Mr - Mr.T).max() / scale_m)
            # the difference quotient's own error, estimated from the step: its truncation error
            # (|D(h) - D(2h)| is 3x that of D(h)) and its rounding (eps |M| / h); U passes where
            # |U - D(h)| <= FD_TOL |U| + that error, whatever the state (a small |U| included)
            D, D2 = (Mp - Mm) / (2 * h), (Mp2 - Mm2) / (4 * h)
            step_error = np.abs(D - D2).max() + 8 * np.finfo(float).eps * scale_m / h
            worst["fd"] = max(worst["fd"], np.abs(Md - D).max()
                              / max(np.abs(Md).max() + step_error / FD_TOL,
                                    1e-12 * scale_m * float(np.abs(qd).max())))
            worst["eig"] = min(worst["eig"], float(np.linalg.eigvalsh((M + M.T) / 2)[0]))
            S = Md - 2 * C
            worst["skew"] = max(worst["skew"], np.abs(S + S.T).max() / scale_d)
            Sf = Md - 2 * Cf
            worst["fskew"] = max(worst["fskew"], np.abs(Sf + Sf.T).max() / scale_d)
            v = [C @ qd, Cc @ qd, Cf @ qd]
            sv = max(max(np.abs(x).max() for x in v), 1e-300)
            worst["cqd"] = max(worst["cqd"], max(np.abs(v[0] - v[1]).max(), np.abs(v[0] - v[2]).max()) / sv)
            worst["cc"] = max(worst["cc"], np.abs(C - Cc).max() / scale_d)
    sym = symbolic_checks(model) if symbolic else {}
    skipped = (symbolic_skip_reason(model) if symbolic else "not asked for (--no-symbolic)")
    if nonfinite == states:
        worst = dict.fromkeys(worst, np.nan)
    return CheckReport(states, worst["sym"], worst["eig"], worst["skew"], worst["cqd"], worst["cc"],
                       worst["fskew"], sym, nonfinite, worst["raw"], worst["fd"], skipped)


def _has_floats(m) -> bool:
    def walk(e):
        if isinstance(e, se.RealDouble):
            return True
        return any(walk(a) for a in e.args)
    return any(walk(e) for e in m)


def _free(dyn) -> list[str]:
    names: set[str] = set()
    for m in (dyn.M, dyn.C):
        for e in m:
            names.update(str(s) for s in e.free_symbols)
    return sorted(names)
