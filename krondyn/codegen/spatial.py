r"""The kernels written out along the chain, in 6-D (Plücker) form.

This is how the compiled models evaluate M (28), C (52) and g (45): the same
matrices, computed link by link instead of from the expanded closed-form
entries (which, for a 7-DOF arm, are ~10⁴ operations for ∂M/∂q alone and
take gcc half a minute to compile; see ``docs/codegen.md``).

Notation (Featherstone's spatial vectors, angular part first; every vector is
a world-frame quantity written in the coordinates of frame 1 — the frame after
the first joint's motion — which changes no dot or cross product and makes
link 1's data constants; gravity is turned into those coordinates):

* joint i moves about/along the unit vector z_i through the point o_i, so
  its motion axis is :math:`S_i = [z_i;\ o_i\times z_i]` (revolute) or
  :math:`[0;\ z_i]` (prismatic); the link Jacobian of eq. (23)–(24) in 6-D is
  :math:`J_l = [S_1 \dots S_l\ 0 \dots 0]`;
* the spatial inertia of link l about the world origin is
  :math:`I_l = \begin{bmatrix} \bar J_l & h_l\times \\ -h_l\times & m_l 1\end{bmatrix}`
  with :math:`h_l = m_l p^0_{C_l}` and
  :math:`\bar J_l = R I_l R^T + m_l(|p_C|^2 1 - p_C p_C^T)`;
* composite inertias :math:`I^c_k = \sum_{l \ge k} I_l`.

Then eq. (28), :math:`M = \sum_l m_l J_{T_l}^TJ_{T_l} + J_{R_l}^T I_l J_{R_l}
= \sum_l J_l^T I_l J_l`, gives :math:`M_{ij} = S_i^T I^c_{\max(i,j)} S_j`, and
eq. (45) gives :math:`g_i = -S_i^T I^c_i [0;\ g^0]`.

The Christoffel matrix — which is the Kronecker C of eq. (52) entry by entry
(see :mod:`krondyn.symbolic.dynamics`) — is, for a chain,
:math:`C = \sum_l J_l^T (I_l \dot J_l + B_l J_l)` with
:math:`\dot S_i = v_i \times S_i`, :math:`v_i = \sum_{k\le i} S_k\dot q_k` and
:math:`B(v) = \tfrac12[(v\times^*) I - I (v\times) + (I v)\bar\times^*]`
(Echeandia & Wensing 2021; Pinocchio's ``computeCoriolisMatrix``). Written
out, B has only two non-zero 3×3 blocks,
:math:`B = \begin{bmatrix} B_{11} & 0 \\ -f\times & 0 \end{bmatrix}` with
:math:`[n; f] = I v` and
:math:`B_{11} = \tfrac12[\omega\times\bar J - \bar J\,\omega\times + 2(\nu\cdot h)1 - h\nu^T - \nu h^T - n\times]`
for :math:`v = [\omega; \nu]`, so that

* :math:`C_{ij} = S_i^T (I^c_j \dot S_j + B^c_j S_j)` for i ≤ j,
* :math:`C_{ij} = (I^c_i S_i)^T \dot S_j + (B^c_i{}^T S_i)^T S_j` for i > j.

The tests check every entry against the symbolic (52) to 1e-12.

``tau`` is the recursive Newton–Euler form of the same model (spatial
accelerations and forces in the same coordinates),
:math:`\tau_i = S_i^T \sum_{l\ge i} (I_l a_l + v_l\times^* I_l v_l)` with
:math:`a_l = a_{l-1} + \dot S_l \dot q_l + S_l \ddot q_l`, :math:`a_0 = [0; -g^0]`,
which equals M q̈ + C q̇ + g exactly (plus G²Jm q̈ for the rotors).
"""
from __future__ import annotations

from dataclasses import dataclass

import symengine as se

from ..robot import JointType, Robot
from ..symbolic.transforms import matmul4
from .program import Program, Tape, _is_atom, input_symbols, upper_index

__all__ = ["spatial_programs"]


