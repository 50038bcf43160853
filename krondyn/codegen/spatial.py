r"""The kernels written out along the chain or the kinematic tree, in 6-D (Plücker) form.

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

**Trees** (:attr:`krondyn.robot.Link.parent`, λ(i) the parent of link i, κ(i) the
support: the ancestors of i and i itself, :meth:`krondyn.robot.Robot.support`). The
forward passes run over λ(i) instead of i − 1 (v_i = v_{λ(i)} + S_i q̇_i,
a_i = a_{λ(i)} + Ṡ_i q̇_i + S_i q̈_i), the composites sum over the subtree of k
(:math:`I^c_k = \sum_{l:\,k\in\kappa(l)} I_l`, accumulated into the parent) and
J_l has the columns S_k for k ∈ κ(l) only. Then M_ij = S_i^T I^c_j S_j when i ∈ κ(j)
and 0 between sibling branches (neither i ∈ κ(j) nor j ∈ κ(i)) — those entries are the
constant 0 of the program, no work; C's two cases become i ∈ κ(j) and j ∈ κ(i) (the sum
over l of the chain formulas runs over the links whose support holds both i and j, the
subtree of the lower one); τ's backward pass adds each link's force into its parent. A
chain (λ(i) = i − 1) gives exactly the steps above. Where the recursion starts —
the coordinates and the parent values of the links on the base — is one function,
:func:`root_frame`.

``tau`` is the recursive Newton–Euler form of the same model (spatial
accelerations and forces in the same coordinates),
:math:`\tau_i = S_i^T \sum_{l\ge i} (I_l a_l + v_l\times^* I_l v_l)` (on a tree the sum
over the subtree of i) with
:math:`a_l = a_{\lambda(l)} + \dot S_l \dot q_l + S_l \ddot q_l`, :math:`a_0 = [0; -g^0]`,
which equals M q̈ + C q̇ + g exactly (plus G²Jm q̈ for the rotors).
"""
from __future__ import annotations

from dataclasses import dataclass

import symengine as se

from ..robot import JointType, Robot
from ..symbolic.transforms import matmul4
from .algebra import (SpatialInertia, add, compose, crf, crm, cross, dot, mat, mul_R, mul_Rv, omega_cross,
                      rodrigues, rotate_back, scale, sym_full)
from .program import Program, Tape, input_symbols, is_atom, upper_index

__all__ = ["spatial_programs", "spatial_recursion", "Recursion", "ChainValues", "Velocities", "NewtonEuler",
           "program_symbols", "root_frame", "RootFrame", "base_gravity", "base_axes", "BASE_DOF", "subtree_sums", "joint_origin", "joint_step",
           "chain_kinematics", "composite_inertias", "kin_stage", "gravity_vector", "mass_matrix",
           "velocities", "coriolis_matrix", "newton_euler", "inverse_dynamics", "rotor_inertias", "friction_exprs"]


@dataclass(frozen=True)
class ChainValues:
    """The kinematic stage's values (expressions over q and p, or the ``_k_``
    symbols of the ``kin`` program's outputs): motion axes S_i = [S_w; S_u],
    link and composite spatial inertias, I^c_j S_j, gravity in E_1 coordinates."""
    S_w: list
    S_u: list
    links: list
    comp: list
    FM: list
    g0: list
    #: λ(i) per link (None: the base), the robot's :attr:`~krondyn.robot.Robot.parents`
    parents: tuple = ()
    #: the free-flyer joint's columns in front of the links (6 on a floating base, else 0)
    base: int = 0

    def support(self, i: int) -> frozenset:
        """κ(i): link *i* and its ancestors (0-based)."""
        out = set()
        k = i
        while k is not None:
            out.add(k)
            k = self.parents[k] if self.parents else (k - 1 if k else None)
        return frozenset(out)

    def parent(self, i: int):
        """λ(i) (None: the base)."""
        return self.parents[i] if self.parents else (i - 1 if i else None)


