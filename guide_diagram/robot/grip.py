"""Where the user's hand meets the robot: grip kinematics and the wrench it puts on the base.

The handle is rigid (Sec. VI-A), so in the plane the grip point is p_B + R(yaw) r_BG with
r_BG the grip offset in F_B read from the model, and a force f (F_W) at the grip is the
wrench (f_x, f_y, tau_z) at the base origin with tau_z = (r_BG x f_B)_z, in F_B.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import ArrayLike
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from guide_diagram.robot.model import BASE_BODY, HANDLE_GRIP_FRAME, add_guide_dog


@functools.cache
def grip_offset_B() -> tuple[float, float, float]:
    """Position of the frame ``handle_grip`` in F_B [m], read from the robot model."""
    plant = MultibodyPlant(0.0)
    model = add_guide_dog(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    X_BG = plant.CalcRelativeTransform(
        context,
        plant.GetBodyByName(BASE_BODY, model).body_frame(),
        plant.GetFrameByName(HANDLE_GRIP_FRAME, model),
    )
    p = X_BG.translation()
    return float(p[0]), float(p[1]), float(p[2])


def wrench_at_base(force_W: ArrayLike, yaw: float, r_BG: ArrayLike) -> np.ndarray:
    """(f_x, f_y, tau_z) in F_B of a planar force ``force_W`` applied at the grip."""
    f = np.asarray(force_W, dtype=float)
    c, s = math.cos(yaw), math.sin(yaw)
    fx_B = c * f[0] + s * f[1]
    fy_B = -s * f[0] + c * f[1]
    return np.array([fx_B, fy_B, r_BG[0] * fy_B - r_BG[1] * fx_B])


class PlanarGrip(LeafSystem):
    """Grip position and velocity of a planar base, and the base wrench of a grip force.

    .. pydrake_system::

        name: PlanarGrip
        input_ports:
        - robot_pose
        - base_velocity
        - grip_force
        output_ports:
        - grip_state
        - wrench

    ``grip_state`` = (x, y, v_x, v_y, yaw) of the grip in F_W from the base pose (x, y, yaw)
    and its twist in F_B (yaw: the handle's heading, that of the base); ``wrench`` = the grip
    force (F_W) as (f_x, f_y, tau_z) at the base, in F_B (ground truth of the interaction,
    used as the applied wrench in ``locomotion: ideal``).
    """

    def __init__(self, r_BG: ArrayLike | None = None) -> None:
        super().__init__()
        self._r = np.asarray(grip_offset_B() if r_BG is None else r_BG, dtype=float)[:2]
        self._pose_port = self.DeclareVectorInputPort("robot_pose", 3)
        self._velocity_port = self.DeclareVectorInputPort("base_velocity", 3)
        self._force_port = self.DeclareVectorInputPort("grip_force", 3)
        self.DeclareVectorOutputPort(
            "grip_state", 5, self._calc_grip_state,
            prerequisites_of_calc={self._pose_port.ticket(), self._velocity_port.ticket()},
        )
        self.DeclareVectorOutputPort(
            "wrench", 3, self._calc_wrench,
            prerequisites_of_calc={self._pose_port.ticket(), self._force_port.ticket()},
        )

    def _calc_grip_state(self, context: Context, output: BasicVector) -> None:
        x, y, yaw = self._pose_port.Eval(context)
        v = self._velocity_port.Eval(context)
        c, s = math.cos(yaw), math.sin(yaw)
        rx, ry = self._r
        # v_grip_B = v_B + w x r (planar)
        vgx, vgy = v[0] - v[2] * ry, v[1] + v[2] * rx
        output.SetFromVector(
            [x + c * rx - s * ry, y + s * rx + c * ry, c * vgx - s * vgy, s * vgx + c * vgy, yaw]
        )

    def _calc_wrench(self, context: Context, output: BasicVector) -> None:
        yaw = self._pose_port.Eval(context)[2]
        output.SetFromVector(wrench_at_base(self._force_port.Eval(context), yaw, self._r))
