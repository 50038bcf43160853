r"""The numeric model returned by :func:`krondyn.compile`."""
from __future__ import annotations

import numpy as np

from ..errors import StateError

__all__ = ["NumericModel"]

_METHODS = ("M", "C", "g", "MCg", "tau", "qdd", "Mdot", "dM_dq", "friction")


class NumericModel:
    r"""Numeric M, C, g, τ, forward dynamics, Ṁ and ∂M/∂q of one robot.

    Made by :func:`krondyn.compile`. Every method takes one state, shape
    (n,), or a batch, shape (N, n) — all state arguments of a call alike —
    and the keyword ``params``: the runtime parameters named in
    :attr:`free`, shape (m,), default :attr:`params`. Results are new
    float64 arrays. With the C backend every method also takes the keyword
    ``threads`` (None: every processor; 1: one thread; default
    :attr:`threads`): a batch is split over that many threads, with the same
    results bit for bit.

    ==================================  ====================================================
    ``M(q)``                            (n, n) / (N, n, n): inertia matrix, eq. (28), with G²Jm
    ``C(q, qd)``                        (n, n) / (N, n, n): Coriolis matrix, eq. (52)
    ``g(q)``                            (n,) / (N, n): gravity vector, eq. (45)
    ``MCg(q, qd)``                      the tuple (M, C, g) from one call
    ``tau(q, qd, qdd)``                 (n,) / (N, n): M q̈ + C q̇ + g (+ friction, with actuators)
    ``qdd(q, qd, tau)``                 (n,) / (N, n): forward dynamics, M q̈ = τ − C q̇ − g − τ_f,
                                        by a Cholesky solve (never an explicit inverse)
    ``Mdot(q, qd)``                     (n, n) / (N, n, n): Ṁ = C + Cᵀ (eq. 55)
    ``dM_dq(q)``                        (n, n²) / (N, n, n²): ∂M/∂q, Definition 2 (column
                                        j n + k holds ∂M[:, j]/∂q_k)
    ``friction(qd)``                    (n,) / (N, n): G²B q̇ + |G|Tc± (Tc+ for q̇ > 0,
                                        Tc− for q̇ < 0, 0 at rest); zero without actuators
    ==================================  ====================================================

    Attributes
    ----------
    n : int
        Number of joints.
    robot : Robot
        The description the model was compiled from.
    backend : {"c", "numpy"}
    free : tuple of str
        Names of the runtime parameters, in the order of ``params``.
    params : ndarray, shape (m,)
        Their default values (NaN where the robot file gives none: then
        ``params=`` is required).
    has_friction : bool
        Whether the robot has actuators (``tau`` and ``qdd`` include friction).
    threads : int or None
        Threads of a batch call by default (None: every processor the process may
        run on); 1 for the NumPy backend.
    info : dict
        How the model was made: ``key``, ``cache`` ("hit", "built" or
        "off"), ``path``, ``seconds``, ``method``, ``width`` (states per
        vector instruction in batches, C backend), ``ops`` (operation counts
        of the kernels), ``compiler``.

    Examples
    --------
    >>> import numpy as np, krondyn
    >>> model = krondyn.compile(krondyn.load("planar2r"), backend="numpy", cache=False)
    >>> model.M(np.zeros(2)).shape, model.g(np.zeros((5, 2))).shape
    ((2, 2), (5, 2))
    """

    def __init__(self, kernel, *, backend: str, robot, free: tuple[str, ...], has_friction: bool,
                 info: dict):
        self._kernel = kernel
        self.backend = backend
        self.robot = robot
        self.robot_name = robot.name
        self.free = tuple(free)
        self.has_friction = bool(has_friction)
        self.info = dict(info)
        self.n = int(kernel.n if hasattr(kernel, "n") else info["n"])
        # Fast path: the kernel's own (C) methods become instance attributes,
        # so a call costs one C call with no Python frame in between. The
        # methods defined below document them (and do the same thing).
        for name in _METHODS:
            setattr(self, name, getattr(kernel, name))

    @property
    def threads(self) -> int | None:
        """Threads of a batch call by default (None: every processor; see :func:`krondyn.compile`)."""
        return getattr(self._kernel, "threads", 1)

    @property
    def params(self) -> np.ndarray:
        """Default values of the runtime parameters, shape (m,)."""
        return np.array(self._kernel.params, dtype=float)

    def with_params(self, params) -> "NumericModel":
        """A model sharing this one's code with other default parameter values.

        Parameters
        ----------
        params : array_like, shape (m,)
        """
        values = np.asarray(params, dtype=float).reshape(-1)
        if values.shape != (len(self.free),):
            raise StateError(f"params: expected {len(self.free)} values ({', '.join(self.free)})")
        kernel = type(self._kernel)(self._kernel_module(), values) if self.backend == "numpy" \
            else type(self._kernel)(values, threads=self._kernel.threads)
        return NumericModel(kernel, backend=self.backend, robot=self.robot, free=self.free,
                            has_friction=self.has_friction, info=self.info)

    def _kernel_module(self):
        return self._kernel._m

    def __repr__(self):
        free = f", free={len(self.free)}" if self.free else ""
        return f"<NumericModel {self.robot_name!r} n={self.n} backend={self.backend!r}{free}>"

    # ---- documented signatures (instances use the kernel's methods directly)
    def M(self, q, *, params=None):
        """Inertia matrix M(q), eq. (28); shape (n, n) or (N, n, n)."""
        return self._kernel.M(q, params=params)

    def C(self, q, qd, *, params=None):
        """Coriolis/centrifugal matrix C(q, q̇), eq. (52); shape (n, n) or (N, n, n)."""
        return self._kernel.C(q, qd, params=params)

    def g(self, q, *, params=None):
        """Gravity vector g(q), eq. (45); shape (n,) or (N, n)."""
        return self._kernel.g(q, params=params)

    def MCg(self, q, qd, *, params=None):
        """(M, C, g) from one call."""
        return self._kernel.MCg(q, qd, params=params)

    def tau(self, q, qd, qdd, *, params=None):
        """Inverse dynamics τ = M q̈ + C q̇ + g (+ friction); shape (n,) or (N, n)."""
        return self._kernel.tau(q, qd, qdd, params=params)

    def qdd(self, q, qd, tau, *, params=None):
        """Forward dynamics: q̈ solving M q̈ = τ − C q̇ − g − τ_f (Cholesky); shape (n,) or (N, n)."""
        return self._kernel.qdd(q, qd, tau, params=params)

    def Mdot(self, q, qd, *, params=None):
        """Ṁ(q, q̇) = C + Cᵀ (eq. 55); shape (n, n) or (N, n, n)."""
        return self._kernel.Mdot(q, qd, params=params)

    def dM_dq(self, q, *, params=None):
        """∂M/∂q in the layout of Definition 2; shape (n, n²) or (N, n, n²)."""
        return self._kernel.dM_dq(q, params=params)

    def friction(self, qd, *, params=None):
        """Joint friction G²B q̇ + |G|Tc±; shape (n,) or (N, n)."""
        return self._kernel.friction(qd, params=params)


# The class-level functions above are shadowed per instance by the kernel's
# methods (see __init__); keep them for help() and the documentation.
