r"""Exact derivatives of straight-line programs by forward-mode differentiation.

A recorded algorithm (a :class:`~krondyn.codegen.program.Tape`: temporaries
``t_k = e_k(inputs, t_0 … t_{k-1})``, each a small expression) is differentiated
step by step: for every direction d (a seed ``ẋ`` on the inputs),

.. math:: \dot t_k = \sum_{s \in \mathrm{vars}(e_k)} \frac{\partial e_k}{\partial s}\,\dot s,

with each partial ∂e_k/∂s taken by SymEngine on the small expression e_k and
written to the tape once (shared by all directions), each ṫ_k a new step of
the tape. Directions in which a step does not depend on the inputs give an
exact zero, which SymEngine drops as the tape is written, so the sparsity of
the chain (link i does not depend on q_j for j > i) is kept for free. The new
steps go through the same CSE and dead-code removal as every program
(:func:`krondyn.codegen.program.Tape.program`).

This gives ``dtau`` — ∂τ/∂q and ∂τ/∂q̇ of the recursive Newton–Euler program of
:mod:`krondyn.codegen.spatial` (2n directions) — and the axis rates ż_j, ȯ_j of
the task-space program (:mod:`krondyn.codegen.taskspace`, one direction, the
seed q̇). The operation counts are in ``docs/codegen.md``.
"""
from __future__ import annotations

import symengine as se

from ..robot import Robot
from .algebra import SpatialInertia, add, crf, crm, cross, dot, omega_cross, scale, sym_full
from .program import Program, Tape, input_symbols, needed_steps
from .spatial import (ChainValues, NewtonEuler, Velocities, chain_kinematics, coriolis_matrix, inverse_dynamics,
                      newton_euler, program_symbols, rotor_inertias, spatial_recursion, subtree_sums, velocities)

__all__ = ["forward_derivatives", "derivative_programs", "rnea_derivatives", "spatial_derivative_programs",
           "floating_derivative_programs"]

_ZERO = se.Integer(0)


def forward_derivatives(tape: Tape, outputs, seeds: dict, ndir: int, *, dtapes=None) -> list[list]:
    """Directional derivatives of *outputs* (expressions over *tape*'s steps and inputs).

    Parameters
    ----------
    tape : Tape
        The recorded algorithm; the derivative steps are appended to it.
    outputs : sequence of Expr
    seeds : dict
        Input symbol → list of *ndir* derivative expressions (its value in each
        direction); inputs not in *seeds* have derivative 0.
    ndir : int
        Number of directions.
    dtapes : list of Tape, optional, keyword-only
        One tape per direction for its derivative steps (the partials, which
        all directions share, go to *tape*): then direction d's steps read
        only *tape*'s steps, the inputs and its own steps.

    Returns
    -------
    list of list of Expr
        ``out[k][d]`` = derivative of ``outputs[k]`` in direction d.

    Examples
    --------
    >>> import symengine as se
    >>> from krondyn.codegen.program import Tape
    >>> x, y = se.symbols("x y")
    >>> tape = Tape("s")
    >>> t = tape.let(se.sin(x) * y)
    >>> d = forward_derivatives(tape, [t * t], {x: [se.Integer(1), se.Integer(0)], y: [se.Integer(0), se.Integer(1)]}, 2)
    >>> defs = dict(tape.temps)
    >>> def expand(e):
    ...     while e.free_symbols & set(defs):
    ...         e = e.xreplace(defs)
    ...     return e
    >>> bool(se.expand(expand(d[0][0]) - 2 * se.sin(x) * se.cos(x) * y**2) == 0)
    True
    """
    let = tape.let
    dlet = [tape.let] * ndir if dtapes is None else [t.let for t in dtapes]
    defs = dict(tape.temps)
    # the steps the outputs need, in tape order
    needed = needed_steps(defs, outputs)
    D: dict = {s: [se.sympify(v) for v in vals] for s, vals in seeds.items()}

    def derive(e):
        e = se.sympify(e)
        if e in D:
            return D[e]
        active = [x for x in e.free_symbols if x in D]
        if not active:
            return None
        partials = [(x, let(e.diff(x))) for x in active]
        out = []
        for d in range(ndir):
            terms = [pe * D[x][d] for x, pe in partials if not (D[x][d] == 0 or pe == 0)]
            out.append(dlet[d](se.Add(*terms)) if terms else _ZERO)
        return out

    for s, e in [(s, e) for s, e in tape.temps if s in needed]:
        if s in needed:
            r = derive(e)
            if r is not None:
                D[s] = r
    result = []
    for e in outputs:
        r = derive(e)
        result.append([_ZERO] * ndir if r is None else r)
    return result


