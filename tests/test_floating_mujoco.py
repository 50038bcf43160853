"""Pinocchio's free-flyer ⇄ MuJoCo's free joint (krondyn.validate.mujoco.to_mujoco / from_mujoco).

A MuJoCo model with a free body and a hinged child and a Pinocchio free-flyer model, both built
here from the same numbers: after conversion the engines agree on the bodies' world poses, on their
world velocities (MuJoCo's mj_objectVelocity against Pinocchio's LOCAL_WORLD_ALIGNED velocity), and
on the dynamics — MuJoCo's qacc under qfrc_applied = the converted τ, converted back, equals
Pinocchio's ABA — which checks the velocity, acceleration and force maps together. One MuJoCo Euler
step from the converted state also lands where Pinocchio's integrate of the same velocities does.
"""
from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from krondyn.configuration import ConfigurationSpace
from krondyn.errors import StateError
from krondyn.validate.mujoco import from_mujoco, to_mujoco

G = 9.81
BASE = dict(mass=3.0, com=np.array([0.02, -0.01, 0.03]), inertia=np.diag([0.2, 0.3, 0.25]))
LINK = dict(mass=1.2, com=np.array([0.0, 0.0, -0.2]), inertia=np.diag([0.02, 0.022, 0.004]))
HINGE_POS = np.array([0.15, 0.05, -0.1])
HINGE_AXIS = np.array([0.0, 1.0, 0.0])


