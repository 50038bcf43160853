"""The C extension's glue (``templates/*.c``: Ṁ, ∂M/∂q, the Cholesky solves, friction, the frames'
Jacobians, the derivatives' solves) against the NumPy backend's own assembly of the same
programs (LAPACK's Cholesky, NumPy's friction and Jacobians), method by method, for sizes at and
around the vector widths (4, 8, 16 coordinates), one state and a batch that leaves a remainder.

Why these sizes: the glue is compiled at -O1 (``c_backend.UNIT_FLAGS``), and GCC 12.2 at -O1
deletes the call to a small static helper that writes an n × n block through a pointer
argument when n = 8 and the helper is called with two different strides (found while writing
Ṁ = C + Cᵀ as one helper for Ṁ and ∂M/∂q: Ṁ came back uninitialised for an 8-joint robot, right
for 7 and 9; a 20-line C file reproduces it: the call is gone from the assembly, and
``-fno-tree-loop-optimize`` or -O2 keeps it). The glue writes such loops inline; this test keeps
any such miscompilation of the glue from passing unseen.
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest

import krondyn

from test_bitwise import random_chain

SIZES = (4, 8, 16)


def _models(n, tmp_path_factory):
    robot = random_chain(seed=1000 + n, n=n)
    cache = tmp_path_factory.getbasetemp() / "glue-cache"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.CompilerWarning)
        c = krondyn.compile(robot, "c", quiet=True, cache_dir=cache)
        py = krondyn.compile(robot, "numpy", quiet=True, cache_dir=cache)
    assert c.backend == "c", "no C compiler: the C glue cannot be checked"
    return robot, c, py


def _close(a, b, what):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, what
    assert np.isfinite(a).all(), what
    scale = max(1.0, float(np.abs(b).max()))
    assert np.abs(a - b).max() <= 1e-11 * scale, (what, float(np.abs(a - b).max()))


@pytest.mark.parametrize("n", SIZES)
def test_every_c_method_equals_the_numpy_assembly(n, tmp_path_factory):
    robot, c, py = _models(n, tmp_path_factory)
    rng = np.random.default_rng(n)
    for shape in ((n,), (2 * 8 + 3, n)):
        q, qd, qdd = rng.uniform(-1, 1, (3,) + shape)
        tau = py.tau(q, qd, qdd)
        calls = {"M": (q,), "g": (q,), "C": (q, qd), "MCg": (q, qd), "tau": (q, qd, qdd), "qdd": (q, qd, tau),
                 "Mdot": (q, qd), "dM_dq": (q,), "friction": (qd,), "tau_derivatives": (q, qd, qdd),
                 "qdd_derivatives": (q, qd, tau)}
        for name, args in calls.items():
            got, want = getattr(c, name)(*args), getattr(py, name)(*args)
            if isinstance(want, tuple):
                for k, (x, y) in enumerate(zip(got, want)):
                    _close(x, y, f"{name}[{k}] {shape}")
            else:
                _close(got, want, f"{name} {shape}")
        # the frames: every link, the tool, one by one and stacked
        _close(c.fk(q), py.fk(q), f"fk {shape}")
        for link in list(range(1, n + 1)) + ["tool"]:
            _close(c.jacobian(q, link), py.jacobian(q, link), f"jacobian {link} {shape}")
            _close(c.jacobian_dot_qd(q, qd, link), py.jacobian_dot_qd(q, qd, link), f"jacobian_dot_qd {link} {shape}")
        links = [1, n, "tool"]
        _close(c.jacobians(q, links), py.jacobians(q, links), f"jacobians {shape}")
    # the forward dynamics inverts the inverse dynamics (the glue's Cholesky solve itself)
    q, qd, qdd = rng.uniform(-1, 1, (3, n))
    _close(c.qdd(q, qd, c.tau(q, qd, qdd)), qdd, "qdd(tau(qdd))")
