"""Energy tank that keeps the variable admittance passive, eq. (5)–(6).

The tank stores the energy the admittance dissipates and pays for stiffness increases:

.. math::

    e(t) = e(0) + \\int_0^t \\Big[ \\dot{\\bar e}^T \\bar D(\\phi) \\dot{\\bar e}
           - \\tfrac12 \\bar e^T \\dot{\\bar K}(\\phi) \\bar e \\Big] d\\sigma,
    \\qquad \\bar e = \\bar p_C - \\bar p_R .

Discretisation (one step of length dt): the dissipated energy is
dt * ev^T D ev and the energy a change of the stiffness scale from c_prev to c_req injects
is 0.5 (c_req - c_prev) k_N |ep|^2 (the exact integral of the K-dot term over a step in
which K jumps). The candidate level is computed first; if it falls below e_min the
stiffness change is refused (eq. 6: c-dot = 0, the scale is held) and only the dissipated
energy is stored. Finally the level is saturated at e_max.

Yaw stiffness (angular variable admittance, :mod:`guide_diagram.control.yaw_policies`).
When the yaw stiffness k_psi is scaled too (c_k_yaw), the tank pays for its changes the
same way: the injection 0.5 (c_yaw_req - c_yaw_prev) k_psi e_psi^2 is added to the
bookkeeping of eq. (5) and gated by eq. (6) on the level left after the linear change
(:func:`tank_step_planar`: first the linear change, then the yaw change, each refused when
it would take the level below e_min; the saturation at e_max comes last). With a constant
yaw scale the injection is zero and the result is that of :func:`tank_step`. The stored
dissipation stays the linear one of the paper (the yaw damping dissipates but is not
harvested: conservative).
"""


from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

from guide_diagram.control.admittance import AdmittanceParams
from guide_diagram.validation import finite, require


@dataclass
class TankParams:
    """Energy tank of eq. (5)–(6) [J]: e_min < e_init <= e_max.

    ``enabled = False`` passes every requested stiffness change through (the ``tank-off``
    scenario): the tank level is still integrated by eq. (5), without bounds, to show the
    energy the stiffness changes inject.
    """

    e_min: float = 0.1
    e_max: float = 3.0
    e_init: float = 0.5
    enabled: bool = True

    def __post_init__(self) -> None:
        self.validate()

    def validate(self, prefix: str = "tank") -> None:
        for name in ("e_min", "e_max", "e_init"):
            finite(getattr(self, name), f"{prefix}.{name}")
        require(self.e_min >= 0, f"{prefix}.e_min must be >= 0 (got {self.e_min})")
        require(
            self.e_min < self.e_init <= self.e_max,
            f"{prefix} must satisfy e_min < e_init <= e_max "
            f"(got {self.e_min}, {self.e_init}, {self.e_max})",
        )




def tank_step(
    energy: float,
    c_prev: float,
    c_requested: float,
    pose_error: ArrayLike,
    velocity_error: ArrayLike,
    damping: ArrayLike,
    k_nominal: float,
    dt: float,
    params: TankParams,
) -> tuple[float, float]:
    """One update of eq. (5)–(6).

    Args:
        energy: tank level e_k [J].
        c_prev: stiffness scale applied so far.
        c_requested: stiffness scale the policy asks for now.
        pose_error: linear part of p_C - p_R (2-vector) [m].
        velocity_error: linear part of dp_C - dp_R (2-vector) [m/s].
        damping: the 2x2 block D-bar(phi) [N s/m].
        k_nominal: k_N [N/m].
        dt: step [s].
        params: bounds; with ``params.enabled`` False every request passes and e is unbounded.

    Returns:
        (e_{k+1}, c applied).
    """
    ep = np.asarray(pose_error, dtype=float)[:2]
    ev = np.asarray(velocity_error, dtype=float)[:2]
    D = np.asarray(damping, dtype=float).reshape(2, 2)
    dissipated = dt * float(ev @ D @ ev)
    injected = 0.5 * (c_requested - c_prev) * k_nominal * float(ep @ ep)
    candidate = energy + dissipated - injected
    if not params.enabled:
        return candidate, c_requested
    if candidate < params.e_min:
        return min(energy + dissipated, params.e_max), c_prev
    return min(candidate, params.e_max), c_requested