def _mat(t, f):
    """Rotation (3×3 lists) and translation (3) of a 4×4 transform tuple."""
    R = [[f(t[r][c]) for c in range(3)] for r in range(3)]
    p = [f(t[r][3]) for r in range(3)]
    return R, p


def _mul_R(A, B):
    return [[sum((A[r][k] * B[k][c] for k in range(3)), se.Integer(0)) for c in range(3)] for r in range(3)]


def _mul_Rv(A, v):
    return [sum((A[r][k] * v[k] for k in range(3)), se.Integer(0)) for r in range(3)]


def _compose(Ra, pa, Rb, pb):
    """(Ra, pa)·(Rb, pb) as plain expressions."""
    return _mul_R(Ra, Rb), [e + pa[r] for r, e in enumerate(_mul_Rv(Ra, pb))]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a, b):
    return sum((x * y for x, y in zip(a, b)), se.Integer(0))


def _add(a, b):
    return [x + y for x, y in zip(a, b)]


def _scale(a, s):
    return [x * s for x in a]


def _sym_mv(J, w):
    """J w for a symmetric 3×3 J given as (xx, yy, zz, xy, xz, yz)."""
    xx, yy, zz, xy, xz, yz = J
    return [xx * w[0] + xy * w[1] + xz * w[2],
            xy * w[0] + yy * w[1] + yz * w[2],
            xz * w[0] + yz * w[1] + zz * w[2]]


def _sym_full(J):
    xx, yy, zz, xy, xz, yz = J
    return [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]


def _rodrigues(axis, c, s):
    """Rotation by the angle with cosine c and sine s about the unit *axis*."""
    x, y, z = axis
    K = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
    aa = [[x * x, x * y, x * z], [y * x, y * y, y * z], [z * x, z * y, z * z]]
    return [[se.sympify(c * int(r == k) + s * K[r][k] + (1 - c) * aa[r][k]).expand()
             for k in range(3)] for r in range(3)]


class _Inertia:
    """A spatial inertia about the world origin: mass m, first moment h = m c,
    rotational inertia Jbar (xx, yy, zz, xy, xz, yz) about the origin."""

    def __init__(self, m, h, J):
        self.m, self.h, self.J = m, h, J

    def apply(self, w, u):
        """I [w; u] = [Jbar w + h × u; m u + w × h]."""
        return _add(_sym_mv(self.J, w), _cross(self.h, u)), _add(_scale(u, self.m), _cross(w, self.h))


def _crm(omega, nu, w, u):
    """[ω; ν] ×  [w; u] (motion cross product) = [ω × w; ν × w + ω × u]."""
    return _cross(omega, w), _add(_cross(nu, w), _cross(omega, u))


def _crf(omega, nu, n, f):
    """[ω; ν] ×* [n; f] (force cross product) = [ω × n + ν × f; ω × f]."""
    return _add(_cross(omega, n), _cross(nu, f)), _cross(omega, f)


@dataclass(frozen=True)
class _Chain:
    """The kinematic stage's values (expressions over q and p, or the ``_k_``
    symbols of the ``kin`` program's outputs): motion axes S_i = [S_w; S_u],
    link and composite spatial inertias, I^c_j S_j, gravity in E_1 coordinates."""
    S_w: list
    S_u: list
    links: list
    comp: list
    FM: list
    g0: list


def _symbols(robot: Robot, free):
    """The internal input symbols and the renaming of the robot's q and parameter names."""
    n = robot.n
    q = [se.Symbol(f"_q_{k}") for k in range(n)]
    qd = [se.Symbol(f"_qd_{k}") for k in range(n)]
    qdd = [se.Symbol(f"_qdd_{k}") for k in range(n)]
    ren = {se.Symbol(name): se.Symbol(f"_p_{k}") for k, name in enumerate(free)}
    ren.update({robot.q[k]: q[k] for k in range(n)})

    def f(e):
        e = se.sympify(e)
        return e.xreplace(ren) if e.free_symbols else e
    return q, qd, qdd, ren, f


