"""The ``locomotion: ideal`` base: its planar pose integrates the velocity command exactly.

This is the paper's tracking assumption behind eq. (4) (dp_B = u), used as the fast mode
for sweeps and as the setting in which the passivity argument of Sec. IV-B holds exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from pydrake.systems.framework import BasicVector, Context, ContinuousState, LeafSystem


class IdealBase(LeafSystem):
    """A planar base that follows the body-frame velocity command exactly.

    .. pydrake_system::

        name: IdealBase
        input_ports:
        - velocity_command
        output_ports:
        - robot_pose
        - base_velocity

    Continuous state p_B = (x, y, yaw) in F_W with

    .. math::  \\dot x = \\cos\\psi\\, u_x - \\sin\\psi\\, u_y, \\quad
               \\dot y = \\sin\\psi\\, u_x + \\cos\\psi\\, u_y, \\quad \\dot\\psi = u_z,

    u = (v_x, v_y, w_z) in F_B. The command is a held (state) output of the admittance, so
    the integrator sees a piecewise-constant input. ``robot_pose`` is the state;
    ``base_velocity`` (the twist in F_B) equals the command.
    """

    def __init__(self, initial_pose: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        super().__init__()
        pose0 = np.asarray(initial_pose, dtype=float)
        if pose0.shape != (3,) or not np.all(np.isfinite(pose0)):
            raise ValueError(f"initial_pose must be 3 finite numbers (got {initial_pose!r})")
        self._command_port = self.DeclareVectorInputPort("velocity_command", 3)
        self._state_index = self.DeclareContinuousState(BasicVector(pose0), 0, 0, 3)
        self.DeclareStateOutputPort("robot_pose", self._state_index)
        self.DeclareVectorOutputPort(
            "base_velocity", 3, self._calc_base_velocity,
            prerequisites_of_calc={self._command_port.ticket()},
        )

    def DoCalcTimeDerivatives(self, context: Context, derivatives: ContinuousState) -> None:
        yaw = context.get_continuous_state_vector().GetAtIndex(2)
        u = self._command_port.Eval(context)
        c, s = math.cos(yaw), math.sin(yaw)
        derivatives.get_mutable_vector().SetFromVector(
            [c * u[0] - s * u[1], s * u[0] + c * u[1], u[2]]
        )

    def _calc_base_velocity(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._command_port.Eval(context))
