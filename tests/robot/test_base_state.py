"""The plant's planar base state, its grip and the body-to-world force
(guide_diagram.robot.base_state), against hand-built plant states and the planar grip.

Conventions: R(psi) the planar rotation by the yaw, r_BG the grip offset in F_B; a force f_W
at the grip is the wrench (R^T f_W, (R r_BG) x f_W) at the base, in F_B.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant

from guide_diagram.robot import model as robot
from guide_diagram.robot.base_state import BodyForceToWorld, PlanarBaseState, PlantGrip
from guide_diagram.robot.grip import PlanarGrip, grip_offset_B, wrench_at_base
from tests.robot.test_grip import YAWS, planar_grip_outputs, rot

# --------------------------------------------------------------------------- plant systems


@pytest.fixture(scope="module")
def plant_and_model():
    plant = MultibodyPlant(0.0)
    model = robot.add_guide_dog(plant)  # default state: the nominal standing pose
    plant.Finalize()
    return plant, model


def plant_state(plant, model, rpy, p, w_W, v_W) -> np.ndarray:
    """The plant state standing (nominal joints) with the base at pose (rpy, p), twist (w, v)."""
    ctx = plant.CreateDefaultContext()
    base = plant.GetBodyByName(robot.BASE_BODY, model)
    plant.SetFreeBodyPose(ctx, base, RigidTransform(RollPitchYaw(*rpy), p))
    plant.SetFreeBodySpatialVelocity(
        ctx, base, SpatialVelocity(np.asarray(w_W, float), np.asarray(v_W, float)))
    return plant.GetPositionsAndVelocities(ctx)


def eval_ports(system, inputs: dict, outputs: tuple[str, ...]):
    ctx = system.CreateDefaultContext()
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(ctx, np.asarray(value, float))
    return [system.GetOutputPort(name).Eval(ctx).copy() for name in outputs]


@pytest.mark.parametrize("yaw", [0.0, 0.8, -2.5, math.pi])
def test_plant_grip_matches_planar_grip_on_a_level_robot(plant_and_model, yaw):
    """Standing level (nominal joints), moving in the plane: the same numbers as the planar
    rigid-body grip with the model's offset (the grip height plays no role when level)."""
    plant, model = plant_and_model
    v_W, w_z = np.array([0.3, -0.2, 0.0]), 0.6
    x = plant_state(plant, model, (0.0, 0.0, yaw), [1.5, -0.7, robot.NOMINAL_BASE_HEIGHT],
                    [0.0, 0.0, w_z], v_W)
    f = np.array([-20.0, 12.0, 0.0])
    grip_state, wrench = eval_ports(PlantGrip(plant, model), {"state": x, "grip_force": f},
                                    ("grip_state", "wrench"))
    twist_B = np.concatenate([rot(yaw).T @ v_W[:2], [w_z]])
    planar_state, planar_wrench = planar_grip_outputs(
        PlanarGrip(), [1.5, -0.7, yaw], twist_B, f)
    np.testing.assert_allclose(grip_state[:4], planar_state[:4], atol=1e-12)
    assert math.remainder(grip_state[4] - planar_state[4], 2 * math.pi) == pytest.approx(
        0.0, abs=1e-12)
    np.testing.assert_allclose(wrench, planar_wrench, atol=1e-11)


def test_plant_grip_on_a_tilted_robot_differs_only_through_the_grip_height(plant_and_model):
    plant, model = plant_and_model
    z_G = grip_offset_B()[2]
    pitch, roll, yaw = 0.05, -0.03, 0.4
    x = plant_state(plant, model, (roll, pitch, yaw), [0.0, 0.0, 0.55], [0.0, 0.0, 0.0],
                    [0.0, 0.0, 0.0])
    grip_state, = eval_ports(PlantGrip(plant, model),
                             {"state": x, "grip_force": np.zeros(3)}, ("grip_state",))
    planar_state, _ = planar_grip_outputs(PlanarGrip(), [0.0, 0.0, yaw], np.zeros(3))
    gap = np.linalg.norm(grip_state[:2] - planar_state[:2])
    assert gap > 0.0
    # Tilting by small angles moves the grip sideways by about its height times the tilt
    # (plus the second-order shortening of the 0.58 m lever arm).
    tilt = math.hypot(pitch, roll)
    assert gap < z_G * tilt * 1.05 + 0.6 * tilt**2
    # A pitch rate q moves the grip (height z_G) along x_B at z_G q on a level robot.
    q = 0.5
    w_W = np.concatenate([rot(yaw) @ [0.0, q], [0.0]])  # q about y_B, in F_W
    x = plant_state(plant, model, (0.0, 0.0, yaw), [0.0, 0.0, 0.55], w_W, [0.0, 0.0, 0.0])
    grip_state, = eval_ports(PlantGrip(plant, model),
                             {"state": x, "grip_force": np.zeros(3)}, ("grip_state",))
    # omega = q y_B, r = (r_x, 0, z_G): omega x r = q (z_G, 0, -r_x) in F_B.
    np.testing.assert_allclose(grip_state[2:4], rot(yaw) @ np.array([q * z_G, 0.0]),
                               atol=1e-12)


