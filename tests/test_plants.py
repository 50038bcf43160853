"""The independent plants (krondyn.validate) against krondyn's model.

Each plant is built from the robot description by a real engine — Pinocchio
(CRBA, RNEA, ABA, its Coriolis matrix) and MuJoCo (mj_forward on generated
MJCF) — and must give krondyn's M, C q̇, g (and forward dynamics) at 20
seeded random states to 1e-10 relative. The Pinocchio plant is also checked
against tests/engines.py's builder from DH numbers (a different path to the
same engine model).
"""
import sys
import warnings

import numpy as np
import pytest

import mujoco  # test dependencies (pyproject [test]): imported, never skipped
import pinocchio  # noqa: F401

import krondyn
from engines import PinocchioRef, assert_close, dh_numbers, pinocchio_from_dh, random_states
from compiled import numeric_model
from krondyn.validate import PlantError, chain_numbers, mujoco_plant, pinocchio_plant
from krondyn.validate.mujoco import inertia_problems, mjcf

ROBOTS = ["paper-3link", "planar2r", "puma560", "stanford"]
#: robots whose inertial data MuJoCo accepts as they are
MUJOCO_OK = ["paper-3link", "planar2r"]


def _load(name):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", krondyn.PhysicalWarning)
        return krondyn.load(name)


@pytest.fixture(scope="module", params=[r for r in ROBOTS if r in krondyn.builtin_names()])
def robot(request):
    return _load(request.param)


def test_pinocchio_plant_matches_krondyn(robot):
    model, plant = numeric_model(robot), pinocchio_plant(robot)
    for q, qd, qdd in random_states(robot.n, 20, seed=3):
        M, C, g = model.M(q), model.C(q, qd), model.g(q)
        assert_close(plant.M(q), M, what="M")
        assert_close(plant.C(q, qd), C, what="C (Pinocchio's Christoffel C = eq. 52)")
        assert_close(plant.Cqd(q, qd), C @ qd, what="C qd")
        assert_close(plant.g(q), g, what="g")
        tau = M @ qdd + C @ qd + g
        assert_close(plant.tau(q, qd, qdd), tau, what="tau (RNEA)")
        assert_close(plant.qdd(q, qd, tau), qdd, what="qdd (ABA)")


@pytest.mark.parametrize("name", MUJOCO_OK)
def test_mujoco_plant_matches_krondyn(name):
    robot = _load(name)
    model, plant = numeric_model(robot), mujoco_plant(robot)
    assert plant.regularization == ()
    for q, qd, qdd in random_states(robot.n, 20, seed=4):
        M, C, g = model.M(q), model.C(q, qd), model.g(q)
        assert_close(plant.M(q), M, what="M (mj_fullM)")
        assert_close(plant.Cqd(q, qd), C @ qd, what="C qd (qfrc_bias)")
        assert_close(plant.g(q), g, what="g (qfrc_bias at qd = 0)")
        tau = M @ qdd + C @ qd + g
        assert_close(plant.qdd(q, qd, tau), qdd, what="qdd (mj_forward qacc)")
        assert_close(plant.tau(q, qd, qdd), tau, what="tau (mj_inverse)")


def test_batches_match_single_states():
    robot = _load("paper-3link")
    rng = np.random.default_rng(5)
    q, qd = rng.uniform(-3, 3, (4, 3)), rng.uniform(-2, 2, (4, 3))
    for plant in (pinocchio_plant(robot), mujoco_plant(robot)):
        assert plant.M(q).shape == (4, 3, 3)
        assert_close(plant.M(q)[2], plant.M(q[2]), what="batch M")
        assert_close(plant.Cqd(q, qd)[1], plant.Cqd(q[1], qd[1]), what="batch C qd")
        assert plant.potential(q).shape == (4,)


