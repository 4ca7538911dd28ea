"""The drives' readings: noise on joints only, torque bias and noise, reproducible."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from guide_diagram.robot import model as robot
from guide_diagram.robot.proprioception import (
    Proprioception,
    ProprioceptionParams,
    joint_indices,
)


@pytest.fixture(scope="module")
def plant():
    plant, _, _ = robot.add_plant(DiagramBuilder())
    return plant


def _readings(system, x, tau, times):
    ctx = system.CreateDefaultContext()
    system.GetInputPort("state").FixValue(ctx, x)
    system.GetInputPort("joint_torques").FixValue(ctx, tau)
    xs, taus = [], []
    for t in times:
        ctx.SetTime(t)
        xs.append(system.GetOutputPort("measured_state").Eval(ctx).copy())
        taus.append(system.GetOutputPort("measured_torques").Eval(ctx).copy())
    return np.array(xs), np.array(taus)


def test_joint_indices_are_the_twelve_revolute_joints(plant):
    q_idx, v_idx = joint_indices(plant)
    assert list(q_idx) == list(range(7, 19))
    assert list(v_idx) == list(range(19 + 6, 19 + 18))


def test_statistics_of_the_readings(plant):
    params = ProprioceptionParams()
    system = Proprioception(plant, params, seed=4)
    x = np.linspace(0.1, 1.0, plant.num_multibody_states())
    tau = np.full(12, 5.0)
    times = np.arange(3000) * 1e-3
    xs, taus = _readings(system, x, tau, times)
    q_idx, v_idx = joint_indices(plant)
    others = np.setdiff1d(np.arange(len(x)), np.r_[q_idx, v_idx])
    np.testing.assert_array_equal(xs[:, others], np.tile(x[others], (len(times), 1)))
    assert np.std(xs[:, q_idx] - x[q_idx]) == pytest.approx(1e-4, rel=0.05)
    assert np.std(xs[:, v_idx] - x[v_idx]) == pytest.approx(0.02, rel=0.05)
    err = taus - tau
    np.testing.assert_allclose(err.mean(axis=0), system.torque_bias, atol=0.03)
    assert np.std(err - system.torque_bias) == pytest.approx(0.3, rel=0.05)
    assert 0.05 < np.sqrt(np.mean(system.torque_bias**2)) < 0.8


def test_reproducible_and_seeded(plant):
    x = np.zeros(plant.num_multibody_states())
    tau = np.zeros(12)
    times = [0.0, 0.5, 1.7, 0.5]
    a = _readings(Proprioception(plant, ProprioceptionParams(), seed=1), x, tau, times)
    b = _readings(Proprioception(plant, ProprioceptionParams(), seed=1), x, tau, times[::-1])
    c = _readings(Proprioception(plant, ProprioceptionParams(), seed=2), x, tau, times)
    np.testing.assert_array_equal(a[1], b[1][::-1])
    np.testing.assert_array_equal(a[1][1], a[1][3])  # same tick, same noise
    assert not np.array_equal(a[1], c[1])


def test_validation_and_no_feedthrough_from_torques_to_state(plant):
    with pytest.raises(ValueError, match=r"senses\.proprioception\.torque_noise"):
        ProprioceptionParams(torque_noise=-1.0)
    system = Proprioception(plant, ProprioceptionParams())
    state_in = system.GetInputPort("state").get_index()
    torque_in = system.GetInputPort("joint_torques").get_index()
    x_out = system.GetOutputPort("measured_state").get_index()
    tau_out = system.GetOutputPort("measured_torques").get_index()
    assert system.HasDirectFeedthrough(state_in, x_out)
    assert not system.HasDirectFeedthrough(torque_in, x_out)
    assert not system.HasDirectFeedthrough(state_in, tau_out)
