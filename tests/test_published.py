"""The built-in PUMA 560 against published numbers: SymPyBotics' test values
(computed with Corke's toolbox, asserted by SymPyBotics to 10 decimals)."""
import json
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

import krondyn
from engines import assert_close, symbolic_evaluator

DATA = json.loads((Path(__file__).parent / "data" / "sympybotics_puma560.json").read_text())


def test_puma560_matches_sympybotics_published_values():
    """SymPyBotics' published M, c = C q̇, g and τ (rigid body: no motors, no
    friction, g = 9.81) at its test state. Corke's link 1 (m = 0,
    I = diag(0, 0.35, 0)) is kept as is."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load("puma560")
    rigid = replace(robot, links=tuple(replace(l, actuator=None) for l in robot.links))
    ev = symbolic_evaluator(krondyn.derive(rigid, numeric=True))
    q, dq, ddq = (np.array(DATA[k], float) for k in ("q", "dq", "ddq"))
    ours = ev(q, dq)
    M_pub = np.array(DATA["M"], float).reshape(6, 6)
    # the published values are printed to ~10-16 significant digits
    assert_close(ours["M"], M_pub, rtol=1e-10, what="M")
    assert_close(ours["C"] @ dq, np.array(DATA["c"]), rtol=1e-10, what="c = C qd")
    assert_close(ours["g"], np.array(DATA["g"]), rtol=1e-10, what="g")
    tau = ours["M"] @ ddq + ours["C"] @ dq + ours["g"]
    assert_close(tau, np.array(DATA["tau"]), rtol=1e-10, what="tau")
