"""Tests of guide_diagram.robot.locomotion.locomotion_controller."""


from pydrake.systems.framework import DiagramBuilder

from guide_diagram.robot import model as robot
from guide_diagram.robot.locomotion.locomotion_controller import LocomotionController


def test_locomotion_controller_ports():
    builder = DiagramBuilder()
    plant, _, model = robot.add_plant(builder)
    controller = LocomotionController(plant, model)
    assert controller.GetInputPort("state").size() == plant.num_multibody_states()
    assert controller.GetInputPort("velocity_command").size() == 3
    assert controller.GetOutputPort("joint_torques").size() == 12
    assert controller.GetOutputPort("stance").size() == 4
    assert controller.GetOutputPort("phase").size() == 1
    assert controller.params.gait.dt == controller.params.period
