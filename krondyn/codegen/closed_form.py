r"""The kernels from the expanded closed-form model (``method="closed-form"``).

The symbolic M (28), the unique entries of ∂M/∂q (Definition 2: for each k,
:math:`\partial M_{ij}/\partial q_k`, i ≤ j) and g (45) go through one
SymEngine ``cse``; C is then assembled in the generated code by the
Kronecker formula (52), entry by entry,

.. math:: C_{ij} = \tfrac12\sum_k \big(\partial_k M_{ij} + \partial_j M_{ik} - \partial_i M_{jk}\big)\dot q_k ,

i.e. :math:`\tfrac12(U + V - V^T)` with U and V of eq. (53). This is the
paper's formula taken literally; it is the cross-check of the default
``method="spatial"`` (:mod:`krondyn.codegen.spatial`), and it is slow to build
for 6–7 joints (see ``docs/codegen.md``).
"""
from __future__ import annotations

import symengine as se

from ..symbolic.dynamics import dynamics
from ..symbolic.kinematics import kinematics
from ..robot import Robot
from .program import Program, build_program, input_symbols, upper_index

__all__ = ["closed_form_programs"]


def closed_form_programs(robot: Robot, free: tuple[str, ...], *, cse: bool = True) -> dict[str, Program]:
    """The kernels of *robot* (same names and layout as
    :func:`krondyn.codegen.spatial.spatial_programs`) from its symbolic model."""
    dyn = dynamics(kinematics(robot))
    n, m = robot.n, len(free)
    syms = input_symbols(n, m)
    ren = {se.Symbol(name): se.Symbol(f"_p_{k}") for k, name in enumerate(free)}
    ren.update({robot.q[k]: se.Symbol(f"_q_{k}") for k in range(n)})

    def f(e):
        return e.xreplace(ren) if e.free_symbols else e

    up = upper_index(n)
    pos = {ij: u for u, ij in enumerate(up)}
    nu = len(up)
    Mu = [f(dyn.M[i, j]) for i, j in up]
    Du = [f(dyn.dM_dq[i, j * n + k]) for k in range(n) for i, j in up]
    g = [f(dyn.g[i, 0]) for i in range(n)]
    kin = build_program("kin", [("k", Mu + Du + g)], syms, cse=cse)
    g_prog = build_program("g", [("g", g)], syms, cse=cse)

    nk = len(Mu) + len(Du) + len(g)
    ks = [se.Symbol(f"_k_{j}") for j in range(nk)]
    ksyms = dict(syms)
    for j, s in enumerate(ks):
        ksyms[s] = ("k", j)
    qd = [se.Symbol(f"_qd_{k}") for k in range(n)]
    qdd = [se.Symbol(f"_qdd_{k}") for k in range(n)]

    def M(i, j):
        return ks[pos[(min(i, j), max(i, j))]]

    def D(i, j, k):     # ∂M_ij / ∂q_k
        return ks[nu + k * nu + pos[(min(i, j), max(i, j))]]

    C = [[sum(((D(i, j, k) + D(i, k, j) - D(j, k, i)) * qd[k] for k in range(n)), se.Integer(0)) / 2
          for j in range(n)] for i in range(n)]                                   # (52)
    gk = [ks[nu + n * nu + i] for i in range(n)]
    tau = [sum((M(i, j) * qdd[j] + C[i][j] * qd[j] for j in range(n)), se.Integer(0)) + gk[i]
           for i in range(n)]
    from .spatial import friction_exprs
    return {
        "g": g_prog,
        "kin": kin,
        "M": build_program("M", [("M", [M(i, j) for i, j in up])], ksyms, cse=False),
        "gk": build_program("gk", [("g", gk)], ksyms, cse=False),
        "C": build_program("C", [("C", [C[i][j] for i in range(n) for j in range(n)])], ksyms, cse=cse),
        "tau": build_program("tau", [("tau", tau)], ksyms, cse=cse),
        "friction": build_program("friction", friction_exprs(robot, f), syms, cse=False),
    }
