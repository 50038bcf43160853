r"""The numeric model returned by :func:`krondyn.compile`."""
from __future__ import annotations

import inspect

import numpy as np

from ..errors import KrondynError, StateError
from .backend import build_part

__all__ = ["NumericModel", "method_docs"]

#: methods of the main module (built by compile)
_METHODS = ("M", "C", "g", "MCg", "tau", "qdd", "Mdot", "dM_dq", "friction")
#: methods of the module built on first use (codegen/extras.py)
_EXTRA = ("fk", "jacobian", "jacobian_dot_qd", "tau_derivatives", "qdd_derivatives")


class NumericModel:
    r"""Numeric M, C, g, τ, forward dynamics, Ṁ, ∂M/∂q, forward kinematics,
    Jacobians and the derivatives of the dynamics of one robot.

    Made by :func:`krondyn.compile`. Every method takes one state, shape
    (n,), or a batch, shape (N, n) — all state arguments of a call alike —
    and the keyword ``params``: the runtime parameters named in
    :attr:`free`, shape (m,), default :attr:`params`. Results are new
    float64 arrays; a batch gives exactly the single-state results. With the C backend every method also
    takes the keyword ``threads`` (None: every processor; 1: one thread; default
    :attr:`threads`): a batch is split over that many threads, with the same results bit
    for bit.

    ====================================  ==================================================
    ``M(q)``                              (n, n): inertia matrix, eq. (28), with G²Jm
    ``C(q, qd)``                          (n, n): Coriolis matrix, eq. (52)
    ``g(q)``                              (n,): gravity vector, eq. (45)
    ``MCg(q, qd)``                        the tuple (M, C, g) from one call
    ``tau(q, qd, qdd)``                   (n,): M q̈ + C q̇ + g (+ friction, with actuators)
    ``qdd(q, qd, tau)``                   (n,): forward dynamics (Cholesky solve)
    ``Mdot(q, qd)``                       (n, n): Ṁ = C + Cᵀ (eq. 55)
    ``dM_dq(q)``                          (n, n²): ∂M/∂q, Definition 2
    ``friction(qd)``                      (n,): G²B q̇ + |G|Tc±
    ``fk(q, link=None)``                  (n, 4, 4) T_0_i, i = 1..n, or one (4, 4)
    ``jacobian(q, link="tool")``          (6, n): [linear; angular] in the base frame
    ``jacobian_dot_qd(q, qd, link=…)``    (6,): J̇ q̇
    ``tau_derivatives(q, qd, qdd)``       (∂τ/∂q, ∂τ/∂q̇), each (n, n)
    ``qdd_derivatives(q, qd, tau)``       (∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = M⁻¹)
    ``linearize(q, qd, tau)``             (A, B) of ẋ = f(x, u), x = (q, q̇), u = τ
    ====================================  ==================================================

    (A batch adds a leading axis N to every result.) The task-space and
    derivative methods are generated and compiled on their first call
    (the part ``"extra"``, :mod:`krondyn.codegen.extras`), through the same build and cache path
    as the model (:func:`krondyn.codegen.backend.build_part`).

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
    >>> T = model.fk(np.zeros(2), link="tool")
    >>> T.shape, model.jacobian(np.zeros(2)).shape
    ((4, 4), (6, 2))
    """

    def __init__(self, kernel, *, backend: str, robot, free: tuple[str, ...], has_friction: bool,
                 info: dict, extra=None):
        self._kernel = kernel
        self.backend = backend
        self.robot = robot
        self.robot_name = robot.name
        self.free = tuple(free)
        self.has_friction = bool(has_friction)
        self.info = dict(info)
        self.n = int(kernel.n if hasattr(kernel, "n") else info["n"])
        self._extra_request = extra
        self._extra = None
        self._A0 = None               # linearize's constant part
        # Fast path: the compiled kernel's methods (which carry these methods'
        # signatures and docstrings) become instance attributes, so that a call
        # costs one C call with no Python frame in between.
        if backend == "c":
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
        kernel = type(self._kernel)(self._kernel._m, values) if self.backend == "numpy" \
            else type(self._kernel)(values, threads=self._kernel.threads)
        return NumericModel(kernel, backend=self.backend, robot=self.robot, free=self.free,
                            has_friction=self.has_friction, info=self.info, extra=self._extra_request)

    def __repr__(self):
        free = f", free={len(self.free)}" if self.free else ""
        return f"<NumericModel {self.robot_name!r} n={self.n} backend={self.backend!r}{free}>"

    def _extra_kernel(self):
        """The task-space and derivative kernel (built or loaded on first use)."""
        if self._extra is None:
            if self._extra_request is None:
                raise KrondynError("this model was made without its generation request; "
                                   "use krondyn.compile for fk, Jacobians and derivatives")
            req = self._extra_request
            module = build_part(req)[0]
            values = np.array(self._kernel.params, dtype=float)
            threads = {"threads": self._kernel.threads} if req.backend.threaded else {}
            self._extra = req.backend.kernel(module, "extra", values, **threads)
            if self.backend == "c":
                for name in _EXTRA:
                    setattr(self, name, getattr(self._extra, name))
        return self._extra

    # ---- the main kernel (instances of the C backend use the kernel's methods directly)
    def M(self, q, *, params=None):
        r"""Inertia matrix M(q), eq. (28) (with the rotor inertias G²Jm on the diagonal).

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only
            Runtime parameters named in :attr:`free` (default :attr:`params`).

        Returns
        -------
        ndarray, shape (n, n) or (N, n, n)
        """
        return self._kernel.M(q, params=params)

    def C(self, q, qd, *, params=None):
        r"""Coriolis/centrifugal matrix C(q, q̇), eq. (52) (Ṁ − 2C skew-symmetric).

        Parameters
        ----------
        q, qd : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray, shape (n, n) or (N, n, n)
        """
        return self._kernel.C(q, qd, params=params)

    def g(self, q, *, params=None):
        r"""Gravity vector g(q), eq. (45).

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray, shape (n,) or (N, n)
        """
        return self._kernel.g(q, params=params)

    def MCg(self, q, qd, *, params=None):
        r"""(M, C, g) from one call (one kinematic pass).

        Parameters
        ----------
        q, qd : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        tuple of ndarray
            M (n, n), C (n, n), g (n,); with a leading axis N for a batch.
        """
        return self._kernel.MCg(q, qd, params=params)

    def tau(self, q, qd, qdd, *, params=None):
        r"""Inverse dynamics τ = M q̈ + C q̇ + g (+ friction, eq. 46, with actuators).

        Parameters
        ----------
        q, qd, qdd : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray, shape (n,) or (N, n)
        """
        return self._kernel.tau(q, qd, qdd, params=params)

    def qdd(self, q, qd, tau, *, params=None):
        r"""Forward dynamics: q̈ solving M q̈ = τ − C q̇ − g − τ_f (Cholesky; no inverse).

        Parameters
        ----------
        q, qd, tau : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray, shape (n,) or (N, n)

        Raises
        ------
        StateError
            M(q) is not positive definite.
        """
        return self._kernel.qdd(q, qd, tau, params=params)

    def Mdot(self, q, qd, *, params=None):
        r"""Ṁ(q, q̇) = C + Cᵀ (eq. 55).

        Parameters
        ----------
        q, qd : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray, shape (n, n) or (N, n, n)
        """
        return self._kernel.Mdot(q, qd, params=params)

    def dM_dq(self, q, *, params=None):
        r"""∂M/∂q in the layout of Definition 2: column j n + k holds ∂M[:, j]/∂q_k.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray, shape (n, n²) or (N, n, n²)
        """
        return self._kernel.dM_dq(q, params=params)

    def friction(self, qd, *, params=None):
        r"""Joint friction G²B q̇ + |G|Tc± (Tc+ for q̇ > 0, Tc− for q̇ < 0, 0 at rest).

        Parameters
        ----------
        qd : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray, shape (n,) or (N, n)
            Zero without actuators.
        """
        return self._kernel.friction(qd, params=params)

    # ---- task space and derivatives (built on first use)
    def fk(self, q, link=None, *, params=None):
        r"""Forward kinematics: the frames T_0_i (eq. 15) in the base frame.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
        link : None, int or "tool", optional
            None: every link frame i = 1..n; an integer i in 1..n (the
            paper's numbering): link frame i; ``"tool"``: the tool frame
            (the robot's ``tool`` transform from frame n).
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray
            (n, 4, 4) or (N, n, 4, 4) for ``link=None``; (4, 4) or (N, 4, 4) for one frame.

        Raises
        ------
        StateError
            A link out of range or unknown, a state of the wrong shape.
        """
        return self._extra_kernel().fk(q, link, params=params)

    def jacobian(self, q, link="tool", *, params=None):
        r"""The geometric Jacobian of a frame's origin (eq. 23–24), in the base frame.

        Rows [linear velocity of the origin; angular velocity], both expressed in
        the base frame (Pinocchio's LOCAL_WORLD_ALIGNED): column j is
        [z_j × (p − o_j); z_j] for a revolute joint, [z_j; 0] for a prismatic one,
        0 for joints after the frame's link.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
        link : int or "tool", optional
            The frame (1..n or ``"tool"``, the default).
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray, shape (6, n) or (N, 6, n)
        """
        return self._extra_kernel().jacobian(q, link, params=params)

    def jacobian_dot_qd(self, q, qd, link="tool", *, params=None):
        r"""J̇ q̇: the frame origin's classical acceleration at q̈ = 0 (rows as :meth:`jacobian`).

        Parameters
        ----------
        q, qd : array_like, shape (n,) or (N, n)
        link : int or "tool", optional
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray, shape (6,) or (N, 6)
        """
        return self._extra_kernel().jacobian_dot_qd(q, qd, link, params=params)

    def tau_derivatives(self, q, qd, qdd, *, params=None):
        r"""∂τ/∂q and ∂τ/∂q̇ of :meth:`tau` (∂τ/∂q̈ is M), exact.

        Generated by forward-mode differentiation of the Newton–Euler program
        (``docs/codegen.md``). Friction is included as in ``tau``: the viscous
        G²B on ∂τ/∂q̇'s diagonal; the Coulomb term is piecewise constant in q̇,
        so its derivative is taken as 0 everywhere (also at q̇ = 0, where it
        jumps).

        Parameters
        ----------
        q, qd, qdd : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        (dtau_dq, dtau_dqd) : ndarrays, shape (n, n) or (N, n, n)
            Entry [i, j] is ∂τ_i/∂q_j (∂τ_i/∂q̇_j).
        """
        return self._extra_kernel().tau_derivatives(q, qd, qdd, params=params)

    def qdd_derivatives(self, q, qd, tau, *, params=None):
        r"""∂q̈/∂q, ∂q̈/∂q̇ and ∂q̈/∂τ of :meth:`qdd`, exact.

        With q̈ = qdd(q, q̇, τ): ∂q̈/∂x = −M⁻¹ ∂τ/∂x at (q, q̇, q̈) and ∂q̈/∂τ =
        M⁻¹, each by solves with the Cholesky factor of M (friction as in
        :meth:`tau_derivatives`).

        Parameters
        ----------
        q, qd, tau : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        (dqdd_dq, dqdd_dqd, dqdd_dtau) : ndarrays, shape (n, n) or (N, n, n)
        """
        return self._extra_kernel().qdd_derivatives(q, qd, tau, params=params)

    def linearize(self, q, qd, tau, *, params=None):
        r"""The continuous-time linearisation of ẋ = f(x, u), x = (q, q̇), u = τ.

        .. math:: A = \begin{bmatrix} 0 & 1 \\ ∂\ddot q/∂q & ∂\ddot q/∂\dot q \end{bmatrix},\quad
                  B = \begin{bmatrix} 0 \\ M^{-1} \end{bmatrix}

        from :meth:`qdd_derivatives` (about any state; an equilibrium has
        q̇ = 0 and τ = g(q)).

        Parameters
        ----------
        q, qd, tau : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        (A, B) : ndarrays, shapes (2n, 2n) and (2n, n), or (N, 2n, 2n) and (N, 2n, n)

        Examples
        --------
        >>> import numpy as np, krondyn
        >>> model = krondyn.compile(krondyn.load("planar2r"), backend="numpy", cache=False)
        >>> q = np.array([0.3, 0.2])
        >>> A, B = model.linearize(q, np.zeros(2), model.g(q))
        >>> A.shape, B.shape
        ((4, 4), (4, 2))
        """
        dq, dqd, minv = self.qdd_derivatives(q, qd, tau, params=params)
        n = self.n
        lead = dq.shape[:-2]
        if self._A0 is None:
            A0 = np.zeros((2 * n, 2 * n))
            A0[:n, n:] = np.eye(n)
            self._A0 = A0
        A = np.broadcast_to(self._A0, lead + (2 * n, 2 * n)).copy()
        A[..., n:, :n] = dq
        A[..., n:, n:] = dqd
        B = np.zeros(lead + (2 * n, n))
        B[..., n:, :] = minv
        return A, B


def method_docs() -> dict:
    """Method name → docstring with a text signature (``name($self, …)\\n--\\n\\n…``)
    for the compiled kernels, so that ``help()`` and :func:`inspect.signature`
    show the same as for :class:`NumericModel`'s methods."""
    out = {}
    for name in _METHODS + _EXTRA:
        f = getattr(NumericModel, name)
        sig = str(inspect.signature(f)).replace("(self", "($self", 1)
        out[name] = f"{name}{sig}\n--\n\n{inspect.getdoc(f)}"
    return out
