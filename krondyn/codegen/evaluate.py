"""Numeric evaluation at one state, for ``krondyn eval``: through the compiled
model of :func:`krondyn.compile` (cached on disk, so a second call is fast)."""
from __future__ import annotations

import numpy as np

__all__ = ["evaluate_once"]


def evaluate_once(robot, q, qd, qdd, *, backend=None, quiet=False, include=(), tau=None) -> dict:
    """M, C, g and τ at one state, and the friction where the robot has actuators.

    Parameters
    ----------
    robot : Robot
    q, qd, qdd : array_like, shape (n,)
    backend : {"c", "numpy"}, optional
        As in :func:`krondyn.compile` (default: compiled C, NumPy where no compiler is found).
    quiet : bool
        No progress display.
    include : collection of str
        Extras: ``"fk"`` (``fk``, n × 4 × 4, the link frames T_0_i), ``"jacobian"``
        (``jacobian``, 6 × n, the tool frame's), ``"derivatives"`` (``dtau_dq``,
        ``dtau_dqd``, n × n; with *tau* also ``dqdd_dq``, ``dqdd_dqd`` at (q, q̇, τ)).
    tau : array_like, shape (n,), optional
        Joint torques: adds ``qdd_from_tau`` (n,), the forward dynamics
        q̈ = M⁻¹(τ − C q̇ − g (− friction)) at (q, q̇, τ).

    Returns
    -------
    dict
        ``M`` (n, n), ``C`` (n, n), ``g`` (n,), ``tau`` (n,) = M q̈ + C q̇ + g
        (+ ``friction`` (n,) = G²B q̇ + |G|Tc±, included in τ, when the robot
        has actuators); with *tau* also ``qdd_from_tau``.

    Raises
    ------
    NonFiniteError
        A result has a NaN or infinite entry (the state or the parameter
        values overflow): never printed as a number.
    """
    from ..errors import NonFiniteError
    from . import compile as compile_model

    model = compile_model(robot, backend, quiet=quiet)
    q, qd, qdd = (np.asarray(x, dtype=float) for x in (q, qd, qdd))
    M, C, g = model.MCg(q, qd)
    out = {"M": M, "C": C, "g": g, "tau": model.tau(q, qd, qdd)}
    if model.has_friction:
        out["friction"] = model.friction(qd)
    if tau is not None:
        out["qdd_from_tau"] = model.qdd(q, qd, np.asarray(tau, dtype=float))
    if "fk" in include:
        out["fk"] = model.fk(q)
    if "jacobian" in include:
        out["jacobian"] = model.jacobian(q, "tool")
    if "derivatives" in include:
        out["dtau_dq"], out["dtau_dqd"] = model.tau_derivatives(q, qd, qdd)
        if tau is not None:
            out["dqdd_dq"], out["dqdd_dqd"], _ = model.qdd_derivatives(q, qd, np.asarray(tau, dtype=float))
    bad = [k for k, v in out.items() if not np.all(np.isfinite(v))]
    if bad:
        raise NonFiniteError(f"{', '.join(bad)}: not finite at this state (an overflow: the state or the "
                             "parameter values are too large)")
    return out