def program_symbols(robot: Robot, free, *, quaternion: bool = False):
    """The internal input symbols and the renaming of the robot's q and parameter names.

    On a floating base the kernels' arrays have nv = n + 6 entries (:func:`base_gravity`): q
    (the joint angles, returned) reads entries 6..nv − 1 of the kernels' ``q`` input, q̇ and q̈
    are the whole v and v̇; with *quaternion* (the standalone exports) the kernels read q =
    [p, quaternion, joints] itself, the joint angles from entry 7 (:func:`base_gravity`)."""
    n, nv = robot.n, robot.nv
    first = (robot.nq if quaternion else nv) - n
    q = [se.Symbol(f"_q_{first + k}") for k in range(n)]
    qd = [se.Symbol(f"_qd_{k}") for k in range(nv)]
    qdd = [se.Symbol(f"_qdd_{k}") for k in range(nv)]
    ren = {se.Symbol(name): se.Symbol(f"_p_{k}") for k, name in enumerate(free)}
    ren.update({robot.q[k]: q[k] for k in range(n)})

    def f(e):
        e = se.sympify(e)
        return e.xreplace(ren) if e.free_symbols else e
    return q, qd, qdd, ren, f


def joint_step(tape: Tape, f, K, link, q_i, R_E, p_E):
    """One joint of the chain: W = E_{i-1} K (the frame the joint moves in), its axis z_i in
    the world, and E_i = W motion_i(q_i), each entry a step of *tape*.

    Returns
    -------
    (R_W, p_W, axis, z_i, R_E, p_E)
    """
    let, vec = tape.let, tape.vec
    R_K, p_K = mat(K, f)
    R_W, p_W = compose(R_E, p_E, R_K, p_K)
    R_W = [vec(row) for row in R_W]
    p_W = vec(p_W)
    axis = [f(a) for a in link.axis]
    zi = vec(mul_Rv(R_W, axis))
    if link.joint is JointType.REVOLUTE:
        c, s = let(se.cos(q_i)), let(se.sin(q_i))
        R_E = [vec(row) for row in mul_R(R_W, rodrigues(axis, c, s))]
        p_E = p_W
    else:
        R_E = R_W
        p_E = vec(add(p_W, scale(zi, q_i)))
    return R_W, p_W, axis, zi, R_E, p_E


@dataclass(frozen=True)
class RootFrame:
    """Where the recursion starts (:func:`root_frame`).

    Attributes
    ----------
    moved : bool
        Whether the coordinates are those of frame E_1 (after the first joint's motion; the
        robot has a single link on the base) rather than the base frame's.
    """
    moved: bool


def root_frame(robot: Robot) -> RootFrame:
    """The coordinates of the recursion: frame E_1 (after the first joint's motion) when link 1
    is the only link on the base — every other link descends from it, so its data and axis are
    constants and gravity is turned into E_1 — else the base frame (a tree with several links on
    the base: their joint frames are constants there). The one place that knows the base: a
    floating root joint would be added here."""
    return RootFrame(moved=robot.children(None) == (0,) and not robot.floating)


#: The columns of the free-flyer joint: v's first six entries, [linear; angular] velocity of the base
BASE_DOF = 6


def base_gravity(g_world=None) -> list:
    """Gravity in the base frame, g_B = R_WBᵀ g_W, on a floating base: the first three entries of
    the kernels' ``q`` input (entries 3..5 are unused; 6.. the joint angles). The base's pose
    enters M, C, g and τ only through g_B (``docs/architecture.md``, the floating-base recursion),
    so the front (:mod:`krondyn.codegen.floating`) turns q = [p, quaternion, joints] into
    z = [g_B, 0, 0, 0, joints] and the kernels keep one size, nv.

    Given *g_world* (g_W's three expressions), the kernels read q = [p, quaternion (x, y, z, w),
    joints] itself instead (the standalone exports: nq entries, the quaternion of unit norm, not
    checked) and g_B is R(quaternion)ᵀ g_W over ``_q_3 … _q_6`` (:func:`~krondyn.codegen.algebra.rotate_back`)."""
    if g_world is None:
        return [se.Symbol(f"_q_{k}") for k in range(3)]
    return rotate_back([se.Symbol(f"_q_{k}") for k in range(3, 7)], g_world)


def base_axes() -> tuple[list, list]:
    r"""S_b, the six motion axes of the free-flyer joint in base coordinates, in v's order: the
    linear velocity's [0; e_k], then the angular velocity's [e_k; 0] (Featherstone's [angular;
    linear] spatial vectors). Returns (S_w, S_u), six 3-vectors each."""
    z, o = se.Integer(0), se.Integer(1)
    e = [[o, z, z], [z, o, z], [z, z, o]]
    zero = [[z, z, z] for _ in range(3)]
    return zero + e, e + zero