def derivative_programs(robot: Robot, free: tuple[str, ...], *, cse: bool = True,
                        split: bool = False) -> dict[str, Program]:
    """The forward-mode form of ``dtau`` (the cross-check of
    :func:`rnea_derivatives`, which the compiled models use).
    """
    return _forward_programs(robot, free, cse=cse, split=split)


def _forward_programs(robot: Robot, free: tuple[str, ...], *, cse: bool = True,
                      split: bool = False) -> dict[str, Program]:
    r"""The derivatives of τ (without friction; the backends add ∂τ_f/∂q̇ = G²B
    on the diagonal). τ is the recursive Newton–Euler program of
    :func:`krondyn.codegen.spatial.spatial_programs` (with the rotor term
    G²Jm q̈, which depends on neither q nor q̇), recorded on one tape and
    differentiated in 2n directions (q_1 … q_n, q̇_1 … q̇_n) by
    :func:`forward_derivatives`.

    Parameters
    ----------
    robot : Robot
        Folded (:func:`krondyn.codegen.prepare.prepare`).
    free : tuple of str
        Runtime parameter names.
    cse : bool
    split : bool, keyword-only
        False: one program ``dtau`` (q, q̇, q̈, p) → ∂τ/∂q (n × n, row-major,
        entry [i, j] = ∂τ_i/∂q_j), then ∂τ/∂q̇ (n × n). True (for C, where one
        function of ~10⁴ operations compiles slowly and spills registers):
        ``dkin`` (q, q̇, q̈, p) → k, the values of τ's program (and of the
        partials) that the derivative steps read, and one program ``dtau_d``
        per direction d = 0 … 2n−1, (k, p) → the n entries ∂τ/∂x_d.

    Returns
    -------
    dict of str → Program
    """
    n, m = robot.n, len(free)
    syms = input_symbols(n, m)
    q, qd, qdd, _, f = program_symbols(robot, free)
    tape = Tape("s")
    ch = chain_kinematics(robot, f, q, tape)
    v = velocities(ch, qd, tape.vec)
    ne = newton_euler(ch, v, qd, qdd, tape.vec)
    tau = inverse_dynamics(ch, ne, qdd, rotor_inertias(robot, f), tape.let, tape.vec)
    one, zero = se.Integer(1), _ZERO
    seeds = {}
    for k in range(n):
        seeds[q[k]] = [one if d == k else zero for d in range(2 * n)]
        seeds[qd[k]] = [one if d == n + k else zero for d in range(2 * n)]
    if not split:
        d = forward_derivatives(tape, tau, seeds, 2 * n)
        dq = [d[i][j] for i in range(n) for j in range(n)]
        dqd = [d[i][n + j] for i in range(n) for j in range(n)]
        return {"dtau": tape.program("dtau", [("dtau_dq", dq), ("dtau_dqd", dqd)], syms, cse=cse)}
    dtapes = [Tape(f"d{d}") for d in range(2 * n)]
    d = forward_derivatives(tape, tau, seeds, 2 * n, dtapes=dtapes)
    # what each direction reads of the primal tape and the inputs: the stage k
    primal = set(s for s, _ in tape.temps) | set(syms)
    params = {s for s, (arr, _) in syms.items() if arr == "p"}
    kin_values, index = [], {}
    progs = {}
    for dd in range(2 * n):
        outs = [d[i][dd] for i in range(n)]
        reads = set()
        for _, e in dtapes[dd].temps:
            reads |= e.free_symbols
        for e in outs:
            reads |= se.sympify(e).free_symbols
        for s in sorted((reads & primal) - params, key=str):
            if s not in index:
                index[s] = len(kin_values)
                kin_values.append(s)
    ren = {s: se.Symbol(f"_k_{j}") for s, j in index.items()}
    ksyms = dict(syms)
    for j in range(len(kin_values)):
        ksyms[se.Symbol(f"_k_{j}")] = ("k", j)
    progs["dkin"] = tape.program("dkin", [("k", kin_values)], syms, cse=cse)
    for dd in range(2 * n):
        dt = Tape(f"d{dd}")
        dt.temps = [(s, e.xreplace(ren)) for s, e in dtapes[dd].temps]
        outs = [se.sympify(d[i][dd]).xreplace(ren) for i in range(n)]
        progs[f"dtau_{dd}"] = dt.program(f"dtau_{dd}", [("dtau", outs)], ksyms, cse=cse)
    return progs


