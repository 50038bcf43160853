"""krondyn.simulate: physics checks along simulated runs, and failures that end cleanly.

* tau = 0, no gravity: K is conserved to integrator tolerance (krondyn's model
  and the independent Pinocchio plant);
* in general E = K + P changes by the work of the torques,
  E(t) − E(0) = ∫ q̇ᵀ τ dt (P from numeric forward kinematics, not from g);
* qᵀ(Ṁ − 2C)q̇ = 0 at every sample, and the model's Ṁ is the time derivative
  of M(q(t)) along the run (central differences).
"""
import math

import numpy as np
import pytest
from scipy.integrate import cumulative_simpson

import pinocchio  # noqa: F401  (a test dependency, pyproject [test]: no skip)

import krondyn
from engines import assert_close
from krondyn.sim.control import PDGravity, SineReference
from krondyn.sim.integrate import METHODS, SimulationError, SimulationResult, simulate
from compiled import numeric_model
from krondyn.validate import pinocchio_plant


@pytest.fixture(scope="module")
def robot():
    return krondyn.load("paper-3link")


@pytest.fixture(scope="module")
def model(robot):
    return numeric_model(robot)


@pytest.fixture(scope="module")
def free_robot(robot):
    return robot.with_parameters(g=0.0)


def zero(t, q, qd):
    return np.zeros(3)


def test_krondyn_simulate_is_the_function_and_result_fields(model):
    assert krondyn.simulate is simulate
    res = krondyn.simulate(model, zero, (0, 0.05), [0.1, 0.2, 0.3], [0, 0, 0])
    assert isinstance(res, SimulationResult) and res.success and res.status == 0
    assert res.t.shape == (51,) and res.t[1] == pytest.approx(1e-3)
    for name in ("q", "qd", "qdd", "tau"):
        assert getattr(res, name).shape == (51, 3)
    assert res.energy.shape == res.kinetic.shape == res.potential.shape == (51,)
    assert not res.q.flags.writeable
    assert res.plant == "krondyn" and res.method.startswith("DOP853")


@pytest.mark.parametrize("which", ["krondyn", "pinocchio"])
def test_kinetic_energy_conserved_without_torque_and_gravity(free_robot, which):
    plant = numeric_model(free_robot) if which == "krondyn" else pinocchio_plant(free_robot)
    res = simulate(plant, zero, (0, 1.0), [0.3, -0.4, 0.8], [2.0, -1.5, 3.0], rtol=1e-12, atol=1e-12,
                   t_eval=np.linspace(0, 1, 201))
    assert res.success
    assert np.abs(res.potential).max() == 0.0
    drift = np.abs(res.kinetic - res.kinetic[0]).max() / res.kinetic[0]
    assert drift < 1e-10, drift
    assert np.ptp(res.q[:, 0]) > 0.5            # it did move


def test_energy_rate_is_the_power_of_the_torques(robot, model):
    """E(t) − E(0) = ∫ q̇ᵀ τ dt along a run with gravity and smooth torques (the arm swings
    through large angles; the quadrature is Simpson's on 1 ms samples)."""
    def ctrl(t, q, qd):
        return np.array([2 * np.sin(3 * t), 1.5 * np.cos(2 * t), 0.3 * np.sin(5 * t)])
    t = np.linspace(0, 1.5, 1501)
    res = simulate(model, ctrl, (0, 1.5), [0.0, 0.2, -0.3], [0.5, 0.0, 0.0], rtol=1e-12, atol=1e-12, t_eval=t)
    assert res.success
    work = cumulative_simpson(res.power, x=res.t, initial=0.0)
    gained = res.energy - res.energy[0]
    scale = np.abs(res.power).max() * 1.5
    assert np.abs(gained - work).max() <= 1e-8 * scale, np.abs(gained - work).max()
    assert np.abs(work).max() > 0.1 * scale / 1.5     # the torques did real work
    # the same run on the Pinocchio plant conserves its own energy balance (Pinocchio's P)
    res_pin = simulate(pinocchio_plant(robot), ctrl, (0, 1.5), [0.0, 0.2, -0.3], [0.5, 0.0, 0.0], rtol=1e-12,
                       atol=1e-12, t_eval=t)
    work_pin = cumulative_simpson(res_pin.power, x=res_pin.t, initial=0.0)
    assert np.abs(res_pin.energy - res_pin.energy[0] - work_pin).max() <= 1e-8 * scale
    assert np.abs(res_pin.q - res.q).max() < 1e-7


