"""One front for every compiled model (codegen/front.py): the three model classes share
CompiledModel — its documentation, with_params, frames and linearize — and linearize agrees
with Pinocchio's computeABADerivatives on every backend."""
from __future__ import annotations

import inspect
import typing
import warnings

import numpy as np
import pytest

import krondyn
from engines import assert_close, dh_numbers, pinocchio_from_dh, random_states
from krondyn.codegen.casadi_backend import CasadiModel
from krondyn.codegen.front import EXTRA_METHODS, METHODS, CompiledModel
from krondyn.codegen.jax_backend import JaxModel
from krondyn.codegen.numeric_model import NumericModel

import jax
import pinocchio as pin

jax.config.update("jax_enable_x64", True)

BACKENDS = ("c", "numpy", "jax", "casadi")


def _load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name)


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    cache = tmp_path_factory.mktemp("front-cache")
    out = {}

    def get(name, backend):
        if (name, backend) not in out:
            out[name, backend] = krondyn.compile(_load(name), backend, cache_dir=cache, quiet=True)
        return out[name, backend]
    return get


def test_the_three_model_classes_share_one_base_and_compile_says_so():
    for cls in (NumericModel, JaxModel, CasadiModel):
        assert issubclass(cls, CompiledModel)
    assert typing.get_type_hints(krondyn.compile)["return"] is CompiledModel


@pytest.mark.parametrize("backend", BACKENDS)
def test_every_method_is_documented_once(models, backend):
    model = models("planar2r", backend)
    for name in METHODS + EXTRA_METHODS + ("linearize", "with_params"):
        doc = inspect.getdoc(getattr(type(model), name))
        assert doc == inspect.getdoc(getattr(CompiledModel, name)), f"{backend} {name}"
        assert "Parameters" in doc or name == "with_params", name


@pytest.mark.parametrize("backend", BACKENDS)
def test_with_params_and_frames_behave_alike(models, backend):
    model = models("planar2r", backend)
    with pytest.raises(krondyn.StateError, match=r"params: expected 0 values"):
        model.with_params([1.0])
    assert model.with_params([]).n == 2 and repr(model).startswith(f"<{type(model).__name__} 'planar2r' n=2")
    for bad, what in (("hand", "no frame 'hand'"), (3, "3 is out of range"), (1.5, "expected an integer")):
        with pytest.raises(krondyn.StateError, match=f"jacobian: link: {what}"):
            model.jacobian(np.zeros(2), link=bad)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", ["paper-3link", "puma560"])
def test_linearize_equals_pinocchio_aba_derivatives(models, name, backend):
    """A = [[0, 1], [∂q̈/∂q, ∂q̈/∂q̇]], B = [0; M⁻¹] against computeABADerivatives (the PUMA
    with its rotor inertias as Pinocchio's armature; friction left out: a robot without
    viscous friction is compared, or Pinocchio's derivative gets the viscous term)."""
    model = models(name, backend)
    robot = model.robot
    conv, rows, kinds, inertials, gravity, armature = dh_numbers(robot)
    pm = pinocchio_from_dh(conv, rows, kinds, inertials, gravity, armature)
    pd = pm.createData()
    n = model.n
    folded = krondyn.substitute(robot)
    viscous = np.array([0.0 if l.actuator is None else float(l.actuator.gear_ratio ** 2 * l.actuator.viscous)
                        for l in folded.links])
    for q, qd, _ in random_states(n, 3, seed=4):
        tau = np.asarray(model.g(q)) + 0.3
        A, B = (np.asarray(x) for x in model.linearize(q, qd, tau))
        # Pinocchio has no Coulomb friction: give it the torque that is left after krondyn's friction
        tau_pin = tau - np.asarray(model.friction(qd))
        pin.computeABADerivatives(pm, pd, q, qd, tau_pin)
        dq, dv, minv = pd.ddq_dq, pd.ddq_dv, pd.Minv
        minv = np.triu(minv) + np.triu(minv, 1).T
        dv = dv - minv * viscous          # the viscous term −M⁻¹ G²B of ∂q̈/∂q̇
        assert_close(A[:n, :n], np.zeros((n, n)), what="A top left")
        assert_close(A[:n, n:], np.eye(n), what="A top right")
        assert_close(A[n:, :n], dq, rtol=1e-9, what=f"{name} {backend} dqdd/dq", floor=1.0)
        assert_close(A[n:, n:], dv, rtol=1e-9, what=f"{name} {backend} dqdd/dqd", floor=1.0)
        assert_close(B[:n], np.zeros((n, n)), what="B top")
        assert_close(B[n:], minv, rtol=1e-9, what=f"{name} {backend} Minv", floor=1.0)
    # a batch gives the single-state results
    Q = np.stack([s[0] for s in random_states(n, 3, seed=5)])
    QD = np.stack([s[1] for s in random_states(n, 3, seed=5)])
    T = np.asarray(model.g(Q)) + 0.1
    A, B = (np.asarray(x) for x in model.linearize(Q, QD, T))
    A1, B1 = (np.asarray(x) for x in model.linearize(Q[1], QD[1], T[1]))
    assert A.shape == (3, 2 * n, 2 * n) and B.shape == (3, 2 * n, n)
    assert_close(A[1], A1, rtol=1e-12, floor=1.0)
    assert_close(B[1], B1, rtol=1e-12, floor=1.0)
