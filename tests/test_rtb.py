"""The built-in PUMA 560 (motors included) against the Robotics Toolbox for Python.

Source of the reference values: roboticstoolbox-python's ``models.DH.Puma560``
(Corke & Armstrong-Hélouvry's numbers, the same ones ``krondyn/robots/puma560.yaml``
transcribes) and its own recursive Newton–Euler code:

* ``inertia(q)``  — rne with q̇ = 0, q̈ = columns of 1, no gravity: the rigid M plus G² Jm;
* ``coriolis(q, q̇)`` — rne of a copy with friction removed (``nofriction(True, True)``):
  the Christoffel C, equal entry by entry to the Kronecker C of eq. (52);
* ``gravload(q)`` — rne at q̇ = q̈ = 0 (friction is zero at rest);
* ``rne(q, q̇, q̈)`` — M q̈ + C q̇ + g + G² B q̇ + |G| Tc± : the torque the motors supply;
* ``friction(q̇)`` — the friction torque *acting on* the joint, −(G² B q̇ + |G| Tc±).

krondyn's model is evaluated by tests/engines.py's ``symbolic_evaluator`` (a Lambdify of
the symbolic M, C, g) plus the friction built from ``Dynamics.viscous`` / ``coulomb``, and
by ``krondyn.compile`` (NumPy backend); see docs/identification.md for the conventions.
"""
import warnings

import numpy as np
import pytest
import symengine as se

import krondyn
from engines import assert_close, random_states, symbolic_evaluator

import roboticstoolbox as rtb  # a test dependency (pyproject [test]): never skipped

RTOL = 1e-8


@pytest.fixture(scope="module")
def models():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        robot = krondyn.load("puma560")
    model = krondyn.derive(robot, numeric=True)
    dyn = model.dynamics
    viscous = np.array([float(e) for e in dyn.viscous])
    coulomb = np.array([[float(dyn.coulomb[i, k]) for k in range(2)] for i in range(robot.n)])

    def friction(qd):
        """τ_f = G² B q̇ + |G| Tc+ (q̇ > 0) or |G| Tc− (q̇ < 0), 0 at rest."""
        return viscous * qd + np.where(qd > 0, coulomb[:, 0], np.where(qd < 0, coulomb[:, 1], 0.0))

    return robot, symbolic_evaluator(model), friction, rtb.models.DH.Puma560()


def states():
    """24 seeded random states; in the last four some joints are exactly at rest
    (q̇_j = 0: no Coulomb friction) or barely moving either way."""
    out = list(random_states(6, 20, seed=11))
    rng = np.random.default_rng(12)
    for k in range(4):
        q, qd, qdd = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-2, 2, 6), rng.uniform(-3, 3, 6)
        qd[k::2] = 0.0
        qd[(k + 1) % 6] = 1e-9 * (-1) ** k
        out.append((q, qd, qdd))
    return out


def test_constants_are_the_toolbox_s(models):
    robot, _, _, puma = models
    for link, ref in zip(robot.links, puma.links):
        a = link.actuator
        assert float(a.gear_ratio) == ref.G and float(a.rotor_inertia) == ref.Jm and float(a.viscous) == ref.B
        assert [float(c) for c in a.coulomb] == list(ref.Tc)
        assert float(link.inertial.mass) == ref.m
    assert [float(g.subs({se.Symbol("g"): 9.81})) for g in robot.gravity] == [0, 0, -9.81]
    assert np.allclose(puma.gravity, [0, 0, -9.81])


def test_M_C_g_tau_match_the_toolbox(models):
    _, ev, friction, puma = models
    worst = {}
    for q, qd, qdd in states():
        ours = ev(q, qd)
        M, C, g = ours["M"], ours["C"], ours["g"]
        tau = M @ qdd + C @ qd + g + friction(qd)
        c_floor = np.abs(M).max() * np.abs(qd).max()
        for name, a, b, floor in [("M", M, puma.inertia(q), 0.0),
                                  ("C", C, puma.coriolis(q, qd), c_floor),
                                  ("g", g, puma.gravload(q), 0.0),
                                  ("tau", tau, puma.rne(q, qd, qdd), 0.0),
                                  ("tau (rne_python)", tau, puma.rne_python(q, qd, qdd), 0.0)]:
            assert_close(a, b, rtol=RTOL, what=name, floor=floor)
            scale = max(np.abs(b).max(), floor)
            worst[name] = max(worst.get(name, 0.0), np.abs(a - b).max() / scale)
    print("max relative error vs roboticstoolbox:", {k: f"{v:.1e}" for k, v in worst.items()})


def test_friction_sign_and_rest_convention(models):
    """The toolbox's ``friction`` is the torque acting on the joint: −(krondyn's τ_f)."""
    _, _, friction, puma = models
    for _, qd, _ in states():
        assert_close(friction(qd), -puma.friction(qd), rtol=RTOL, what="friction")
    qd = np.zeros(6)
    assert np.all(friction(qd) == 0) and np.all(puma.friction(qd) == 0)
    # Tc+ for q̇ > 0 (joint rate, whatever the sign of the gear ratio), so friction opposes motion
    for sign in (1.0, -1.0):
        f = friction(sign * np.full(6, 1e-12))
        assert np.all(np.sign(f) == sign)


def test_compiled_model_matches_the_toolbox(models):
    """krondyn.compile's numeric model (NumPy backend) against the same toolbox functions."""
    robot, _, _, puma = models
    model = krondyn.compile(robot, backend="numpy", cache=False, quiet=True)
    assert model.has_friction
    for q, qd, qdd in states():
        M = model.M(q)
        assert_close(M, puma.inertia(q), rtol=RTOL, what="compiled M")
        assert_close(model.C(q, qd), puma.coriolis(q, qd), rtol=RTOL, what="compiled C",
                     floor=np.abs(M).max() * np.abs(qd).max())
        assert_close(model.g(q), puma.gravload(q), rtol=RTOL, what="compiled g")
        assert_close(model.tau(q, qd, qdd), puma.rne(q, qd, qdd), rtol=RTOL, what="compiled tau")
        assert_close(model.friction(qd), -puma.friction(qd), rtol=RTOL, what="compiled friction")