def test_pinocchio_plant_matches_the_dh_builder():
    """Two ways to build the Pinocchio model: from the generic description (origin, axis,
    tip) and from the DH numbers (tests/engines.py)."""
    for name in ("paper-3link", "planar2r"):
        robot = _load(name)
        ref = PinocchioRef(pinocchio_from_dh(*dh_numbers(robot)))
        plant = pinocchio_plant(robot)
        for q, qd, _ in random_states(robot.n, 5, seed=6):
            assert_close(plant.M(q), ref.M(q), what="M")
            assert_close(plant.C(q, qd), ref.C(q, qd), what="C")
            assert_close(plant.g(q), ref.g(q), what="g")


def test_potential_energy_of_the_plants_agree_and_match_g():
    """P from Pinocchio, MuJoCo and krondyn's numeric forward kinematics agree,
    and its gradient (central differences) is krondyn's g."""
    from krondyn.validate import potential_energy
    robot = _load("paper-3link")
    model, p_pin, p_mj = numeric_model(robot), pinocchio_plant(robot), mujoco_plant(robot)
    chain = chain_numbers(robot)
    for q, _, _ in random_states(3, 5, seed=7):
        P = p_pin.potential(q)
        assert abs(p_mj.potential(q) - P) <= 1e-12 * (1 + abs(P))
        assert abs(potential_energy(chain, q) - P) <= 1e-12 * (1 + abs(P))
        h = 1e-6
        grad = [(p_pin.potential(q + h * e) - p_pin.potential(q - h * e)) / (2 * h) for e in np.eye(3)]
        assert_close(grad, model.g(q), rtol=1e-7, what="dP/dq")


def test_mujoco_refuses_puma_links_it_cannot_take():
    robot = _load("puma560")
    with pytest.raises(PlantError) as info:
        mujoco_plant(robot)
    msg = str(info.value)
    assert "link 1" in msg and "link 3" in msg and "triangle" in msg and "mass 0" in msg
    assert "regularize" in msg
    assert [i for i, _ in inertia_problems(chain_numbers(robot))] == [0, 2]


def test_mujoco_regularised_puma_reports_its_effect():
    """regularize=True changes only links 1 and 3, says so, and the reported effect is
    exactly the difference MuJoCo's M shows against krondyn's; C qd and g are unaffected."""
    from krondyn.validate.pinocchio import PinocchioPlant, build_model
    robot = _load("puma560")
    plant = mujoco_plant(robot, regularize=True)
    assert len(plant.regularization) == 2
    assert plant.regularization[0].startswith("link 1") and plant.regularization[1].startswith("link 3")
    effect = plant.regularization_effect()
    # link 1 only rotates about its own y axis with its com on the joint axis: no effect from it;
    # link 3's principal moments rise by 0.00375 kg m^2 each (xx, zz)
    assert effect["M"] == pytest.approx(0.00375, rel=1e-9)
    assert effect["Cqd"] <= 1e-12 * effect["Cqd_scale"] and effect["g"] <= 1e-12 * effect["g_scale"]
    model = numeric_model(robot)
    same = PinocchioPlant(robot)                 # Pinocchio with the regularised numbers
    same.model = build_model(plant.chain)
    same.data = same.model.createData()
    worst_M = 0.0
    for q, qd, _ in random_states(robot.n, 10, seed=8):
        assert_close(plant.M(q), same.M(q), what="MuJoCo vs Pinocchio, both regularised: M")
        assert_close(plant.Cqd(q, qd), model.C(q, qd) @ qd, what="C qd")
        assert_close(plant.g(q), model.g(q), what="g")
        worst_M = max(worst_M, float(np.abs(plant.M(q) - model.M(q)).max()))
    assert worst_M <= effect["M"] * (1 + 1e-9)


