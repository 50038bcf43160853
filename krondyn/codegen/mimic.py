r"""Mimic joints in the compiled programs: one projection stage, for every backend.

A robot with mimic joints (:class:`~krondyn.robot.Mimic`) has n independent coordinates q
and n_f ≥ n joints, q_full = G q + b with G constant (:meth:`~krondyn.robot.Robot.mimic_map`).
The programs are written for the full robot (every joint independent,
:meth:`~krondyn.robot.Robot.without_mimic`) and then projected here, at the program level, so
that the C, NumPy, JAX and CasADi backends and every export language get the projected model
without knowing about mimic joints:

* **inputs**: each full joint's q, q̇, q̈ becomes a temporary of the independent inputs,
  q_f = a q_l + b, q̇_f = a q̇_l, q̈_f = a q̈_l (the k of ``kin`` keeps its layout);
* **outputs**, by virtual work (δW = τ_fullᵀ δq_full = τᵀ δq for δq_full = G δq):

  .. math::
     M = G^T M_{full} G,\quad C = G^T C_{full} G,\quad g = G^T g_{full},\quad
     \tau = G^T \tau_{full}(G q + b, G\dot q, G\ddot q),\quad
     \frac{\partial\tau}{\partial q} = G^T \frac{\partial\tau_{full}}{\partial q_{full}} G,\quad
     \frac{\partial\tau}{\partial\dot q} = G^T \frac{\partial\tau_{full}}{\partial\dot q_{full}} G.

  G constant keeps Ṁ − 2C skew (Ṁ = Gᵀ Ṁ_full G). The rotor inertias are in M_full and τ_full,
  so they are projected with them (a² G²Jm on the leader).
* **friction** constants, per joint in the full model, are mapped onto the leader: the viscous
  a² G²B, the Coulomb a |G|Tc± on the leader's Tc± (a > 0) or Tc∓ (a < 0) — exactly
  Gᵀ τ_f,full(G q̇). A mimic joint's actuator has no sigmoid friction
  (:class:`~krondyn.robot.Robot` refuses it).

The task-space programs ``fk`` and ``fkd`` are not used by the projected model: every model
answers ``fk``, ``jacobian`` and ``jacobian_dot_qd`` from the full robot's model of its backend
(every link's frame, J = J_full G; :class:`~krondyn.codegen.numeric_model.NumericModel`, and
``_mimic_task_space`` in :mod:`krondyn.codegen` for JAX and CasADi); in the projected part
they are placeholders of the n-joint layout (zeros, never called).
"""
from __future__ import annotations

import symengine as se

from ..errors import KrondynError
from ..robot import Robot
from .program import Program, _finish, input_symbols, upper_index
from .spatial import FRICTION_ROWS

__all__ = ["mimic_programs", "project_program"]

#: output groups of n_f entries (one per joint), projected by Gᵀ
_VECTORS = ("g", "tau")
#: output groups of n_f × n_f entries (row-major), projected as Gᵀ X G
_SQUARES = ("C", "dtau_dq", "dtau_dqd")
#: output groups left as they are (the kinematic stage, read by the other programs)
_KEPT = ("k",)
#: the task-space programs (placeholders of the n-joint layout in a projected part)
_TASKSPACE = ("fk", "fkd")


def mimic_programs(robot: Robot, build) -> dict:
    """The programs of *robot* for its independent coordinates.

    Parameters
    ----------
    robot : Robot
        Folded (:func:`krondyn.codegen.prepare.prepare`), with or without mimic joints.
    build : callable
        ``build(full_robot) → {name: Program}``: the programs of a robot without mimic joints.

    Returns
    -------
    dict of str → Program
        ``build(robot)`` itself when *robot* has no mimic joints (the code is unchanged, bit
        for bit); else every program projected (:func:`project_program`).
    """
    if not robot.has_mimic:
        return build(robot)
    full = build(robot.without_mimic())
    G, b = robot.mimic_map()
    rows = _friction_map(robot)
    return {name: project_program(prog, G, b, friction=rows, frames=len(robot.frames)) for name, prog in full.items()}


def _number(x: float):
    x = float(x)
    return se.Integer(int(x)) if x.is_integer() and abs(x) < 2**53 else se.RealDouble(x)


def _friction_map(robot: Robot):
    """Per full joint: (its index, its multiplier a (1 for an independent joint), its coordinate)."""
    return [(i, float(link.mimic.multiplier) if link.mimic is not None else 1.0, c)
            for i, (link, c) in enumerate(zip(robot.links, robot.coordinate_of))]