def joint_origin(robot: Robot, i: int):
    """K_i, the fixed transform from the frame of λ(i) after its motion to the frame joint i
    moves in: tip_{λ(i)} · origin_i (origin_i for a link on the base)."""
    p = robot.parents[i]
    link = robot.links[i]
    return link.origin if p is None else matmul4(robot.links[p].tip, link.origin)


def _identity():
    return [[se.Integer(int(r == c)) for c in range(3)] for r in range(3)], [se.Integer(0)] * 3


def chain_kinematics(robot: Robot, f, q, tape: Tape, *, quaternion: bool = False) -> ChainValues:
    """Stage 1 (q → world-frame axes and inertias, in the coordinates of :func:`root_frame`).

    W_i = E_{λ(i)} K_i is the frame the joint moves in (:func:`joint_origin`), E_i = W_i motion_i
    the frame after the motion, link frame i = E_i tip_i; each link's frame is computed once,
    whatever number of descendants read it.
    """
    n = robot.n
    let, vec = tape.let, tape.vec
    S_w, S_u, links = [], [], []
    root = root_frame(robot)
    frames = [None] * n                       # (R_E, p_E) per link
    g_F = vec([f(x) for x in robot.gravity]) if not root.moved else None
    for i, link in enumerate(robot.links):
        p = robot.parents[i]
        R_P, p_P = _identity() if p is None else frames[p]
        R_W, p_W, axis, zi, R_E, p_E = joint_step(tape, f, joint_origin(robot, i), link, q[i], R_P, p_P)
        if i == 0 and root.moved:
            # Coordinates: from here on every vector is written in frame E_1 (after
            # the first joint's motion) instead of the base frame. M, C, g and tau
            # are built from dot and cross products of (Plücker) vectors, which a
            # change of coordinates leaves unchanged, and link 1's data become
            # constants. Only gravity has to be turned into E_1: g_F = R_E1^T g0.
            g_F = vec(mul_Rv([list(r) for r in zip(*R_E)], [f(x) for x in robot.gravity]))
            R_E, p_E = _identity()
            zi = list(axis)          # the axis is fixed by its own rotation
            p_W = [se.Integer(0)] * 3 if link.joint is JointType.REVOLUTE else scale(axis, -q[i])
        frames[i] = (R_E, p_E)
        if link.joint is JointType.REVOLUTE:
            S_w.append(zi)
            S_u.append(vec(cross(p_W, zi)))
        else:
            S_w.append([se.Integer(0)] * 3)
            S_u.append(zi)
        # inertial data moved from link frame i into E_i (constants), then to the world
        R_t, p_t = mat(link.tip, f)
        inert = link.inertial
        mass = f(inert.mass)
        rc = add(mul_Rv(R_t, [f(x) for x in inert.com]), p_t)
        Ii = sym_full([f(x) for x in inert.inertia])
        It = mul_R(mul_R(R_t, Ii), [list(r) for r in zip(*R_t)])
        It = [se.sympify(x).expand() for x in (It[0][0], It[1][1], It[2][2], It[0][1], It[0][2], It[1][2])]
        It = vec(It)
        com = vec(add(p_E, mul_Rv(R_E, vec(rc))))
        A = [vec(row) for row in mul_R(R_E, sym_full(It))]
        JC = vec([dot(A[r], R_E[c]) for r, c in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))])
        links.append(_about_origin(mass, com, JC, tape))
    parents = tuple(robot.parents)
    if robot.floating:
        S_w, S_u, links, parents = _floating_root(robot, f, S_w, S_u, links, tape)
        g_F = vec(base_gravity([f(x) for x in robot.gravity] if quaternion else None))
    comp = composite_inertias(links, tape, parents)
    # I^c_j S_j, used by M and C
    FM = []
    for j in range(len(S_w)):
        nn, ff = comp[j].apply(S_w[j], S_u[j])
        FM.append(vec(nn) + vec(ff))
    return ChainValues(S_w, S_u, links, comp, FM, g_F, parents, BASE_DOF if robot.floating else 0)


