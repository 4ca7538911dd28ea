"""The handle-force block (guide_diagram.robot.handle_force): a force in F_W at the grip."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant

from guide_diagram.robot import model as robot
from guide_diagram.robot.handle_force import HandleForce


def test_handle_force_applies_the_force_at_the_grip():
    plant = MultibodyPlant(1e-3)
    model = robot.add_guide_dog(plant)
    plant.Finalize()
    system = HandleForce(plant, model)
    context = system.CreateDefaultContext()
    system.GetInputPort("force").FixValue(context, [-50.0, 10.0, 0.0])
    (applied,) = system.GetOutputPort("spatial_forces").Eval(context)
    handle = plant.GetBodyByName("handle", model)
    assert applied.body_index == handle.index()
    np.testing.assert_allclose(applied.F_Bq_W.translational(), [-50.0, 10.0, 0.0])
    np.testing.assert_allclose(applied.F_Bq_W.rotational(), 0.0)
    # the point is the grip: 0.40 m from the handle's origin, at the grip frame's position
    plant_context = plant.CreateDefaultContext()
    X_WH = handle.EvalPoseInWorld(plant_context)
    X_WG = plant.GetFrameByName("handle_grip", model).CalcPoseInWorld(plant_context)
    np.testing.assert_allclose(X_WH @ applied.p_BoBq_B, X_WG.translation(), atol=1e-12)
    assert np.linalg.norm(applied.p_BoBq_B) == pytest.approx(0.40)


def test_handle_force_is_stateless_feedthrough_and_its_grip_point_is_a_copy():
    plant = MultibodyPlant(1e-3)
    model = robot.add_guide_dog(plant)
    plant.Finalize()
    system = HandleForce(plant, model)
    context = system.CreateDefaultContext()
    assert context.num_total_states() == 0
    assert system.HasDirectFeedthrough(0, 0)
    p = system.p_HoG_H
    assert np.linalg.norm(p) == pytest.approx(0.40)
    p[:] = 0.0  # editing the returned array does not move the grip
    assert np.linalg.norm(system.p_HoG_H) == pytest.approx(0.40)
    # Zero force in, a zero spatial force out (still one entry, on the handle).
    system.GetInputPort("force").FixValue(context, np.zeros(3))
    (applied,) = system.GetOutputPort("spatial_forces").Eval(context)
    np.testing.assert_array_equal(applied.F_Bq_W.get_coeffs(), np.zeros(6))
