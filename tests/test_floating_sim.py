"""``krondyn.simulate`` on floating bases: integration on the manifold, checked by physics.

Two robots — Solo12 (example-robot-data's URDF, floating) and a random floating tree (the random
trees of ``test_trees`` with a massive base body) — on two plants — Pinocchio's ABA and MuJoCo's
``mj_forward`` (its free joint converted by ``to_mujoco`` / ``from_mujoco``). The references are
computed here, independently of the simulation: Pinocchio's centroidal momentum and centre of mass
(for Solo12 from Pinocchio's own reading of the URDF), closed forms (a free body's centre of mass
falls at g), MuJoCo's own RK4 stepping, finite differences of a MuJoCo run.

Tolerances. Every run uses the integrator's rtol = atol = 1e-10 (the defaults); a conserved
quantity must then stay within GLOBAL = 100 × rtol of its scale — the local error control bounds
each step's error by about rtol, and a run of these lengths takes a few dozen steps. Measured
(Solo12, 0.5 s, 3 rad/s of spin): energy 2e-11, centroidal momentum 3e-11, centre of mass 1e-11 m;
the random tree 1e-10 to 2e-10.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import krondyn
import krondyn.sim.integrate as integrate_module
from krondyn.chain import base_numbers, chain_numbers, floating_potential_energy
from krondyn.configuration import ConfigurationSpace
from krondyn.errors import SimulationError, StateError
from krondyn.io.urdf import robot_from_urdf_string
from krondyn.lie import quat_to_matrix
from krondyn.sim.plant import Plant, plant_sizes
from krondyn.validate import PlantError
from krondyn.validate.mujoco import MujocoPlant, from_mujoco, to_mujoco
from krondyn.validate.pinocchio import PinocchioPlant, robot_model
from test_floating import load_real
from test_trees import random_tree_urdf

RTOL = 1e-10
GLOBAL = 100 * RTOL
DURATION = 0.5
BASE_BODY = ('<link name="base"><inertial><origin xyz="0.02 -0.01 0.03"/><mass value="2.5"/>'
             '<inertia ixx="0.05" iyy="0.07" izz="0.06" ixy="0.001" ixz="0" iyz="0.002"/></inertial></link>')


def solo():
    """Solo12 and Pinocchio's own free-flyer model of its URDF (the independent reference)."""
    robot, ref = load_real("solo_description/robots/solo12.urdf")
    return robot, ref


def tree():
    """A random floating tree (revolute, continuous and prismatic joints) with a massive base; its
    reference is Pinocchio's model of krondyn's description (the URDF's continuous joints would be
    two configuration entries in Pinocchio's own reader)."""
    text, _ = random_tree_urdf(3)
    text = text.replace('<link name="base"/>', BASE_BODY)
    robot = robot_from_urdf_string(text, source="tree3.urdf", tree=True, floating=True)
    return robot, robot_model(robot)


ROBOTS = {"solo12": solo, "tree": tree}
def compiled(robot):
    """krondyn's own floating-base model (the C backend), as a plant."""
    return krondyn.compile(robot, quiet=True)


PLANTS = {"pinocchio": PinocchioPlant, "mujoco": MujocoPlant, "krondyn": compiled}


@pytest.fixture(scope="module", params=list(ROBOTS))
def robot_and_ref(request):
    return ROBOTS[request.param]()


def initial_state(robot, seed=1, spin=3.0):
    """A random configuration and velocity, the base turning at *spin* rad/s (so that the run
    re-centres its chart several times: RECENTRE_ANGLE = 0.5 rad)."""
    rng = np.random.default_rng(seed)
    q0 = ConfigurationSpace.of(robot).random_configuration(rng)
    v0 = rng.uniform(-1, 1, robot.nv)
    w = rng.normal(size=3)
    v0[3:6] = spin * w / np.linalg.norm(w)
    return q0, v0


def with_gravity(ref, g):
    model = ref.copy()
    model.gravity.linear = np.array([0.0, 0.0, -g])
    return model


def free(robot):
    return lambda t, q, v: np.zeros(robot.nv)


def rotation_angle(q0, q1):
    R = quat_to_matrix(q0[3:7]).T @ quat_to_matrix(q1[3:7])
    return float(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))


def momentum_and_com(ref, res):
    data = ref.createData()
    h = np.array([pin.computeCentroidalMomentum(ref, data, q, v).vector.copy() for q, v in zip(res.q, res.qd)])
    com = np.array([pin.centerOfMass(ref, data, q).copy() for q in res.q])
    return h, com


# --- (a) zero gravity: momentum and energy conserved; (c) unit quaternions ------------------------

