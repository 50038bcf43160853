r"""The regressor: τ = Y(q, q̇, q̈) θ, linear in the standard parameters θ, and the base parameters.

Derived from the same Lagrangian as :mod:`krondyn.symbolic.dynamics`, rewritten so that it is
linear in the parameters (see ``docs/identification.md`` for the conventions).

Standard parameters of link i (frame i, in this order)
    ``m{i}``; the first moments h = m r_C: ``h{i}x h{i}y h{i}z``; the inertia tensor about
    the **origin of link frame i** (axes of frame i), entries
    ``IO{i}xx IO{i}yy IO{i}zz IO{i}xy IO{i}xz IO{i}yz`` (I_O = I_C + m S(r_C)ᵀS(r_C), parallel
    axes; the names follow :data:`krondyn.robot.STANDARD_FIELDS`); then, where the link has an actuator, the motor-side ``Jm{i} B{i} Tcp{i} Tcn{i}``
    (rotor inertia, viscous friction, Coulomb friction Tc⁺ and Tc⁻); then, where the actuator
    has a sigmoid friction (φ1, φ2, φ3), its amplitude ``Fs{i}`` = φ1 (joint side).

Kinetic and potential energy, linear in θ
    With p_O, R the origin and rotation of frame i, ω_i its angular velocity in frame i,
    v_O = J_O q̇ (J_O = ∂p_O/∂q) and ω_i = J_R q̇ (paper eq. 25), the centre of mass moves
    with v_C = v_O + R S(ω_i) r_C, so that

    .. math::
       K_i = \tfrac12 m\,\mathbf v_O^T\mathbf v_O - \mathbf v_O^T\mathbf R\,\mathbf S(\mathbf h)\,\boldsymbol\omega_i
             + \tfrac12\boldsymbol\omega_i^T\mathbf I_O\boldsymbol\omega_i,\qquad
       P_i = -\mathbf g_0^T(m\,\mathbf p_O + \mathbf R\,\mathbf h)

    and M(θ) = Σ_k θ_k M_k with

    * m: :math:`\mathbf J_O^T\mathbf J_O`,
    * h_a: :math:`-(\mathbf A_a + \mathbf A_a^T)`, :math:`\mathbf A_a = \mathbf J_O^T\mathbf R\,\mathbf S(\mathbf e_a)\mathbf J_R`,
    * I_O entries: :math:`\mathbf J_R^T\mathbf E\,\mathbf J_R` (E the symmetric unit tensor of the entry),
    * Jm: G² on the diagonal entry (i, i).

    Each column of Y is τ_k = M_k q̈ + C_k q̇ + g_k, C_k from M_k by the Kronecker formula (52),
    :math:`\mathbf C_k = \tfrac12(\mathbf U_k + \mathbf V_k - \mathbf V_k^T)`,
    :math:`\mathbf U_k = \tfrac{\partial\mathbf M_k}{\partial\mathbf q}(\mathbf 1_n\otimes\dot{\mathbf q})`,
    :math:`\mathbf V_k = \tfrac{\partial\mathbf M_k}{\partial\mathbf q}(\dot{\mathbf q}\otimes\mathbf 1_n)` (eq. 53),
    g_k = (∂P_k/∂q)ᵀ (eq. 45). Friction columns: B: G² q̇_i; Tc⁺: |G| [q̇_i > 0]; Tc⁻: |G| [q̇_i < 0]
    (zero at rest); Fs: σ(q̇_i) = 1/(1 + e^(−φ2(q̇_i+φ3))) − 1/(1 + e^(−φ2φ3)), evaluated as
    (tanh(φ2(q̇_i+φ3)/2) − tanh(φ2φ3/2))/2. The sigmoid is linear in φ1 only: φ2 and φ3 are the
    robot file's values (they must be numbers), and identification estimates φ1 given them.

Numerics
    Two ways to the same Y (``method=``; the default ``"auto"`` takes ``"symbolic"`` up to
    :data:`AUTO_SYMBOLIC_JOINTS` joints, where it is quick, and ``"compiled"`` above):

    * ``"compiled"``: τ is linear in θ, so each column is Y_k = ∂τ/∂θ_k, read off the
      compiled model's τ (the spatial Newton–Euler program of :func:`krondyn.compile`, with the
      inertial parameters as runtime inputs, ``free="inertial"``) at 1 + 10 n parameter points:
      τ(0) (no link), m = 1 (the mass column), m = 1 with r_C = e_a and I_C = −m S(e_a)ᵀS(e_a)
      (first moment h = e_a, I_O = 0; minus the mass column), and I_C = E (the entry's unit
      tensor). The differences are exact up to round-off (the function is linear). Work and memory
      grow as n² per state: a 14-joint chain takes seconds (``docs/security.md``).
    * ``"symbolic"``: SymEngine derives the link kinematics R, J_O, J_R and their ∂/∂q
      (Definition 2) with the robot's numbers folded in, and ``Lambdify(cse=True)`` evaluates them;
      M_k, ∂M_k/∂q (by the product rule, Theorem 1), g_k and the Kronecker products of (53) are
      then assembled with NumPy for a whole batch of states. The expressions grow quickly with the
      chain, so it is refused above :data:`MAX_SYMBOLIC_JOINTS` joints.

    The actuator columns (Jm, B, Tc±, Fs) are written out in both. :func:`linear_dynamics` gives
    the same M(θ), P(θ) symbolically.

Base parameters
    :meth:`Regressor.base_parameters` (the computation is in :mod:`krondyn.ident.base`).

>>> import krondyn
>>> reg = krondyn.regressor(krondyn.load("planar2r"))
>>> reg.names[:5]
('m1', 'h1x', 'h1y', 'h1z', 'IO1xx')
>>> base = reg.base_parameters()
>>> base.count
6
>>> base.expressions[0]
'h1x + m1 + m2'
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import symengine as se

from ..errors import KrondynError, NonFiniteError, StateError
from ..symbolic.kinematics import kinematics, skew
from ..symbolic.matcalc import column, matrix_derivative
from ..robot import ACTUATOR_FIELDS, SIGMOID_FIELD, STANDARD_FIELDS, Robot, parameter_name, substitute
from .base import base_parameters

__all__ = ["Regressor", "regressor", "linear_dynamics", "parameter_names",
           "standard_parameters", "standard_from_inertial", "inertial_from_standard"]


_CHUNK = 128  # states per NumPy batch (bounds the memory of ∂M_k/∂q)
#: The symbolic regressor (``method="symbolic"``) is refused for longer chains: its expressions
#: grow quickly with n (a 6-joint random chain takes ~10 s, 10 joints minutes).
MAX_SYMBOLIC_JOINTS = 7
#: ``method="auto"`` uses the symbolic regressor up to this many joints (it builds in well under
#: a second there, without a compiler), the compiled one above.
AUTO_SYMBOLIC_JOINTS = 4
#: The most joints a regressor is built for (the compiled path: a cold build compiles the chain
#: with 10 n runtime inputs, ~60 s at 30 joints on 2 busy cores; then 10 n + 1 evaluations of τ
#: per state, Y of n × (10 n + …) entries per state).
MAX_REGRESSOR_JOINTS = 32
#: The most entries (states × n × p) one call of :meth:`Regressor.Y` returns (8 bytes each: 256 MB).
MAX_Y_ENTRIES = 32_000_000


def parameter_names(robot: Robot) -> tuple[str, ...]:
    """Names of the standard parameters θ of *robot*, in order (see the module docstring).

    >>> import warnings, krondyn
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", krondyn.PhysicalWarning)   # the PUMA's m1 = 0
    ...     puma = krondyn.load("puma560")
    >>> parameter_names(puma)[10:16]
    ('Jm1', 'B1', 'Tcp1', 'Tcn1', 'm2', 'h2x')
    """
    names = []
    for i, link in enumerate(robot.links, start=1):
        names += [parameter_name(q, i, a) for q, a in STANDARD_FIELDS]
        if link.actuator is not None:
            names += [parameter_name(q, i, a) for q, a in ACTUATOR_FIELDS]
            if link.actuator.sigmoid is not None:
                names.append(parameter_name(SIGMOID_FIELD[0], i, SIGMOID_FIELD[1]))
    return tuple(names)


def standard_from_inertial(mass, com, inertia) -> np.ndarray:
    """A link's ten standard parameters from mass, centre of mass and inertia about it.

    Parameters
    ----------
    mass : float
    com : array_like, shape (3,)
        r_C in the link frame.
    inertia : array_like, shape (6,) or (3, 3)
        I_C, entries (xx, yy, zz, xy, xz, yz) or the tensor.

    Returns
    -------
    ndarray, shape (10,)
        (m, m r_C, I_O entries (xx, yy, zz, xy, xz, yz)), I_O = I_C + m S(r_C)ᵀ S(r_C).

    >>> standard_from_inertial(2.0, [0.5, 0, 0], [0.1, 0.2, 0.3, 0, 0, 0]).round(6).tolist()
    [2.0, 1.0, 0.0, 0.0, 0.1, 0.7, 0.8, 0.0, 0.0, 0.0]
    """
    m = float(mass)
    c = np.asarray(com, dtype=float).reshape(3)
    I = _tensor(inertia)
    IO = I + m * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([m, *(m * c), IO[0, 0], IO[1, 1], IO[2, 2], IO[0, 1], IO[0, 2], IO[1, 2]])


def inertial_from_standard(theta) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia about it (3×3) from a link's ten standard parameters.

    The inverse of :func:`standard_from_inertial`; needs m ≠ 0.
    """
    th = np.asarray(theta, dtype=float).reshape(10)
    m = th[0]
    if m == 0:
        raise ValueError("inertial_from_standard: zero mass has no centre of mass")
    c = th[1:4] / m
    IO = _tensor(th[4:10])
    return m, c, IO - m * (c @ c * np.eye(3) - np.outer(c, c))