def test_mjcf_has_no_damping_limits_contact_and_uses_rk4():
    from defusedxml import ElementTree
    robot = _load("paper-3link")
    plant = mujoco_plant(robot, timestep=1e-4)
    root = ElementTree.fromstring(plant.xml)
    option = root.find("option")
    assert option.get("integrator") == "RK4" and float(option.get("timestep")) == 1e-4
    assert option.find("flag").get("contact") == "disable"
    joints = root.findall(".//joint")
    assert len(joints) == 3
    for j in joints:
        assert float(j.get("damping")) == 0 and j.get("range") is None and j.get("limited") == "false"
        assert float(j.get("armature")) == 0
    assert plant.model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert np.allclose(plant.model.opt.gravity, [0, 0, -9.807])
    assert np.allclose(plant.model.body_mass[1:], [5.248, 2.412, 1.577], rtol=0, atol=1e-15)


def test_armature_is_G2_Jm():
    robot = _load("puma560")
    chain = chain_numbers(robot)
    expected = [62.6111 ** 2 * 200e-6, 107.815 ** 2 * 200e-6, 53.7063 ** 2 * 200e-6]
    assert [l.armature for l in chain.links[:3]] == pytest.approx(expected, rel=1e-12)
    plant = pinocchio_plant(robot)
    assert plant.model.armature[:3] == pytest.approx(expected, rel=1e-12)
    assert "armature=" in mjcf(chain)


def test_missing_engine_says_how_to_install(monkeypatch):
    robot = _load("paper-3link")
    for module, build in (("mujoco", mujoco_plant), ("pinocchio", pinocchio_plant)):
        monkeypatch.setitem(sys.modules, module, None)       # import now raises ImportError
        with pytest.raises(krondyn.KrondynError, match=r"pip install 'krondyn\[validate\]'"):
            build(robot)
        monkeypatch.undo()


def test_unvalued_parameter_is_named():
    robot = _load("paper-3link").without_values(["m2"])
    with pytest.raises(krondyn.KrondynError, match="m2"):
        pinocchio_plant(robot)


MIXED = """
name: mixed
source: "a test arm: general origins, unaligned and negative axes, a prismatic joint, products of inertia, a rotor"
gravity: [0.3, -0.2, -9.81]
links:
  - joint: revolute
    origin: {xyz: [0.1, 0, 0.3], rpy: [0.2, -0.1, 0.4]}
    axis: [0.6, 0, 0.8]
    mass: 2.0
    com: [0.1, 0.05, -0.02]
    inertia: [0.05, 0.04, 0.03, 0.001, -0.002, 0.003]
    actuator: {gear_ratio: 30, rotor_inertia: 1.0e-5}
  - joint: prismatic
    origin: {xyz: [0.2, 0.1, 0], rpy: [0, 0.5, 0]}
    axis: [0, 1, 0]
    mass: 1.0
    com: [0, 0.1, 0.02]
    inertia: [0.01, 0.02, 0.015]
  - joint: revolute
    origin: {xyz: [0, 0, 0.25], rpy: [0.3, 0, 0]}
    axis: [0, 0, -1]
    mass: 0.5
    com: [0.05, 0, 0]
    inertia: [0.002, 0.003, 0.004, 0, 0.0005, 0]
"""


def test_general_joints_on_both_plants(tmp_path):
    """URDF-style origins, an unaligned axis, a −z axis, a prismatic joint, full inertia
    tensors and an actuator: both plants against krondyn."""
    path = tmp_path / "mixed.yaml"
    path.write_text(MIXED)
    robot = krondyn.load(path)
    model = numeric_model(robot)
    plants = (pinocchio_plant(robot), mujoco_plant(robot))
    assert plants[0].model.armature[0] == pytest.approx(30 ** 2 * 1e-5)
    for q, qd, qdd in random_states(3, 20, seed=9):
        M, C, g = model.M(q), model.C(q, qd), model.g(q)
        tau = M @ qdd + C @ qd + g
        for plant in plants:
            assert_close(plant.M(q), M, what=f"{plant.name} M")
            assert_close(plant.Cqd(q, qd), C @ qd, what=f"{plant.name} C qd")
            assert_close(plant.g(q), g, what=f"{plant.name} g")
            assert_close(plant.qdd(q, qd, tau), qdd, what=f"{plant.name} qdd")
        assert_close(plants[0].C(q, qd), C, what="pinocchio C")