def rnea_derivatives(ch: ChainValues, v: Velocities, ne: NewtonEuler, let, vec) -> tuple[list, list]:
    r"""∂τ/∂q and ∂τ/∂q̇ (row-major n × n lists, without friction) written on the tape
    from the chain *ch*, the velocities *v* and τ's forward pass *ne*
    (:func:`krondyn.codegen.spatial.newton_euler`, the function τ's program is built with).

    In the coordinates of frame E_1 the motion of joint j moves links j … n (on a tree: the
    subtree of j) rigidly with the twist S_j, so that ∂X/∂q_j = S_j ⋆ X for their axes,
    inertias and composite forces, except where velocities and accelerations
    of the parent link λ = λ(j) (j − 1 on a chain) enter. Writing

    * :math:`w_j = S_j \times v_{\lambda}`,
      :math:`\alpha_j = -S_j \times a_{\lambda} + w_j \times v_{\lambda}`
      (a_0 = [0; −g], so q_1 acts only through gravity),
    * :math:`\dot I_l = v_l\times^* I_l - I_l\, v_l\times` (the rate of the
      inertia: ḣ = ω × h + m ν, :math:`\dot{\bar J} = \omega\times\bar J - \bar J\,\omega\times + 2(h\cdot\nu)1 - \nu h^T - h\nu^T`),
      and composites :math:`\dot I^c_i`, :math:`h^c_i = \sum_{l\ge i} I_l v_l`, the
      Newton–Euler forces :math:`F_i = \sum_{l\ge i} f_l` (on a tree, sums over the subtree of i),

    the derivative of τ_i = S_i · F_i is, the rigid parts cancelling
    (:math:`(S_j\times S_i)\cdot F + S_i\cdot(S_j\times^* F) = 0`),

    .. math::
        \frac{\partial\tau_i}{\partial q_j} = (I^c_i S_i)\cdot\alpha_j + Y_i\cdot w_j \ (i \ge j),
        \qquad S_i\cdot G_j \ (i < j),

    (on a tree: the first where j ∈ κ(i), the second where i ∈ κ(j), and 0 between sibling
    branches, where q_j moves neither S_i nor the forces below link i),

    with :math:`Y_i = -\dot I^c_i S_i + S_i\times^* h^c_i` and
    :math:`G_j = S_j\times^* F_j + I^c_j\alpha_j - \dot I^c_j w_j - w_j\times^* h^c_j`;
    and, the Christoffel symbols being symmetric,
    :math:`\partial\tau/\partial\dot q = 2\,C(q,\dot q)` (C of eq. 52). The
    tests check both against Pinocchio's ``computeRNEADerivatives`` and
    against the forward-mode program (``method="forward"``).
    """
    n = len(ch.S_w)
    zero3 = [_ZERO] * 3
    S = [(ch.S_w[i], ch.S_u[i]) for i in range(n)]
    # Newton–Euler (τ's own forward pass): accelerations, link forces, momenta I_l v_l
    a_par, forces, mom = ne.a_parent, ne.forces, ne.momenta
    # inertia rates
    rates = []
    for i in range(n):
        L, w, u = ch.links[i], v.om[i], v.nu[i]
        hd = vec(add(cross(w, L.h), scale(u, L.m)))
        X = omega_cross(w, sym_full(L.J))
        uh = let(dot(u, L.h))
        Jd = vec([X[r][c] + X[c][r] + 2 * uh * int(r == c) - L.h[r] * u[c] - u[r] * L.h[c]
                  for r, c in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))])
        rates.append(SpatialInertia(_ZERO, hd, Jd))
    # composites over each subtree (from the tip on a chain): F_i, h^c_i, İ^c_i
    def combine(acc, own):
        (aF, ah, aI), (oF, oh, oI) = acc, own
        return ((vec(add(aF[0], oF[0])), vec(add(aF[1], oF[1]))), (vec(add(ah[0], oh[0])), vec(add(ah[1], oh[1]))),
                SpatialInertia(_ZERO, vec(add(aI.h, oI.h)), vec(add(aI.J, oI.J))))
    sums = subtree_sums(list(zip(forces, mom, rates)), ch.parents, combine)
    Fc, hc, Ic_dot = [x[0] for x in sums], [x[1] for x in sums], [x[2] for x in sums]
    # per joint j: w_j, α_j, G_j; per i: Y_i
    W, A, G, Y = [], [], [], []
    for j in range(n):
        lam = ch.parent(j)
        vw, vu = (v.om[lam], v.nu[lam]) if lam is not None else (zero3, zero3)
        pw, pu = a_par[j]
        ww, wu = crm(S[j][0], S[j][1], vw, vu)
        ww, wu = vec(ww), vec(wu)
        sa = crm(S[j][0], S[j][1], pw, pu)
        wv = crm(ww, wu, vw, vu)
        al_w, al_u = vec(add(scale(sa[0], -1), wv[0])), vec(add(scale(sa[1], -1), wv[1]))
        W.append((ww, wu))
        A.append((al_w, al_u))
        t1 = crf(S[j][0], S[j][1], Fc[j][0], Fc[j][1])
        t2 = ch.comp[j].apply(al_w, al_u)
        t3 = Ic_dot[j].apply(ww, wu)
        t4 = crf(ww, wu, hc[j][0], hc[j][1])
        G.append((vec([t1[0][r] + t2[0][r] - t3[0][r] - t4[0][r] for r in range(3)]),
                  vec([t1[1][r] + t2[1][r] - t3[1][r] - t4[1][r] for r in range(3)])))
        y1 = Ic_dot[j].apply(S[j][0], S[j][1])
        y2 = crf(S[j][0], S[j][1], hc[j][0], hc[j][1])
        Y.append((vec([y2[0][r] - y1[0][r] for r in range(3)]), vec([y2[1][r] - y1[1][r] for r in range(3)])))
    dq = []
    support = [ch.support(i) for i in range(n)]
    for i in range(n):
        FM = ch.FM[i]
        for j in range(n):
            if j in support[i]:
                e = dot(FM, A[j][0] + A[j][1]) + dot(Y[i][0] + Y[i][1], W[j][0] + W[j][1])
            elif i in support[j]:
                e = dot(G[j][0] + G[j][1], S[i][0] + S[i][1])
            else:                       # sibling branches: q_j moves neither S_i nor the forces below i
                e = _ZERO
            dq.append(let(e))
    dqd = [let(2 * c) for c in coriolis_matrix(ch, v, let, vec)]
    return dq, dqd


