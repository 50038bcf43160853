"""A NumericModel for the tests: ``krondyn.compile`` where it exists, else a
small stand-in with the same duck-typed protocol, built on SymEngine's
Lambdify of ``krondyn.derive(robot, numeric=True).dynamics`` (the symbolic
M, C, g, U = Ṁ, ∂M/∂q themselves).

Protocol: attributes ``n``, ``robot``; methods ``M(q)``, ``C(q, qd)``,
``g(q)``, ``tau(q, qd, qdd)``, ``qdd(q, qd, tau)``, ``Mdot(q, qd)``,
``dM_dq(q)``, ``friction(qd)``, each taking (n,) or (N, n).
"""
from __future__ import annotations

import functools

import numpy as np
import symengine as se

import krondyn


def has_compile() -> bool:
    return callable(getattr(krondyn, "compile", None))


@functools.lru_cache(maxsize=None)
def _cached(robot):
    if has_compile():
        try:
            return krondyn.compile(robot, backend="c")
        except Exception:                       # no C compiler: the NumPy backend
            return krondyn.compile(robot, backend="numpy")
    return LambdifyModel(robot)


def numeric_model(robot):
    """krondyn.compile(robot) if available, else :class:`LambdifyModel` (cached per robot)."""
    return _cached(robot)


class LambdifyModel:
    """The NumericModel protocol on SymEngine Lambdify (stand-in for krondyn.compile)."""

    def __init__(self, robot):
        dyn = krondyn.derive(robot, numeric=True).dynamics
        self.robot, self.n = robot, robot.n
        n = self.n
        q, qd = list(dyn.robot.q), list(dyn.robot.qd)
        self._Mg = se.Lambdify(q, [e for m in (dyn.M, dyn.g) for e in m], cse=True)
        self._CU = se.Lambdify(q + qd, [e for m in (dyn.C, dyn.U) for e in m], cse=True)
        self._dM = se.Lambdify(q, list(dyn.dM_dq), cse=True)
        self._visc = np.array([float(e) for e in dyn.viscous])
        self._coul = np.array([[float(e) for e in dyn.coulomb.row(i)] for i in range(n)]).reshape(n, 2)

    def _eval(self, f, x):
        x = np.asarray(x, dtype=float)
        out = np.asarray(f(x))
        return out.reshape(x.shape[:-1] + (-1,))

    def _Mg_split(self, q):
        n = self.n
        out = self._eval(self._Mg, q)
        return out[..., : n * n].reshape(out.shape[:-1] + (n, n)), out[..., n * n:]

    def M(self, q):
        return self._Mg_split(q)[0]

    def g(self, q):
        return self._Mg_split(q)[1]

    def _CU_split(self, q, qd):
        n = self.n
        out = self._eval(self._CU, np.concatenate(np.broadcast_arrays(np.asarray(q, float), np.asarray(qd, float)), axis=-1))
        shape = out.shape[:-1] + (n, n)
        return out[..., : n * n].reshape(shape), out[..., n * n:].reshape(shape)

    def C(self, q, qd):
        return self._CU_split(q, qd)[0]

    def Mdot(self, q, qd):
        return self._CU_split(q, qd)[1]

    def dM_dq(self, q):
        n = self.n
        out = self._eval(self._dM, q)
        return out.reshape(out.shape[:-1] + (n, n * n))

    def friction(self, qd):
        qd = np.asarray(qd, dtype=float)
        return self._visc * qd + np.where(qd > 0, self._coul[:, 0], np.where(qd < 0, self._coul[:, 1], 0.0))

    def tau(self, q, qd, qdd):
        M, g = self._Mg_split(q)
        C = self.C(q, qd)
        return (np.einsum("...ij,...j->...i", M, np.asarray(qdd, float))
                + np.einsum("...ij,...j->...i", C, np.asarray(qd, float)) + g)

    def qdd(self, q, qd, tau):
        M, g = self._Mg_split(q)
        C = self.C(q, qd)
        rhs = np.asarray(tau, float) - np.einsum("...ij,...j->...i", C, np.asarray(qd, float)) - g
        return np.linalg.solve(M, rhs[..., None])[..., 0]
