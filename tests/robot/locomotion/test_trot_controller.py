"""Tests of guide_diagram.robot.locomotion.trot_controller: the LeafSystem around trot_step
(ports, state, rate) and its torques on the standing guide dog."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from guide_diagram.robot import model as robot
from guide_diagram.robot.locomotion.trot_controller import TrotController
from guide_diagram.robot.locomotion.trot_params import TrotParams
from guide_diagram.robot.locomotion.trot_step import TrotMemory


def test_ports_state_and_rate(plant_model):
    plant, model = plant_model
    controller = TrotController(plant, model)
    assert controller.GetInputPort("state").size() == plant.num_multibody_states()
    assert controller.GetInputPort("velocity_command").size() == 3
    assert controller.GetOutputPort("joint_torques").size() == 12
    assert controller.params.period == pytest.approx(TrotParams().period)
    context = controller.CreateDefaultContext()
    assert context.num_discrete_state_groups() == 2
    assert context.get_discrete_state(1).size() == TrotMemory.SIZE


def test_initial_torques_hold_the_standing_robot_up(plant_model):
    """At rest with a zero command, the initial update computes finite torques whose
    stance feet push down: the knees carry most of the weight (KFE torques non-zero)."""
    plant, model = plant_model
    controller = TrotController(plant, model)
    context = controller.CreateDefaultContext()
    plant_context = plant.CreateDefaultContext()
    controller.GetInputPort("state").FixValue(
        context, plant.GetPositionsAndVelocities(plant_context))
    controller.GetInputPort("velocity_command").FixValue(context, np.zeros(3))
    simulator = Simulator(controller, context)
    simulator.Initialize()  # the initialization update computes the first torques
    tau = controller.GetOutputPort("joint_torques").Eval(simulator.get_context())
    assert np.all(np.isfinite(tau))
    knees = [i for i, name in enumerate(robot.JOINT_NAMES) if name.endswith("KFE")]
    assert np.max(np.abs(tau[knees])) > 5.0  # N m: the legs carry 52 kg