def spatial_derivative_programs(robot: Robot, free: tuple[str, ...], *, cse: bool = True) -> dict[str, Program]:
    """The programs of :func:`krondyn.codegen.spatial.spatial_programs` and ``dtau``
    (k, q̇, q̈ → ∂τ/∂q then ∂τ/∂q̇, each n × n row-major, without friction;
    :func:`rnea_derivatives`), written on the same recursion."""
    rec = spatial_recursion(robot, free, cse=cse)
    tape = rec.tape
    # τ's forward pass recorded once more for the derivatives (the same function, not a copy of its
    # code): the steps the two programs read stay apart, as the generated code always had them
    # (sharing them changes the order CSE gives the sums of ∂τ/∂q: results 1 ulp apart)
    ne = newton_euler(rec.chain, rec.velocities, rec.qd, rec.qdd, tape.vec)
    dq, dqd = rnea_derivatives(rec.chain, rec.velocities, ne, tape.let, tape.vec)
    return {"dtau": tape.program("dtau", [("dtau_dq", dq), ("dtau_dqd", dqd)], rec.ksyms, cse=cse)} | rec.programs


def floating_derivative_programs(robot: Robot, free: tuple[str, ...], *, cse: bool = True) -> dict[str, Program]:
    r"""The programs of a floating robot's derivative part: ``kin`` (q → k and ∂k/∂z), ``M``,
    ``tau``, ``friction`` and ``dtau`` (k, v, v̇ → ∂τ/∂z then ∂τ/∂v, nv × nv each, row-major).

    The kernels' configuration input is z = [g_B, 0, 0, 0, joints]
    (:func:`krondyn.codegen.spatial.base_gravity`). The closed form of :func:`rnea_derivatives`
    rests on ∂τ/∂q̇ = 2C, the symmetry of Christoffel symbols, which the base's quasi-velocities do
    not have; so ∂τ/∂z and ∂τ/∂v are taken by forward-mode differentiation of the recursion
    (:func:`forward_derivatives`): the kinematic stage in the directions of z (g_B's three
    entries and the joint angles; column 3..5 are 0), its outputs' derivatives stored after k,
    then τ's program in those directions and the nv of v. The front
    (:class:`krondyn.codegen.floating.FloatingModel`) turns ∂τ/∂g_B into the tangent space's
    orientation columns."""
    rec = spatial_recursion(robot, free, cse=cse)
    nv, n = robot.nv, robot.n
    one = se.Integer(1)
    zdirs = list(se.Symbol(f"_q_{k}") for k in range(3)) + list(rec.q)
    nz = len(zdirs)
    seeds = {s: [one if d == k else _ZERO for d in range(nz)] for k, s in enumerate(zdirs)}
    dk = forward_derivatives(rec.kin_tape, list(rec.kin_values), seeds, nz)
    nk = len(rec.kin_values)
    extra, kseeds = [], {}
    ksyms = dict(rec.ksyms)
    for j, row in enumerate(dk):
        vals = []
        for d in range(nz):
            e = se.sympify(row[d])
            if e.free_symbols:
                sym = se.Symbol(f"_k_{nk + len(extra)}")
                ksyms[sym] = ("k", nk + len(extra))
                extra.append(e)
                vals.append(sym)
            else:
                vals.append(e)
        kseeds[se.Symbol(f"_k_{j}")] = vals + [_ZERO] * nv
    syms = input_symbols(nv, len(free))
    kin = rec.kin_tape.program("kin", [("k", list(rec.kin_values) + extra)], syms, cse=cse)
    tape = rec.tape
    ne = newton_euler(rec.chain, rec.velocities, rec.qd, rec.qdd, tape.vec)
    tau = inverse_dynamics(rec.chain, ne, rec.qdd, rotor_inertias(robot, program_symbols(robot, free)[4]),
                           tape.let, tape.vec)
    for k, s in enumerate(rec.qd):
        kseeds[s] = [_ZERO] * nz + [one if d == k else _ZERO for d in range(nv)]
    d = forward_derivatives(tape, tau, kseeds, nz + nv)
    col = [0, 1, 2, None, None, None] + list(range(3, nz))
    dq = [_ZERO if col[j] is None else d[i][col[j]] for i in range(nv) for j in range(nv)]
    dv = [d[i][nz + j] for i in range(nv) for j in range(nv)]
    programs = {k: rec.programs[k] for k in ("M", "tau", "friction")}
    programs["kin"] = kin
    programs["dtau"] = tape.program("dtau", [("dtau_dq", dq), ("dtau_dqd", dv)], ksyms, cse=cse)
    return programs