def _tensor(inertia) -> np.ndarray:
    a = np.asarray(inertia, dtype=float)
    if a.shape == (3, 3):
        return a
    xx, yy, zz, xy, xz, yz = a.reshape(6)
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def _value(expr, values: dict) -> float:
    if expr.free_symbols:
        if not all(str(s) in values for s in expr.free_symbols):
            return math.nan
        expr = expr.subs({se.Symbol(k): v for k, v in values.items()})
    return float(expr)


def standard_parameters(robot: Robot) -> np.ndarray:
    """θ of *robot* from its inertial and actuator values (NaN where a value is not given).

    Returns
    -------
    ndarray, shape (p,), in the order of :func:`parameter_names`.
    """
    values = robot.values
    out = []
    for link in robot.links:
        ine = link.inertial
        nums = [_value(e, values) for e in (ine.mass, *ine.com, *ine.inertia)]
        if any(math.isnan(x) for x in nums):
            out += [math.nan] * 10
        else:
            std = list(standard_from_inertial(nums[0], nums[1:4], nums[4:10]))
            if not all(math.isfinite(x) for x in std):
                raise NonFiniteError(f"{robot.source}: {link.name}: its standard parameters (m, m c, I + m [c]x^T [c]x) "
                                     "overflow (huge inertial values?)")
            out += std
        a = link.actuator
        if a is not None:
            out += [_value(e, values) for e in (a.rotor_inertia, a.viscous, *a.coulomb)]
            if a.sigmoid is not None:
                out.append(_value(a.sigmoid[0], values))
    return np.array(out, dtype=float)