def _kinematics(robot: Robot, f, q, tape: Tape) -> _Chain:
    """Stage 1 (q → world-frame axes and inertias, in E_1 coordinates).

    W_i = E_{i-1} K_{i-1} is the frame the joint moves in, E_i = W_i motion_i
    the frame after the motion, link frame i = E_i tip_i.
    """
    n = robot.n
    let, vec = tape.let, tape.vec
    S_w, S_u, links = [], [], []
    R_E = [[se.Integer(int(r == c)) for c in range(3)] for r in range(3)]
    p_E = [se.Integer(0)] * 3
    K = robot.links[0].origin
    g_F = None
    for i, link in enumerate(robot.links):
        R_K, p_K = _mat(K, f)
        R_W, p_W = _compose(R_E, p_E, R_K, p_K)
        R_W = [vec(row) for row in R_W]
        p_W = vec(p_W)
        axis = [f(a) for a in link.axis]
        zi = vec(_mul_Rv(R_W, axis))
        if link.joint is JointType.REVOLUTE:
            c, s = let(se.cos(q[i])), let(se.sin(q[i]))
            R_E = [vec(row) for row in _mul_R(R_W, _rodrigues(axis, c, s))]
            p_E = p_W
        else:
            R_E = R_W
            p_E = vec(_add(p_W, _scale(zi, q[i])))
        if i == 0:
            # Coordinates: from here on every vector is written in frame E_1 (after
            # the first joint's motion) instead of the base frame. M, C, g and tau
            # are built from dot and cross products of (Plücker) vectors, which a
            # change of coordinates leaves unchanged, and link 1's data become
            # constants. Only gravity has to be turned into E_1: g_F = R_E1^T g0.
            g_F = vec(_mul_Rv([list(r) for r in zip(*R_E)], [f(x) for x in robot.gravity]))
            R_E = [[se.Integer(int(r == c_)) for c_ in range(3)] for r in range(3)]
            p_E = [se.Integer(0)] * 3
            zi = list(axis)          # the axis is fixed by its own rotation
            p_W = [se.Integer(0)] * 3 if link.joint is JointType.REVOLUTE else _scale(axis, -q[i])
        if link.joint is JointType.REVOLUTE:
            S_w.append(zi)
            S_u.append(vec(_cross(p_W, zi)))
        else:
            S_w.append([se.Integer(0)] * 3)
            S_u.append(zi)
        # inertial data moved from link frame i into E_i (constants), then to the world
        R_t, p_t = _mat(link.tip, f)
        inert = link.inertial
        mass = f(inert.mass)
        rc = _add(_mul_Rv(R_t, [f(x) for x in inert.com]), p_t)
        Ii = _sym_full([f(x) for x in inert.inertia])
        It = _mul_R(_mul_R(R_t, Ii), [list(r) for r in zip(*R_t)])
        It = [se.sympify(x).expand() for x in (It[0][0], It[1][1], It[2][2], It[0][1], It[0][2], It[1][2])]
        It = vec(It)
        com = vec(_add(p_E, _mul_Rv(R_E, vec(rc))))
        A = [vec(row) for row in _mul_R(R_E, _sym_full(It))]
        JC = vec([_dot(A[r], R_E[c]) for r, c in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))])
        h = vec(_scale(com, mass))
        hc = let(_dot(h, com))
        JO = vec([JC[0] + hc - h[0] * com[0], JC[1] + hc - h[1] * com[1], JC[2] + hc - h[2] * com[2],
                  JC[3] - h[0] * com[1], JC[4] - h[0] * com[2], JC[5] - h[1] * com[2]])
        links.append(_Inertia(mass, h, JO))
        if i + 1 < n:
            K = matmul4(link.tip, robot.links[i + 1].origin)
    comp = _composite(links, tape)
    # I^c_j S_j, used by M and C
    FM = []
    for j in range(n):
        nn, ff = comp[j].apply(S_w[j], S_u[j])
        FM.append(vec(nn) + vec(ff))
    return _Chain(S_w, S_u, links, comp, FM, g_F)


