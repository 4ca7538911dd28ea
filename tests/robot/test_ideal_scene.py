"""The terrain-following scene (guide_diagram.robot.ideal_scene): the torso pose over the
terrain under a planar pose, and the plant positions that put the base there.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant

from guide_diagram.robot import model as robot
from guide_diagram.robot.ideal_scene import TerrainFollowingPositions, terrain_following_pose
from guide_diagram.world import terrain
from guide_diagram.world.terrain import TerrainParams

PLAYGROUND = TerrainParams(layout="playground")
A = math.radians(PLAYGROUND.max_angle_deg)


def on_the_ramp() -> float:
    """An x_W in the middle of the constant 8.5 deg part of the uphill ramp."""
    lo, hi = terrain.slope_sections(PLAYGROUND)["ramp_up_constant"]
    return 0.5 * (lo + hi)


@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5])
def test_flat_ground_pose_is_level_at_the_nominal_height(yaw):
    X = terrain_following_pose(TerrainParams(layout="flat"), np.array([2.0, -3.0, yaw]))
    np.testing.assert_allclose(X.translation(), [2.0, -3.0, robot.NOMINAL_BASE_HEIGHT],
                               atol=1e-15)
    np.testing.assert_allclose(RollPitchYaw(X.rotation()).vector(), [0.0, 0.0, yaw],
                               atol=1e-12)
    # The playground away from the slope is flat ground too.
    X = terrain_following_pose(PLAYGROUND, np.array([0.0, 0.0, yaw]))
    np.testing.assert_allclose(X.translation()[2], robot.NOMINAL_BASE_HEIGHT, atol=1e-15)


@pytest.mark.parametrize("yaw, pitch, roll", [
    (0.0, -A, 0.0),  # facing up: nose up (negative pitch about y_B)
    (math.pi, A, 0.0),  # facing down: nose down
    # Facing across (+y_W) the slope rises on the robot's right: left side down, roll < 0.
    (math.pi / 2, 0.0, -A),
    (-math.pi / 2, 0.0, A),
])
def test_on_the_ramp_the_torso_pitches_with_the_slope(yaw, pitch, roll):
    x, y = on_the_ramp(), 0.4
    X = terrain_following_pose(PLAYGROUND, np.array([x, y, yaw]))
    R = X.rotation().matrix()
    n = np.array([-math.sin(A), 0.0, math.cos(A)])  # the ramp's upward normal
    # z_B along the terrain normal, at the nominal height above the ground point below.
    np.testing.assert_allclose(R[:, 2], n, atol=1e-12)
    ground = np.array([x, y, terrain.height_at(PLAYGROUND, x, y)])
    np.testing.assert_allclose(X.translation(), ground + robot.NOMINAL_BASE_HEIGHT * n,
                               atol=1e-12)
    # The x axis rises or falls with the slope along the heading: sin(phi) with phi the
    # terrain's slope in that direction (0 across).
    phi = terrain.slope_at(PLAYGROUND, x, y, yaw)
    assert R[2, 0] == pytest.approx(math.sin(phi), abs=1e-12)
    assert phi == pytest.approx(-pitch if abs(pitch) > 0 else 0.0, abs=1e-12)
    rpy = RollPitchYaw(X.rotation())
    assert rpy.pitch_angle() == pytest.approx(pitch, abs=1e-12)
    assert rpy.roll_angle() == pytest.approx(roll, abs=1e-12)
    assert math.remainder(rpy.yaw_angle() - yaw, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_terrain_following_positions_put_the_plant_base_there():
    plant = MultibodyPlant(0.0)
    model = robot.add_guide_dog(plant)
    plant.Finalize()
    system = TerrainFollowingPositions(plant, model, PLAYGROUND)
    assert system.GetInputPort("robot_pose").size() == 3
    assert system.GetOutputPort("positions").size() == plant.num_positions()
    ctx = system.CreateDefaultContext()
    pose = np.array([on_the_ramp(), -0.5, 0.3])
    system.GetInputPort("robot_pose").FixValue(ctx, pose)
    q = system.GetOutputPort("positions").Eval(ctx)
    plant_ctx = plant.CreateDefaultContext()
    plant.SetPositions(plant_ctx, q)
    X_WB = plant.GetBodyByName(robot.BASE_BODY, model).EvalPoseInWorld(plant_ctx)
    expected = terrain_following_pose(PLAYGROUND, pose)
    assert X_WB.IsNearlyEqualTo(expected, 1e-12)
    # The legs stay at the nominal standing angles.
    np.testing.assert_allclose(q[7:], robot.nominal_joint_positions(), atol=1e-15)