def _geometry_symbols(robot: Robot) -> set[str]:
    """Names used by the geometry, gravity and gear ratios (what the regressor depends on)."""
    names: set[str] = set()
    for e in robot.gravity:
        names.update(str(s) for s in e.free_symbols)
    for link in robot.links:
        for e in (*(x for row in (*link.origin, *link.tip) for x in row), *link.axis):
            names.update(str(s) for s in e.free_symbols)
        if link.actuator is not None:
            names.update(str(s) for s in link.actuator.gear_ratio.free_symbols)
            for e in (link.actuator.sigmoid or ())[1:]:          # φ2, φ3: not linear
                names.update(str(s) for s in e.free_symbols)
    return names


def linear_dynamics(robot: Robot):
    """M(θ) and P(θ) of *robot* as SymEngine expressions, linear in the standard parameters.

    The derivation of the module docstring, done symbolically (any parameter values of the
    robot stay as they are; call :func:`krondyn.substitute` first to fold them in).

    Returns
    -------
    M : symengine matrix, shape (n, n)
    P : symengine expression
    theta : tuple of Symbol
        The standard parameters, named as :func:`parameter_names`.
    """
    names = parameter_names(robot)
    clash = sorted(_geometry_symbols(robot) & set(names))
    if clash:
        raise KrondynError(f"{robot.source}: the geometry uses {', '.join(clash)}, a name of a standard "
                           "parameter; rename it or substitute its value first")
    kin = kinematics(robot)
    n, q = robot.n, robot.q
    qv = se.DenseMatrix(list(q))
    g0 = column(list(robot.gravity))
    theta = tuple(se.Symbol(s) for s in names)
    M = se.zeros(n, n)
    P = se.Integer(0)
    k = 0
    for i, link in enumerate(robot.links):
        m, hx, hy, hz, xx, yy, zz, xy, xz, yz = theta[k:k + 10]
        k += 10
        h = column([hx, hy, hz])
        IO = se.DenseMatrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        pO, R = se.DenseMatrix(kin.p_0_i[i]), se.DenseMatrix(kin.R_0_i[i])
        JO, JR = pO.jacobian(qv), se.DenseMatrix(kin.J_R_i[i])
        A = JO.T * R * skew(h) * JR
        M = M + JO.T * JO * m + JR.T * IO * JR - A - A.T
        P = P - (g0.T * (pO * m + R * h))[0, 0]
        if link.actuator is not None:
            M[i, i] = M[i, i] + link.actuator.gear_ratio ** 2 * theta[k]
            k += 4 + (link.actuator.sigmoid is not None)
    return M, P, theta