def _about_origin(mass, com, JC, tape: Tape) -> SpatialInertia:
    """The spatial inertia about the origin of a body of *mass* with its centre of mass at *com*
    and rotational inertia *JC* about it (both in the recursion's coordinates): h = m p_C,
    J̄ = J_C + m(|p_C|² 1 − p_C p_Cᵀ)."""
    let, vec = tape.let, tape.vec
    h = vec(scale(com, mass))
    hc = let(dot(h, com))
    JO = vec([JC[0] + hc - h[0] * com[0], JC[1] + hc - h[1] * com[1], JC[2] + hc - h[2] * com[2],
              JC[3] - h[0] * com[1], JC[4] - h[0] * com[2], JC[5] - h[1] * com[2]])
    return SpatialInertia(mass, h, JO)


def _floating_root(robot: Robot, f, S_w, S_u, links, tape: Tape):
    """The chain with the free-flyer joint in front: six columns (:func:`base_axes`) that form a
    chain of their own, the base body's inertia on the last (the first five carry none), and the
    links on the base hung from it. Every later stage then treats the base's columns as joints:
    M_bb = S_bᵀ I^c_0 S_b with I^c_0 the composite of every body, the base body included."""
    Sb_w, Sb_u = base_axes()
    zero = se.Integer(0)
    bodies = [SpatialInertia(zero, [zero] * 3, [zero] * 6) for _ in range(BASE_DOF - 1)]
    inert = robot.base.inertial
    if inert is None:
        bodies.append(SpatialInertia(zero, [zero] * 3, [zero] * 6))
    else:
        J = [se.sympify(f(x)) for x in inert.inertia]
        bodies.append(_about_origin(f(inert.mass), tape.vec([f(x) for x in inert.com]), tape.vec(J), tape))
    parents = tuple(None if k == 0 else k - 1 for k in range(BASE_DOF))
    parents += tuple(BASE_DOF - 1 if p is None else p + BASE_DOF for p in robot.parents)
    return Sb_w + list(S_w), Sb_u + list(S_u), bodies + list(links), parents


def subtree_sums(own: list, parents, combine, done=None) -> list:
    """out[i] = combine(Σ out[c] over the children c of i, own[i]) (own[i] for a leaf): the sum of
    *own* over the subtree of every link, from the last link (parents come before their
    children). On a chain (empty *parents* or λ(i) = i − 1), out[i] = combine(out[i + 1], own[i]).
    *done(i, out[i])*, if given, is called as soon as out[i] is complete (so that the steps
    recorded on a tape come in the chain's order)."""
    n = len(own)
    if not parents:
        parents = tuple(None if i == 0 else i - 1 for i in range(n))
    kids = [None] * n
    out = [None] * n
    for i in reversed(range(n)):
        out[i] = own[i] if kids[i] is None else combine(kids[i], own[i])
        if done is not None:
            done(i, out[i])
        p = parents[i]
        if p is not None:
            kids[p] = out[i] if kids[p] is None else combine(kids[p], out[i])
    return out


def composite_inertias(links, tape: Tape, parents=()) -> list:
    """Composite inertias I^c_k = Σ I_l over the subtree of k (l ≥ k on a chain), from the tip."""
    def combine(acc, L):
        return SpatialInertia(tape.let(acc.m + L.m), tape.vec(add(acc.h, L.h)), tape.vec(add(acc.J, L.J)))
    return subtree_sums(list(links), parents, combine)


def kin_stage(ch: ChainValues, params_set) -> tuple[ChainValues, list]:
    """The chain with every non-trivial value replaced by an output ``_k_j`` of
    the ``kin`` program (returned with the list of those values)."""
    kin_values, index = [], {}

    def keep(x):
        if is_atom(x) and not isinstance(x, se.Symbol) or x in params_set:
            return x
        if x not in index:
            index[x] = len(kin_values)
            kin_values.append(x)
        return se.Symbol(f"_k_{index[x]}")

    def inertia(L):
        return SpatialInertia(keep(L.m), [keep(x) for x in L.h], [keep(x) for x in L.J])
    out = ChainValues([[keep(x) for x in v] for v in ch.S_w], [[keep(x) for x in v] for v in ch.S_u],
                 [inertia(L) for L in ch.links], [inertia(L) for L in ch.comp],
                 [[keep(x) for x in v] for v in ch.FM], [keep(x) for x in ch.g0], ch.parents, ch.base)
    return out, kin_values


def gravity_vector(ch: ChainValues, g0, let) -> list:
    """g (45): g_i = -S_i · I^c_i [0; g0]."""
    return [let(-(dot(ch.S_w[i], cross(ch.comp[i].h, g0)) + dot(ch.S_u[i], scale(g0, ch.comp[i].m))))
            for i in range(len(ch.S_w))]


