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

import textwrap

import numpy as np
import symengine as se

from ..errors import StateError
from .escape import python_text

__all__ = ["CompiledModel", "frame_index", "check_states", "check_params", "METHODS", "EXTRA_METHODS"]

#: methods of the main part (built by compile)
METHODS = ("M", "C", "g", "MCg", "tau", "qdd", "Mdot", "dM_dq", "friction")
#: methods of the part built on first use (codegen/extras.py)
EXTRA_METHODS = ("fk", "jacobian", "jacobian_dot_qd", "tau_derivatives", "qdd_derivatives")
#: quantities composed in the front from the methods above (the centre of mass)
FRONT_METHODS = ("com", "com_jacobian", "mass", "centroidal_map", "centroidal_map_dot_v")


def frame_index(fn: str, link, default: int, n: int, last: int | None = None) -> int:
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
    last : int, optional
        The largest integer taken (default *n*): a backend's kernels also take the frame
        numbers the front resolves names to (n + 1 the tool, n + 2 … the named frames).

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
        raise StateError(f"{fn}: link: no frame {python_text(link[:60])!r}: expected an integer 1..{n}, 'tool' "
                         "or the name of a link or a frame (robot.links, robot.frames)")
    if isinstance(link, (bool, float)) or not hasattr(link, "__index__"):
        raise StateError(f"{fn}: link: expected an integer 1..{n} or 'tool'")
    v = link.__index__()
    if not 1 <= v <= (n if last is None else last):
        raise StateError(f"{fn}: link: {v} is out of range: expected 1..{n} or 'tool'")
    return v


def _mimic_expand(fn: str, x, G, b, n: int, name: str):
    """G x (+ b): a state of the n coordinates as the full robot's (numbers, JAX arrays, CasADi)."""
    module = type(x).__module__
    if module.startswith("casadi"):
        import casadi as ca
        out = ca.mtimes(ca.DM(G), x)
        return out if b is None else out + ca.DM(b)
    if module.startswith("jax"):
        import jax.numpy as jnp
        x = check_states(fn, (name,), (x,), n, asarray=jnp.asarray, finite=False)[0]
    else:
        x = check_states(fn, (name,), (x,), n)[0]
    out = x @ G.T
    return out if b is None else out + b


def _cross(a, b, xp):
    """a × b over the last axis (NumPy or jax.numpy)."""
    return xp.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _rotate(R, p):
    """R p for rotations R (..., 3, 3) and vectors p (..., 3), as three products and two sums per
    entry in a fixed order (the same bits for one frame and for a stack of frames)."""
    return R[..., :, 0] * p[..., None, 0] + R[..., :, 1] * p[..., None, 1] + R[..., :, 2] * p[..., None, 2]


def _cross_columns(W, r, xp):
    """Each column of W (..., 3, n) crossed with r (..., 3): (..., 3, n)."""
    r = r[..., :, None]
    return xp.stack([W[..., 1, :] * r[..., 2, :] - W[..., 2, :] * r[..., 1, :],
                     W[..., 2, :] * r[..., 0, :] - W[..., 0, :] * r[..., 2, :],
                     W[..., 0, :] * r[..., 1, :] - W[..., 1, :] * r[..., 0, :]], axis=-2)


def _shape_text(shape) -> str:
    return "(" + ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"


def _real_array(fn: str, name: str, x, asarray):
    """*x* as a real float array (integers converted), or the one-line error naming *name*."""
    try:
        a = asarray(x)
        if a.dtype.kind not in "fc":
            a = a.astype(float)
    except (TypeError, ValueError):
        raise StateError(f"{fn}: {name}: not an array of numbers") from None
    if a.dtype.kind == "c":
        raise StateError(f"{fn}: {name}: not an array of numbers")
    return a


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
        a = _real_array(fn, name, x, asarray)
        if a.ndim not in (1, 2) or a.shape[-1] != n:
            raise StateError(f"{fn}: {name}: expected shape ({n},) or (N, {n}), got {_shape_text(a.shape)}")
        if shape is None:
            shape = a.shape
        elif a.shape != shape:
            raise StateError(f"{fn}: {name}: expected shape {_shape_text(shape)} like the first argument")
        if finite and not np.isfinite(a).all():
            bad = np.argwhere(~np.isfinite(a))[0]
            at = f"{bad[0]}" if a.ndim == 1 else f"[{bad[0]}, {bad[1]}]"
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
    p = _real_array(fn, "params", params, asarray)
    if p.shape != (m,):
        raise StateError(f"{fn}: params: expected {m} values (the names in free)")
    if finite and not np.isfinite(p).all():
        raise StateError(f"{fn}: params: {names[np.flatnonzero(~np.isfinite(p))[0]]} is not finite")
    return p