def _composite(links, tape: Tape) -> list:
    """Composite inertias I^c_k = Σ_{l ≥ k} I_l, from the tip."""
    comp = [None] * len(links)
    acc = None
    for i in reversed(range(len(links))):
        L = links[i]
        acc = L if acc is None else _Inertia(tape.let(acc.m + L.m), tape.vec(_add(acc.h, L.h)),
                                             tape.vec(_add(acc.J, L.J)))
        comp[i] = acc
    return comp


def _kin_stage(ch: _Chain, params_set) -> tuple[_Chain, list]:
    """The chain with every non-trivial value replaced by an output ``_k_j`` of
    the ``kin`` program (returned with the list of those values)."""
    kin_values, index = [], {}

    def keep(x):
        if _is_atom(x) and not isinstance(x, se.Symbol) or x in params_set:
            return x
        if x not in index:
            index[x] = len(kin_values)
            kin_values.append(x)
        return se.Symbol(f"_k_{index[x]}")

    def inertia(L):
        return _Inertia(keep(L.m), [keep(x) for x in L.h], [keep(x) for x in L.J])
    out = _Chain([[keep(x) for x in v] for v in ch.S_w], [[keep(x) for x in v] for v in ch.S_u],
                 [inertia(L) for L in ch.links], [inertia(L) for L in ch.comp],
                 [[keep(x) for x in v] for v in ch.FM], [keep(x) for x in ch.g0])
    return out, kin_values


def gravity_vector(ch: _Chain, g0, let) -> list:
    """g (45): g_i = -S_i · I^c_i [0; g0]."""
    return [let(-(_dot(ch.S_w[i], _cross(ch.comp[i].h, g0)) + _dot(ch.S_u[i], _scale(g0, ch.comp[i].m))))
            for i in range(len(ch.S_w))]


def mass_matrix(ch: _Chain, rotor, let) -> list:
    """The unique entries of M (28), row by row: M_ij = S_i · (I^c_j S_j) (+ G²Jm on the diagonal)."""
    out = []
    for i, j in upper_index(len(ch.S_w)):
        e = _dot(ch.S_w[i] + ch.S_u[i], ch.FM[j])
        out.append(let(e + rotor[i] if i == j else e))
    return out


@dataclass(frozen=True)
class _Velocities:
    """Link velocities v_i = [ω_i; ν_i] and axis rates Ṡ_i = v_i × S_i."""
    om: list
    nu: list
    Sd_w: list
    Sd_u: list


def velocities(ch: _Chain, qd, vec) -> _Velocities:
    """v_i = v_{i-1} + S_i q̇_i, Ṡ_i = v_i × S_i."""
    om, nu, Sd_w, Sd_u = [], [], [], []
    w_prev, u_prev = [se.Integer(0)] * 3, [se.Integer(0)] * 3
    for i in range(len(ch.S_w)):
        w_i = vec(_add(w_prev, _scale(ch.S_w[i], qd[i])))
        u_i = vec(_add(u_prev, _scale(ch.S_u[i], qd[i])))
        om.append(w_i)
        nu.append(u_i)
        a, b = _crm(w_i, u_i, ch.S_w[i], ch.S_u[i])
        Sd_w.append(vec(a))
        Sd_u.append(vec(b))
        w_prev, u_prev = w_i, u_i
    return _Velocities(om, nu, Sd_w, Sd_u)