def test_skew_symmetry_at_every_sample(robot, model):
    """Ṁ − 2C is skew and q̇ᵀ(Ṁ − 2C)q̇ = 0 at every sample, with Ṁ computed two ways that
    do not go through C: U = ∂M/∂q (1 ⊗ q̇) (eq. 40, from dM_dq) and central differences
    of M(q(t)) along the run."""
    ctrl = PDGravity(model, SineReference((1.0, 0.75, 0.5)), kp=50.0, kd=5.0)
    t = np.linspace(0, 1.0, 401)
    res = simulate(model, ctrl, (0, 1.0), [0.0, 0.0, 0.0], [1.0, -1.0, 2.0], rtol=1e-12, atol=1e-12, t_eval=t)
    assert res.success
    n = 3
    C = model.C(res.q, res.qd)
    dM = model.dM_dq(res.q)                                     # (N, n, n²)
    U = np.einsum("nijk,nk->nij", dM.reshape(len(t), n, n, n), res.qd)   # column j n + k: dM[:, j]/dq_k
    assert_close(U, model.Mdot(res.q, res.qd), rtol=1e-12, what="U of eq. 40 vs model Mdot")
    N = U - 2 * C
    quad = np.einsum("ni,nij,nj->n", res.qd, N, res.qd)
    scale = np.einsum("ni,nij,nj->n", np.abs(res.qd), np.abs(U) + 2 * np.abs(C), np.abs(res.qd)).max()
    assert np.abs(quad).max() <= 1e-13 * scale, np.abs(quad).max()
    skew_err = np.abs(N + np.swapaxes(N, 1, 2)).max()
    assert skew_err <= 1e-13 * np.abs(U).max(), skew_err
    # U is the time derivative of M(q(t)) along the run (central differences of the samples)
    M = model.M(res.q)
    h = t[1] - t[0]
    fd = (M[2:] - M[:-2]) / (2 * h)
    assert_close(fd, U[1:-1], rtol=1e-3, what="Mdot vs dM/dt")


def test_nonfinite_torque_stops_with_a_message(model):
    def bad(t, q, qd):
        return np.full(3, np.nan) if t > 0.3 else np.zeros(3)
    res = simulate(model, bad, (0, 1.0), np.zeros(3), np.zeros(3))
    assert not res.success and res.status == -1
    assert "torque is not finite" in res.message and "t = 0.3" in res.message
    assert 0.25 < res.t[-1] <= 0.3 + 1e-12
    for a in (res.q, res.qd, res.qdd, res.tau, res.energy):
        assert np.all(np.isfinite(a))


def test_diverging_state_stops_with_a_message(model):
    res = simulate(model, lambda t, q, qd: np.array([1e7, 0, 0]), (0, 10.0), np.zeros(3), np.zeros(3),
                   max_state=1e4)
    assert not res.success and "diverged" in res.message
    assert res.t[-1] < 10.0 and np.all(np.isfinite(res.q))


def test_stiff_problem_gives_up_instead_of_hanging(model):
    stiff = PDGravity(model, SineReference((1.0, 0.75, 0.5)), kp=1e12, kd=1e3)
    res = simulate(model, stiff, (0, 1.0), np.zeros(3), np.zeros(3), max_nfev=5_000)
    assert not res.success and "gave up after 5000 evaluations" in res.message and "Radau" in res.message


def test_bad_arguments_are_named(model):
    with pytest.raises(SimulationError, match="method"):
        simulate(model, zero, (0, 1), np.zeros(3), np.zeros(3), method="euler")
    with pytest.raises(krondyn.StateError, match="q0"):
        simulate(model, zero, (0, 1), np.zeros(2), np.zeros(3))
    with pytest.raises(SimulationError, match="t_span"):
        simulate(model, zero, (1, 0), np.zeros(3), np.zeros(3))
    with pytest.raises(SimulationError, match="rtol"):
        simulate(model, zero, (0, 1), np.zeros(3), np.zeros(3), rtol=-1)
    with pytest.raises(SimulationError, match="t_eval"):
        simulate(model, zero, (0, 1), np.zeros(3), np.zeros(3), t_eval=[0.5, 0.2])
    with pytest.raises(SimulationError, match="torque: returned shape"):
        simulate(model, lambda t, q, qd: np.zeros(2), (0, 1), np.zeros(3), np.zeros(3))
    assert "DOP853" in METHODS and "Radau" in METHODS


def test_implicit_method_runs(model):
    res = simulate(model, zero, (0, 0.2), [0.1, 0.2, 0.3], np.zeros(3), method="Radau", rtol=1e-8, atol=1e-8)
    ref = simulate(model, zero, (0, 0.2), [0.1, 0.2, 0.3], np.zeros(3))
    assert res.success and np.abs(res.q - ref.q).max() < 1e-6


def test_progress_is_reported(model):
    seen = []
    simulate(model, zero, (0, 0.5), [0.1, 0.2, 0.3], np.zeros(3), progress=seen.append)
    assert seen and seen[-1] == 1.0 and all(0 <= f <= 1 for f in seen)
    assert math.isclose(max(seen), 1.0)


def test_import_krondyn_stays_cheap():
    """`krondyn.simulate` is exported without importing SciPy, matplotlib or the engines."""
    import subprocess
    import sys
    code = ("import sys, krondyn; assert callable(krondyn.simulate); "
            "print(sorted(m for m in ('scipy', 'matplotlib', 'mujoco', 'pinocchio') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
