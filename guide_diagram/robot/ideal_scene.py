"""The scene of ``locomotion: ideal``: the robot posed on the terrain so its camera sees slopes.

The ideal base only has a planar pose (x, y, yaw). To render what its front depth camera
sees, the robot model is placed kinematically on the terrain: the torso sits at the
nominal standing height above the ground point below the base, along the terrain normal,
with its x axis along the heading projected onto the ground plane (so the body pitches
and rolls with the ground, as a walking robot's torso roughly does), and the legs at the
nominal standing joint angles. The MultibodyPlant here is never simulated: it only turns
those positions into SceneGraph poses (MultibodyPositionToGeometryPose).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import BasicVector, Context, DiagramBuilder, LeafSystem
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from guide_diagram.robot import loader
from guide_diagram.robot import model as robot
from guide_diagram.robot.description import RobotDescription, get_description
from guide_diagram.world import terrain
from guide_diagram.world.terrain import TerrainParams


def terrain_following_pose(
    params: TerrainParams, pose: np.ndarray, base_height: float = robot.NOMINAL_BASE_HEIGHT
) -> RigidTransform:
    """X_WB of a torso standing on the terrain at planar pose (x, y, yaw)."""
    x, y, yaw = (float(v) for v in pose[:3])
    n = np.asarray(terrain.normal_at(params, x, y), dtype=float)
    ground = np.array([x, y, float(terrain.height_at(params, x, y))])
    heading = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    x_axis = heading - (heading @ n) * n
    x_axis /= np.linalg.norm(x_axis)
    y_axis = np.cross(n, x_axis)
    R = RotationMatrix(np.column_stack([x_axis, y_axis, n]))
    return RigidTransform(R, ground + base_height * n)


class TerrainFollowingPositions(LeafSystem):
    """Generalized positions of the robot standing on the terrain at the planar base pose.

    .. pydrake_system::

        name: TerrainFollowingPositions
        input_ports:
        - robot_pose
        output_ports:
        - positions
    """

    def __init__(
        self, plant: MultibodyPlant, model: ModelInstanceIndex, params: TerrainParams,
        description: RobotDescription | None = None,
    ) -> None:
        super().__init__()
        description = description or get_description()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()
        self._base = plant.GetBodyByName(description.base_body, model)
        self._height = description.nominal_base_height
        self._params = params
        self._pose_port = self.DeclareVectorInputPort("robot_pose", 3)
        self.DeclareVectorOutputPort(
            "positions", plant.num_positions(), self._calc_positions,
            prerequisites_of_calc={self._pose_port.ticket()},
        )

    def _calc_positions(self, context: Context, output: BasicVector) -> None:
        X_WB = terrain_following_pose(self._params, self._pose_port.Eval(context), self._height)
        self._plant.SetFreeBodyPose(self._plant_context, self._base, X_WB)
        output.SetFromVector(self._plant.GetPositions(self._plant_context))


@dataclass
class KinematicScene:
    """What :func:`add_kinematic_scene` adds."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    model: ModelInstanceIndex
    positions: TerrainFollowingPositions


def add_kinematic_scene(builder: DiagramBuilder, params: TerrainParams,
                        description: RobotDescription | None = None) -> KinematicScene:
    """SceneGraph with the terrain and the robot posed by :class:`TerrainFollowingPositions`.

    Connect the planar base pose to ``positions.robot_pose``. The robot's own geometry is
    kept out of the perception role (the depth camera sees the terrain only).
    ``description``: the robot (default the project's guide dog).
    """
    description = description or get_description()
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    plant = MultibodyPlant(0.0)
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    model = loader.add_robot(plant, description)
    loader.set_standing_pose(plant, model, description)
    terrain.add_terrain(plant, params)
    plant.Finalize()
    robot.hide_robot_from_perception(plant, scene_graph, model)
    positions = builder.AddNamedSystem(
        "terrain_following", TerrainFollowingPositions(plant, model, params, description)
    )
    to_pose = builder.AddNamedSystem(
        "positions_to_geometry_pose", MultibodyPositionToGeometryPose(plant)
    )
    builder.Connect(positions.GetOutputPort("positions"), to_pose.get_input_port())
    builder.Connect(
        to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id())
    )
    return KinematicScene(plant, scene_graph, model, positions)
