"""The typed interfaces of the simulation stage: which objects are plants and dynamics models."""
from __future__ import annotations

import numpy as np
import pytest

import krondyn
from krondyn.sim.integrate import SimulationError
from krondyn.sim.plant import DynamicsModel, Plant
from krondyn.validate import mujoco_plant, pinocchio_plant


@pytest.fixture(scope="module")
def robot():
    return krondyn.load("paper-3link")


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_compiled_models_are_plants_and_dynamics_models(robot, backend):
    model = krondyn.compile(robot, backend=backend)
    assert isinstance(model, Plant) and isinstance(model, DynamicsModel)


def test_engine_plants(robot):
    pin, mj = pinocchio_plant(robot), mujoco_plant(robot)
    assert isinstance(pin, Plant) and isinstance(pin, DynamicsModel)
    # MuJoCo gives the bias C q̇ + g, not the matrix C: a plant, not a controller's model
    assert isinstance(mj, Plant) and not isinstance(mj, DynamicsModel)


def test_simulate_refuses_what_is_not_a_plant(robot):
    class NoForwardDynamics:
        n = 3

        def M(self, q):
            return np.eye(3)

    with pytest.raises(SimulationError, match="^model: expected a plant"):
        krondyn.simulate(NoForwardDynamics(), lambda t, q, qd: np.zeros(3), (0, 0.1), np.zeros(3), np.zeros(3))
