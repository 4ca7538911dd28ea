"""The ``locomotion: ideal`` base: its planar pose integrates the velocity command exactly.

This is the paper's tracking assumption behind eq. (4) (dp_B = u), used as the fast mode
for sweeps and as the setting in which the passivity argument of Sec. IV-B holds exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem


def integrate_body_twist(pose: ArrayLike, twist_B: ArrayLike, dt: float) -> np.ndarray:
    """Exact SE(2) motion over dt under a constant body twist (v_x, v_y, w_z) in F_B.

    .. math::  p(t + dt) = p(t) + R(\\psi) \\int_0^{dt} R(w \\tau) v\\, d\\tau,
               \\quad \\psi(t + dt) = \\psi + w\\, dt
    """
    x, y, yaw = (float(v) for v in pose)
    vx, vy, w = (float(v) for v in twist_B)
    theta = w * dt
    if abs(theta) < 1e-9:
        a, b = dt * (1.0 - theta * theta / 6.0), dt * theta / 2.0
    else:
        a, b = math.sin(theta) / w, (1.0 - math.cos(theta)) / w
    dx_B, dy_B = a * vx - b * vy, b * vx + a * vy
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([x + c * dx_B - s * dy_B, y + s * dx_B + c * dy_B, yaw + theta])


class IdealBase(LeafSystem):
    """A planar base that follows the body-frame velocity command exactly.

    .. pydrake_system::

        name: IdealBase
        input_ports:
        - velocity_command
        output_ports:
        - robot_pose
        - base_velocity

    Discrete state p_B = (x, y, yaw) in F_W and the twist being followed, updated every
    ``period`` by :func:`integrate_body_twist` (exact for a command held over the step).
    The admittance's command is itself held for 10 ms, so with the default 1 ms period the
    only approximation is that a new command takes effect one base step (1 ms) after the
    admittance computes it. ``robot_pose`` and ``base_velocity`` (the twist in F_B the base
    is moving with) are state outputs.
    """

    def __init__(self, initial_pose: ArrayLike = (0.0, 0.0, 0.0), period: float = 1e-3) -> None:
        super().__init__()
        pose0 = np.asarray(initial_pose, dtype=float)
        if pose0.shape != (3,) or not np.all(np.isfinite(pose0)):
            raise ValueError(f"initial_pose must be 3 finite numbers (got {initial_pose!r})")
        if not period > 0:
            raise ValueError(f"period must be > 0 (got {period})")
        self._period = period
        self._command_port = self.DeclareVectorInputPort("velocity_command", 3)
        self._pose_index = self.DeclareDiscreteState(BasicVector(pose0))
        self._twist_index = self.DeclareDiscreteState(3)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("robot_pose", self._pose_index)
        self.DeclareStateOutputPort("base_velocity", self._twist_index)

    def _update(self, context: Context, state: DiscreteValues) -> None:
        u = self._command_port.Eval(context)
        pose = context.get_discrete_state(self._pose_index).get_value()
        state.get_mutable_vector(self._pose_index).SetFromVector(
            integrate_body_twist(pose, u, self._period)
        )
        state.get_mutable_vector(self._twist_index).SetFromVector(u)