def test_plant_grip_ports(plant_and_model):
    plant, model = plant_and_model
    system = PlantGrip(plant, model)
    assert system.GetInputPort("state").size() == plant.num_multibody_states()
    assert system.GetInputPort("grip_force").size() == 3
    assert system.GetOutputPort("wrench").size() == 3
    force = system.GetInputPort("grip_force").get_index()
    assert not system.HasDirectFeedthrough(force, system.GetOutputPort("grip_state").get_index())


def test_hand_built_state_layout_is_the_plants(plant_and_model):
    """The layout PlanarBaseState reads: q = (quaternion wxyz, p_WB, joints), v = (w_WB, v_WB,
    joint rates), both base velocities in F_W."""
    plant, model = plant_and_model
    x = hand_built_state(plant, (0.1, -0.2, 0.7), [1.0, 2.0, 0.5], [0.3, -0.4, 0.5],
                         [0.6, -0.7, 0.8])
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, x)
    base = plant.GetBodyByName(robot.BASE_BODY, model)
    X_WB = base.EvalPoseInWorld(ctx)
    np.testing.assert_allclose(X_WB.translation(), [1.0, 2.0, 0.5], atol=1e-15)
    rpy = RollPitchYaw(X_WB.rotation())
    np.testing.assert_allclose(rpy.vector(), [0.1, -0.2, 0.7], atol=1e-12)
    V_WB = base.EvalSpatialVelocityInWorld(ctx)
    np.testing.assert_allclose(V_WB.rotational(), [0.3, -0.4, 0.5], atol=1e-15)
    np.testing.assert_allclose(V_WB.translational(), [0.6, -0.7, 0.8], atol=1e-15)


def hand_built_state(plant, rpy, p, w_W, v_W) -> np.ndarray:
    nq, nv = plant.num_positions(), plant.num_velocities()
    x = np.zeros(nq + nv)
    q = RollPitchYaw(*rpy).ToQuaternion()
    x[0:4] = [q.w(), q.x(), q.y(), q.z()]
    x[4:7] = p
    x[7:nq] = robot.nominal_joint_positions()
    x[nq:nq + 3] = w_W
    x[nq + 3:nq + 6] = v_W
    x[nq + 6:] = np.linspace(-1.0, 1.0, nv - 6)  # joint rates play no role
    return x


@pytest.mark.parametrize("rpy", [(0.0, 0.0, 0.0), (0.0, 0.0, 2.0), (0.0, 0.0, -3.0),
                                 (0.1, -0.15, 0.9), (-0.2, 0.1, -2.2)])
def test_planar_base_state_from_a_hand_built_state(plant_and_model, rpy):
    plant, _ = plant_and_model
    v_W, w_W = np.array([0.5, -0.3, 0.05]), np.array([0.02, -0.01, 0.4])
    x = hand_built_state(plant, rpy, [3.0, -4.0, 0.6], w_W, v_W)
    pose, twist = eval_ports(PlanarBaseState(plant), {"state": x},
                             ("robot_pose", "base_velocity"))
    yaw = rpy[2]  # the Z-Y-X yaw of the base
    assert math.remainder(pose[2] - yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(pose[:2], [3.0, -4.0], atol=1e-15)
    # Heading-frame twist: the world velocity rotated by -yaw, and the vertical rate.
    np.testing.assert_allclose(twist[:2], rot(yaw).T @ v_W[:2], atol=1e-12)
    assert twist[2] == w_W[2]


def test_planar_base_state_heading_frame_over_all_yaws(plant_and_model):
    plant, _ = plant_and_model
    system = PlanarBaseState(plant)
    for yaw in YAWS:
        x = hand_built_state(plant, (0.0, 0.0, yaw), [0.0, 0.0, 0.5], [0, 0, 0], [1.0, 0, 0])
        _, twist = eval_ports(system, {"state": x}, ("robot_pose", "base_velocity"))
        # Moving along +x_W: forward speed cos(yaw), sideways -sin(yaw) in the heading frame.
        np.testing.assert_allclose(twist, [math.cos(yaw), -math.sin(yaw), 0.0], atol=1e-12)


# --------------------------------------------------------------------------- BodyForceToWorld


@pytest.mark.parametrize("yaw", YAWS)
def test_body_force_to_world_inverts_the_base_rotation(yaw):
    system = BodyForceToWorld()
    w_B = np.array([-50.0, 8.0, 0.0])
    force, = eval_ports(system, {"wrench": w_B, "robot_pose": [1.0, 1.0, yaw]}, ("force",))
    np.testing.assert_allclose(force[:2], rot(yaw) @ w_B[:2], atol=1e-12)
    assert force[2] == 0.0
    # Back through wrench_at_base (grip on the base origin): the same body wrench.
    np.testing.assert_allclose(wrench_at_base(force, yaw, [0.0, 0.0]), w_B, atol=1e-12)
