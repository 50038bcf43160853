"""Floating bases compiled, as users call them (a review): runtime parameters of the base body
alongside the links' reaching the frames, ∂M/∂q on CasADi symbols — against Pinocchio's
free-flyer model of the same robot (:func:`krondyn.validate.pinocchio.robot_model`) or central
differences of Pinocchio's CRBA.
"""
from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import krondyn
from krondyn.io.robotfile import robot_from_mapping
from krondyn.validate.pinocchio import robot_model
from test_floating_compiled import close, states

LWA = pin.LOCAL_WORLD_ALIGNED

#: a base body whose mass is a parameter, and a link length that is one (the frames depend on it)
HOPPER = {
    "name": "hopper",
    "gravity": [0, 0, -9.81],
    "parameters": {"mb": 4.0, "l": 0.4},
    "base": {"type": "floating", "name": "body", "mass": "mb", "com": [0.02, -0.01, 0.05],
             "inertia": [0.1, 0.2, 0.15, 0.01, -0.02, 0.005]},
    "links": [{"name": "thigh", "joint": "revolute", "origin": {"xyz": [0, 0.1, 0]}, "axis": [0, 1, 0],
               "mass": 1.0, "com": [0, 0, -0.2], "inertia": [0.01, 0.01, 0.001]},
              {"name": "shin", "joint": "prismatic", "origin": {"xyz": [0, 0, "-l"]}, "axis": [0, 0, 1],
               "mass": 0.5, "com": [0, 0, -0.1], "inertia": [0.004, 0.004, 0.0005],
               "limits": {"position": [-0.1, 0.1]}}],
}


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("floating-review-cache")


def build(robot, backend, cache, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.CompilerWarning)
        return krondyn.compile(robot, backend=backend, cache_dir=cache, quiet=True, **options)


def _shin_frame(ref):
    """Pinocchio's frame at the shin's link frame (robot_model adds joints, not frames)."""
    return ref.addFrame(pin.Frame("shin", ref.getJointId("joint2"), 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))


def _check_frames(model, ref, Q, V, **params):
    fid = _shin_frame(ref)
    for q, v in zip(Q, V):
        data = ref.createData()
        pin.forwardKinematics(ref, data, q, v, np.zeros(ref.nv))
        pin.updateFramePlacements(ref, data)
        J = pin.computeFrameJacobian(ref, ref.createData(), q, fid, LWA)
        close(model.fk(q, "shin", **params), data.oMf[fid].homogeneous, what="fk")
        close(np.asarray(model.fk(q, **params))[1], data.oMf[fid].homogeneous, what="fk of every link")
        close(model.jacobian(q, "shin", **params), J, what="J")
        close(np.asarray(model.jacobians(q, ["shin", "thigh"], **params))[0], J, what="jacobians")
        close(model.jacobian_dot_qd(q, v, "shin", **params),
              pin.getFrameClassicalAcceleration(ref, data, fid, LWA).vector, what="J-dot v")
        close(model.com(q, **params), pin.centerOfMass(ref, ref.createData(), q), what="com")
        close(model.centroidal_map(q, **params), pin.computeCentroidalMap(ref, ref.createData(), q), what="A_G")
        close(model.M(q, **params), pin.crba(ref, ref.createData(), q), what="M")


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_a_parameter_of_the_base_body_alone_is_free_with_the_frames(backend, cache):
    """free=["mb", "l"]: mb is in the base body only, which the frames' fixed-base model does not
    have (it was a KrondynError "'mb' is not a parameter" at the first fk), and the params the
    frames get are l alone (params=, with_params, the defaults)."""
    robot = robot_from_mapping(HOPPER, source="hopper.yaml")
    model = build(robot, backend, cache, free=["mb", "l"])
    assert model.free == ("mb", "l")
    Q, V, _ = states(robot, 2, 3)
    _check_frames(model, robot_model(robot), Q, V)
    other = robot_model(robot.with_parameters(mb=6.5, l=0.3))
    _check_frames(model, other, Q, V, params=np.array([6.5, 0.3]))
    _check_frames(model, other, Q, V, params=[6.5, 0.3])
    _check_frames(model.with_params([6.5, 0.3]), other, Q, V)
    assert model.with_params([6.5, 0.3]).mass() == pytest.approx(8.0, rel=1e-14)
    # the base body's parameter alone: the frames' model has none
    only = build(robot, backend, cache, free=["mb"])
    _check_frames(only, robot_model(robot.with_parameters(mb=6.5)), Q, V, params=[6.5])
    with pytest.raises(krondyn.errors.StateError, match=r"params: expected 2 values \(mb, l\)"):
        model.fk(Q[0], "shin", params=[6.5])


def test_a_parameter_of_the_base_body_on_jax(cache):
    """The same through JAX, params= a traced argument under jit."""
    import jax
    jax.config.update("jax_enable_x64", True)
    robot = robot_from_mapping(HOPPER, source="hopper.yaml")
    model = build(robot, "jax", cache, free=["mb", "l"])
    Q, V, _ = states(robot, 2, 4)
    other = robot_model(robot.with_parameters(mb=6.5, l=0.3))
    fid = _shin_frame(other)
    f = jax.jit(lambda q, p: model.jacobian(q, "shin", params=p))
    for q in Q:
        J = pin.computeFrameJacobian(other, other.createData(), q, fid, LWA)
        close(f(q, np.array([6.5, 0.3])), J, what="jit J")
        close(model.jacobian(q, "shin", params=np.array([6.5, 0.3])), J, what="J")


def test_dM_dq_on_casadi_symbols(cache):
    """∂M/∂q of a floating base on SX and MX symbols (it was a CasADi dimension mismatch: an
    nv × nv² matrix times a 1 × nv² row): the base's columns 0, the joints' central differences
    of Pinocchio's CRBA."""
    import casadi as ca
    robot = robot_from_mapping(HOPPER, source="hopper.yaml")
    ref = robot_model(robot)
    model = build(robot, "casadi", cache)
    nq, nv = robot.nq, robot.nv
    Q, _, _ = states(robot, 2, 5)
    h = 1e-6
    for sym in (ca.SX, ca.MX):
        q = sym.sym("q", nq)
        fn = ca.Function("dM", [q], [model.dM_dq(q)])
        for x in Q:
            dM = np.array(fn(x)).reshape(nv, nv, nv)
            assert not dM[:, :, :6].any()
            for k in range(robot.n):
                e = np.zeros(nq)
                e[7 + k] = h
                want = (pin.crba(ref, ref.createData(), x + e) - pin.crba(ref, ref.createData(), x - e)) / (2 * h)
                want = np.triu(want) + np.triu(want, 1).T
                close(dM[:, :, 6 + k], want, rtol=1e-7, what=f"{sym.__name__} dM/dq{k + 1}")
            close(dM, np.asarray(model.dM_dq(x)).reshape(nv, nv, nv), rtol=1e-14, what="numbers")