@pytest.mark.parametrize("plant_name", list(PLANTS))
def test_zero_gravity_conserves_momentum_and_energy(robot_and_ref, plant_name):
    robot, ref = robot_and_ref
    robot = robot.with_parameters(g=0.0)
    plant = PLANTS[plant_name](robot)
    q0, v0 = initial_state(robot)
    res = krondyn.simulate(plant, free(robot), (0, DURATION), q0, v0, rtol=RTOL, atol=RTOL)
    assert res.success, res.message
    assert res.q.shape == (len(res.t), robot.nq) and res.qd.shape == (len(res.t), robot.nv)
    assert res.floating and (res.n, res.nq, res.nv) == (robot.n, robot.nq, robot.nv)
    assert rotation_angle(res.q[0], res.q[-1]) > 2 * integrate_module.RECENTRE_ANGLE or \
        np.linalg.norm(res.qd[:, 3:6], axis=1).mean() * DURATION > 3 * integrate_module.RECENTRE_ANGLE
    # (c) every sampled quaternion is unit, without a projection of the state
    np.testing.assert_allclose(np.linalg.norm(res.q[:, 3:7], axis=1), 1.0, rtol=0, atol=1e-12)
    # energy: K = ½ vᵀ M v with no potential; against Pinocchio's kinetic energy of the same samples
    data = ref.createData()
    K_ref = np.array([pin.computeKineticEnergy(ref, data, q, v) for q, v in zip(res.q, res.qd)])
    np.testing.assert_allclose(res.kinetic, K_ref, rtol=1e-12, atol=0)
    np.testing.assert_allclose(res.energy, res.energy[0], rtol=0, atol=GLOBAL * res.energy[0])
    # centroidal momentum (world frame, about the centre of mass): constant without external forces
    h, _ = momentum_and_com(with_gravity(ref, 0.0), res)
    np.testing.assert_allclose(h, np.broadcast_to(h[0], h.shape), rtol=0, atol=GLOBAL * np.abs(h[0]).max())


# --- (b) with gravity and no contact, the centre of mass falls at exactly g ------------------------

@pytest.mark.parametrize("plant_name", list(PLANTS))
def test_centre_of_mass_falls_at_g(robot_and_ref, plant_name):
    robot, ref = robot_and_ref
    g = 9.81
    robot = robot.with_parameters(g=g)
    plant = PLANTS[plant_name](robot)
    q0, v0 = initial_state(robot, seed=2)
    tau = lambda t, q, v: np.concatenate([np.zeros(6), 0.2 * np.sin(5 * t + np.arange(robot.n))])   # noqa: E731
    res = krondyn.simulate(plant, tau, (0, DURATION), q0, v0, rtol=RTOL, atol=RTOL,
                           t_eval=np.linspace(0, DURATION, 2001))
    assert res.success, res.message
    model = with_gravity(ref, g)
    data = model.createData()
    pin.centerOfMass(model, data, q0, v0)
    c0, vc0 = data.com[0].copy(), data.vcom[0].copy()
    h, com = momentum_and_com(model, res)
    t = res.t[:, None]
    want = c0 + vc0 * t + 0.5 * np.array([0.0, 0.0, -g]) * t ** 2
    np.testing.assert_allclose(com, want, rtol=0, atol=GLOBAL * (1 + np.abs(want).max()))
    # joint torques are internal: the angular momentum about the centre of mass stays (gravity acts
    # at the centre of mass), the linear one grows by m g t
    mass = sum(model.inertias[j].mass for j in range(1, model.njoints))
    np.testing.assert_allclose(h[:, 3:], np.broadcast_to(h[0, 3:], h[:, 3:].shape), rtol=0,
                               atol=GLOBAL * np.abs(h[0]).max())
    np.testing.assert_allclose(h[:, :3], h[0, :3] + mass * np.array([0, 0, -g]) * t, rtol=0,
                               atol=GLOBAL * np.abs(h).max())
    # the power balance d(K + P)/dt = vᵀ τ (τ: the joint torques, the base wrench zero): K + P − ∫ vᵀτ dt
    # constant. The quadrature (Simpson, on 0.5 and 0.25 ms samples) sets the error here, not the
    # integrator: it must fall as h⁴ (16× per halving; Solo12's light legs reach 160 rad/s) down to
    # the integrator's GLOBAL floor
    from scipy.integrate import cumulative_simpson
    scale = 1 + np.abs(res.energy).max()
    drifts = []
    for every in (2, 1):
        e, p, t_ = res.energy[::every], res.power[::every], res.t[::every]
        drifts.append(np.abs(e - e[0] - cumulative_simpson(p, x=t_, initial=0.0)).max())
    assert drifts[1] < max(drifts[0] / 8, GLOBAL * scale), drifts
    assert drifts[1] < 1e-6 * scale, drifts


