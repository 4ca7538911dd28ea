"""Tests of guide_diagram.robot.locomotion.kinematics."""

import math

import numpy as np
import pytest

from guide_diagram.robot import model as robot
from guide_diagram.robot.locomotion.kinematics import RobotKinematics, rotation_from_quaternion


def _random_state(plant, rng):
    context = plant.CreateDefaultContext()
    x = plant.GetPositionsAndVelocities(context).copy()
    nq = plant.num_positions()
    quat = np.array([1.0, *rng.normal(0, 0.1, 3)])
    x[:4] = quat / np.linalg.norm(quat)
    x[4:7] += rng.normal(0, 0.1, 3)
    x[7:nq] += rng.normal(0, 0.2, 12)
    x[nq:] = rng.normal(0, 0.5, plant.num_velocities())
    return x


def test_quaternion_rotation_matches_drake(plant_model):
    plant, model = plant_model
    x = _random_state(plant, np.random.default_rng(3))
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, x)
    R = plant.GetBodyByName("base", model).EvalPoseInWorld(context).rotation().matrix()
    np.testing.assert_allclose(rotation_from_quaternion(x[:4]), R, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_leg_jacobian_matches_finite_differences(plant_model, seed):
    plant, model = plant_model
    kin = RobotKinematics(plant, model)
    x = _random_state(plant, np.random.default_rng(seed))
    ks = kin.compute(x)
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, x)
    q_idx = kin.joint_position_indices
    h = 1e-6
    for i, name in enumerate(robot.FOOT_FRAMES):
        frame = plant.GetFrameByName(name, model)
        # the shank-fixed point at the bottom of the sphere at x
        X_WF = frame.CalcPoseInWorld(context)
        p_FC = X_WF.inverse() @ ks.p_WC[i]
        J_fd = np.empty((3, 3))
        for j in range(3):
            col = q_idx[3 * i + j]
            xp, xm = x.copy(), x.copy()
            xp[col] += h
            xm[col] -= h
            plant.SetPositionsAndVelocities(context, xp)
            pp = frame.CalcPoseInWorld(context) @ p_FC
            plant.SetPositionsAndVelocities(context, xm)
            pm = frame.CalcPoseInWorld(context) @ p_FC
            J_fd[:, j] = (pp - pm) / (2 * h)
        plant.SetPositionsAndVelocities(context, x)
        np.testing.assert_allclose(ks.J_C[i], J_fd, atol=1e-7)
        np.testing.assert_allclose(ks.p_WC[i], X_WF.translation() - [0, 0, robot.FOOT_RADIUS])


def test_kinematic_state_base_terms(plant_model):
    plant, model = plant_model
    kin = RobotKinematics(plant, model)
    x = _random_state(plant, np.random.default_rng(7))
    ks = kin.compute(x)
    nq = plant.num_positions()
    np.testing.assert_allclose(ks.p_WB, x[4:7])
    np.testing.assert_allclose(ks.w_WB, x[nq : nq + 3])
    np.testing.assert_allclose(ks.v_WB, x[nq + 3 : nq + 6])
    assert ks.yaw == pytest.approx(math.atan2(ks.R_WB[1, 0], ks.R_WB[0, 0]))