def mass_matrix(ch: ChainValues, rotor, let) -> list:
    """The unique entries of M (28), row by row: M_ij = S_i · (I^c_j S_j) (+ G²Jm on the diagonal)
    for i ∈ κ(j); the exact 0 between sibling branches (no work)."""
    out = []
    support = [ch.support(j) for j in range(len(ch.S_w))]
    for i, j in upper_index(len(ch.S_w)):
        if i not in support[j]:
            out.append(se.Integer(0))
            continue
        e = dot(ch.S_w[i] + ch.S_u[i], ch.FM[j])
        out.append(let(e + rotor[i] if i == j else e))
    return out


@dataclass(frozen=True)
class Velocities:
    """Link velocities v_i = [ω_i; ν_i] and axis rates Ṡ_i = v_i × S_i."""
    om: list
    nu: list
    Sd_w: list
    Sd_u: list


def velocities(ch: ChainValues, qd, vec) -> Velocities:
    """v_i = v_{λ(i)} + S_i q̇_i (v = 0 on a fixed base), Ṡ_i = v_i × S_i.

    On a floating base every column of the free-flyer joint moves with the base: its velocity
    is v_0 = S_b v_b = [ω_B; v_B] and Ṡ_b = v_0 × S_b (the base's axes turn with it)."""
    om, nu, Sd_w, Sd_u = [], [], [], []
    v0 = (vec(qd[3:6]), vec(qd[0:3])) if ch.base else None
    for i in range(len(ch.S_w)):
        p = ch.parent(i)
        if i < ch.base:
            w_i, u_i = v0
        else:
            w_prev, u_prev = ([se.Integer(0)] * 3, [se.Integer(0)] * 3) if p is None else (om[p], nu[p])
            w_i = vec(add(w_prev, scale(ch.S_w[i], qd[i])))
            u_i = vec(add(u_prev, scale(ch.S_u[i], qd[i])))
        om.append(w_i)
        nu.append(u_i)
        a, b = crm(w_i, u_i, ch.S_w[i], ch.S_u[i])
        Sd_w.append(vec(a))
        Sd_u.append(vec(b))
    return Velocities(om, nu, Sd_w, Sd_u)


def coriolis_matrix(ch: ChainValues, v: Velocities, let, vec) -> list:
    """C (52) as the Christoffel matrix, row-major: B_l, composite B^c (see the module text)."""
    n = len(ch.S_w)
    S_w, S_u = ch.S_w, ch.S_u
    B11, fl = [], []
    for l in range(n):
        L = ch.links[l]
        w, u = v.om[l], v.nu[l]
        nl, f_l = L.apply(w, u)
        nl, f_l = vec(nl), vec(f_l)
        X = omega_cross(w, sym_full(L.J))
        uh = let(dot(u, L.h))
        Nx = [[0, -nl[2], nl[1]], [nl[2], 0, -nl[0]], [-nl[1], nl[0], 0]]
        B = [[let((X[r][c] + X[c][r] + 2 * uh * int(r == c) - L.h[r] * u[c] - u[r] * L.h[c] - Nx[r][c]) / 2)
              for c in range(3)] for r in range(3)]
        B11.append(B)
        fl.append(f_l)
    def combine(acc, own):
        return ([[let(acc[0][r][c] + own[0][r][c]) for c in range(3)] for r in range(3)],
                vec(add(acc[1], own[1])))
    sums = subtree_sums(list(zip(B11, fl)), ch.parents, combine)
    Bc, fc = [b for b, _ in sums], [x for _, x in sums]
    FC, H = [], []
    for j in range(n):
        a, b = ch.comp[j].apply(v.Sd_w[j], v.Sd_u[j])
        top = add(a, mul_Rv(Bc[j], S_w[j]))
        bot = add(b, scale(cross(fc[j], S_w[j]), -1))
        FC.append(vec(top) + vec(bot))
        BcT = [list(r) for r in zip(*Bc[j])]
        H.append(vec(add(mul_Rv(BcT, S_w[j]), cross(fc[j], S_u[j]))))
    out = []
    support = [ch.support(j) for j in range(n)]
    for i in range(n):
        for j in range(n):
            if i in support[j]:
                e = dot(S_w[i] + S_u[i], FC[j])
            elif j in support[i]:
                e = dot(ch.FM[i], v.Sd_w[j] + v.Sd_u[j]) + dot(H[i], S_w[j])
            else:                       # sibling branches: the exact 0
                e = se.Integer(0)
            out.append(let(e))
    return out


