"""The paper's three-link arm: derive M, C, g, check the skew symmetry, evaluate at a state.

Run: python examples/paper_model.py
"""
import numpy as np
import sympy as sp

import krondyn
from krondyn.symbolic.checks import check_model
from krondyn.symbolic.simplify import simplify_matrix

robot = krondyn.load("paper-3link")
model = krondyn.derive(robot)

M = simplify_matrix(model.M, model.q)
print("M22 =", M[1, 1])                        # eq. (64)
print("g =", list(simplify_matrix(model.g, model.q)))   # eq. (69)
print("LaTeX of C23:", sp.latex(simplify_matrix(model.C, model.q)[1, 2]))

report = check_model(model, states=10)
print("\n".join(report.lines()))

# numbers from eq. (71) substituted, evaluated at one state
numeric = krondyn.derive(robot, numeric=True)
values = {str(s): v for s, v in zip([*model.q, *model.qd], [0.1, 0.2, 0.3, 1.0, 0.5, -0.5])}
C = np.array(numeric.C.subs(values), dtype=float)
print("C at the state:\n", C)