# ---- the numeric regressor ---------------------------------------------------------------

_E = np.array([[[0, 0, 0], [0, 0, -1], [0, 1, 0]],        # S(e_x)
               [[0, 0, 1], [0, 0, 0], [-1, 0, 0]],        # S(e_y)
               [[0, -1, 0], [1, 0, 0], [0, 0, 0]]], float)  # S(e_z)


def _unit_tensors() -> np.ndarray:
    """The symmetric unit tensors of the entries xx, yy, zz, xy, xz, yz, shape (6, 3, 3)."""
    F = np.zeros((6, 3, 3))
    for k, (a, b) in enumerate([(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]):
        F[k, a, b] = F[k, b, a] = 1.0
    return F


_F = _unit_tensors()


@dataclass(frozen=True)
class Regressor:
    """τ = Y(q, q̇, q̈) θ for one robot (build it with :func:`regressor`).

    Attributes
    ----------
    robot : Robot
        The description it was built from.
    names : tuple of str
        The standard parameters θ, in order (see the module docstring).
    theta : tuple of float
        Their values from the robot file (NaN where not given); :attr:`theta_array` as an array.
    link_of : tuple of int
        The link (0-based) each parameter belongs to.
    """
    robot: Robot
    names: tuple[str, ...]
    theta: tuple[float, ...]
    link_of: tuple[int, ...]
    gear_ratios: tuple[float | None, ...]
    gravity: tuple[float, float, float]
    #: (φ2, φ3) of each link's sigmoid friction, None where it has none
    sigmoids: tuple[tuple[float, float] | None, ...]
    _kin: object = field(repr=False, compare=False)
    #: "compiled" or "symbolic" (see the module docstring)
    method: str = "compiled"
    #: mimic joints: the regressor of the full robot (every joint independent), whose
    #: Y_full(G q + b, G q̇, G q̈) is projected, Y = Gᵀ Y_full (None without mimic joints)
    full: "Regressor | None" = field(default=None, repr=False, compare=False)

    @property
    def n(self) -> int:
        return self.robot.n

    @property
    def p(self) -> int:
        """Number of standard parameters."""
        return len(self.names)

    @property
    def theta_array(self) -> np.ndarray:
        return np.array(self.theta, dtype=float)

    def Y(self, q, qd, qdd) -> np.ndarray:
        """The regressor at one state or a batch.

        Parameters
        ----------
        q, qd, qdd : array_like, shape (n,) or (N, n)

        Returns
        -------
        ndarray, shape (n, p) or (N, n, p)
        """
        q, qd, qdd, single = _states(self.n, q, qd, qdd)
        if q.shape[0] * self.n * self.p > MAX_Y_ENTRIES:
            from ..errors import LimitError
            raise LimitError(f"regressor: {q.shape[0]} states × {self.n} joints × {self.p} parameters is more than "
                             f"{MAX_Y_ENTRIES} entries of Y in one call (pass fewer states at a time)")
        out = np.empty((q.shape[0], self.n, self.p))
        for s in range(0, q.shape[0], _CHUNK):
            out[s:s + _CHUNK] = self._batch(q[s:s + _CHUNK], qd[s:s + _CHUNK], qdd[s:s + _CHUNK])
        return out[0] if single else out

    def tau(self, q, qd, qdd, theta=None) -> np.ndarray:
        """Y θ: the actuator torques (default θ: the robot file's values).

        Returns
        -------
        ndarray, shape (n,) or (N, n)
        """
        th = self.theta_array if theta is None else np.asarray(theta, dtype=float)
        if th.shape != (self.p,):
            raise StateError(f"theta: expected shape ({self.p},), got {th.shape}")
        if np.isnan(th).any():
            missing = [self.names[k] for k in np.flatnonzero(np.isnan(th))]
            raise KrondynError(f"theta: no value for {', '.join(missing)}")
        return self.Y(q, qd, qdd) @ th

    def base_parameters(self, *, samples: int = 300, seed: int = 0, rtol: float = 1e-8):
        """The base (minimal identifiable) parameters, a :class:`krondyn.ident.base.BaseParameters`.

        Parameters
        ----------
        samples : int, keyword-only
            Random states to stack Y over (q uniform in [−π, π], q̇ in [−2, 2], q̈ in [−3, 3]).
        seed : int, keyword-only
            Seed of the states (the result is reproducible).
        rtol : float, keyword-only
            Rank tolerance: with every column scaled to unit norm, a column counts as
            independent when its distance from the span of the others kept is above *rtol*
            (and the rank is the number of |R_ii| > rtol |R_00| of the pivoted QR).
        """
        return base_parameters(self, samples=samples, seed=seed, rtol=rtol)

    # -- assembly ----------------------------------------------------------------------------
    def _batch(self, q, qd, qdd) -> np.ndarray:
        if self.full is not None:                   # mimic joints: Y = Gᵀ Y_full (virtual work)
            G, b = (np.array(a) for a in self.robot.mimic_map())
            Y = self.full._batch(q @ G.T + b, qd @ G.T, qdd @ G.T)
            return np.einsum("ic,Nip->Ncp", G, Y)
        if self.method == "compiled":
            return self._batch_compiled(q, qd, qdd)
        return self._batch_symbolic(q, qd, qdd)

    def _actuator_columns(self, i, qd, qdd):
        """The columns of link i's actuator (Jm, B, Tc⁺, Tc⁻, then Fs), shape (N, n, 4 or 5); None without one."""
        G = self.gear_ratios[i]
        if G is None:
            return None
        N, n = qd.shape
        act = np.zeros((N, n, 4 + (self.sigmoids[i] is not None)))
        act[:, i, 0] = G * G * qdd[:, i]
        act[:, i, 1] = G * G * qd[:, i]
        act[:, i, 2] = abs(G) * (qd[:, i] > 0)
        act[:, i, 3] = abs(G) * (qd[:, i] < 0)
        if self.sigmoids[i] is not None:
            p2, p3 = self.sigmoids[i]
            act[:, i, 4] = 0.5 * (np.tanh(0.5 * p2 * (qd[:, i] + p3)) - np.tanh(0.5 * p2 * p3))
        return act

    def _batch_compiled(self, q, qd, qdd) -> np.ndarray:
        """Y_k = τ(θ with θ_k = 1) − τ(reference), τ of the compiled model (linear in θ)."""
        n, N = self.n, q.shape[0]
        model = self._kin
        P = 10 * n

        def tau(p):
            return np.asarray(model.tau(q, qd, qdd, params=p), dtype=float).reshape(N, n)
        zero = np.zeros(P)
        t0 = tau(zero)
        cols = []
        for i in range(n):
            blk = np.empty((N, n, 10))
            base = 10 * i
            p = zero.copy()
            p[base] = 1.0                                         # m = 1, r_C = 0, I_C = 0
            tm = tau(p)
            blk[:, :, 0] = tm - t0
            for a in range(3):                                    # h = e_a: r_C = e_a, I_C = −S(e_a)ᵀS(e_a)
                p = zero.copy()
                p[base] = 1.0
                p[base + 1 + a] = 1.0
                for b in range(3):
                    if b != a:
                        p[base + 4 + b] = -1.0                    # the diagonal entries other than aa
                blk[:, :, 1 + a] = tau(p) - tm
            for e in range(6):                                    # I_O = I_C = the unit tensor of the entry
                p = zero.copy()
                p[base + 4 + e] = 1.0
                blk[:, :, 4 + e] = tau(p) - t0
            cols.append(blk)
            act = self._actuator_columns(i, qd, qdd)
            if act is not None:
                cols.append(act)
        return np.concatenate(cols, axis=2)

    def _batch_symbolic(self, q, qd, qdd) -> np.ndarray:
        n, N = self.n, q.shape[0]
        raw = np.asarray(self._kin(q)).reshape(N, -1)
        g0 = np.array(self.gravity)
        eye = np.eye(n)
        # Kronecker products of (53) for every state: (1_n ⊗ q̇) and (q̇ ⊗ 1_n), each n² × n
        K1 = np.einsum("jc,Nl->Njlc", eye, qd).reshape(N, n * n, n)
        K2 = np.einsum("Nj,lc->Njlc", qd, eye).reshape(N, n * n, n)
        cols = []
        off = 0
        sizes = (9, 3 * n, 3 * n, 9 * n, 3 * n * n, 3 * n * n)
        for i, link in enumerate(self.robot.links):
            parts = []
            for size in sizes:
                parts.append(raw[:, off:off + size])
                off += size
            R = parts[0].reshape(N, 3, 3)
            JO = parts[1].reshape(N, 3, n)
            JR = parts[2].reshape(N, 3, n)
            dR = parts[3].reshape(N, 3, 3, n)        # Definition 2: [a, b, l] = ∂R[a, b]/∂q_l
            dJO = parts[4].reshape(N, 3, n, n)
            dJR = parts[5].reshape(N, 3, n, n)
            Mk = np.empty((N, 10, n, n))
            dMk = np.empty((N, 10, n, n, n))
            gk = np.zeros((N, 10, n))
            # m: J_Oᵀ J_O
            Mk[:, 0] = np.einsum("Nai,Naj->Nij", JO, JO)
            d = np.einsum("Nail,Naj->Nijl", dJO, JO)
            dMk[:, 0] = d + d.transpose(0, 2, 1, 3)
            gk[:, 0] = -np.einsum("a,Nal->Nl", g0, JO)
            # h_a: −(A_a + A_aᵀ), A_a = J_Oᵀ R S(e_a) J_R
            B = np.einsum("Nbc,acd->Nabd", R, _E)
            dB = np.einsum("Nbcl,acd->Nabdl", dR, _E)
            A = np.einsum("Nbi,Nabd,Ndj->Naij", JO, B, JR, optimize=True)
            dA = (np.einsum("Nbil,Nabd,Ndj->Naijl", dJO, B, JR, optimize=True)
                  + np.einsum("Nbi,Nabdl,Ndj->Naijl", JO, dB, JR, optimize=True)
                  + np.einsum("Nbi,Nabd,Ndjl->Naijl", JO, B, dJR, optimize=True))
            Mk[:, 1:4] = -(A + A.transpose(0, 1, 3, 2))
            dMk[:, 1:4] = -(dA + dA.transpose(0, 1, 3, 2, 4))
            gk[:, 1:4] = -np.einsum("c,Ncal->Nal", g0, dR)
            # I_O entries: J_Rᵀ E J_R
            Mk[:, 4:10] = np.einsum("Nci,kcd,Ndj->Nkij", JR, _F, JR, optimize=True)
            d = np.einsum("Ncil,kcd,Ndj->Nkijl", dJR, _F, JR, optimize=True)
            dMk[:, 4:10] = d + d.transpose(0, 1, 3, 2, 4)
            # τ_k = M_k q̈ + C_k q̇ + g_k, C_k = (U_k + V_k − V_kᵀ)/2 by (52)–(53)
            dM2 = dMk.reshape(N, 10, n, n * n)                 # Definition 2 layout, n × n²
            U = dM2 @ K1[:, None]
            V = dM2 @ K2[:, None]
            C = (U + V - V.transpose(0, 1, 3, 2)) / 2
            tau = (np.einsum("Nkij,Nj->Nki", Mk, qdd) + np.einsum("Nkij,Nj->Nki", C, qd) + gk)
            cols.append(tau.transpose(0, 2, 1))                # (N, n, 10)
            act = self._actuator_columns(i, qd, qdd)
            if act is not None:
                cols.append(act)
        return np.concatenate(cols, axis=2)


def _states(n, q, qd, qdd):
    from ..io.state import as_state
    arrs = [as_state(x, n, name) for x, name in ((q, "q"), (qd, "qd"), (qdd, "qdd"))]
    shapes = {a.shape for a in arrs}
    if len(shapes) != 1:
        raise StateError(f"q, qd, qdd: shapes differ: {', '.join(str(a.shape) for a in arrs)}")
    single = arrs[0].ndim == 1
    return (*(np.atleast_2d(a) for a in arrs), single)


def regressor(robot: Robot, *, method: str = "auto") -> Regressor:
    """Build the regressor Y(q, q̇, q̈) of *robot*: τ = Y θ (see the module docstring).

    Parameters
    ----------
    robot : Robot
        From :func:`krondyn.load`. Geometry, gravity and gear ratios must have values; inertial and friction values
        are optional (they only give :attr:`Regressor.theta`).
    method : {"auto", "compiled", "symbolic"}, keyword-only
        ``"auto"`` (default): ``"symbolic"`` up to :data:`AUTO_SYMBOLIC_JOINTS` joints (and for
        a kinematic tree), else ``"compiled"``. ``"compiled"``: the columns from the compiled model's τ (any chain up to
        :data:`MAX_REGRESSOR_JOINTS` joints); ``"symbolic"``: from the symbolic link
        kinematics (up to :data:`MAX_SYMBOLIC_JOINTS` joints). Both give the same Y to round-off.

    Returns
    -------
    Regressor

    Raises
    ------
    KrondynError
        A value the regressor needs is missing, or *method* is unknown.
    LimitError
        More joints than the method's limit.

    Examples
    --------
    >>> import krondyn, numpy as np
    >>> robot = krondyn.load("planar2r")
    >>> reg = krondyn.regressor(robot)
    >>> Y = reg.Y([0.3, -0.4], [0.5, 1.0], [-1.0, 2.0])
    >>> Y.shape
    (2, 20)
    """
    from ..robot import require_fixed_base, require_robot
    robot = require_fixed_base(require_robot(robot), "krondyn.regressor")
    from ..errors import LimitError
    if method not in ("auto", "compiled", "symbolic"):
        raise KrondynError(f"method: expected 'auto', 'compiled' or 'symbolic', got {method!r}")
    if robot.has_mimic:
        # τ = Gᵀ τ_full(G q + b, G q̇, G q̈) = Gᵀ Y_full θ: the same θ (every link's, a mimic
        # joint's link and actuator too), Y projected
        from dataclasses import replace
        full = regressor(robot.without_mimic(), method=method)
        return replace(full, robot=robot, full=full)
    if method == "auto":
        method = "symbolic" if robot.n <= AUTO_SYMBOLIC_JOINTS else "compiled"
    limit = MAX_SYMBOLIC_JOINTS if method == "symbolic" else MAX_REGRESSOR_JOINTS
    if robot.n > limit:
        raise LimitError(f"{robot.source}: the {method} regressor takes at most {limit} joints, the robot has "
                         f"{robot.n}" + (" (use method='compiled')" if method == "symbolic" and
                                         robot.n <= MAX_REGRESSOR_JOINTS else "") + " (docs/security.md)")
    values = robot.values
    needed = _geometry_symbols(robot)
    missing = sorted(s for s in needed if s not in values)
    if missing:
        raise KrondynError(f"{robot.source}: parameters: {robot.describe_missing(missing)} "
                           "(the regressor needs numeric geometry, gravity, gear ratios and sigmoid phi2, phi3)")
    folded = substitute(robot)
    fun = _symbolic_kinematics(folded) if method == "symbolic" else _compiled_model(robot)
    gears = tuple(None if link.actuator is None else float(link.actuator.gear_ratio) for link in folded.links)
    names = parameter_names(robot)
    sigmoids = tuple(None if link.actuator is None or link.actuator.sigmoid is None else
                     (float(link.actuator.sigmoid[1]), float(link.actuator.sigmoid[2])) for link in folded.links)
    link_of = []
    for i, link in enumerate(robot.links):
        link_of += [i] * (10 if link.actuator is None else 14 + (link.actuator.sigmoid is not None))
    return Regressor(robot=robot, names=names, theta=tuple(float(x) for x in standard_parameters(robot)),
                     link_of=tuple(link_of), gear_ratios=gears, sigmoids=sigmoids,
                     gravity=tuple(float(e) for e in folded.gravity), _kin=fun, method=method)


def _symbolic_kinematics(folded: Robot):
    """Lambdify of R, J_O, J_R and their ∂/∂q for every link (the symbolic method)."""
    kin = kinematics(folded)
    n, q = folded.n, folded.q
    qv = se.DenseMatrix(list(q))
    flat = []
    for i in range(n):
        pO, R, JR = se.DenseMatrix(kin.p_0_i[i]), se.DenseMatrix(kin.R_0_i[i]), se.DenseMatrix(kin.J_R_i[i])
        JO = pO.jacobian(qv)
        for mat in (R, JO, JR, matrix_derivative(R, q), matrix_derivative(JO, q), matrix_derivative(JR, q)):
            flat.extend(mat)
    return se.Lambdify(list(q), flat, cse=True)


def _compiled_model(robot: Robot):
    """The compiled model of the rigid chain (no actuators: their columns are written out) with
    the inertial parameters as runtime inputs, ``free="inertial"`` (10 per link, COM_FIELDS order)."""
    import warnings
    from dataclasses import replace
    from ..codegen import compile as compile_model
    from ..errors import ParameterWarning, PhysicalWarning
    rigid = replace(robot, links=tuple(replace(link, actuator=None) for link in robot.links))
    with warnings.catch_warnings():
        # the inertial values are replaced by runtime inputs, and parameters only the actuators
        # used are unused here: neither is the user's concern
        warnings.simplefilter("ignore", ParameterWarning)
        warnings.simplefilter("ignore", PhysicalWarning)
        model = compile_model(rigid, free="inertial", quiet=True)
    if len(model.free) != 10 * robot.n:
        raise KrondynError(f"{robot.source}: the compiled regressor expected {10 * robot.n} inertial inputs, "
                           f"got {len(model.free)}")
    return model