def project_program(prog: Program, G, b, *, friction=None, frames: int = 0) -> Program:
    """*prog* (written for the n_f full joints) as a program of the n independent coordinates.

    Parameters
    ----------
    prog : Program
    G : sequence of sequence of float, shape (n_f, n)
        q_full = G q + b.
    b : sequence of float, shape (n_f,)
    friction : list of (int, float, int), optional
        Per full joint: its index, multiplier and coordinate (for the friction rows).
    frames : int
        The robot's named frames (the task-space programs' frames after the links and the tool).

    Returns
    -------
    Program
        The same name; inputs q, q̇, q̈ of n entries (k and p as before); outputs projected by
        group (see the module text).
    """
    nf, n = len(G), len(G[0])
    Gs = [[_number(x) for x in row] for row in G]
    col = [next(j for j in range(n) if G[i][j] != 0) for i in range(nf)]     # one entry per row of G
    a_of = [Gs[i][col[i]] for i in range(nf)]
    old_inputs = {s: v for s, v in prog.symbols.items() if v[0] in ("q", "qd", "qdd")}
    symbols = {s: v for s, v in prog.symbols.items() if v[0] in ("k", "p")}
    m = sum(1 for v in symbols.values() if v[0] == "p")
    new = input_symbols(n, m)
    symbols.update({s: v for s, v in new.items() if v[0] != "p"})
    by_key = {v: s for s, v in new.items()}
    # 1. the full joints' inputs as temporaries of the independent ones
    rename, temps = {}, []
    for s, (arr, k) in sorted(old_inputs.items(), key=lambda kv: (kv[1][0], kv[1][1])):
        fresh = se.Symbol(f"_mimic_{arr}_{k}")
        rename[s] = fresh
        c = col[k]
        expr = a_of[k] * by_key[(arr, c)]
        if arr == "q" and b[k] != 0:
            expr = expr + _number(b[k])
        temps.append((fresh, expr))

    def ren(e):
        return e.xreplace(rename) if rename and e.free_symbols else e
    temps += [(s, ren(e)) for s, e in prog.temps]
    # 2. the old outputs as temporaries, the new ones their projections
    outs = []
    for k, e in enumerate(prog.outputs):
        s = se.Symbol(f"_mimic_out_{k}")
        temps.append((s, ren(e)))
        outs.append(s)
    blocks, at = {}, 0
    for name, size in prog.groups:
        blocks[name] = outs[at:at + size]
        at += size
    fric = None
    if all(row in blocks and len(blocks[row]) == nf for row in FRICTION_ROWS):
        fric = _project_friction(blocks, friction or [(i, 1.0, i) for i in range(nf)], n)
    groups, outputs = [], []
    for name, size in prog.groups:
        block = blocks[name]
        if fric is not None and name in fric:
            out = fric[name]
        elif prog.name in _TASKSPACE:
            size_n = {"T": 12 * (n + 1 + frames)}.get(name, 3 * n)
            out = [se.Integer(0)] * size_n
        elif name in _KEPT:
            out = block
        elif name in _VECTORS and size == nf:
            acc = [[] for _ in range(n)]
            for i in range(nf):
                acc[col[i]].append(a_of[i] * block[i])
            out = [_sum(t) for t in acc]
        elif name == "M" and size == nf * (nf + 1) // 2:
            # G has one entry per row (joint i → coordinate col[i], factor a_of[i]): each full entry
            # adds to one projected entry, O(n_f²) work
            acc = {}
            for (i, j), e in zip(upper_index(nf), block):
                for r, c in ((i, j), (j, i)) if i != j else ((i, j),):
                    if col[r] <= col[c]:
                        acc.setdefault((col[r], col[c]), []).append(a_of[r] * a_of[c] * e)
            out = [_sum(acc.get(key, ())) for key in upper_index(n)]
        elif name in _SQUARES and size == nf * nf:
            acc = {}
            for i in range(nf):
                for j in range(nf):
                    acc.setdefault((col[i], col[j]), []).append(a_of[i] * a_of[j] * block[i * nf + j])
            out = [_sum(acc.get((r, c), ())) for r in range(n) for c in range(n)]
        else:
            raise KrondynError(f"{prog.name}: output group {name!r} ({size} entries) has no mimic projection "
                               "(a program layout this stage does not know: codegen/mimic.py)")
        groups.append((name, len(out)))
        outputs.extend(out)
    return _finish(prog.name, temps, outputs, tuple(groups), symbols, cse=False)


def _sum(terms):
    terms = [t for t in terms if t != 0]
    return se.Add(*terms) if terms else se.Integer(0)


def _project_friction(blocks: dict, friction, n) -> dict:
    """The friction rows of n coordinates from the n_f joints' (virtual work; module text):
    viscous a² G²B, Coulomb a |G|Tc± onto Tc± (a > 0) or Tc∓ (a < 0); the sigmoid rows are the
    independent joint's own (a mimic joint has none, so their sum over the joints is it)."""
    out = {row: [[] for _ in range(n)] for row in FRICTION_ROWS}
    swap = {"coulomb_pos": "coulomb_neg", "coulomb_neg": "coulomb_pos"}
    for i, a, c in friction:
        out["viscous"][c].append(_number(a * a) * blocks["viscous"][i])
        for row in swap:
            out[row if a > 0 else swap[row]][c].append(_number(a) * blocks[row][i])
        for row in FRICTION_ROWS[3:]:
            out[row][c].append(blocks[row][i])
    return {row: [_sum(t) for t in terms] for row, terms in out.items()}