@dataclass(frozen=True)
class NewtonEuler:
    """The forward pass of recursive Newton–Euler: per link i the spatial acceleration of
    its parent (``a_parent[i]``, a_0 = [0; −g⁰]), its force f_i = I_i a_i + v_i ×* I_i v_i
    (``forces``) and its momentum I_i v_i (``momenta``), each a pair [angular; linear]."""
    a_parent: list
    forces: list
    momenta: list


def newton_euler(ch: ChainValues, v: Velocities, qd, qdd, vec) -> NewtonEuler:
    """The forward pass: a_i = a_{λ(i)} + Ṡ_i q̇_i + S_i q̈_i, the link forces and momenta."""
    n = len(ch.S_w)
    a_base = ([se.Integer(0)] * 3, [-x for x in ch.g0])
    a_par, acc, forces, mom = [], [], [], []
    for i in range(n):
        p = ch.parent(i)
        acc_w, acc_u = a_base if p is None else acc[p]
        a_par.append((acc_w, acc_u))
        if i < ch.base:         # the base: a_0 = S_b v̇_b − [0; g_B], as Σ_b Ṡ_b v_b = v_0 × v_0 = 0
            acc_w = vec(add(acc_w, scale(ch.S_w[i], qdd[i])))
            acc_u = vec(add(acc_u, scale(ch.S_u[i], qdd[i])))
        else:
            acc_w = vec(add(add(acc_w, scale(v.Sd_w[i], qd[i])), scale(ch.S_w[i], qdd[i])))
            acc_u = vec(add(add(acc_u, scale(v.Sd_u[i], qd[i])), scale(ch.S_u[i], qdd[i])))
        acc.append((acc_w, acc_u))
        L = ch.links[i]
        n1, f1 = L.apply(acc_w, acc_u)
        n2, f2 = L.apply(v.om[i], v.nu[i])
        n2, f2 = vec(n2), vec(f2)
        n3, f3 = crf(v.om[i], v.nu[i], n2, f2)
        forces.append((vec(add(n1, n3)), vec(add(f1, f3))))
        mom.append((n2, f2))
    return NewtonEuler(a_par, forces, mom)


def inverse_dynamics(ch: ChainValues, ne: NewtonEuler, qdd, rotor, let, vec) -> list:
    """τ by recursive Newton–Euler in the world frame (without friction): the backward
    pass τ_i = S_i · Σ f_l over the subtree of i (l ≥ i on a chain; each force added into the
    parent's) (+ G²Jm q̈_i) over the forward pass *ne*."""
    out = [None] * len(ch.S_w)

    def tau_i(i, F):
        out[i] = let(dot(ch.S_w[i], F[0]) + dot(ch.S_u[i], F[1]) + rotor[i] * qdd[i])
    subtree_sums(list(ne.forces), ch.parents, lambda acc, own: (vec(add(acc[0], own[0])), vec(add(acc[1], own[1]))),
                 tau_i)
    return out


def rotor_inertias(robot: Robot, f) -> list:
    """G² Jm per entry of v (0 without an actuator and on the base's six)."""
    return [se.Integer(0)] * (robot.nv - robot.n) + [
        se.Integer(0) if link.actuator is None else f(link.actuator.gear_ratio ** 2 * link.actuator.rotor_inertia)
        for link in robot.links]


@dataclass(frozen=True)
class Recursion:
    """The recorded spatial recursion of one robot: what later programs build on.

    Attributes
    ----------
    programs : dict of str → Program
        ``g``, ``kin``, ``M``, ``gk``, ``C``, ``tau``, ``friction`` (:func:`spatial_programs`).
    tape : Tape
        The tape of the stages that read k (temporaries ``_u_…``); a quantity built on the
        recursion (∂τ/∂q, ∂τ/∂q̇ in :mod:`krondyn.codegen.derivatives`) records its steps here.
    ksyms : dict
        The input symbols of those stages (q, q̇, q̈, p and the ``_k_j`` of ``kin``).
    chain : ChainValues
        The kinematic stage, its values named by ``_k_j``.
    velocities : Velocities
    newton_euler : NewtonEuler
        τ's forward pass.
    qd, qdd : list of Symbol
        The internal rate and acceleration symbols.
    kin_tape : Tape
        The kinematic stage's tape (q → k; temporaries ``_s_…``).
    kin_values : list of Expr
        The values ``kin`` outputs (over *kin_tape*'s steps), in the order of the ``_k_j``.
    q : list of Symbol
        The joint-angle symbols (on a floating base entries 6.. of the ``q`` input).
    """
    programs: dict
    tape: Tape
    ksyms: dict
    chain: ChainValues
    velocities: Velocities
    newton_euler: NewtonEuler
    qd: list
    qdd: list
    kin_tape: Tape = None
    kin_values: list = ()
    q: list = ()