def tank_step_planar(
    energy: float,
    c_prev: float,
    c_requested: float,
    c_yaw_prev: float,
    c_yaw_requested: float,
    pose_error: ArrayLike,
    velocity_error: ArrayLike,
    damping: ArrayLike,
    k_nominal: float,
    k_yaw: float,
    dt: float,
    params: TankParams,
) -> tuple[float, float, float]:
    """:func:`tank_step` with the yaw stiffness change paid too (module docstring).

    ``pose_error`` is (x, y, yaw) [m, m, rad]; ``k_yaw`` is k_psi [N m/rad].
    Returns (e_{k+1}, c applied, c_yaw applied).
    """
    ep = np.asarray(pose_error, dtype=float)
    ev = np.asarray(velocity_error, dtype=float)[:2]
    D = np.asarray(damping, dtype=float).reshape(2, 2)
    level = energy + dt * float(ev @ D @ ev)
    injected = 0.5 * (c_requested - c_prev) * k_nominal * float(ep[:2] @ ep[:2])
    injected_yaw = 0.5 * (c_yaw_requested - c_yaw_prev) * k_yaw * float(ep[2] * ep[2])
    if not params.enabled:
        return level - injected - injected_yaw, c_requested, c_yaw_requested
    c, c_yaw = c_prev, c_yaw_prev
    if level - injected >= params.e_min:
        level, c = level - injected, c_requested
    if level - injected_yaw >= params.e_min:
        level, c_yaw = level - injected_yaw, c_yaw_requested
    return min(level, params.e_max), c, c_yaw


class EnergyTank(LeafSystem):
    """Gates the stiffness scale requested by the SlopeScheduler through the energy tank.

    .. pydrake_system::

        name: EnergyTank
        input_ports:
        - pose_error
        - velocity_error
        - requested_stiffness_scale
        - damping_scale
        - requested_yaw_stiffness_scale (optional)
        output_ports:
        - stiffness_scale
        - energy
        - yaw_stiffness_scale

    Discrete state [e, c, c_yaw] updated every ``period`` by :func:`tank_step` (or
    :func:`tank_step_planar` when ``requested_yaw_stiffness_scale`` is connected; left
    unconnected, the yaw scale stays 1); every output is
    state (no direct feedthrough), so the admittance -> tank -> admittance loop has no
    algebraic loop. The damping block is D-bar = damping_scale * d_N * I2. The initial
    stiffness scale is 1 (nominal).
    """

    def __init__(
        self,
        params: TankParams,
        admittance_params: AdmittanceParams,
        period: float = 0.01,
    ) -> None:
        super().__init__()
        params.validate()
        if admittance_params.mass is None or admittance_params.inertia_zz is None:
            raise ValueError("admittance_params need the robot's mass and inertia_zz")
        admittance_params = admittance_params.resolved()
        self._params = params
        self._k_nominal = admittance_params.k_nominal
        self._d_nominal = admittance_params.d_nominal
        self._k_yaw = admittance_params.k_yaw
        self._period = period
        self._pose_error_port = self.DeclareVectorInputPort("pose_error", 3)
        self._velocity_error_port = self.DeclareVectorInputPort("velocity_error", 3)
        self._requested_port = self.DeclareVectorInputPort("requested_stiffness_scale", 1)
        self._damping_port = self.DeclareVectorInputPort("damping_scale", 1)
        self._requested_yaw_port = self.DeclareVectorInputPort(
            "requested_yaw_stiffness_scale", 1)
        self._energy_index = self.DeclareDiscreteState(BasicVector([params.e_init]))
        self._scale_index = self.DeclareDiscreteState(BasicVector([1.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("stiffness_scale", self._scale_index)
        self.DeclareStateOutputPort("energy", self._energy_index)
        self._yaw_scale_index = self.DeclareDiscreteState(BasicVector([1.0]))
        self.DeclareStateOutputPort("yaw_stiffness_scale", self._yaw_scale_index)

    def _update(self, context: Context, state: DiscreteValues) -> None:
        energy = context.get_discrete_state(self._energy_index).GetAtIndex(0)
        c_prev = context.get_discrete_state(self._scale_index).GetAtIndex(0)
        c_d = self._damping_port.Eval(context)[0]
        if self._requested_yaw_port.HasValue(context):
            c_yaw_prev = context.get_discrete_state(self._yaw_scale_index).GetAtIndex(0)
            energy_next, c_next, c_yaw_next = tank_step_planar(
                energy, c_prev, self._requested_port.Eval(context)[0], c_yaw_prev,
                self._requested_yaw_port.Eval(context)[0],
                self._pose_error_port.Eval(context), self._velocity_error_port.Eval(context),
                c_d * self._d_nominal * np.eye(2), self._k_nominal, self._k_yaw,
                self._period, self._params,
            )
            state.get_mutable_vector(self._yaw_scale_index).SetAtIndex(0, c_yaw_next)
            state.get_mutable_vector(self._energy_index).SetAtIndex(0, energy_next)
            state.get_mutable_vector(self._scale_index).SetAtIndex(0, c_next)
            return
        energy_next, c_next = tank_step(
            energy,
            c_prev,
            self._requested_port.Eval(context)[0],
            self._pose_error_port.Eval(context),
            self._velocity_error_port.Eval(context),
            c_d * self._d_nominal * np.eye(2),
            self._k_nominal,
            self._period,
            self._params,
        )
        state.get_mutable_vector(self._energy_index).SetAtIndex(0, energy_next)
        state.get_mutable_vector(self._scale_index).SetAtIndex(0, c_next)
