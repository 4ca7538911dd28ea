"""The robot's planar base state and its grip, read from the MultibodyPlant state.

On the real robot these come from its state estimator; here the plant state plays that
role (an ideal estimator of the base pose and twist). Nothing else is read: no contact
results, no applied forces.
"""

from __future__ import annotations

import math

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from guide_diagram.robot.model import BASE_BODY, HANDLE_GRIP_FRAME


class PlanarBaseState(LeafSystem):
    """Base pose p_B = (x, y, yaw) in F_W and twist (v_x, v_y, w_z) in the heading frame.

    .. pydrake_system::

        name: PlanarBaseState
        input_ports:
        - state
        output_ports:
        - robot_pose
        - base_velocity

    The twist is expressed in the gravity-aligned heading frame (F_W rotated by the base
    yaw), the frame in which the planar admittance commands u (eq. 4).
    """

    def __init__(self, plant: MultibodyPlant) -> None:
        super().__init__()
        nq, nv = plant.num_positions(), plant.num_velocities()
        self._nq = nq
        self._state_port = self.DeclareVectorInputPort("state", nq + nv)
        tickets = {self._state_port.ticket()}
        self.DeclareVectorOutputPort("robot_pose", 3, self._calc_pose,
                                     prerequisites_of_calc=tickets)
        self.DeclareVectorOutputPort("base_velocity", 3, self._calc_twist,
                                     prerequisites_of_calc=tickets)

    def _calc_pose(self, context: Context, output: BasicVector) -> None:
        x = self._state_port.Eval(context)
        w, qx, qy, qz = x[0], x[1], x[2], x[3]
        yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        output.SetFromVector([x[4], x[5], yaw])

    def _calc_twist(self, context: Context, output: BasicVector) -> None:
        x = self._state_port.Eval(context)
        w, qx, qy, qz = x[0], x[1], x[2], x[3]
        yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        c, s = math.cos(yaw), math.sin(yaw)
        n = self._nq
        w_z, vx_W, vy_W = x[n + 2], x[n + 3], x[n + 4]
        output.SetFromVector([c * vx_W + s * vy_W, -s * vx_W + c * vy_W, w_z])


class PlantGrip(LeafSystem):
    """The handle grip of the simulated robot, and the true base wrench of a grip force.

    .. pydrake_system::

        name: PlantGrip
        input_ports:
        - state
        - grip_force
        output_ports:
        - grip_state
        - wrench

    ``grip_state`` = (x, y, v_x, v_y, yaw) of the grip point in F_W (for the simulated
    user; yaw is the handle's heading);
    ``wrench`` = the grip force (F_W) as (f_x, f_y, tau_z) at O_B in the heading frame,
    tau_z about the vertical through O_B: the ground truth ``w_true`` the estimate is
    compared with (logs only).
    """

    def __init__(self, plant: MultibodyPlant, model: ModelInstanceIndex,
                 base_body: str = BASE_BODY, grip_frame: str = HANDLE_GRIP_FRAME) -> None:
        """``base_body``, ``grip_frame``: the names (a robot description's)."""
        super().__init__()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()
        self._base = plant.GetBodyByName(base_body, model)
        self._grip = plant.GetFrameByName(grip_frame, model)
        self._world = plant.world_frame()
        nx = plant.num_multibody_states()
        self._state_port = self.DeclareVectorInputPort("state", nx)
        self._force_port = self.DeclareVectorInputPort("grip_force", 3)
        self.DeclareVectorOutputPort(
            "grip_state", 5, self._calc_grip_state,
            prerequisites_of_calc={self._state_port.ticket()},
        )
        self.DeclareVectorOutputPort(
            "wrench", 3, self._calc_wrench,
            prerequisites_of_calc={self._state_port.ticket(), self._force_port.ticket()},
        )

    def _update_kinematics(self, context: Context) -> None:
        self._plant.SetPositionsAndVelocities(self._plant_context, self._state_port.Eval(context))

    def _calc_grip_state(self, context: Context, output: BasicVector) -> None:
        self._update_kinematics(context)
        X_WG = self._grip.CalcPoseInWorld(self._plant_context)
        V_WG = self._grip.CalcSpatialVelocityInWorld(self._plant_context)
        p, v = X_WG.translation(), V_WG.translational()
        R = X_WG.rotation().matrix()
        output.SetFromVector([p[0], p[1], v[0], v[1], math.atan2(R[1, 0], R[0, 0])])

    def _calc_wrench(self, context: Context, output: BasicVector) -> None:
        self._update_kinematics(context)
        X_WB = self._base.EvalPoseInWorld(self._plant_context)
        p_BG_W = self._grip.CalcPoseInWorld(self._plant_context).translation() - X_WB.translation()
        f = self._force_port.Eval(context)
        R = X_WB.rotation().matrix()
        yaw = math.atan2(R[1, 0], R[0, 0])
        c, s = math.cos(yaw), math.sin(yaw)
        tau_z = p_BG_W[0] * f[1] - p_BG_W[1] * f[0]
        output.SetFromVector([c * f[0] + s * f[1], -s * f[0] + c * f[1], tau_z])


class BodyForceToWorld(LeafSystem):
    """A scripted force (f_x, f_y in the heading frame; tau_z must be 0) rotated into F_W.

    .. pydrake_system::

        name: BodyForceToWorld
        input_ports:
        - wrench
        - robot_pose
        output_ports:
        - force
    """

    def __init__(self) -> None:
        super().__init__()
        self._wrench_port = self.DeclareVectorInputPort("wrench", 3)
        self._pose_port = self.DeclareVectorInputPort("robot_pose", 3)
        self.DeclareVectorOutputPort(
            "force", 3, self._calc_force,
            prerequisites_of_calc={self._wrench_port.ticket(), self._pose_port.ticket()},
        )

    def _calc_force(self, context: Context, output: BasicVector) -> None:
        w = self._wrench_port.Eval(context)
        yaw = self._pose_port.Eval(context)[2]
        c, s = math.cos(yaw), math.sin(yaw)
        output.SetFromVector([c * w[0] - s * w[1], s * w[0] + c * w[1], 0.0])