def spatial_recursion(robot: Robot, free: tuple[str, ...], *, cse: bool = True,
                      quaternion: bool = False) -> Recursion:
    """Record the recursion of *robot* and its programs (see :func:`spatial_programs`); on a
    floating base every array has nv entries (:func:`base_gravity`), but q nq with *quaternion*."""
    n, m = robot.nv, len(free)
    syms = input_symbols(n, m, robot.nq if quaternion else None)
    q, qd, qdd, ren, f = program_symbols(robot, free, quaternion=quaternion)

    tape = kin_tape = Tape("s")
    ch = chain_kinematics(robot, f, q, tape, quaternion=quaternion)
    g_direct = gravity_vector(ch, ch.g0, tape.let)
    params_set = set(ren[se.Symbol(name)] for name in free)
    ck, kin_values = kin_stage(ch, params_set)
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
    ne = newton_euler(ck, v, qd, qdd, vec)
    tau_out = inverse_dynamics(ck, ne, qdd, rotor, let, vec)
    programs = {
        "g": g_prog,
        "kin": kin,
        "M": tape.program("M", [("M", M_out)], ksyms, cse=cse),
        "gk": tape.program("gk", [("g", g_out)], ksyms, cse=cse),
        "C": tape.program("C", [("C", C_out)], ksyms, cse=cse),
        "tau": tape.program("tau", [("tau", tau_out)], ksyms, cse=cse),
        "friction": Tape("f").program("friction", friction_exprs(robot, f), syms, cse=False),
    }
    return Recursion(programs, tape, ksyms, ck, v, ne, qd, qdd, kin_tape, kin_values, q)


def spatial_programs(robot: Robot, free: tuple[str, ...], *, cse: bool = True,
                     quaternion: bool = False) -> dict[str, Program]:
    """The kernels of *robot*: ``g`` (q → g), ``kin`` (q → k, the kinematic
    stage), ``M`` (k → unique M entries), ``gk`` (k → g), ``C`` (k, q̇ → C),
    ``tau`` (k, q̇, q̈ → τ without friction) and ``friction`` (constants).
    (``dtau``, built on the same recursion: :func:`krondyn.codegen.derivatives.spatial_derivative_programs`.)

    Parameters
    ----------
    robot : Robot
        With every value folded in (:func:`krondyn.codegen.prepare.prepare`),
        so that its expressions use only q and the names in *free*.
    free : tuple of str
        Runtime parameter names, in the order of the ``p`` input.
    cse : bool
        Run ``cse`` over the recorded steps.
    quaternion : bool
        A floating base's kernels read q = [p, quaternion, joints] itself (nq entries; the
        standalone exports), not z (:func:`base_gravity`).

    Returns
    -------
    dict of str → Program
        Layouts in :mod:`krondyn.codegen.program`.
    """
    return spatial_recursion(robot, free, cse=cse, quaternion=quaternion).programs


def friction_exprs(robot: Robot, f):
    """The joint-side friction constants (as in :mod:`krondyn.symbolic.dynamics`), six rows
    of n: viscous G²B, Coulomb |G|Tc+ and |G|Tc−, the sigmoid's φ1, φ2, φ3 per joint (0
    without an actuator or a sigmoid). Every backend evaluates from them
    τ_f = G²B q̇ + |G|Tc± + φ1/2 (tanh(φ2 (q̇ + φ3)/2) − tanh(φ2 φ3/2)) (``FRICTION_ROWS``)."""
    zero = se.Integer(0)
    rows = [[zero] * (robot.nv - robot.n) for _ in FRICTION_ROWS]      # none on a floating base's six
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
