"""The examples' claims, on shortened runs (tests/test_cli.py runs each example whole).

* examples/opspace_panda.py — the Panda's tool on a Cartesian circle, task-space
  inverse dynamics on the Pinocchio plant: the error is the closed-form solution
  of ë + Kd ė + Kp e = 0.
* examples/lqr_paper_arm.py — an LQR about q* ≠ 0 (τ* = g(q*)) of the paper arm,
  on the MuJoCo plant: it converges, and for small perturbations the nonlinear
  run differs from the linear prediction by O(ε²) (A and B from krondyn's
  ``linearize`` are right to first order; a wrong A or B would leave O(ε)).
* examples/solo12_standing.py — Solo12 on four point contacts: tests/test_example_solo12.py.
"""
from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np
import scipy.linalg

EXAMPLES = Path(__file__).parents[1] / "examples"


def example(name):
    return runpy.run_path(str(EXAMPLES / name))          # functions only: the __main__ block does not run


def test_opspace_example_tracks_the_circle():
    ex = example("opspace_panda.py")
    res, reference, error, predicted = ex["track"](duration=1.0, samples_per_s=100)
    assert res.success, res.message
    assert abs(error[0] - 0.02) < 1e-15
    assert np.abs(error - predicted).max() < 1e-9             # measured 2.7e-12 m


def test_lqr_example_stabilises_the_equilibrium_on_mujoco():
    ex = example("lqr_paper_arm.py")
    robot, A, B, K, x_star, tau_star = ex["design"]()
    import krondyn
    g = krondyn.compile(robot, quiet=True).g
    assert np.abs(x_star[:3]).min() > 0.3 and np.abs(tau_star - g(x_star[:3])).max() == 0
    assert np.abs(tau_star).max() > 1.0                          # gravity really loads this pose
    assert np.linalg.eigvals(A).real.max() > 1.0                 # open loop unstable (measured +5.3)
    assert np.linalg.eigvals(A - B @ K).real.max() < -5.0        # LQR: measured −10.0
    res, dx = ex["regulate"](robot, K, x_star, tau_star, ex["PERTURBATION"], 2.0)
    assert res.success, res.message
    dist = np.linalg.norm(dx, axis=1)
    assert dist[0] > 0.3 and dist[-1] < 1e-6                     # measured 4.4e-9 at 2 s
    Acl = A - B @ K
    devs = []
    for eps in (1e-2, 1e-3):
        d0 = ex["PERTURBATION"] * eps / np.abs(ex["PERTURBATION"]).max()
        res, dx = ex["regulate"](robot, K, x_star, tau_star, d0, 0.5, tol=1e-12)
        linear = np.array([scipy.linalg.expm(Acl * t) @ d0 for t in res.t])
        devs.append(np.abs(dx - linear).max())
    # second order: a tenth of the perturbation, a hundredth of the deviation (measured 1.16e-4, 1.15e-6)
    assert 80 < devs[0] / devs[1] < 125
    assert devs[1] < 5 * 1e-3 ** 2