def mujoco_model(timestep=1e-3, integrator="Euler"):
    f = lambda v: " ".join(repr(float(x)) for x in v)      # noqa: E731
    xml = f"""<mujoco>
  <option timestep="{timestep}" gravity="0 0 {-G}" integrator="{integrator}"><flag contact="disable"/></option>
  <worldbody>
    <body name="trunk">
      <freejoint name="root"/>
      <inertial pos="{f(BASE['com'])}" mass="{BASE['mass']}" diaginertia="{f(np.diag(BASE['inertia']))}"/>
      <body name="leg" pos="{f(HINGE_POS)}">
        <joint name="hip" type="hinge" axis="{f(HINGE_AXIS)}" damping="0" armature="0"/>
        <inertial pos="{f(LINK['com'])}" mass="{LINK['mass']}" diaginertia="{f(np.diag(LINK['inertia']))}"/>
      </body>
    </body>
  </worldbody>
</mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


def pinocchio_model():
    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(root, pin.Inertia(BASE["mass"], BASE["com"], BASE["inertia"]), pin.SE3.Identity())
    hip = model.addJoint(root, pin.JointModelRY(), pin.SE3(np.eye(3), HINGE_POS), "hip")
    model.appendBodyToJoint(hip, pin.Inertia(LINK["mass"], LINK["com"], LINK["inertia"]), pin.SE3.Identity())
    model.gravity.linear = np.array([0.0, 0.0, -G])
    return model


@pytest.fixture(scope="module")
def engines():
    m = mujoco_model()
    return m, mujoco.MjData(m), pinocchio_model()


def states(count, seed):
    rng = np.random.default_rng(seed)
    space = ConfigurationSpace(1, floating=True)
    for q in space.random_configuration(rng, count, position_box=(-1.0, 1.0)):
        yield q, rng.uniform(-2, 2, 7), rng.uniform(-5, 5, 7)


def test_poses_and_world_velocities_agree(engines):
    m, d, model = engines
    data = model.createData()
    for q, v, _ in states(20, 1):
        mj = to_mujoco(q, v)
        d.qpos[:], d.qvel[:] = mj.qpos, mj.qvel
        mujoco.mj_forward(m, d)
        pin.forwardKinematics(model, data, q, v)
        for body, joint in (("trunk", 1), ("leg", 2)):
            bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)
            np.testing.assert_allclose(d.xpos[bid], data.oMi[joint].translation, atol=1e-13)
            np.testing.assert_allclose(d.xmat[bid].reshape(3, 3), data.oMi[joint].rotation, atol=1e-13)
            vel = np.zeros(6)                              # [angular, linear], world axes, at the body frame
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, bid, vel, 0)
            ref = pin.getVelocity(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
            np.testing.assert_allclose(vel[3:], ref.linear, atol=1e-12)
            np.testing.assert_allclose(vel[:3], ref.angular, atol=1e-12)


def test_forward_dynamics_agree_through_the_conversion(engines):
    m, d, model = engines
    data = model.createData()
    for q, v, tau in states(20, 2):
        mj = to_mujoco(q, v, tau=tau)
        d.qpos[:], d.qvel[:], d.qfrc_applied[:] = mj.qpos, mj.qvel, mj.qfrc
        mujoco.mj_forward(m, d)
        back = from_mujoco(d.qpos, d.qvel, qacc=d.qacc)
        a = pin.aba(model, data, q, v, tau)
        np.testing.assert_allclose(back.a, a, rtol=0, atol=1e-12 * (1 + np.abs(a).max()))
        np.testing.assert_allclose(back.q, q, atol=0)
        np.testing.assert_allclose(back.v, v, atol=1e-15 * (1 + np.abs(v).max()))
        # and the other way: Pinocchio's acceleration converted is MuJoCo's qacc
        np.testing.assert_allclose(to_mujoco(q, v, a=a).qacc, d.qacc, atol=1e-12 * (1 + np.abs(a).max()))


def test_an_euler_step_lands_where_integrate_does(engines):
    """MuJoCo's Euler step moves the free joint by its new qvel: position += h v^W, quaternion
    ⊗= exp(h ω). Pinocchio's integrate by h v is the SE(3) exponential; the two differ by
    O(h²|v||ω|), so with h = 1e-3 they agree to ~1e-6, while a wrong frame would miss by ~1e-3."""
    m, d, model = engines
    h = m.opt.timestep
    for q, v, _ in states(10, 3):
        mj = to_mujoco(q, v)
        d.qpos[:], d.qvel[:], d.qfrc_applied[:] = mj.qpos, mj.qvel, 0
        mujoco.mj_forward(m, d)
        mujoco.mj_step(m, d)
        after = from_mujoco(d.qpos, d.qvel)
        v_new = after.v                                   # Euler: qpos moves with the new velocity
        want = pin.integrate(model, q, h * v_new)
        np.testing.assert_allclose(after.q[:3], want[:3], atol=5 * h * h * (1 + np.abs(v_new).max()) ** 2)
        np.testing.assert_allclose(np.abs(after.q[3:7] @ want[3:7]), 1, atol=1e-9)
        np.testing.assert_allclose(after.q[7:], want[7:], atol=1e-15)


def test_round_trips_and_batches():
    rng = np.random.default_rng(4)
    space = ConfigurationSpace(3, floating=True)
    q = space.random_configuration(rng, 50)
    v, a, tau = (rng.standard_normal((50, 9)) for _ in range(3))
    mj = to_mujoco(q, v, a=a, tau=tau)
    assert mj.qpos.shape == (50, 10) and mj.qvel.shape == (50, 9)
    np.testing.assert_array_equal(mj.qpos[:, 3], q[:, 6])          # w first
    np.testing.assert_array_equal(mj.qpos[:, 4:7], q[:, 3:6])
    back = from_mujoco(mj.qpos, mj.qvel, qacc=mj.qacc, qfrc=mj.qfrc)
    for got, want in ((back.q, q), (back.v, v), (back.a, a), (back.tau, tau)):
        np.testing.assert_allclose(got, want, atol=1e-14)
    # the power tau·v is the same in both layouts
    np.testing.assert_allclose(np.sum(mj.qfrc * mj.qvel, 1), np.sum(tau * v, 1), rtol=1e-13)
    one = to_mujoco(q[7], v[7])
    np.testing.assert_allclose(one.qvel, mj.qvel[7], atol=0)


def test_bad_states():
    q = ConfigurationSpace(1, floating=True).neutral()
    bad = q.copy()
    bad[6] = 1.01
    with pytest.raises(StateError, match="q: the quaternion has norm 1.01"):
        to_mujoco(bad)
    with pytest.raises(StateError, match="v: expected 7 entries"):
        to_mujoco(q, np.zeros(8))
    with pytest.raises(StateError, match="needs the velocity"):
        to_mujoco(q, a=np.zeros(7))
    with pytest.raises(StateError, match="qpos: expected shape"):
        from_mujoco(np.zeros(3))
    with pytest.raises(StateError, match="not finite"):
        from_mujoco([0, 0, 0, 1, 0, 0, np.nan, 0])


# --- real robots: MuJoCo reads the URDF itself -------------------------------------------------------

MUJOCO_REAL = ["solo_description/robots/solo12.urdf", "a1_description/urdf/a1.urdf",
               "go2_description/urdf/go2.urdf", "g1_description/urdf/g1_29dof_rev_1_0.urdf"]


@pytest.mark.parametrize("relative", MUJOCO_REAL, ids=lambda r: r.split("/")[-1].split(".")[0])
def test_real_robots_through_mujocos_own_urdf_reader(relative):
    """Three readings of one URDF: krondyn's (floating=True), Pinocchio's (JointModelFreeFlyer) and
    MuJoCo's (MjSpec, a free joint added to the root body, visuals and collisions removed). A random
    state in krondyn's layout, converted by to_mujoco (MuJoCo's joints matched by name), gives
    MuJoCo's qacc under qfrc_applied = τ; converted back by from_mujoco it is Pinocchio's ABA."""
    import re
    import warnings

    from test_floating import load_real, example_robot_data
    robot, ref = load_real(relative)
    ref.gravity.linear = np.array([0.0, 0.0, -9.81])
    text = re.sub(r"<(visual|collision)>.*?</\1>", "", example_robot_data(relative).read_text(), flags=re.S)
    spec = mujoco.MjSpec.from_string(text)
    spec.worldbody.first_body().add_freejoint()
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    spec.option.gravity = [0.0, 0.0, -9.81]
    m = spec.compile()
    d = mujoco.MjData(m)
    assert (m.nq, m.nv) == (robot.nq, robot.nv)
    ours = [ref.names[j] for j in range(2, ref.njoints)]
    perm = np.array([ours.index(m.joint(k).name) for k in range(1, m.njnt)])   # MuJoCo's joint k-1 is ours perm[k-1]
    space = ConfigurationSpace.of(robot)
    rng = np.random.default_rng(8)
    data = ref.createData()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        qs = space.random_configuration(rng, 4)
    for q in qs:
        v, tau = rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)
        mj = to_mujoco(q, v, tau=tau)
        d.qpos[:] = np.concatenate([mj.qpos[:7], mj.qpos[7:][perm]])
        d.qvel[:] = np.concatenate([mj.qvel[:6], mj.qvel[6:][perm]])
        d.qfrc_applied[:] = np.concatenate([mj.qfrc[:6], mj.qfrc[6:][perm]])
        mujoco.mj_forward(m, d)
        assert d.nefc == 0                                  # no limit or contact constraint acts
        unperm = lambda x, head: np.concatenate([x[:head], x[head:][np.argsort(perm)]])   # noqa: E731
        back = from_mujoco(unperm(d.qpos, 7), unperm(d.qvel, 6), qacc=unperm(d.qacc, 6))
        a = pin.aba(ref, data, q, v, tau)
        np.testing.assert_allclose(back.a, a, rtol=0, atol=1e-12 * (1 + np.abs(a).max()))
        np.testing.assert_allclose(back.q, q, rtol=0, atol=1e-15)