def coriolis_matrix(ch: _Chain, v: _Velocities, let, vec) -> list:
    """C (52) as the Christoffel matrix, row-major: B_l, composite B^c (see the module text)."""
    n = len(ch.S_w)
    S_w, S_u = ch.S_w, ch.S_u
    B11, fl = [], []
    for l in range(n):
        L = ch.links[l]
        w, u = v.om[l], v.nu[l]
        nl, f_l = L.apply(w, u)
        nl, f_l = vec(nl), vec(f_l)
        Jf = _sym_full(L.J)
        X = [[None] * 3 for _ in range(3)]          # X = ω× J
        for c in range(3):
            col = _cross(w, [Jf[0][c], Jf[1][c], Jf[2][c]])
            for r in range(3):
                X[r][c] = col[r]
        uh = let(_dot(u, L.h))
        Nx = [[0, -nl[2], nl[1]], [nl[2], 0, -nl[0]], [-nl[1], nl[0], 0]]
        B = [[let((X[r][c] + X[c][r] + 2 * uh * int(r == c) - L.h[r] * u[c] - u[r] * L.h[c] - Nx[r][c]) / 2)
              for c in range(3)] for r in range(3)]
        B11.append(B)
        fl.append(f_l)
    Bc, fc = [None] * n, [None] * n
    accB, accf = None, None
    for l in reversed(range(n)):
        if accB is None:
            accB, accf = B11[l], fl[l]
        else:
            accB = [[let(accB[r][c] + B11[l][r][c]) for c in range(3)] for r in range(3)]
            accf = vec(_add(accf, fl[l]))
        Bc[l], fc[l] = accB, accf
    FC, H = [], []
    for j in range(n):
        a, b = ch.comp[j].apply(v.Sd_w[j], v.Sd_u[j])
        top = _add(a, _mul_Rv(Bc[j], S_w[j]))
        bot = _add(b, _scale(_cross(fc[j], S_w[j]), -1))
        FC.append(vec(top) + vec(bot))
        BcT = [list(r) for r in zip(*Bc[j])]
        H.append(vec(_add(_mul_Rv(BcT, S_w[j]), _cross(fc[j], S_u[j]))))
    out = []
    for i in range(n):
        for j in range(n):
            if i <= j:
                e = _dot(S_w[i] + S_u[i], FC[j])
            else:
                e = _dot(ch.FM[i], v.Sd_w[j] + v.Sd_u[j]) + _dot(H[i], S_w[j])
            out.append(let(e))
    return out


def inverse_dynamics(ch: _Chain, v: _Velocities, qd, qdd, rotor, let, vec) -> list:
    """τ by recursive Newton–Euler in the world frame (without friction)."""
    n = len(ch.S_w)
    acc_w, acc_u = [se.Integer(0)] * 3, [-x for x in ch.g0]
    forces = []
    for i in range(n):
        acc_w = vec(_add(_add(acc_w, _scale(v.Sd_w[i], qd[i])), _scale(ch.S_w[i], qdd[i])))
        acc_u = vec(_add(_add(acc_u, _scale(v.Sd_u[i], qd[i])), _scale(ch.S_u[i], qdd[i])))
        L = ch.links[i]
        n1, f1 = L.apply(acc_w, acc_u)
        n2, f2 = L.apply(v.om[i], v.nu[i])
        n2, f2 = vec(n2), vec(f2)
        n3, f3 = _crf(v.om[i], v.nu[i], n2, f2)
        forces.append((vec(_add(n1, n3)), vec(_add(f1, f3))))
    out = [None] * n
    accn = accf = None
    for i in reversed(range(n)):
        if accn is None:
            accn, accf = forces[i]
        else:
            accn = vec(_add(accn, forces[i][0]))
            accf = vec(_add(accf, forces[i][1]))
        out[i] = let(_dot(ch.S_w[i], accn) + _dot(ch.S_u[i], accf) + rotor[i] * qdd[i])
    return out


def rotor_inertias(robot: Robot, f) -> list:
    """G² Jm per joint (0 without an actuator)."""
    return [se.Integer(0) if link.actuator is None else f(link.actuator.gear_ratio ** 2 * link.actuator.rotor_inertia)
            for link in robot.links]