# --- (d) the Pinocchio and the MuJoCo plant give the same run -------------------------------------

def test_pinocchio_and_mujoco_runs_agree(robot_and_ref):
    robot, _ = robot_and_ref
    robot = robot.with_parameters(g=9.81)
    q0, v0 = initial_state(robot, seed=3)
    tau = lambda t, q, v: np.concatenate([np.zeros(6), 0.3 * np.cos(4 * t + np.arange(robot.n))])   # noqa: E731
    runs = [krondyn.simulate(make(robot), tau, (0, DURATION), q0, v0, rtol=RTOL, atol=RTOL)
            for make in PLANTS.values()]
    space = ConfigurationSpace.of(robot)
    a = runs[0]
    for b in runs[1:]:              # MuJoCo's and krondyn's own model against Pinocchio's
        assert a.success and b.success
        scale = 1 + np.abs(a.qd).max()
        np.testing.assert_allclose(space.difference(a.q, b.q), 0.0, rtol=0, atol=GLOBAL * scale)
        np.testing.assert_allclose(b.qd, a.qd, rtol=0, atol=GLOBAL * scale)
        np.testing.assert_allclose(b.energy, a.energy, rtol=0, atol=GLOBAL * np.abs(a.energy).max())


def test_mujocos_own_rk4_converges_to_the_krondyn_run():
    """MuJoCo's mj_step (RK4 on its free joint, world-frame position) against krondyn's DOP853 on the
    manifold driving Pinocchio: the difference falls by about 2⁴ per halving of MuJoCo's step —
    the two integrate the same motion (measured: 0.0022, 9.3e-5, 4.9e-6 rad/m at 4, 2, 1 ms)."""
    robot, _ = solo()
    robot = robot.with_parameters(g=9.81)
    q0, v0 = initial_state(robot, seed=4, spin=2.5)
    tau = lambda t, q, v: np.concatenate([np.zeros(6), 0.3 * np.sin(3 * t + np.arange(robot.n))])   # noqa: E731
    t1 = 0.2
    ref = krondyn.simulate(PinocchioPlant(robot), tau, (0, t1), q0, v0, rtol=1e-12, atol=1e-12,
                           t_eval=np.linspace(0, t1, 51))
    space = ConfigurationSpace.of(robot)
    errors = []
    for h in (2e-3, 1e-3):
        run = MujocoPlant(robot, timestep=h).rollout(tau, (0, t1), q0, v0, sample_every=4e-3)
        assert run.success and run.q.shape == ref.q.shape
        np.testing.assert_allclose(run.t, ref.t, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(run.q[:, 3:7], axis=1), 1.0, atol=1e-12)
        errors.append(np.abs(space.difference(ref.q, run.q)).max())
    assert errors[1] < 1e-4, errors
    assert errors[0] / errors[1] > 10, errors                  # 4th order: 16; 2nd order would give 4


def test_mujoco_qacc_of_a_free_joint_is_the_derivative_of_qvel():
    """Finite differences along a MuJoCo run (RK4, 0.1 ms): the central difference of krondyn's v
    (from_mujoco of qpos, qvel) is from_mujoco's acceleration (Rᵀ qacc_lin − ω × v_B) to O(h²), and
    a mere rotation of qacc misses it by |ω × v_B|."""
    import mujoco

    robot, _ = solo()
    robot = robot.with_parameters(g=9.81)
    plant = MujocoPlant(robot, timestep=1e-4)
    q0, v0 = initial_state(robot, seed=5)
    m, d = plant.model, mujoco.MjData(plant.model)
    state = to_mujoco(q0, v0)
    d.qpos[:], d.qvel[:] = state.qpos, state.qvel
    vs, accs = [], []
    for _ in range(3):
        mujoco.mj_forward(m, d)
        st = from_mujoco(d.qpos, d.qvel, qacc=d.qacc)
        vs.append(st.v)
        accs.append((st, d.qacc.copy()))
        mujoco.mj_step(m, d)
    fd = (vs[2] - vs[0]) / (2 * m.opt.timestep)
    st, qacc = accs[1]
    scale = np.abs(st.a).max()
    np.testing.assert_allclose(fd, st.a, rtol=0, atol=1e-6 * scale)
    # and the plant's qdd is that acceleration
    np.testing.assert_allclose(plant.qdd(st.q, st.v, np.zeros(robot.nv)), st.a, rtol=0, atol=1e-12 * scale)
    naive = np.concatenate([quat_to_matrix(st.q[3:7]).T @ qacc[:3], qacc[3:]])
    miss = np.abs(np.cross(st.v[3:6], st.v[:3])).max()
    assert miss > 0.1 and np.abs(fd - naive).max() > 0.5 * miss


