"""What every compiled model shares, whatever evaluates it (C, NumPy, JAX, CasADi).

:class:`CompiledModel` is the one front of :func:`krondyn.compile`'s results: the methods and
their documentation (written once, here; a backend's class implements the evaluation only and
inherits the docstrings), the runtime parameters and :meth:`~CompiledModel.with_params`, frame
resolution (:func:`frame_index`: 1..n the link frames, n + 1 the tool frame, 0 every link
frame, with the same one-line errors everywhere) and :meth:`~CompiledModel.linearize`, built on
``qdd_derivatives``. The backends' classes — :class:`~krondyn.codegen.numeric_model.NumericModel`
(C, NumPy), :class:`~krondyn.codegen.jax_backend.JaxModel`,
:class:`~krondyn.codegen.casadi_backend.CasadiModel` — descend from it.
"""
from __future__ import annotations

import numpy as np

from ..errors import StateError
from .escape import python_text

__all__ = ["CompiledModel", "frame_index", "check_states", "check_params", "METHODS", "EXTRA_METHODS"]

#: methods of the main part (built by compile)
METHODS = ("M", "C", "g", "MCg", "tau", "qdd", "Mdot", "dM_dq", "friction")
#: methods of the part built on first use (codegen/extras.py)
EXTRA_METHODS = ("fk", "jacobian", "jacobian_dot_qd", "tau_derivatives", "qdd_derivatives")


def frame_index(fn: str, link, default: int, n: int) -> int:
    """The frame index of *link* for method *fn* of an *n*-joint model.

    Parameters
    ----------
    fn : str
        The method, for the message.
    link : None, int or "tool"
        None gives *default*; an integer 1..n a link frame (the paper's numbering);
        ``"tool"`` the tool frame, n + 1.
    default : int
    n : int

    Raises
    ------
    StateError
        An unknown name, a non-integer, an integer out of range.
    """
    if link is None:
        return default
    if isinstance(link, str):
        if link == "tool":
            return n + 1
        raise StateError(f"{fn}: link: no frame {python_text(link[:60])!r}: expected an integer 1..{n} or 'tool'")
    if isinstance(link, (bool, float)) or not hasattr(link, "__index__"):
        raise StateError(f"{fn}: link: expected an integer 1..{n} or 'tool'")
    v = link.__index__()
    if not 1 <= v <= n:
        raise StateError(f"{fn}: link: {v} is out of range: expected 1..{n} or 'tool'")
    return v


def _shape_text(shape) -> str:
    return "(" + ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"


def check_states(fn: str, names, values, n: int, *, asarray=np.asarray, finite: bool = True) -> list:
    """The state arguments of method *fn* as arrays, checked as the C backend checks them.

    The one state check of the NumPy, JAX and CasADi models (the C extension does the same in
    ``templates/common.c``, with the same messages).

    Parameters
    ----------
    fn : str
        The method, for the message.
    names : sequence of str
        The arguments' names (``q``, ``qd``, …).
    values : sequence of array_like
        Each of shape (n,) or (N, n), all of one shape.
    n : int
    asarray : callable, optional
        Turns a value into a float array (``numpy.asarray`` or ``jax.numpy.asarray``).
    finite : bool, optional
        Check that every entry is finite (not possible on traced JAX values).

    Returns
    -------
    list of arrays, each of shape (n,) or (N, n)

    Raises
    ------
    StateError
        A missing argument, one that is not an array of numbers, of the wrong shape, of another
        shape than the first, or with an entry that is not finite.
    """
    out, shape = [], None
    for name, x in zip(names, values):
        if x is None:
            raise StateError(f"{fn}: {name}: missing")
        try:
            a = asarray(x)
            if a.dtype.kind not in "fc":
                a = a.astype(float)
        except (TypeError, ValueError):
            raise StateError(f"{fn}: {name}: not an array of numbers") from None
        if a.dtype.kind == "c":
            raise StateError(f"{fn}: {name}: not an array of numbers")
        if a.ndim not in (1, 2) or a.shape[-1] != n:
            raise StateError(f"{fn}: {name}: expected shape ({n},) or (N, {n}), got {_shape_text(a.shape)}")
        if shape is None:
            shape = a.shape
        elif a.shape != shape:
            raise StateError(f"{fn}: {name}: expected shape {_shape_text(shape)} like the first argument")
        if finite:
            bad = np.argwhere(~np.isfinite(np.asarray(a)))
            if bad.size:
                at = f"{bad[0][0]}" if a.ndim == 1 else f"[{bad[0][0]}, {bad[0][1]}]"
                raise StateError(f"{fn}: {name}: entry {at} is not finite")
        out.append(a)
    return out


def check_params(fn: str, params, defaults, names, *, asarray=np.asarray, finite: bool = True):
    """The runtime parameters of a call: *defaults* for None (every one must have a value),
    else *params* checked: shape (m,), finite.

    Parameters
    ----------
    fn : str
    params : None or array_like, shape (m,)
    defaults : ndarray, shape (m,)
        NaN where the robot file gives no value.
    names : tuple of str
        The names in ``free``.
    asarray : callable, optional
    finite : bool, optional

    Returns
    -------
    array, shape (m,)

    Raises
    ------
    StateError
    """
    m = len(names)
    if params is None:
        missing = [nm for nm, v in zip(names, defaults) if np.isnan(v)]
        if missing:
            raise StateError(f"{fn}: params: no value for {missing[0]}: pass params=")
        return asarray(defaults)
    try:
        p = asarray(params)
        if p.dtype.kind not in "fc":
            p = p.astype(float)
    except (TypeError, ValueError):
        raise StateError(f"{fn}: params: not an array of numbers") from None
    if p.shape != (m,):
        raise StateError(f"{fn}: params: expected {m} values (the names in free)")
    if finite:
        bad = np.flatnonzero(~np.isfinite(np.asarray(p)))
        if bad.size:
            raise StateError(f"{fn}: params: {names[bad[0]]} is not finite")
    return p


