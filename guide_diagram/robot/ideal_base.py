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

    The command u = (v_x, v_y, w_z) in F_B is the admittance's held state output: constant
    between its ticks. The state is the pose p_k at the last update t_k (updates every
    ``period``, aligned with the admittance's ticks), and the output is the exact motion
    since then under the command now held,

    .. math::  p_B(t) = \\operatorname{integrate}(p_k, u, t - t_k)

    (:func:`integrate_body_twist`), so p_B is exact at every instant with only one update
    per control tick: at t_{k+1} the update reads u_k (the value held over the step, since
    Drake applies simultaneous updates from the pre-update state), and between ticks the
    output uses the command just computed. ``robot_pose`` and ``base_velocity`` (= u, the
    twist in F_B) depend on the command input, which is state upstream.
    """

    def __init__(self, initial_pose: ArrayLike = (0.0, 0.0, 0.0), period: float = 0.01) -> None:
        super().__init__()
        pose0 = np.asarray(initial_pose, dtype=float)
        if pose0.shape != (3,) or not np.all(np.isfinite(pose0)):
            raise ValueError(f"initial_pose must be 3 finite numbers (got {initial_pose!r})")
        if not period > 0:
            raise ValueError(f"period must be > 0 (got {period})")
        self._period = period
        self._command_port = self.DeclareVectorInputPort("velocity_command", 3)
        # (x, y, yaw) at the last update and the time of that update.
        self._state_index = self.DeclareDiscreteState(BasicVector(np.r_[pose0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        tickets = {self._command_port.ticket(), self.xd_ticket(), self.time_ticket()}
        self.DeclareVectorOutputPort(
            "robot_pose", 3, self._calc_pose, prerequisites_of_calc=tickets
        )
        self.DeclareVectorOutputPort(
            "base_velocity", 3, self._calc_base_velocity,
            prerequisites_of_calc={self._command_port.ticket()},
        )

    def _pose_now(self, context: Context) -> np.ndarray:
        x = context.get_discrete_state(self._state_index).get_value()
        dt = context.get_time() - x[3]
        u = self._command_port.Eval(context)
        return integrate_body_twist(x[:3], u, dt) if dt > 0.0 else x[:3].copy()

    def _update(self, context: Context, state: DiscreteValues) -> None:
        state.get_mutable_vector(self._state_index).SetFromVector(
            np.r_[self._pose_now(context), context.get_time()]
        )

    def _calc_pose(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._pose_now(context))

    def _calc_base_velocity(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._command_port.Eval(context))
