"""The public symbolic model: the derivation's results as SymPy matrices.

:func:`derive` runs the pipeline robot → :func:`~krondyn.symbolic.kinematics.kinematics`
→ :func:`~krondyn.symbolic.dynamics.dynamics` in SymEngine and returns a frozen
:class:`Model` whose attributes convert lazily to SymPy (so they print as
LaTeX in Jupyter and can be simplified or printed with SymPy's printers).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from .dynamics import Dynamics, dynamics
from .kinematics import Kinematics, kinematics
from ..robot import Robot, substitute

__all__ = ["Model", "SymbolicMatrix", "derive"]


class _LazySympy:
    """SymPy, imported on first use (keeps ``import krondyn`` cheap)."""

    def __getattr__(self, name):
        import sympy
        return getattr(sympy, name)


sp = _LazySympy()


def to_sympy(m) -> sp.ImmutableMatrix:
    """A SymEngine matrix as a SymPy ImmutableMatrix."""
    return sp.ImmutableMatrix(m.rows, m.cols, [e._sympy_() for e in m])


class SymbolicMatrix:
    """A SymEngine matrix seen as a SymPy matrix, converted entry by entry on first use.

    Converting a large SymEngine matrix to SymPy costs far more than deriving it
    (the Panda's C with 70 symbolic inertial parameters: about 5 s against 0.1 s),
    so the model's matrices convert only the entries that are read:
    ``A[i, j]``, iteration and ``len`` work entry by entry; every other SymPy
    matrix attribute or operation (``A.T``, ``A.subs(...)``, ``A * B``,
    ``sympy.simplify(A)``, ``sympy.latex(A)``) converts the whole matrix once
    (:meth:`as_sympy`). :attr:`se` is the SymEngine matrix itself.

    Examples
    --------
    >>> import krondyn
    >>> M = krondyn.derive(krondyn.load("planar2r")).M
    >>> M.shape, type(M[0, 1]).__module__.split(".")[0]
    ((2, 2), 'sympy')
    >>> M.as_sympy() == M.T
    True
    """
    __slots__ = ("se", "_entries", "_full")
    _op_priority = 10.02          # above SymPy's matrices: ``sympy_matrix + A`` comes here


    def __init__(self, m):
        self.se = m
        self._entries = {}
        self._full = None

    @property
    def shape(self) -> tuple[int, int]:
        return (self.se.rows, self.se.cols)

    @property
    def rows(self) -> int:
        return self.se.rows

    @property
    def cols(self) -> int:
        return self.se.cols

    @property
    def free_symbols(self) -> set:
        """The SymPy symbols the entries use (read from SymEngine, no conversion)."""
        return {sp.Symbol(str(s)) for e in self.se for s in e.free_symbols}

    def _entry(self, i: int, j: int):
        rows, cols = self.shape
        if not (-rows <= i < rows and -cols <= j < cols):
            raise IndexError(f"index ({i}, {j}) out of range for a {rows}×{cols} matrix")
        key = (i % rows, j % cols)
        out = self._entries.get(key)
        if out is None:
            out = self._entries[key] = self.se[key]._sympy_()
        return out

    def __getitem__(self, key):
        import operator
        try:
            if isinstance(key, tuple) and len(key) == 2:
                return self._entry(operator.index(key[0]), operator.index(key[1]))
            k = operator.index(key)
        except TypeError:                       # slices and other keys: the SymPy matrix decides
            return self.as_sympy()[key]
        size = self.rows * self.cols
        if not -size <= k < size:
            raise IndexError(f"index {k} out of range for a matrix of {size} entries")
        return self._entry(*divmod(k % size, self.cols))

    def __iter__(self):
        return (self._entry(i, j) for i in range(self.rows) for j in range(self.cols))

    def __len__(self) -> int:
        return self.rows * self.cols

    def as_sympy(self) -> SymbolicMatrix:
        """The whole matrix as a SymPy ImmutableMatrix (converted once)."""
        if self._full is None:
            self._full = sp.ImmutableMatrix(self.rows, self.cols, list(self))
        return self._full

    def _sympy_(self):                           # sympy.sympify(A), so sympy.simplify(A) etc. work
        return self.as_sympy()

    def _latex(self, printer):
        return printer._print(self.as_sympy())

    def __array__(self, dtype=None, copy=None):
        import numpy as np
        return np.array(self.as_sympy().tolist(), dtype=object if dtype is None else dtype)

    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.as_sympy(), name)

    def __repr__(self) -> str:
        return repr(self.as_sympy())

    def __str__(self) -> str:
        return str(self.as_sympy())

    def __eq__(self, other):
        return self.as_sympy() == _full(other)

    def __hash__(self):
        return hash(self.as_sympy())

    def __neg__(self):
        return -self.as_sympy()


def _full(x):
    return x.as_sympy() if isinstance(x, SymbolicMatrix) else x


def _binary(op):
    def f(self, other):
        return op(self.as_sympy(), _full(other))

    def r(self, other):
        return op(_full(other), self.as_sympy())
    return f, r


import operator as _op  # noqa: E402

for _name, _fn in (("add", _op.add), ("sub", _op.sub), ("mul", _op.mul), ("matmul", _op.matmul),
                   ("truediv", _op.truediv), ("pow", _op.pow)):
    _f, _r = _binary(_fn)
    setattr(SymbolicMatrix, f"__{_name}__", _f)
    setattr(SymbolicMatrix, f"__r{_name}__", _r)
del _name, _fn, _f, _r


@dataclass(frozen=True)
class Model:
    """M(q), C(q, q̇), g(q) of a robot, and the stages' results.

    On a floating base M, C, g are over v = [ν, q̇] (nv = n + 6 rows, the base's first: eqs (28),
    (45), (52) with the base's columns and C's Boltzmann–Hamel term,
    :mod:`krondyn.symbolic.floating`); the link frames and Jacobians stay relative to the base.

    The matrices ``M, C, g, dM_dq, U, V, Mdot, C_christoffel, C_factor`` and the
    per-link tuples ``T_0_i, R_0_i, p_C0_i, omega_i, omega0_i, J_T0_i, J_R_i,
    J_R0_i`` are :class:`SymbolicMatrix` views: SymPy entries converted one by one
    on first use (``model.M[0, 1]``), the whole SymPy matrix with
    ``model.M.as_sympy()``, the SymEngine matrix with ``model.M.se``. ``P`` and
    ``K`` are SymPy expressions built on first use. ``dynamics`` holds every
    quantity in SymEngine, for the numeric stages.
    """
    robot: Robot
    dynamics: Dynamics
    numeric: bool = False

    @property
    def kinematics(self) -> Kinematics:
        return self.dynamics.kinematics

    @property
    def n(self) -> int:
        return self.robot.n

    @property
    def nv(self) -> int:
        """The size of M, C, g: n, or n + 6 on a floating base (the base's six velocities first)."""
        return self.robot.nv

    @cached_property
    def q(self):
        return sp.symbols(f"q1:{self.n + 1}")

    @cached_property
    def v(self):
        """The velocity's symbols, M's row order: ``qd1..qdn``, on a floating base after the base's
        ``vx, vy, vz, wx, wy, wz`` (ν in the base frame, :mod:`krondyn.symbolic.floating`)."""
        from .floating import velocities
        return tuple(sp.Symbol(str(s)) for s in velocities(self.robot))

    @cached_property
    def qd(self):
        return sp.symbols(f"qd1:{self.n + 1}")

    @cached_property
    def M(self) -> SymbolicMatrix:
        """Generalized inertia matrix, eq. (28)."""
        return SymbolicMatrix(self.dynamics.M)

    @cached_property
    def C(self) -> SymbolicMatrix:
        """Coriolis/centrifugal matrix by the Kronecker formula, eq. (52)."""
        return SymbolicMatrix(self.dynamics.C)

    @cached_property
    def g(self) -> SymbolicMatrix:
        """Gravity vector, eq. (45)."""
        return SymbolicMatrix(self.dynamics.g)

    @cached_property
    def dM_dq(self) -> SymbolicMatrix:
        """∂M/∂q in the layout of Definition 2 (n × n²)."""
        return SymbolicMatrix(self.dynamics.dM_dq)

    @cached_property
    def U(self) -> SymbolicMatrix:
        """U of eq. (53), equal to Ṁ (eq. 40)."""
        return SymbolicMatrix(self.dynamics.U)

    @property
    def Mdot(self) -> SymbolicMatrix:
        """Ṁ = ∂M/∂q (1_n ⊗ q̇), eq. (40)."""
        return self.U

    @cached_property
    def V(self) -> SymbolicMatrix:
        """V of eq. (53)."""
        return SymbolicMatrix(self.dynamics.V)

    @cached_property
    def C_christoffel(self) -> SymbolicMatrix:
        """C from Christoffel symbols of the first kind."""
        return SymbolicMatrix(self.dynamics.C_christoffel)

    @cached_property
    def C_factor(self) -> SymbolicMatrix:
        """C' = U − Vᵀ/2 of refs [11, 12] (same C q̇ as eq. 52, Ṁ − 2C' not skew)."""
        return SymbolicMatrix(self.dynamics.C_factor)

    @cached_property
    def P(self) -> sp.Expr:
        """Potential energy, eq. (17)."""
        return self.dynamics.P._sympy_()

    @cached_property
    def K(self) -> sp.Expr:
        """Kinetic energy ½ q̇ᵀ M q̇, eq. (27)."""
        return self.dynamics.K._sympy_()

    def _links(self, name):
        return tuple(SymbolicMatrix(m) for m in getattr(self.kinematics, name))

    T_0_i = cached_property(lambda self: self._links("T_0_i"))
    R_0_i = cached_property(lambda self: self._links("R_0_i"))
    p_0_i = cached_property(lambda self: self._links("p_0_i"))
    p_C0_i = cached_property(lambda self: self._links("p_C0_i"))
    omega_i = cached_property(lambda self: self._links("omega_i"))
    omega0_i = cached_property(lambda self: self._links("omega0_i"))
    J_T0_i = cached_property(lambda self: self._links("J_T0_i"))
    J_R_i = cached_property(lambda self: self._links("J_R_i"))
    J_R0_i = cached_property(lambda self: self._links("J_R0_i"))

    @cached_property
    def fk(self) -> tuple:
        """The link frames T_0_i, i = 1 … n (eq. 15), as 4 × 4 :class:`SymbolicMatrix` views
        (the same as :attr:`T_0_i`); the tool frame is :attr:`T_0_tool`."""
        return self.T_0_i

    @cached_property
    def T_0_tool(self) -> SymbolicMatrix:
        """The tool frame T_0_n · T_n_tool (the robot's ``tool`` transform)."""
        return SymbolicMatrix(_tool_frame(self.kinematics, self.work_robot))

    @cached_property
    def work_robot(self) -> Robot:
        """The description the matrices were derived from (values folded in when ``numeric``)."""
        return self.kinematics.robot

    def jacobian(self, link="tool") -> SymbolicMatrix:
        r"""The geometric Jacobian (6 × n) of a frame's origin, in the base frame.

        Rows [linear; angular] (Pinocchio's LOCAL_WORLD_ALIGNED), column j:
        :math:`[z_j \times (p - o_j);\ z_j]` for a revolute joint, :math:`[z_j;\ 0]`
        for a prismatic one, 0 for j not moving the frame's link (after it on a chain, not
        its ancestor on a tree); z_j is joint j's
        axis and o_j a point on it, both in the base frame (eq. 23–24 for a
        frame origin instead of a centre of mass).

        Parameters
        ----------
        link : int or "tool"
            The frame: 1 … n (link frame i) or ``"tool"``. With mimic joints the frames are
            every link's (1 … the number of links) and the columns the n coordinates':
            J = J_full G.

        Examples
        --------
        >>> import krondyn, sympy as sp
        >>> J = krondyn.derive(krondyn.load("planar2r")).jacobian(2)
        >>> J.shape, sp.simplify(J[5, 0]), sp.simplify(J[5, 1])
        ((6, 2), 1, 1)
        """
        from ..errors import OptionError
        n = len(self.robot.links)                 # the frames: every link's (a mimic joint's too)
        if link == "tool":
            index, T = n, _tool_frame(self.kinematics, self.work_robot)
        elif isinstance(link, int) and not isinstance(link, bool) and 1 <= link <= n:
            index, T = link, self.kinematics.T_0_i[link - 1]
        else:
            raise OptionError(f"link: expected an integer 1..{n} or 'tool', got {link!r}")
        return SymbolicMatrix(_frame_jacobian(self.kinematics, self.work_robot, T, index))

    def compact(self):
        """M, C, g in the compact form: common subexpressions named once, C through eq. (52).

        Returns
        -------
        CompactForm
            See :func:`krondyn.symbolic.printing.compact_form` (``definitions``,
            ``derivatives``, ``entries``, ``substituted()``); print it with
            :func:`~krondyn.symbolic.printing.compact_text` and friends.

        Examples
        --------
        >>> import krondyn
        >>> form = krondyn.derive(krondyn.load("planar2r")).compact()
        >>> form.subexpressions > 0, [str(s) for s, _ in form.derivatives][:2]
        (True, ['dM_1_1_1', 'dM_1_1_2'])
        """
        from .printing import compact_form
        n = self.nv
        selection = ([("M", (i, j)) for i in range(n) for j in range(n)]
                     + [("C", (i, j)) for i in range(n) for j in range(n)] + [("g", (i,)) for i in range(n)])
        return compact_form(self.dynamics, selection)

    def _repr_latex_(self) -> str:
        r"""M, C, g as LaTeX for Jupyter, bounded.

        Arms of up to :data:`LATEX_MAX_JOINTS` joints show M (28), C (52) and
        g (45) with each entry in its Fourier form
        (:func:`~krondyn.symbolic.simplify.simplify_matrix`, about a second for
        three joints), provided the LaTeX stays under :data:`LATEX_MAX_CHARS`
        characters; larger models show a one-line summary instead of megabytes
        of LaTeX (print single entries, e.g. ``model.M[0, 0]``, or use
        ``krondyn derive ROBOT --format latex``). Computed once per model.

        >>> import krondyn
        >>> text = krondyn.derive(krondyn.load("planar2r"))._repr_latex_()
        >>> text.startswith(r"$\mathbf{M} =") and r"\mathbf{g} =" in text
        True
        >>> print(krondyn.derive(krondyn.load("panda"))._repr_latex_())
        $\text{panda: } n = 7,\ \mathbf{M}, \mathbf{C} \in \mathbb{R}^{7 \times 7},\ \mathbf{g} \in \mathbb{R}^{7}\ \text{(too large to display: print single entries, e.g. model.M[0, 0])}$
        """
        return self._latex_view

    @cached_property
    def _latex_view(self) -> str:
        n = self.nv
        size = (r"n_v = " if self.robot.floating else "n = ") + str(n)     # a floating base: over v
        summary = (r"$\text{" + _latex_text(self.robot.name) + r": } " + size
                   + r",\ \mathbf{M}, \mathbf{C} \in \mathbb{R}^{" + f"{n} \\times {n}" + r"},\ \mathbf{g} \in "
                   r"\mathbb{R}^{" + str(n) + r"}\ \text{(too large to display: print single entries, "
                   r"e.g. model.M[0, 0])}$")
        if n > LATEX_MAX_JOINTS:
            return summary
        from .simplify import simplify_matrix
        parts = [sp.latex(simplify_matrix(m, self.q)) for m in (self.M, self.C, self.g)]
        text = (r"$\mathbf{M} = " + parts[0] + r",\quad \mathbf{C} = " + parts[1]
                + r",\quad \mathbf{g} = " + parts[2] + "$")
        return text if len(text) <= LATEX_MAX_CHARS else summary


def _tool_frame(kin, robot):
    import symengine as se
    return se.ImmutableMatrix(se.DenseMatrix(kin.T_0_i[-1]) * se.DenseMatrix(4, 4, [e for row in robot.tool for e in row]))


def _frame_jacobian(kin, robot, T, index):
    """6 × n Jacobian of the origin of the frame T (on link *index*), from the joint frames."""
    import symengine as se
    from ..robot import JointType
    n = robot.n
    p = [T[r, 3] for r in range(3)]
    J = se.zeros(6, n)
    support = set(robot.support(index - 1))      # the joints that move the frame's link (κ)
    for j, link in enumerate(robot.links):
        parent = robot.parents[j]
        prev = se.eye(4) if parent is None else se.DenseMatrix(kin.T_0_i[parent])
        W = prev * se.DenseMatrix(4, 4, [e for row in link.origin for e in row])   # the frame joint j moves in
        z = [sum((W[r, c] * link.axis[c] for c in range(3)), se.Integer(0)) for r in range(3)]
        if j in support:
            # joint j's column; a mimic joint's goes, times its multiplier, to its leader's
            # coordinate (J = J_full G)
            c = robot.coordinate_of[j]
            k = robot.joint_rate(j, [se.Integer(1)] * n)            # 1, or the exact multiplier a
            if link.joint is JointType.REVOLUTE:
                d = [p[r] - W[r, 3] for r in range(3)]
                lin = [z[1] * d[2] - z[2] * d[1], z[2] * d[0] - z[0] * d[2], z[0] * d[1] - z[1] * d[0]]
                for r in range(3):
                    J[r, c], J[3 + r, c] = J[r, c] + k * lin[r], J[3 + r, c] + k * z[r]
            else:
                for r in range(3):
                    J[r, c] = J[r, c] + k * z[r]
    return se.ImmutableMatrix(J)


#: :meth:`Model._repr_latex_` shows M, C, g in full up to this many joints ...
LATEX_MAX_JOINTS = 3
#: ... and this many characters of LaTeX; otherwise a summary
LATEX_MAX_CHARS = 40_000


def _latex_text(name: str) -> str:
    """A robot's name for LaTeX's \\text{...}: letters, digits and ``-_. `` kept, ``_`` escaped."""
    kept = "".join(ch for ch in name if ch.isalnum() or ch in "-_. ")
    return kept.replace("_", r"\_") or "robot"


def derive(robot: Robot, *, numeric: bool = False, keep=()) -> Model:
    """Derive the closed-form dynamic model of *robot*.

    Parameters
    ----------
    robot : Robot
        From :func:`krondyn.load`.
    numeric : bool, keyword-only
        Substitute the robot file's parameter values first (names listed in
        *keep* stay symbolic).

    Returns
    -------
    Model
        On a floating base M, C, g are over v = [ν, q̇] (nv = n + 6, the base's velocity in the
        base frame first, Pinocchio's free-flyer): M of the joint angles only, g of the base
        quaternion ``qx, qy, qz, qw`` too, C with the base's Boltzmann–Hamel term
        (:mod:`krondyn.symbolic.floating`).

    Raises
    ------
    KrondynError
        On a floating base, a robot parameter named as one of the base's symbols.

    Examples
    --------
    >>> import krondyn
    >>> import sympy as sp
    >>> model = krondyn.derive(krondyn.load("paper-3link"))
    >>> [sp.simplify(model.M[0, k]) for k in (1, 2)]     # eq. (65): M12 = M13 = 0
    [0, 0]
    >>> model.g[0]
    0
    """
    from ..robot import require_robot
    robot = require_robot(robot)
    work = substitute(robot, keep=keep) if numeric else robot
    if work.floating:
        _require_free_base_symbols(work)
    dyn = dynamics(kinematics(work))
    if _largest_number(work) > SAFE_MAGNITUDE:
        check_finite(dyn)
    return Model(robot=robot, dynamics=dyn, numeric=numeric)


def _require_free_base_symbols(robot: Robot) -> None:
    """A floating base's symbols (:func:`~krondyn.symbolic.floating.base_symbols`) must not
    also be a parameter of *robot*: one clear error naming the first such parameter."""
    from ..errors import KrondynError
    from ..robot import map_expressions
    from .floating import base_symbols
    taken = {str(s) for s in base_symbols()}
    used: set = set()

    def look(e):
        used.update(str(s) for s in e.free_symbols)
        return e
    map_expressions(robot, look)
    clash = sorted(taken & used)
    if clash:
        raise KrondynError(f"{robot.source}: parameter {clash[0]!r}: on a floating base krondyn.derive names the "
                           f"base's symbols {', '.join(sorted(taken))}; rename the parameter")


#: M, C, g multiply a few numbers of the description each (m l², ½ m l² q̇, m g l, G² Jm; rotation
#: entries are at most 1): while none exceeds this in magnitude (six factors and 10^6 terms stay
#: below 1e300), no coefficient can overflow and :func:`check_finite` (which costs about as
#: much as the derivation) is skipped
SAFE_MAGNITUDE = 1e40


def _largest_number(robot: Robot) -> float:
    """The largest magnitude of a number in *robot*'s description (inf if one is not finite)."""
    import symengine as se
    best = [0.0]

    def look(e):
        for atom in e.atoms(se.Number):
            try:
                best[0] = max(best[0], abs(complex(atom)))
            except (TypeError, ValueError, RuntimeError, OverflowError):
                best[0] = float("inf")
        return e

    from ..robot import map_expressions
    map_expressions(robot, look)
    return best[0]


def check_finite(dyn: Dynamics) -> None:
    """Raise :class:`~krondyn.errors.NonFiniteError` if a number in M, C or g is
    infinite or NaN (SymEngine's ``oo``, ``zoo``, ``nan``: a coefficient that overflowed
    once huge parameter values were multiplied), naming the first such entry."""
    import cmath

    import symengine as se

    from ..errors import NonFiniteError
    for name in ("M", "C", "g"):
        mat = getattr(dyn, name)
        for r in range(mat.rows):
            for c in range(mat.cols):
                for atom in mat[r, c].atoms(se.Number):
                    try:
                        ok = cmath.isfinite(complex(atom))
                    except (TypeError, ValueError, RuntimeError, OverflowError):
                        ok = False
                    if not ok:
                        where = f"{r + 1}" if mat.cols == 1 else f"{r + 1},{c + 1}"
                        raise NonFiniteError(f"{dyn.robot.source}: {name}[{where}]: a coefficient is {atom} "
                                             "(an overflow: parameter values too large?)")