class CompiledModel:
    r"""The interface of a compiled model: M, C, g, τ, forward dynamics, Ṁ, ∂M/∂q, friction,
    forward kinematics, Jacobians, the derivatives of the dynamics and the linearisation of
    one robot, for one state (n,) or a batch (N, n), with the keyword ``params`` (the runtime
    parameters named in ``free``, shape (m,), default :attr:`params`).

    A backend's class sets the attributes below and implements the evaluation; the docstrings
    of the methods are this class's (a subclass's method without one inherits it).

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

    (A batch adds a leading axis N to every result.)

    Attributes
    ----------
    n : int
        Number of joints.
    robot : Robot
        The description the model was compiled from.
    robot_name : str
    backend : str
        ``"c"``, ``"numpy"``, ``"jax"`` or ``"casadi"``.
    free : tuple of str
        Names of the runtime parameters, in the order of ``params``.
    has_friction : bool
        Whether the robot has actuators (``tau`` and ``qdd`` include friction).
    info : dict
        How the model was made (see :class:`~krondyn.codegen.numeric_model.NumericModel`).
    """

    backend = ""

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        for name, value in list(vars(cls).items()):
            base = getattr(CompiledModel, name, None)
            if callable(value) and getattr(value, "__doc__", None) is None and base is not None and base.__doc__:
                value.__doc__ = base.__doc__

    def _setup(self, *, robot, free, has_friction: bool, info: dict, n: int) -> None:
        """Set the attributes every backend's model has."""
        self.robot = robot
        self.robot_name = robot.name
        self.free = tuple(free)
        self.has_friction = bool(has_friction)
        self.info = dict(info)
        self.n = int(n)

    # ---- runtime parameters
    @property
    def params(self) -> np.ndarray:
        """Default values of the runtime parameters, shape (m,) (NaN where the robot file gives none:
        then ``params=`` is required)."""
        return np.array(self._default_params(), dtype=float)

    def _default_params(self):
        raise NotImplementedError

    def with_params(self, params) -> "CompiledModel":
        """A model sharing this one's code with other default parameter values.

        Parameters
        ----------
        params : array_like, shape (m,)
        """
        values = np.asarray(params, dtype=float).reshape(-1)
        if values.shape != (len(self.free),):
            raise StateError(f"params: expected {len(self.free)} values ({', '.join(self.free)})")
        return self._with_defaults(values)

    def _with_defaults(self, values: np.ndarray) -> "CompiledModel":
        raise NotImplementedError

    def _link(self, fn, link, default):
        return frame_index(fn, link, default, self.n)

    def __repr__(self):
        free = f", free={len(self.free)}" if self.free else ""
        return f"<{type(self).__name__} {self.robot_name!r} n={self.n}{self._repr_backend()}{free}>"

    def _repr_backend(self) -> str:
        return ""

    # ---- the methods (implemented by each backend)
    def M(self, q, *, params=None):
        r"""Inertia matrix M(q), eq. (28) (with the rotor inertias G²Jm on the diagonal).

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only
            Runtime parameters named in ``free`` (default :attr:`params`).

        Returns
        -------
        ndarray, shape (n, n) or (N, n, n)
        """
        raise NotImplementedError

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
        raise NotImplementedError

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
        raise NotImplementedError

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
        raise NotImplementedError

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
        raise NotImplementedError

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
        raise NotImplementedError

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
        raise NotImplementedError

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
        raise NotImplementedError

    def friction(self, qd, *, params=None):
        r"""Joint friction G²B q̇ + |G|Tc± (Tc+ for q̇ > 0, Tc− for q̇ < 0, 0 at rest), plus the
        sigmoid where an actuator has one (:class:`krondyn.robot.Actuator`).

        Parameters
        ----------
        qd : array_like, shape (n,) or (N, n)
        params : array_like, shape (m,), optional, keyword-only

        Returns
        -------
        ndarray, shape (n,) or (N, n)
            Zero without actuators.
        """
        raise NotImplementedError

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
        raise NotImplementedError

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
        raise NotImplementedError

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
        raise NotImplementedError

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
        raise NotImplementedError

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
        raise NotImplementedError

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
        return self._linear_blocks(dq, dqd, minv)

    def _linear_blocks(self, dq, dqd, minv):
        """(A, B) of :meth:`linearize` from the blocks of :meth:`qdd_derivatives` (NumPy arrays;
        the JAX model builds them with ``jax.numpy``)."""
        n = self.n
        lead = dq.shape[:-2]
        A0 = self.__dict__.get("_A0")
        if A0 is None:
            A0 = np.zeros((2 * n, 2 * n))
            A0[:n, n:] = np.eye(n)
            self.__dict__["_A0"] = A0
        A = np.broadcast_to(A0, lead + (2 * n, 2 * n)).copy()
        A[..., n:, :n] = dq
        A[..., n:, n:] = dqd
        B = np.zeros(lead + (2 * n, n))
        B[..., n:, :] = minv
        return A, B