# --- the chart ------------------------------------------------------------------------------------

def test_the_run_does_not_depend_on_where_the_chart_is_recentred(monkeypatch):
    robot, _ = tree()
    robot = robot.with_parameters(g=9.81)
    plant = PinocchioPlant(robot)
    q0, v0 = initial_state(robot, seed=6, spin=6.0)
    runs = []
    for angle in (0.05, 0.5, 2.5):
        monkeypatch.setattr(integrate_module, "RECENTRE_ANGLE", angle)
        runs.append(krondyn.simulate(plant, free(robot), (0, DURATION), q0, v0, rtol=RTOL, atol=RTOL))
    space = ConfigurationSpace.of(robot)
    scale = 1 + np.abs(runs[0].qd).max()
    for other in runs[1:]:
        np.testing.assert_allclose(space.difference(runs[0].q, other.q), 0.0, rtol=0, atol=GLOBAL * scale)
        np.testing.assert_allclose(other.qd, runs[0].qd, rtol=0, atol=GLOBAL * scale)
    assert rotation_angle(runs[0].q[0], runs[0].q[-1]) > 0.5


def test_the_plant_protocol_on_a_floating_base():
    robot, _ = tree()
    for make in PLANTS.values():
        plant = make(robot)
        assert isinstance(plant, Plant) and plant_sizes(plant) == (robot.n, robot.nq, robot.nv)
        q = ConfigurationSpace.of(robot).random_configuration(0)
        assert plant.M(q).shape == (robot.nv, robot.nv)
        assert plant.qdd(q, np.zeros(robot.nv), np.zeros(robot.nv)).shape == (robot.nv,)
        assert plant.M(np.stack([q, q])).shape == (2, robot.nv, robot.nv)


def test_a_plant_without_potential_gets_it_from_the_description():
    """P from krondyn's numeric kinematics (every body, the base body included) against Pinocchio's
    computePotentialEnergy on Pinocchio's own reading of Solo12, and a run on such a plant."""
    robot, ref = solo()
    robot = robot.with_parameters(g=9.81)
    ref = with_gravity(ref, 9.81)
    data = ref.createData()
    chain, base = chain_numbers(robot, tree=True), base_numbers(robot)
    qs = ConfigurationSpace.of(robot).random_configuration(7, 5, position_box=(-3.0, 3.0))
    P = floating_potential_energy(chain, base, qs)
    np.testing.assert_allclose(P, [pin.computePotentialEnergy(ref, data, q) for q in qs], rtol=1e-12, atol=1e-12)

    class NoPotential:                        # a future compiled floating model: n, nq, nv, M, qdd, robot
        def __init__(self, plant):
            self._plant, self.robot = plant, plant.robot
            self.n, self.nq, self.nv = plant.n, plant.nq, plant.nv

        def M(self, q):
            return self._plant.M(q)

        def qdd(self, q, v, tau):
            return self._plant.qdd(q, v, tau)

    pinocchio = PinocchioPlant(robot)
    q0, v0 = initial_state(robot, seed=8)
    a = krondyn.simulate(NoPotential(pinocchio), free(robot), (0, 0.1), q0, v0)
    b = krondyn.simulate(pinocchio, free(robot), (0, 0.1), q0, v0)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_allclose(a.potential, b.potential, rtol=1e-12, atol=1e-12)


# --- bad input ------------------------------------------------------------------------------------