def _sections(states: str, returns: str, *, link: str | None = None, raises: str | None = None):
    """Give a method of :class:`CompiledModel` its Parameters, Returns (and Raises) sections:
    the states *states* (``"q, qd"``), the frame argument *link* (its description) and
    ``params``, written once for every method."""
    arrays = "array_like, shape (n,) or (N, n)"
    link = f"link : None, int or str, optional\n{textwrap.indent(link, '    ')}\n" if link else ""
    text = (f"\n\nParameters\n----------\n{states} : {arrays}\n{link}"
            "params : array_like, shape (m,), optional, keyword-only\n"
            "    Runtime parameters named in ``free`` (default :attr:`params`).\n"
            f"\nReturns\n-------\n{returns}\n")
    if raises:
        text += f"\nRaises\n------\n{raises}\n"

    def document(f):
        f.__doc__ = f.__doc__.rstrip() + textwrap.indent(text, " " * 8) + " " * 8
        return f
    return document


#: what a frame argument names (fk, jacobian, jacobian_dot_qd)
_FRAME = ("An integer 1..n: link frame i (the paper's numbering); a name: a link's\n"
          "(``robot.links[i - 1].name``) or a frame's of :attr:`Robot.frames <krondyn.robot.Robot.frames>`\n"
          "(``\"tool\"``, a URDF link merged through a fixed joint, a ``frames:`` entry).")
