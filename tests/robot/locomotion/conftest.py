"""Fixtures shared by the locomotion tests: the guide dog plant."""


import pytest
from pydrake.multibody.plant import MultibodyPlant

from guide_diagram.robot import model as robot


@pytest.fixture(scope="module")
def plant_model():
    plant = MultibodyPlant(1e-3)
    model = robot.add_guide_dog(plant)
    plant.Finalize()
    return plant, model