def spatial_programs(robot: Robot, free: tuple[str, ...], *, cse: bool = True,
                     derivatives: bool = False) -> dict[str, Program]:
    """The kernels of *robot*: ``g`` (q → g), ``kin`` (q → k, the kinematic
    stage), ``M`` (k → unique M entries), ``gk`` (k → g), ``C`` (k, q̇ → C),
    ``tau`` (k, q̇, q̈ → τ without friction) and ``friction`` (constants);
    with *derivatives*, also ``dtau`` (k, q̇, q̈ → ∂τ/∂q then ∂τ/∂q̇, each n × n
    row-major, without friction; :func:`krondyn.codegen.derivatives.rnea_derivatives`).

    Parameters
    ----------
    robot : Robot
        With every value folded in (:func:`krondyn.codegen.prepare.prepare`),
        so that its expressions use only q and the names in *free*.
    free : tuple of str
        Runtime parameter names, in the order of the ``p`` input.
    cse : bool
        Run ``cse`` over the recorded steps.

    Returns
    -------
    dict of str → Program
        Layouts in :mod:`krondyn.codegen.program`.
    """
    n, m = robot.n, len(free)
    syms = input_symbols(n, m)
    q, qd, qdd, ren, f = _symbols(robot, free)

    tape = Tape("s")
    ch = _kinematics(robot, f, q, tape)
    g_direct = gravity_vector(ch, ch.g0, tape.let)
    params_set = set(ren[se.Symbol(name)] for name in free)
    ck, kin_values = _kin_stage(ch, params_set)
    kin = tape.program("kin", [("k", kin_values)], syms, cse=cse)
    g_prog = tape.program("g", [("g", g_direct)], syms, cse=cse)

    # ---- the later stages read k (their own tape: its temporaries are _u_…)
    tape = Tape("u")
    let, vec = tape.let, tape.vec
    ksyms = dict(syms)
    for j in range(len(kin_values)):
        ksyms[se.Symbol(f"_k_{j}")] = ("k", j)
    rotor = rotor_inertias(robot, f)
    M_out = mass_matrix(ck, rotor, let)
    g_out = gravity_vector(ck, ck.g0, let)
    v = velocities(ck, qd, vec)
    C_out = coriolis_matrix(ck, v, let, vec)
    tau_out = inverse_dynamics(ck, v, qd, qdd, rotor, let, vec)
    extra = {}
    if derivatives:
        from .derivatives import rnea_derivatives
        dq, dqd = rnea_derivatives(ck, v, qd, qdd, let, vec)
        extra["dtau"] = tape.program("dtau", [("dtau_dq", dq), ("dtau_dqd", dqd)], ksyms, cse=cse)
    return extra | {
        "g": g_prog,
        "kin": kin,
        "M": tape.program("M", [("M", M_out)], ksyms, cse=cse),
        "gk": tape.program("gk", [("g", g_out)], ksyms, cse=cse),
        "C": tape.program("C", [("C", C_out)], ksyms, cse=cse),
        "tau": tape.program("tau", [("tau", tau_out)], ksyms, cse=cse),
        "friction": Tape("f").program("friction", friction_exprs(robot, f), syms, cse=False),
    }


def friction_exprs(robot: Robot, f):
    """The joint-side friction constants (as in :mod:`krondyn.symbolic.dynamics`), six rows
    of n: viscous G²B, Coulomb |G|Tc+ and |G|Tc−, the sigmoid's φ1, φ2, φ3 per joint (0
    without an actuator or a sigmoid). Every backend evaluates from them
    τ_f = G²B q̇ + |G|Tc± + φ1/2 (tanh(φ2 (q̇ + φ3)/2) − tanh(φ2 φ3/2)) (``FRICTION_ROWS``)."""
    zero = se.Integer(0)
    rows = [[] for _ in FRICTION_ROWS]
    for link in robot.links:
        a = link.actuator
        if a is None:
            vals = [zero] * 6
        else:
            sig = a.sigmoid if a.sigmoid is not None else (zero, zero, zero)
            vals = [f(a.gear_ratio ** 2 * a.viscous), f(se.Abs(a.gear_ratio) * a.coulomb[0]),
                    f(se.Abs(a.gear_ratio) * a.coulomb[1]), *(f(e) for e in sig)]
        for row, v in zip(rows, vals):
            row.append(v)
    return list(zip(FRICTION_ROWS, rows))


#: The rows of the friction constants, each n long, in the order the backends read them.
FRICTION_ROWS = ("viscous", "coulomb_pos", "coulomb_neg", "sigmoid_phi1", "sigmoid_phi2", "sigmoid_phi3")