_FRAME_ERRORS = "StateError\n    A frame out of range or unknown, a state of the wrong shape."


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
        out = self._with_defaults(values)
        if self._mimic is not None:
            out._mimic = self._mimic
        return out

    def _with_defaults(self, values: np.ndarray) -> "CompiledModel":
        raise NotImplementedError

    def _link(self, fn, link, default):
        return frame_index(fn, link, default, self.n, self._frame_count())

    def __repr__(self):
        free = f", free={len(self.free)}" if self.free else ""
        return f"<{type(self).__name__} {self.robot_name!r} n={self.n}{self._repr_backend()}{free}>"

    def _repr_backend(self) -> str:
        return ""

    # ---- the methods (implemented by each backend)
    @_sections("q", "ndarray, shape (n, n) or (N, n, n)")
    def M(self, q, *, params=None):
        r"""Inertia matrix M(q), eq. (28) (with the rotor inertias G²Jm on the diagonal)."""
        raise NotImplementedError

    @_sections("q, qd", "ndarray, shape (n, n) or (N, n, n)")
    def C(self, q, qd, *, params=None):
        r"""Coriolis/centrifugal matrix C(q, q̇), eq. (52) (Ṁ − 2C skew-symmetric)."""
        raise NotImplementedError

    @_sections("q", "ndarray, shape (n,) or (N, n)")
    def g(self, q, *, params=None):
        r"""Gravity vector g(q), eq. (45)."""
        raise NotImplementedError

    @_sections("q, qd", "tuple of ndarray\n    M (n, n), C (n, n), g (n,); with a leading axis N for a batch.")
    def MCg(self, q, qd, *, params=None):
        r"""(M, C, g) from one call (one kinematic pass)."""
        raise NotImplementedError

    @_sections("q, qd, qdd", "ndarray, shape (n,) or (N, n)")
    def tau(self, q, qd, qdd, *, params=None):
        r"""Inverse dynamics τ = M q̈ + C q̇ + g (+ friction, eq. 46, with actuators)."""
        raise NotImplementedError

    @_sections("q, qd, tau", "ndarray, shape (n,) or (N, n)", raises="StateError\n    M(q) is not positive definite.")
    def qdd(self, q, qd, tau, *, params=None):
        r"""Forward dynamics: q̈ solving M q̈ = τ − C q̇ − g − τ_f (Cholesky; no inverse)."""
        raise NotImplementedError

    @_sections("q, qd", "ndarray, shape (n, n) or (N, n, n)")
    def Mdot(self, q, qd, *, params=None):
        r"""Ṁ(q, q̇) = C + Cᵀ (eq. 55)."""
        raise NotImplementedError

    @_sections("q", "ndarray, shape (n, n²) or (N, n, n²)")
    def dM_dq(self, q, *, params=None):
        r"""∂M/∂q in the layout of Definition 2: column j n + k holds ∂M[:, j]/∂q_k."""
        raise NotImplementedError

    @_sections("qd", "ndarray, shape (n,) or (N, n)\n    Zero without actuators.")
    def friction(self, qd, *, params=None):
        r"""Joint friction G²B q̇ + |G|Tc± (Tc+ for q̇ > 0, Tc− for q̇ < 0, 0 at rest), plus the
        sigmoid where an actuator has one (:class:`krondyn.robot.Actuator`)."""
        raise NotImplementedError

    @_sections("q", "ndarray\n    (n, 4, 4) or (N, n, 4, 4) for ``link=None``; (4, 4) or (N, 4, 4) for one frame.",
               link="None (the default): every link frame i = 1..n. " + _FRAME, raises=_FRAME_ERRORS)
    def fk(self, q, link=None, *, params=None):
        r"""Forward kinematics: the frames T_0_i (eq. 15) in the base frame (of a named frame
        T_0_i · X, X its fixed transform from its link's frame)."""
        if self._mimic is not None:
            return self._mimic_frames("fk", (q,), link, params)
        return self._fk(q, self._resolve("fk", link), params=params)

    @_sections("q", "ndarray, shape (6, n) or (N, 6, n)", link='``"tool"`` (the default) or ' + _FRAME,
               raises=_FRAME_ERRORS)
    def jacobian(self, q, link="tool", *, params=None):
        r"""The geometric Jacobian of a frame's origin (eq. 23–24), in the base frame.

        Rows [linear velocity of the origin; angular velocity], both expressed in
        the base frame (Pinocchio's LOCAL_WORLD_ALIGNED): column j is
        [z_j × (p − o_j); z_j] for a revolute joint, [z_j; 0] for a prismatic one,
        0 for joints that do not move the frame's link."""
        if self._mimic is not None:
            return self._mimic_frames("jacobian", (q,), link, params)
        return self._jacobian(q, self._resolve("jacobian", link, "tool"), params=params)

    @_sections("q, qd", "ndarray, shape (6,) or (N, 6)", link='As :meth:`jacobian`.', raises=_FRAME_ERRORS)
    def jacobian_dot_qd(self, q, qd, link="tool", *, params=None):
        r"""J̇ q̇: the frame origin's classical acceleration at q̈ = 0 (rows as :meth:`jacobian`).

        Of a named frame at r = R_0_i p from the origin of its link i (p its fixed offset):
        a = a_i + α × r + ω × (ω × r), α = J̇_R q̇ and ω = J_R q̇ of link i."""
        if self._mimic is not None:
            return self._mimic_frames("jacobian_dot_qd", (q, qd), link, params)
        return self._jacobian_dot_qd(q, qd, self._resolve("jacobian_dot_qd", link, "tool"), params=params)

    #: the most frames one call of :meth:`jacobians` takes
    MAX_JACOBIANS = 4096

    def jacobians(self, q, links, *, params=None):
        r"""The Jacobians of several frames at once, stacked: contact Jacobians of feet or fingers.

        Each is :meth:`jacobian` of that frame — the same numbers, bit for bit (rows [linear
        velocity of the origin; angular velocity], in the base frame). For one state the C,
        NumPy and JAX models make one kinematic pass for all of them (the ``fk`` program, from
        which the Jacobian of every link frame is read, and a named frame's from its link's),
        where k calls of :meth:`jacobian` make k passes; a batch, for which that pass over every
        frame costs more memory traffic than it saves, and the CasADi model (whose functions are
        graphs, made once per frame) take them frame by frame.

        Parameters
        ----------
        q : array_like, shape (n,) or (N, n)
        links : list or tuple of int or str
            1 to :attr:`MAX_JACOBIANS` frames, each as :meth:`jacobian`'s *link*: an integer
            1..n, ``"tool"``, or the name of a link or of a frame of :attr:`Robot.frames
            <krondyn.robot.Robot.frames>`.
        params : array_like, shape (m,), optional, keyword-only
            Runtime parameters named in ``free`` (default :attr:`params`).

        Returns
        -------
        ndarray, shape (k, 6, n) or (N, k, 6, n)
            In the order of *links*; ``J.reshape(6 * k, n)`` of one state is the stacked
            (6k × n) contact Jacobian. CasADi symbols give the (6k × n) matrix.

        Raises
        ------
        StateError
            *links* not a list or tuple (one name is not), empty or too long; a frame out of
            range or unknown; a state of the wrong shape.

        Examples
        --------
        >>> import numpy as np, krondyn
        >>> model = krondyn.compile(krondyn.load("planar2r"), backend="numpy", cache=False)
        >>> J = model.jacobians(np.zeros(2), [1, "tool"])
        >>> J.shape, bool(np.array_equal(J[1], model.jacobian(np.zeros(2))))
        ((2, 6, 2), True)
        """
        if not isinstance(links, (list, tuple)):
            raise StateError(f"jacobians: links: expected a list or tuple of frames (integers 1..{len(self.robot.links)}, "
                             f"'tool' or names), got {type(links).__name__}")
        if not 1 <= len(links) <= self.MAX_JACOBIANS:
            raise StateError(f"jacobians: links: {len(links)} frames: expected 1 to {self.MAX_JACOBIANS}")
        if self._mimic is not None:
            return self._mimic_frames("jacobians", (q,), list(links), params)
        frames = self._frame_numbers("jacobians", links)
        every = getattr(self, "_jacobian_all", None)
        # one pass for one state (the fk program's every frame, then the rows asked); a batch pays
        # for the every-frame pass in memory, so it takes a call per frame
        # (benchmarks/bench_contacts.py, docs/benchmarks.md)
        if every is None or type(q).__module__.startswith("casadi") or np.ndim(q) != 1:
            Js = [self._jacobian(q, int(f), params=params) for f in frames]
            if any(type(J).__module__.startswith("casadi") for J in Js):
                import casadi as ca
                return ca.vertcat(*Js)
            return (np if isinstance(Js[0], np.ndarray) else self._xp).stack(Js, axis=-3)
        JA = every(q, params=params)                      # (frames, 6, n): links, tool, named frames
        return JA[frames - 1]

    @_sections("q, qd, qdd", "(dtau_dq, dtau_dqd) : ndarrays, shape (n, n) or (N, n, n)\n"
                             "    Entry [i, j] is ∂τ_i/∂q_j (∂τ_i/∂q̇_j).")
    def tau_derivatives(self, q, qd, qdd, *, params=None):
        r"""∂τ/∂q and ∂τ/∂q̇ of :meth:`tau` (∂τ/∂q̈ is M), exact.

        Generated by forward-mode differentiation of the Newton–Euler program
        (``docs/codegen.md``). Friction is included as in ``tau``: the viscous
        G²B on ∂τ/∂q̇'s diagonal; the Coulomb term is piecewise constant in q̇,
        so its derivative is taken as 0 everywhere (also at q̇ = 0, where it
        jumps)."""
        raise NotImplementedError

    @_sections("q, qd, tau", "(dqdd_dq, dqdd_dqd, dqdd_dtau) : ndarrays, shape (n, n) or (N, n, n)")
    def qdd_derivatives(self, q, qd, tau, *, params=None):
        r"""∂q̈/∂q, ∂q̈/∂q̇ and ∂q̈/∂τ of :meth:`qdd`, exact.

        With q̈ = qdd(q, q̇, τ): ∂q̈/∂x = −M⁻¹ ∂τ/∂x at (q, q̇, q̈) and ∂q̈/∂τ =
        M⁻¹, each by solves with the Cholesky factor of M (friction as in
        :meth:`tau_derivatives`)."""
        raise NotImplementedError

    # ---- mimic joints (codegen/mimic.py): every frame from the model of the full robot
    #: of a robot with mimic joints: () → the model of the same backend of its full robot (every
    #: joint independent, :meth:`Robot.without_mimic`), made on first use and shared by
    #: :meth:`with_params`' models
    _mimic = None

    def _mimic_frames(self, fn: str, states, link, params, *, takes_link: bool = True):
        """fk / jacobian / jacobian_dot_qd / jacobians of any frame, com / com_jacobian, at
        q_full = G q + b, q̇_full = G q̇: J = J_full G, J̇ q̇ = J̇_full q̇_full — with the array's
        own operations, so that ``jax.jit`` / ``vmap`` and CasADi's symbols go through."""
        G, b = self.__dict__.get("_mimic_map") or self.__dict__.setdefault(
            "_mimic_map", tuple(np.array(a, dtype=float) for a in self.robot.mimic_map()))
        full = self._mimic()
        p = self._default_params() if params is None else params
        names = ("q", "qd")
        expanded = [_mimic_expand(fn, x, G, b if k == 0 else None, self.n, names[k]) for k, x in enumerate(states)]
        out = getattr(full, fn)(*expanded, *((link,) if takes_link else ()), params=p)
        if fn not in ("jacobian", "jacobians", "com_jacobian", "centroidal_map"):
            return out
        if type(out).__module__.startswith("casadi"):
            import casadi as ca
            return ca.mtimes(out, ca.DM(G))
        return out @ G

    # ---- frames: names resolved here, once, for every backend (whose kernels evaluate the link
    # frames 1..n, the tool n + 1 and the named frames n + 2 … of the fk program, codegen/taskspace.py)
    _xp = np

    def _resolve(self, fn, link, default=None):
        """The frame number the backends' kernels take for *link*: None (*default*), an integer
        1..n (checked here, so that a user's integer never names the tool or a named frame),
        ``"tool"`` (n + 1), a link's name, or the name of the k-th frame of :attr:`Robot.frames`
        (n + 2 + k; a frame's name wins over a link's)."""
        if link is None:
            link = default
            if link is None:
                return None
        if not isinstance(link, str):
            return frame_index(fn, link, 0, self.n)
        names = self.__dict__.get("_names")
        if names is None:
            n = self.n
            names = {lk.name: i + 1 for i, lk in enumerate(self.robot.links)}
            names.update({fr.name: n + 2 + k for k, fr in enumerate(self.robot.frames)})
            names["tool"] = n + 1
            self.__dict__["_names"] = names
        hit = names.get(link)
        if hit is None:
            frame_index(fn, link, 0, self.n)        # the one message for an unknown name
        return hit

    def _frame_numbers(self, fn, links) -> np.ndarray:
        """The frame numbers of *links* (:meth:`_resolve` of each), remembered for the last few
        lists asked (a controller asks for the same feet at every step)."""
        memo = self.__dict__.setdefault("_frame_lists", {})
        try:
            key = tuple((type(link), link) for link in links)      # 1, 1.0 and True are not one key
            hit = memo.get(key)
        except TypeError:                   # an unhashable entry: resolved (and refused) below
            key, hit = None, None
        if hit is None:
            hit = np.array([self._resolve(fn, link, "tool") for link in links], dtype=np.intp)
            if key is not None and len(memo) < 64:
                memo[key] = hit
        return hit

    def _frame_count(self) -> int:
        """How many frames the kernels take: the links, the tool and the named frames."""
        return self.n + 1 + len(self.robot.frames)

    def _numbers(self, exprs, params, what: str) -> np.ndarray:
        """The float values of description expressions *exprs* (a nested list) with the runtime
        parameters *params* (default :attr:`params`)."""
        values = dict(self.robot.values)
        p = check_params(what, params, np.asarray(self._default_params(), dtype=float), self.free)
        values.update(zip(self.free, (float(x) for x in p)))
        sub = {se.Symbol(k): v for k, v in values.items()}
        try:
            out = np.array([[float(e.subs(sub) if e.free_symbols else e) for e in row] for row in exprs])
        except (RuntimeError, TypeError):
            raise StateError(f"{what}: a parameter has no value: pass params=") from None
        if not np.isfinite(out).all():
            raise StateError(f"{what}: not finite with these parameters")
        return out

    # ---- the centre of mass: composed here from fk and the Jacobians of points on the links
    def mass(self, *, params=None) -> float:
        r"""The total mass Σ m_i of the links (with runtime parameters *params*).

        Examples
        --------
        >>> import krondyn
        >>> model = krondyn.compile(krondyn.load("planar2r"), backend="numpy", cache=False)
        >>> float(model.mass()) == sum(model.robot.values[f"m{i}"] for i in (1, 2))
        True
        """
        return float(self._link_masses(params)[0].sum())

    def _link_masses(self, params):
        """(m_i (n,), r_Ci (n, 3) in link frame i) as floats."""
        key = "_mc"
        if params is None and key in self.__dict__:
            return self.__dict__[key]
        rows = [[lk.inertial.mass, *lk.inertial.com] for lk in self.robot.links]
        mc = self._numbers(rows, params, "com")
        out = (mc[:, 0], mc[:, 1:])
        if params is None:
            self.__dict__[key] = out
        return out

    @_sections("q", "ndarray, shape (3,) or (N, 3)")
    def com(self, q, *, params=None):
        r"""The centre of mass of the robot in the base frame, Σ m_i p_Ci / Σ m_i (p_Ci = T_0_i r_Ci,
        eqs. 15, 17), as Pinocchio's ``centerOfMass``."""
        if self._mimic is not None:
            return self._mimic_frames("com", (q,), None, params, takes_link=False)
        xp = self._xp
        m, c = self._link_masses(params)
        T = self._fk(q, None, params=params)                     # (..., n, 4, 4)
        p = T[..., :3, 3] + xp.einsum("...iab,ib->...ia", T[..., :3, :3], xp.asarray(c, dtype=T.dtype))
        return xp.einsum("i,...ia->...a", xp.asarray(m / m.sum(), dtype=T.dtype), p)

    @_sections("q", "ndarray, shape (3, n) or (N, 3, n)")
    def com_jacobian(self, q, *, params=None):
        r"""∂com/∂q = Σ m_i J_T(p_Ci) / Σ m_i, J_T(p_Ci) the linear rows of the Jacobian (eq. 23) of
        link i's centre of mass, as Pinocchio's ``jacobianCenterOfMass``."""
        if self._mimic is not None:
            return self._mimic_frames("com_jacobian", (q,), None, params, takes_link=False)
        xp = self._xp
        m, c = self._link_masses(params)
        T = self._fk(q, None, params=params)
        w = m / m.sum()
        out = 0.0
        for i in range(self.n):
            J = self._jacobian(q, i + 1, params=params)
            r = xp.einsum("...ab,b->...a", T[..., i, :3, :3], xp.asarray(c[i], dtype=T.dtype))
            out = out + w[i] * (J[..., :3, :] + _cross_columns(J[..., 3:, :], r, xp))
        return out

    def _link_inertias(self, params) -> np.ndarray:
        """I_i about link i's centre of mass, in link frame i, (n_links, 3, 3) floats."""
        key = "_inertias"
        if params is None and key in self.__dict__:
            return self.__dict__[key]
        rows = [list(lk.inertial.inertia) for lk in self.robot.links]
        xx, yy, zz, xy, xz, yz = self._numbers(rows, params, "centroidal_map").T
        out = np.stack([np.stack([xx, xy, xz], -1), np.stack([xy, yy, yz], -1), np.stack([xz, yz, zz], -1)], -2)
        if params is None:
            self.__dict__[key] = out
        return out

    def _centroidal_terms(self, q, params):
        """Per link i: (m_i, R_0_i, r_i = R_0_i r_Ci, c_i − c, I_i in the base frame, J_i (6, n)),
        with c the centre of mass."""
        xp = self._xp
        m, rc = self._link_masses(params)
        inertia = self._link_inertias(params)
        T = self._fk(q, None, params=params)                     # (..., n, 4, 4)
        w = xp.asarray(m / m.sum(), dtype=T.dtype)
        r = [_rotate(T[..., i, :3, :3], xp.asarray(rc[i], dtype=T.dtype)) for i in range(len(m))]
        c_i = [T[..., i, :3, 3] + r[i] for i in range(len(m))]
        c = sum(w[i] * c_i[i] for i in range(len(m)))
        out = []
        for i in range(len(m)):
            R = T[..., i, :3, :3]
            Iw = R @ xp.asarray(inertia[i], dtype=T.dtype) @ xp.swapaxes(R, -1, -2)
            out.append((float(m[i]), r[i], c_i[i] - c, Iw, i + 1))
        return out

    @_sections("q", "ndarray, shape (6, n) or (N, 6, n)")
    def centroidal_map(self, q, *, params=None):
        r"""The centroidal momentum matrix A_G: h_G = A_G q̇ is the robot's momentum, [linear;
        angular about the centre of mass], in the base frame, as Pinocchio's
        ``computeCentroidalMap``:
        A_G = Σ_i [m_i J_T(c_i); R_i I_i R_iᵀ J_R_i + m_i (c_i − c) × J_T(c_i)] (c_i link i's
        centre of mass, J_T(c_i) its Jacobian, eqs. 23–24, I_i its inertia). The linear rows are
        :meth:`mass` times :meth:`com_jacobian`."""
        if self._mimic is not None:
            return self._mimic_frames("centroidal_map", (q,), None, params, takes_link=False)
        xp = self._xp
        lin = ang = 0.0
        for m, r, d, Iw, link in self._centroidal_terms(q, params):
            J = self._jacobian(q, link, params=params)
            Jc = J[..., :3, :] + _cross_columns(J[..., 3:, :], r, xp)          # J_T(c_i)
            lin = lin + m * Jc
            ang = ang + Iw @ J[..., 3:, :] - m * _cross_columns(Jc, d, xp)    # d × Jc = −(Jc × d)
        return xp.concatenate([lin, ang], axis=-2)

    @_sections("q, qd", "ndarray, shape (6,) or (N, 6)")
    def centroidal_map_dot_v(self, q, qd, *, params=None):
        r"""Ȧ_G q̇, the rate of the centroidal momentum at q̈ = 0 (Pinocchio's
        ``computeCentroidalMapTimeVariation`` times q̇):
        Σ_i [m_i a_i; R_i I_i R_iᵀ α_i + ω_i × (R_i I_i R_iᵀ ω_i) + m_i (c_i − c) × a_i], with ω_i,
        α_i link i's angular velocity and acceleration and a_i its centre of mass's
        acceleration at q̈ = 0 (:meth:`jacobian_dot_qd` of that point; the term
        Σ m_i (ċ_i − ċ) × ċ_i is 0)."""
        if self._mimic is not None:
            return self._mimic_frames("centroidal_map_dot_v", (q, qd), None, params, takes_link=False)
        xp = self._xp
        lin = ang = 0.0
        for m, r, d, Iw, link in self._centroidal_terms(q, params):
            J = self._jacobian(q, link, params=params)
            a = self._jacobian_dot_qd(q, qd, link, params=params)          # [a_origin; α]
            v = xp.einsum("...an,...n->...a", J, xp.asarray(qd, dtype=J.dtype))
            w, alpha = v[..., 3:], a[..., 3:]
            ac = a[..., :3] + _cross(alpha, r, xp) + _cross(w, _cross(w, r, xp), xp)
            Iw_w = xp.einsum("...ab,...b->...a", Iw, w)
            lin = lin + m * ac
            ang = (ang + xp.einsum("...ab,...b->...a", Iw, alpha) + _cross(w, Iw_w, xp)
                   + m * _cross(d, ac, xp))
        return xp.concatenate([lin, ang], axis=-1)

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
