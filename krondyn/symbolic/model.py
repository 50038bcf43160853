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

__all__ = ["Model", "derive"]


class _LazySympy:
    """SymPy, imported on first use (keeps ``import krondyn`` cheap)."""

    def __getattr__(self, name):
        import sympy
        return getattr(sympy, name)


sp = _LazySympy()


def to_sympy(m) -> sp.ImmutableMatrix:
    """A SymEngine matrix as a SymPy ImmutableMatrix."""
    return sp.ImmutableMatrix(m.rows, m.cols, [e._sympy_() for e in m])


@dataclass(frozen=True)
class Model:
    """M(q), C(q, q̇), g(q) of a robot, and the stages' results.

    The attributes ``M, C, g, dM_dq, U, V, Mdot, C_christoffel, C_factor, P, K``
    and the per-link tuples ``T_0_i, R_0_i, p_C0_i, omega_i, omega0_i, J_T0_i,
    J_R_i, J_R0_i`` are SymPy objects built on first use. ``dynamics`` holds
    the same quantities in SymEngine, for the numeric stages.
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

    @cached_property
    def q(self):
        return sp.symbols(f"q1:{self.n + 1}")

    @cached_property
    def qd(self):
        return sp.symbols(f"qd1:{self.n + 1}")

    @cached_property
    def M(self) -> sp.ImmutableMatrix:
        """Generalized inertia matrix, eq. (28)."""
        return to_sympy(self.dynamics.M)

    @cached_property
    def C(self) -> sp.ImmutableMatrix:
        """Coriolis/centrifugal matrix by the Kronecker formula, eq. (52)."""
        return to_sympy(self.dynamics.C)

    @cached_property
    def g(self) -> sp.ImmutableMatrix:
        """Gravity vector, eq. (45)."""
        return to_sympy(self.dynamics.g)

    @cached_property
    def dM_dq(self) -> sp.ImmutableMatrix:
        """∂M/∂q in the layout of Definition 2 (n × n²)."""
        return to_sympy(self.dynamics.dM_dq)

    @cached_property
    def U(self) -> sp.ImmutableMatrix:
        """U of eq. (53), equal to Ṁ (eq. 40)."""
        return to_sympy(self.dynamics.U)

    @property
    def Mdot(self) -> sp.ImmutableMatrix:
        """Ṁ = ∂M/∂q (1_n ⊗ q̇), eq. (40)."""
        return self.U

    @cached_property
    def V(self) -> sp.ImmutableMatrix:
        """V of eq. (53)."""
        return to_sympy(self.dynamics.V)

    @cached_property
    def C_christoffel(self) -> sp.ImmutableMatrix:
        """C from Christoffel symbols of the first kind."""
        return to_sympy(self.dynamics.C_christoffel)

    @cached_property
    def C_factor(self) -> sp.ImmutableMatrix:
        """C' = U − Vᵀ/2 of refs [11, 12] (same C q̇ as eq. 52, Ṁ − 2C' not skew)."""
        return to_sympy(self.dynamics.C_factor)

    @cached_property
    def P(self) -> sp.Expr:
        """Potential energy, eq. (17)."""
        return self.dynamics.P._sympy_()

    @cached_property
    def K(self) -> sp.Expr:
        """Kinetic energy ½ q̇ᵀ M q̇, eq. (27)."""
        return self.dynamics.K._sympy_()

    def _links(self, name):
        return tuple(to_sympy(m) for m in getattr(self.kinematics, name))

    T_0_i = cached_property(lambda self: self._links("T_0_i"))
    R_0_i = cached_property(lambda self: self._links("R_0_i"))
    p_0_i = cached_property(lambda self: self._links("p_0_i"))
    p_C0_i = cached_property(lambda self: self._links("p_C0_i"))
    omega_i = cached_property(lambda self: self._links("omega_i"))
    omega0_i = cached_property(lambda self: self._links("omega0_i"))
    J_T0_i = cached_property(lambda self: self._links("J_T0_i"))
    J_R_i = cached_property(lambda self: self._links("J_R_i"))
    J_R0_i = cached_property(lambda self: self._links("J_R0_i"))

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
        n = self.n
        summary = (r"$\text{" + _latex_text(self.robot.name) + r": } n = " + str(n)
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
    work = substitute(robot, keep=keep) if numeric else robot
    return Model(robot=robot, dynamics=dynamics(kinematics(work)), numeric=numeric)