def test_bad_floating_states():
    robot, _ = tree()
    plant = PinocchioPlant(robot)
    q0, v0 = initial_state(robot)
    zero = free(robot)
    off = q0.copy()
    off[3:7] *= 1 + 1e-6
    cases = [((off, v0), StateError, r"^q0: the base quaternion \(entries 4..7, x y z w\) has norm 1.000001"),
             ((q0[:-1], v0), StateError, rf"^q0: expected shape \({robot.nq},\), got \({robot.nq - 1},\)"),
             ((q0[7:], v0[6:]), StateError, rf"^q0: expected shape \({robot.nq},\)"),
             ((q0, v0[:-1]), StateError, rf"^qd0: expected shape \({robot.nv},\), got \({robot.nv - 1},\)"),
             ((q0, np.append(v0, 0.0)), StateError, rf"^qd0: expected shape \({robot.nv},\)"),
             ((np.where(np.arange(robot.nq) == 0, np.nan, q0), v0), StateError, "^q0: contains non-finite")]
    for (q, v), error, message in cases:
        with pytest.raises(error, match=message) as info:
            krondyn.simulate(plant, zero, (0, 0.01), q, v)
        assert "\n" not in str(info.value)
    # within the tolerance of the quaternion rule the run starts from the normalised quaternion
    near = q0.copy()
    near[3:7] *= 1 + 5e-10
    res = krondyn.simulate(plant, zero, (0, 0.01), near, v0)
    np.testing.assert_allclose(res.q[0], q0, atol=1e-9)
    assert abs(np.linalg.norm(res.q[0, 3:7]) - 1) < 1e-15
    with pytest.raises(SimulationError, match=rf"^torque: returned shape \({robot.n},\), expected \({robot.nv},\)"):
        krondyn.simulate(plant, lambda t, q, v: np.zeros(robot.n), (0, 0.01), q0, v0)
    with pytest.raises(StateError, match="^q: the base quaternion"):
        plant.qdd(off, v0, np.zeros(robot.nv))

    class Odd:
        n, nq, nv = 3, 9, 9

        def M(self, q):
            return np.eye(9)

        def qdd(self, q, v, tau):
            return np.zeros(9)
    with pytest.raises(SimulationError, match=r"^model: nq = 9, nv = 9 with n = 3 joints"):
        krondyn.simulate(Odd(), lambda t, q, v: np.zeros(9), (0, 0.01), np.zeros(9), np.zeros(9))


def test_mujoco_tree_in_another_joint_order():
    """A robot file whose links are not numbered depth first (link 3 hangs from link 1, link 2 from
    the base): MuJoCo and Pinocchio number their joints 1, 3, 2 (each subtree's velocities
    contiguous; before this, the Pinocchio plant's M of such a tree was wrong by 0.018); both plants
    permute, and agree with each other and with krondyn's compiled model.
    A massless floating base is refused (MuJoCo's free body needs a mass)."""
    from krondyn.io.robotfile import robot_from_mapping

    def link(name, parent, xyz, axis):
        return {"name": name, "joint": "revolute", "origin": {"xyz": xyz, "rpy": [0.1, -0.2, 0.3]}, "axis": axis,
                "mass": 1.0, "com": [0.05, 0.0, -0.1], "inertia": [0.01, 0.012, 0.008], "parent": parent}
    mapping = {"name": "fork", "gravity": [0, 0, -9.81],
               "base": {"type": "floating", "name": "body", "mass": 2.0, "com": [0, 0, 0.05],
                        "inertia": [0.1, 0.2, 0.15]},
               "links": [link("a", None, [0.1, 0, 0], [0, 1, 0]), link("b", None, [-0.1, 0, 0], [1, 0, 0]),
                         link("c", "a", [0, 0, -0.3], [0, 0, 1])]}
    massless = robot_from_mapping(dict(mapping, base={"type": "floating", "name": "body"}), source="fork.yaml")
    with pytest.raises(PlantError, match=r"^fork.yaml: MuJoCo cannot take the floating base body \(body\): mass 0"):
        MujocoPlant(massless)
    for floating in (True, False):
        if not floating:
            mapping = dict(mapping, base={"type": "fixed"})
        robot = robot_from_mapping(mapping, source="fork.yaml")
        mj, ref = MujocoPlant(robot), PinocchioPlant(robot)
        assert mj._order is not None and list(mj._order) == [0, 2, 1]
        rng = np.random.default_rng(9)
        q = ConfigurationSpace.of(robot).random_configuration(rng)
        v, tau = rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)
        np.testing.assert_allclose(mj.M(q), ref.M(q), atol=1e-12)
        np.testing.assert_allclose(mj.qdd(q, v, tau), ref.qdd(q, v, tau), atol=1e-11)
        np.testing.assert_allclose(mj.tau(q, v, tau), ref.tau(q, v, tau), atol=1e-11)
        np.testing.assert_allclose(mj.g(q), ref.g(q), atol=1e-12)
        np.testing.assert_allclose(mj.potential(q), ref.potential(q), atol=1e-12)
        if not floating:                      # and krondyn's own compiled model, a third reading
            model = krondyn.compile(robot, backend="numpy", cache=False)
            np.testing.assert_allclose(ref.M(q), model.M(q), atol=1e-12)
            np.testing.assert_allclose(ref.qdd(q, v, tau), model.qdd(q, v, tau), atol=1e-11)
