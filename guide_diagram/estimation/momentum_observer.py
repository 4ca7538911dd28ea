"""Momentum-based estimator of the external wrench on the robot (paper Sec. IV-D).

The estimator extends the generalized-momentum observer to the centroidal momentum of the
whole robot (linear momentum and angular momentum about the centre of mass, CoM):

.. math::

    \\hat w_{com}(t) = K_o \\Big( \\mu(q, v) - \\mu(0)
        - \\int_0^t \\big( h(q, \\tau) + \\hat w_{com}(\\sigma) \\big) d\\sigma \\Big),

    h = \\begin{bmatrix} m\\, g_W \\\\ 0 \\end{bmatrix}
        + \\sum_{i \\in \\text{contact}}
          \\begin{bmatrix} f_i \\\\ (p_{WF_i} - p_{WG}) \\times f_i \\end{bmatrix},

with :math:`g_W = (0, 0, -9.81)` m/s² the gravity vector in F_W (the paper's ":math:`-mg`"
with g pointing up), :math:`p_{WG}` the CoM, :math:`p_{WF_i}` the contact point of stance foot i
and :math:`f_i` its ground reaction force in F_W.

Why no extra term for the moving CoM: for the angular momentum :math:`k_P` about a point P
moving with velocity :math:`v_P`, :math:`\\dot k_P = \\tau_P - v_P \\times m v_G`. For P the CoM
G itself the cross term vanishes (:math:`v_G \\times m v_G = 0`), so taking mu about the
*current* CoM at every tick (Drake's ``CalcSpatialMomentumInWorldAboutPoint`` at
``CalcCenterOfMassPositionInWorld``) makes :math:`\\dot \\mu = h + w_{ext}` exact, with
:math:`w_{ext}` the external wrench about the CoM. (About a world-fixed point the cross term
would have to be added to h.)

Ground reaction forces (after Fink et al. 2020). The rows of the equations of motion
:math:`M \\dot v + C(q, v) v = \\tau_g(q) + B u + \\sum J^T f` that belong to the three
joints of stance leg i involve only that foot's force, through the 3×3 block
:math:`J_i` of its translational Jacobian with respect to the leg's joint speeds:

.. math::

    J_i^T f_i = M_i \\dot v + C_i(q, v) v - \\tau_{g,i}(q) - \\tau_i .

The commanded (already saturated) joint torques :math:`\\tau_i` are used as the applied ones.
The 3×3 system is solved exactly when :math:`|\\det J_i| > 10^{-5}` m³ (a bent leg of 0.3 m
segments has about 10^{-2}) and, near a singular (straight-knee) configuration, as damped least
squares :math:`f_i = (J_i J_i^T + \\lambda^2 I)^{-1} J_i b` with :math:`\\lambda = 0.02` m,
which keeps the force bounded (about :math:`|b| / 2\\lambda`).

*Choice of the leg model* (``leg_dynamics``, ``contact_legs``). The paper's reading is
quasi-static legs, :math:`J_i^T f_i = -\\tau_{g,i} - \\tau_i`, summed over the legs the gait
schedule puts in stance (``"gravity"``, ``"stance"``). Measured on the trot at 0.5 m/s
(no external force) that leaves a bias of -4.3 N in f_x and a 1.3 N (std) ripple at the step
frequency, and a 20 N side pull reads 16.6 N: the swing feet touch down a few ms before
the schedule says so, with an impact that the leg's inertia absorbs and the motors never
see. The default therefore keeps the full leg rows (``"full"``): :math:`M_i \\dot v + C_i v`
with :math:`\\dot v` the backward difference of the velocities between ticks (as in
Fink et al. 2020, who use the full dynamics; on hardware that difference needs the filtered
velocity of a state estimator). A leg in the air then reconstructs to :math:`f_i \\approx 0`
by itself, so early contacts and their impacts can be counted: ``"all"`` sums every leg;
the default ``"fused"`` sums the stance legs of the schedule plus any swing leg whose force
pushes on the ground by more than ``contact_force_min`` (10 N) with a regular Jacobian,
which rejects the garbage of a straight swing leg. Measured (``"fused"``, trot at 0.5 m/s,
low-passed, 7-10 s): bias -0.5 N in f_x, raw ripple <= 0.1 N (std), a 20 N side pull reads
19.93 N, a 50 N pull from behind 50.41 N; uphill on the 8.5° ramp -0.6 N, 19.94 N and
50.47 N; standing 19.90 N and 49.77 N.

*Joint stops.* A leg with a joint within ``joint_limit_margin`` (0.02 rad) of a position
limit is left out: the stop carries load that the commanded torques do not show (in the
closed loop the knee reaches its -0.05 rad stop at lift-off, and counting that leg gave a
spurious 80 N spike; leaving it out, 16 N raw and 3 N after the low-pass).

The contact point of a foot is taken ``foot_contact_offset`` metres from the origin of the
foot frame ``{leg}_FOOT`` against the ground normal (0 when the frame is already at the sole;
the sphere radius when it is at the centre of a spherical foot, as on the guide dog). The
normal is that of the least-squares plane through the footholds, the foot-frame origins of
each foot's last stance (the gait schedule's flags), kept in the state: proprioception
only, as the locomotion controller does. *Why:* on the 8.5° slope the contact point sits
4.4 mm downhill of the point straight below the sphere centre; taking the vertical instead
biased f_x by about -4 N while trotting uphill.

Discretisation (period dt, 1 kHz by default). At tick k the observer has the momentum
:math:`\\mu_k` and :math:`h_k`, the modelled rate of change over the step that led to it
(Drake's discrete plant with sampled output ports, its default, hands a consumer's update at
:math:`t_k` the state after the step driven by the torques it reads at :math:`t_k`). With the
integral estimate :math:`\\rho_k = \\mu_0 + \\sum_{j=1}^{k} dt\\, h_j +
\\sum_{j=0}^{k-1} dt\\, \\hat w_j`:

.. math::

    \\rho_k = \\rho_{k-1}^+ + dt\\, h_k, \\qquad \\hat w_k = K_o (\\mu_k - \\rho_k), \\qquad
    \\rho_k^+ = \\rho_k + dt\\, \\hat w_k,

with :math:`\\hat w_0 = 0` at the first tick. For a true wrench :math:`w` this gives the
linear recursion :math:`\\hat w_{k+1} = (I - dt K_o) \\hat w_k + dt K_o w_k` (see
:func:`observer_linear_model`), i.e. :math:`\\hat w_k = w (1 - (1 - dt K_o)^k)` for a
step, which is :math:`w (1 - e^{-K_o t})` up to :math:`O(dt)`. For :math:`K_o = 5`: -3 dB at
5/(2π) ≈ 0.80 Hz, 98 % settling ln(50)/5 = 0.7824 s (paper Sec. V).

Orders and frames.
``wrench_com`` is :math:`[f_W; \\tau_{G,W}]` (force first, as the paper builds w_hat from "the
first two linear components and the last torque component"; note that Drake's SpatialForce
is [torque; force]), in F_W, torque about the CoM, N and N·m.
``wrench`` is :math:`(f_x, f_y, \\tau_z)` "transformed into F_B": the torque is moved to the
origin of F_B (the robot's geometric centre of eq. 1), :math:`\\tau_B = \\tau_G + (p_{WG} -
p_{WB}) \\times f`, and the vector is expressed in the gravity-aligned heading frame of F_B
(yaw of the base only). *Choice:* the admittance maps w_hat back to F_W by the yaw alone, so
the yaw-only frame makes that round trip exact on slopes too (with the full R_WB a pitched
body would mix f_z into f_x); it is the same heading frame as the slope estimator's.
:func:`planar_wrench_in_heading_frame` applies the same transformation to the ground truth.

The observer reads only q, v (the plant state, which a real robot estimates), the commanded
joint torques and the stance flags of the gait schedule; never contact results or the
applied handle force.

Cost: about 140 µs per tick with four legs (measured in the closed loop of ``study-test-2``;
most of it is some 25 small pydrake calls and their Python glue; ``"full"`` adds one
CalcInverseDynamics, about 10 µs); body, frame and index look-ups are done once in the
constructor, and the plant context is the observer's own, reused every tick.
"""


import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, ModelInstanceIndex, MultibodyForces
from pydrake.systems.framework import Context, DiscreteValues, EventStatus, LeafSystem
from pydrake.systems.primitives import LinearSystem

from guide_diagram.robot.locomotion.ground import fit_ground_plane
from guide_diagram.robot.model import FOOT_RADIUS
from guide_diagram.validation import positive, require


@dataclass
class ObserverParams:
    """Momentum observer gain K_o = gain I6 [1/s] and its low-pass y_k = a y_k-1 + (1-a) x_k."""

    gain: float = 5.0
    filter_alpha: float = 0.99
    filter_period: float = 0.01
    period: float = 0.001

    def __post_init__(self) -> None:
        self.validate()

    def validate(self, prefix: str = "observer") -> None:
        positive(self.gain, f"{prefix}.gain")
        require(
            0.0 <= self.filter_alpha < 1.0,
            f"{prefix}.filter_alpha must be in [0, 1) (got {self.filter_alpha})",
        )
        positive(self.filter_period, f"{prefix}.filter_period")
        positive(self.period, f"{prefix}.period")
        require(self.period <= 0.01 and self.filter_period <= 0.05,
                f"{prefix}.period must be <= 0.01 s and {prefix}.filter_period <= 0.05 s "
                f"(got {self.period}, {self.filter_period})")



LEGS: tuple[str, ...] = ("LF", "RF", "LH", "RH")
LEG_JOINTS: tuple[str, ...] = ("HAA", "HFE", "KFE")
_Z_W = np.array([0.0, 0.0, 1.0])
_SINGULAR_DET = 1e-5  # |det J| below which a leg counts as singular [m^3]
_DAMPING_SQ = 4e-4  # lambda^2 of the damped least-squares fallback, lambda = 0.02 m [m^2]


# --------------------------------------------------------------------------------------
# Pure functions (no Context).
# --------------------------------------------------------------------------------------


def observer_step(
    momentum_estimate: np.ndarray,
    momentum: np.ndarray,
    h: np.ndarray,
    gain: float | np.ndarray,
    period: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One tick k of the discrete observer.

    .. math::

        \\rho_k = \\rho_{k-1}^+ + dt\\, h_k, \\qquad \\hat w_k = K_o (\\mu_k - \\rho_k),
        \\qquad \\rho_k^+ = \\rho_k + dt\\, \\hat w_k

    where h_k is the modelled rate of change of mu over the step that led to mu_k.

    Args:
        momentum_estimate: rho_{k-1}^+ (6), the integral estimate of the momentum carried
            from the previous tick [N·s; N·m·s].
        momentum: mu_k (6), the measured centroidal momentum, same order.
        h: h_k (6), gravity + ground reactions over the last step [N; N·m].
        gain: K_o, a scalar or the 6 diagonal entries [1/s].
        period: dt [s].

    Returns:
        (w_k, rho_k^+), each of size 6.
    """
    rho = momentum_estimate + period * h
    w = gain * (momentum - rho)
    return w, rho + period * w


def foot_force_from_torques(
    J_leg: np.ndarray,
    tau_leg: np.ndarray,
    tau_g_leg: np.ndarray,
    bias_leg: np.ndarray | None = None,
) -> np.ndarray:
    """Ground reaction force on a stance foot from its leg's joint torques (quasi-static).

    Solves :math:`J^T f = b = C v - \\tau_g - \\tau` (C v omitted when ``bias_leg`` is None),
    exactly when :math:`|\\det J| > 10^{-5}` m³, else by damped least squares
    :math:`f = (J J^T + \\lambda^2 I)^{-1} J b`, :math:`\\lambda = 0.02` m. Batched: every
    argument may carry a leading leg axis (n×3×3 and n×3).

    Args:
        J_leg: 3×3 translational Jacobian of the foot contact point in F_W with respect to
            the leg's three joint speeds [m/rad].
        tau_leg: applied joint torques of the leg (3) [N·m].
        tau_g_leg: generalized gravity forces of the leg's joints (3), Drake's sign
            (right-hand side of the equations of motion) [N·m].
        bias_leg: optional C(q, v) v of the leg's joints (3) [N·m].

    Returns:
        f (3, or n×3), the force the ground exerts on the foot, in F_W [N].
    """
    J = np.asarray(J_leg, dtype=float)
    b = -np.asarray(tau_leg, dtype=float) - tau_g_leg
    if bias_leg is not None:
        b = b + bias_leg
    Jt = np.swapaxes(J, -1, -2)
    singular = np.abs(np.linalg.det(J)) <= _SINGULAR_DET
    if not np.any(singular):
        return np.linalg.solve(Jt, b[..., None])[..., 0]
    # Damped least squares where singular (and an identity placeholder in the exact solve).
    A = J @ Jt + _DAMPING_SQ * np.eye(3)
    damped = np.linalg.solve(A, (J @ b[..., None]))[..., 0]
    Jt_safe = np.where(singular[..., None, None], np.eye(3), Jt)
    exact = np.linalg.solve(Jt_safe, b[..., None])[..., 0]
    return np.where(singular[..., None], damped, exact)


def _solve_transposed_3x3(J: list, b: list) -> list | None:
    """f with J^T f = b for a 3×3 J given as nested lists, by cofactors (scalar Python,
    about 10× cheaper than numpy on 3×3); None when |det J| <= 1e-5 m³.

    With the rows r_i of J and c_0 = r_1 × r_2, c_1 = r_2 × r_0, c_2 = r_0 × r_1:
    J^{-1} = [c_0 c_1 c_2] / det J, so f_k = c_k · b / det J.
    """
    (a0, a1, a2), (b0, b1, b2), (d0, d1, d2) = J
    c00, c01, c02 = b1 * d2 - b2 * d1, b2 * d0 - b0 * d2, b0 * d1 - b1 * d0
    det = a0 * c00 + a1 * c01 + a2 * c02
    if abs(det) <= _SINGULAR_DET:
        return None
    c10, c11, c12 = d1 * a2 - d2 * a1, d2 * a0 - d0 * a2, d0 * a1 - d1 * a0
    c20, c21, c22 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    x, y, z = b
    return [
        (c00 * x + c01 * y + c02 * z) / det,
        (c10 * x + c11 * y + c12 * z) / det,
        (c20 * x + c21 * y + c22 * z) / det,
    ]


def _cross(r: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Row-wise r × f for (..., 3) arrays (np.cross costs about 15 µs per call)."""
    r0, r1, r2 = r[..., 0], r[..., 1], r[..., 2]
    f0, f1, f2 = f[..., 0], f[..., 1], f[..., 2]
    return np.stack((r1 * f2 - r2 * f1, r2 * f0 - r0 * f2, r0 * f1 - r1 * f0), axis=-1)


def wrench_about_point(p_WP: np.ndarray, p_WF: np.ndarray, f_W: np.ndarray) -> np.ndarray:
    """Wrench [force; torque about P] (6) of point forces f_W (n×3) applied at p_WF (n×3)."""
    p_WF = np.reshape(p_WF, (-1, 3))
    f_W = np.reshape(f_W, (-1, 3))
    out = np.empty(6)
    out[:3] = f_W.sum(axis=0)
    out[3:] = _cross(p_WF - p_WP, f_W).sum(axis=0)
    return out


def planar_wrench_in_heading_frame(
    force_W: np.ndarray, torque_W: np.ndarray, yaw: float
) -> np.ndarray:
    """(f_x, f_y, tau_z) of a wrench in the gravity-aligned heading frame of yaw ``yaw``.

    ``torque_W`` must already be taken about the point the planar wrench refers to (the origin
    of F_B for w_hat and w_true). Rotating about z_W leaves tau_z unchanged.

    .. math::

        \\begin{bmatrix} f_x \\\\ f_y \\end{bmatrix}_H = R_z(\\psi)^T
        \\begin{bmatrix} f_x \\\\ f_y \\end{bmatrix}_W
    """
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array(
        [c * force_W[0] + s * force_W[1], -s * force_W[0] + c * force_W[1], torque_W[2]]
    )


def ground_normal_from_footholds(footholds: np.ndarray | Sequence[Sequence[float]]) -> np.ndarray:
    """Upward unit normal of the least-squares plane z = a + b x + c y through the footholds
    (n×3, F_W): :math:`n \\propto (-b, -c, 1)`, the plane of
    :func:`guide_diagram.robot.locomotion.ground.fit_ground_plane` (the trot controller's).

    The footholds are the foot-frame origins (sphere centres) of the last stance of each
    foot, so the plane is parallel to the ground the robot stands on. Fewer than three or
    collinear footholds give z_W.
    """
    P = np.asarray(footholds, dtype=float)
    if P.ndim != 2 or P.shape[0] < 3:
        return _Z_W.copy()
    try:
        return fit_ground_plane(P).normal
    except ValueError:  # collinear
        return _Z_W.copy()


def yaw_of_rotation(R_WB: np.ndarray) -> float:
    """Heading angle of F_B: the yaw of its x axis projected on the horizontal plane [rad]."""
    return float(np.arctan2(R_WB[1, 0], R_WB[0, 0]))


def observer_linear_model(gain: float | Sequence[float] = 5.0, period: float = 0.001):
    """Discrete state-space model of the observer from the true to the estimated wrench.

    .. math::

        x_{k+1} = (I - dt K_o) x_k + dt K_o w_k, \\qquad \\hat w_k = x_k

    (6 inputs, 6 states, 6 outputs; exact for the :class:`MomentumObserver` update on a
    plant whose h is modelled exactly). Returned as a Drake ``LinearSystem`` with
    ``time_period = period``, for Bode plots and ``Linearize``-style analysis.
    """
    K = np.diag(np.broadcast_to(np.asarray(gain, dtype=float), (6,)))
    _check_gain(np.diag(K), period)
    A = np.eye(6) - period * K
    B = period * K
    return LinearSystem(A, B, np.eye(6), np.zeros((6, 6)), period)


def _check_gain(gain: np.ndarray, period: float) -> None:
    if not period > 0:
        raise ValueError(f"period must be > 0 (got {period})")
    if np.any(~np.isfinite(gain)) or np.any(gain <= 0):
        raise ValueError(f"gain must be > 0 (got {gain})")
    if np.any(gain * period >= 1.0):
        raise ValueError(
            f"gain * period must be < 1 for a monotone discrete response (got {gain * period})"
        )


# --------------------------------------------------------------------------------------
# LeafSystem.
# --------------------------------------------------------------------------------------


class MomentumObserver(LeafSystem):
    """External wrench from the centroidal momentum, joint torques and stance flags.

    .. pydrake_system::

        name: MomentumObserver
        input_ports:
        - state
        - joint_torques
        - stance
        output_ports:
        - wrench_com
        - wrench

    ::

        @system
        name: MomentumObserver
        input_ports:
        - state          (q, v of the plant, size num_multibody_states)
        - joint_torques  (commanded, saturated; actuator order, size num_actuated_dofs)
        - stance         (4 flags LF RF LH RH, > 0.5 = stance)
        output_ports:
        - wrench_com     ([f_W; tau_G_W], 6: N, N·m about the CoM)
        - wrench         ((f_x, f_y, tau_z) in the heading frame of F_B, 3: N, N·m at O_B)
        @endsystem

    Discrete at ``period`` (1 kHz default, first tick at t = 0), state groups ``wrench_com``
    (6), ``momentum_estimate`` rho (6), ``wrench`` (3), an ``initialized`` flag (1), the
    previous velocity (nv, for the backward difference) and the footholds (3 per leg, for
    the ground normal); the outputs are state. The first
    tick sets rho_0 = mu of the state it reads (not an initialization event: a discrete
    MultibodyPlant with sampled output ports, Drake's default, hands a consumer's update at
    t_k the state x_{k+1}, while an initialization event sees x_0, which would leave a step
    of K_o dt m g in the estimate).
    See the module docstring for the equations and choices.

    Args:
        plant: the finalized MultibodyPlant whose state feeds ``state``; the observer keeps
            its own plant context for kinematics.
        params: ``config.ObserverParams``; K_o = ``params.gain`` · I6 [1/s].
        period: update period [s]; None takes ``params.period`` (1 ms).
        base_body: name of the floating base body (F_B).
        legs: leg prefixes in the order of the ``stance`` flags; joints ``{leg}_{joint}`` for
            ``joint_names``, foot frames ``{leg}_FOOT``. Empty: a free body, h = m g only.
        foot_contact_offset: distance of the contact point from the foot frame origin,
            against the ground normal [m]; default the guide dog's foot-sphere radius
            (``{leg}_FOOT`` is at its centre).
        leg_dynamics: ``"gravity"`` (quasi-static legs: gravity only) or ``"full"`` (also
            the legs' inertial and Coriolis torques M_i v̇ + C_i v, v̇ by the backward
            difference of the velocities between ticks).
        contact_legs: ``"stance"`` (the legs the ``stance`` flags name), ``"all"`` (every
            leg; with ``"full"`` dynamics a leg in the air reconstructs to f ≈ 0, so early
            touch-downs and their impacts are caught) or ``"fused"`` (default: the stance
            legs, plus a swing leg whose reconstructed force pushes on the ground by more
            than ``contact_force_min`` along the normal and whose Jacobian is regular).
        contact_force_min: normal-force threshold of ``"fused"`` [N].
        joint_limit_margin: a leg with a joint closer than this to a position limit is left
            out of h [rad] (the stop's torque is not in the commanded torques, so its
            reconstructed force is wrong; seen at lift-off with the knee at its -0.05 rad
            stop). Joints without limits are never excluded.
        model_instances: instances whose bodies make up the robot (mass, CoM, momentum);
            default the instance of ``base_body``.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        params: ObserverParams | None = None,
        period: float | None = None,
        *,
        base_body: str = "base",
        legs: Sequence[str] = LEGS,
        joint_names: Sequence[str] = LEG_JOINTS,
        foot_contact_offset: float = FOOT_RADIUS,
        leg_dynamics: str = "full",
        contact_legs: str = "fused",
        contact_force_min: float = 10.0,
        joint_limit_margin: float = 0.02,
        model_instances: Sequence[ModelInstanceIndex] | None = None,
    ) -> None:
        super().__init__()
        params = ObserverParams() if params is None else params
        params.validate()
        period = params.period if period is None else period
        gain = np.full(6, float(params.gain))
        _check_gain(gain, period)
        if not plant.is_finalized():
            raise ValueError("plant must be finalized")
        if not np.isfinite(foot_contact_offset) or foot_contact_offset < 0:
            raise ValueError(f"foot_contact_offset must be >= 0 (got {foot_contact_offset})")
        self._gain = gain
        self._period = float(period)
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()
        if leg_dynamics not in ("gravity", "full"):
            raise ValueError(f"leg_dynamics must be 'gravity' or 'full' (got {leg_dynamics!r})")
        if contact_legs not in ("stance", "fused", "all"):
            raise ValueError(
                f"contact_legs must be 'stance', 'fused' or 'all' (got {contact_legs!r})"
            )
        if not contact_force_min >= 0:
            raise ValueError(f"contact_force_min must be >= 0 (got {contact_force_min})")
        self._contact_legs = contact_legs
        self._contact_force_min = float(contact_force_min)
        self._full_dynamics = leg_dynamics == "full"
        self._no_forces = MultibodyForces(plant)  # zero applied forces for the RNEA
        self._zero_vdot = np.zeros(plant.num_velocities())
        self._base = plant.GetBodyByName(base_body)
        if model_instances is None:
            model_instances = [self._base.model_instance()]
        self._instances = list(model_instances)
        self._mass = plant.CalcTotalMass(self._plant_context, self._instances)
        if not self._mass > 0:
            raise ValueError(f"model_instances must hold a positive mass (got {self._mass})")
        self._h_gravity = np.zeros(6)
        self._h_gravity[:3] = self._mass * plant.gravity_field().gravity_vector()
        self._world = plant.world_frame()
        self._offset = float(foot_contact_offset)

        # Index maps: leg joint -> velocity index and -> actuator index.
        B = plant.MakeActuationMatrix()  # nv × nu permutation
        self._legs = tuple(legs)
        self._feet = []
        v_idx = np.zeros((len(self._legs), len(joint_names)), dtype=int)
        u_idx = np.zeros_like(v_idx)
        q_idx = np.zeros_like(v_idx)
        q_lo = np.zeros(v_idx.shape)
        q_hi = np.zeros(v_idx.shape)
        for i, leg in enumerate(self._legs):
            self._feet.append(plant.GetFrameByName(f"{leg}_FOOT"))
            for j, jn in enumerate(joint_names):
                joint = plant.GetJointByName(f"{leg}_{jn}")
                if joint.num_velocities() != 1:
                    raise ValueError(f"joint {leg}_{jn} must have one velocity")
                v_idx[i, j] = joint.velocity_start()
                q_idx[i, j] = joint.position_start()
                q_lo[i, j] = joint.position_lower_limits()[0]
                q_hi[i, j] = joint.position_upper_limits()[0]
                cols = np.flatnonzero(B[v_idx[i, j]])
                if cols.size != 1:
                    raise ValueError(f"joint {leg}_{jn} must have exactly one actuator")
                u_idx[i, j] = cols[0]
        self._v_idx = v_idx
        self._u_idx = u_idx
        self._every_leg = np.arange(len(self._legs))
        # A leg whose joint is within joint_limit_margin of a position limit: the mechanical
        # stop carries load that the commanded torques do not show.
        if not joint_limit_margin >= 0:
            raise ValueError(f"joint_limit_margin must be >= 0 (got {joint_limit_margin})")
        self._q_idx = q_idx
        self._q_lo = (q_lo + joint_limit_margin).tolist()
        self._q_hi = (q_hi - joint_limit_margin).tolist()
        self._nq = plant.num_positions()
        # Column selection of each leg's Jacobian block: a slice when its speeds are adjacent.
        self._v_slice = [
            slice(r[0], r[0] + r.size) if np.all(np.diff(r) == 1) else r for r in v_idx
        ]

        nx = plant.num_multibody_states()
        self._state_port = self.DeclareVectorInputPort("state", nx)
        self._torque_port = self.DeclareVectorInputPort(
            "joint_torques", plant.num_actuated_dofs()
        )
        self._stance_port = self.DeclareVectorInputPort("stance", max(len(self._legs), 1))

        self._w_index = self.DeclareDiscreteState(6)
        self._rho_index = self.DeclareDiscreteState(6)
        self._wrench_index = self.DeclareDiscreteState(3)
        self._init_index = self.DeclareDiscreteState(1)  # 0 until the first tick
        self._v_prev_index = self.DeclareDiscreteState(plant.num_velocities())
        self._foothold_index = self.DeclareDiscreteState(3 * len(self._legs))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("wrench_com", self._w_index)
        self.DeclareStateOutputPort("wrench", self._wrench_index)

    # -- accessors -------------------------------------------------------------------
    @property
    def mass(self) -> float:
        """Total mass of the robot m [kg]."""
        return self._mass

    @property
    def gain(self) -> np.ndarray:
        """Diagonal of K_o (6) [1/s]."""
        return self._gain.copy()

    @property
    def period(self) -> float:
        return self._period

    def get_state_input_port(self):
        return self._state_port

    def get_joint_torques_input_port(self):
        return self._torque_port

    def get_stance_input_port(self):
        return self._stance_port

    # -- model terms (also usable without a system Context) ---------------------------
    def calc_foot_forces(
        self,
        x: np.ndarray,
        u: np.ndarray,
        legs: Sequence[int] | None = None,
        vdot: np.ndarray | None = None,
        ground_normal: np.ndarray = _Z_W,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Reconstructed ground reaction forces f_i (n×3, F_W, N) and contact points p_WC_i
        (n×3, m) of the legs ``legs`` (default all) at state x with actuator torques u
        (``vdot``, the accelerations for the ``"full"`` leg dynamics, default 0; the contact
        point is ``foot_contact_offset`` from the foot frame against ``ground_normal``).

        Sets the observer's own plant context to x.
        """
        plant, ctx = self._plant, self._plant_context
        plant.SetPositionsAndVelocities(ctx, x)
        legs = np.arange(len(self._legs)) if legs is None else np.asarray(legs, dtype=int)
        forces, points, _, _ = self._foot_forces(
            u, legs, vdot, np.asarray(ground_normal, float)
        )
        return np.array(forces).reshape(-1, 3), np.array(points).reshape(-1, 3)

    def _foot_forces(
        self, u: np.ndarray, legs: np.ndarray, vdot: np.ndarray | None, n_W: np.ndarray
    ) -> tuple[list, list, list, list]:
        """Per-leg forces, contact points and foot-frame origins as lists of 3-lists, and
        whether each leg's Jacobian was regular (context already set); ``n_W`` the upward
        unit ground normal."""
        plant, ctx = self._plant, self._plant_context
        rows = self._v_idx[legs].ravel()  # velocity indices of the legs' joints
        tau = -plant.CalcGravityGeneralizedForces(ctx)
        if self._full_dynamics:
            # M v̇ + C v in one recursive Newton-Euler pass (no mass matrix, no bias term).
            tau += plant.CalcInverseDynamics(
                ctx, self._zero_vdot if vdot is None else vdot, self._no_forces
            )
        b_flat = (tau[rows] - np.asarray(u)[self._u_idx[legs].ravel()]).tolist()
        ox, oy, oz = (-self._offset * n_W).tolist()  # contact point from the foot origin, F_W
        forces, points, origins, regular = [], [], [], []
        for n, i in enumerate(legs.tolist()):
            b = b_flat[3 * n : 3 * n + 3]
            foot = self._feet[i]
            # X_WF as [R_WF | p_WF] in one call (a third of the cost of rotation + translation).
            (r00, r01, r02, cx), (r10, r11, r12, cy), (r20, r21, r22, cz) = (
                foot.CalcPoseInWorld(ctx).GetAsMatrix34().tolist()
            )
            # The contact point -offset n_W from the foot origin, in the foot frame: R_WF^T r.
            p_FC = np.array([
                r00 * ox + r10 * oy + r20 * oz,
                r01 * ox + r11 * oy + r21 * oz,
                r02 * ox + r12 * oy + r22 * oz,
            ])
            J = plant.CalcJacobianTranslationalVelocity(
                ctx, JacobianWrtVariable.kV, foot, p_FC, self._world, self._world
            )[:, self._v_slice[i]]
            f = _solve_transposed_3x3(J.tolist(), b)
            regular.append(f is not None)
            if f is None:  # near-singular leg: damped least squares
                f = foot_force_from_torques(J, -np.asarray(b), np.zeros(3)).tolist()
            forces.append(f)
            points.append([cx + ox, cy + oy, cz + oz])
            origins.append([cx, cy, cz])
        return forces, points, origins, regular

    def calc_momentum_and_h(
        self,
        x: np.ndarray,
        u: np.ndarray,
        stance: np.ndarray,
        vdot: np.ndarray | None = None,
        ground_normal: np.ndarray = _Z_W,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Centroidal momentum mu = [m v_G; k_G] (6), h (6) and p_WG (3) at state x.

        ``u`` are the joint torques in actuator order, ``stance`` the flags (ignored with
        ``contact_legs="all"``), ``vdot`` the accelerations of the ``"full"`` leg dynamics
        (default 0), ``ground_normal`` the upward ground normal that places the contact
        points. Uses (and overwrites) the observer's own plant context.
        """
        mu, h, p_WG, _, _ = self._momentum_and_h(
            x, u, stance, vdot, np.asarray(ground_normal, float)
        )
        return mu, h, p_WG

    def _momentum_and_h(self, x, u, stance, vdot, n_W):
        """calc_momentum_and_h plus the legs computed and their foot-frame origins."""
        plant, ctx = self._plant, self._plant_context
        plant.SetPositionsAndVelocities(ctx, x)
        p_WG = plant.CalcCenterOfMassPositionInWorld(ctx, self._instances)
        L = plant.CalcSpatialMomentumInWorldAboutPoint(ctx, self._instances, p_WG)
        mu = np.empty(6)
        mu[:3] = L.translational()
        mu[3:] = L.rotational()
        h = self._h_gravity.copy()
        flags = np.asarray(stance)[: len(self._legs)] > 0.5
        if self._contact_legs == "stance":
            legs = np.flatnonzero(flags)
        else:
            legs = self._every_leg
        if legs.size == 0:
            return mu, h, p_WG, legs, []
        forces, points, origins, regular = self._foot_forces(u, legs, vdot, n_W)
        q = x[: self._nq]
        gx, gy, gz = p_WG.tolist()
        nx, ny, nz = n_W.tolist()
        f_min = self._contact_force_min
        fx = fy = fz = tx = ty = tz = 0.0
        for i, (f0, f1, f2), (cx, cy, cz), ok in zip(
            legs.tolist(), forces, points, regular, strict=True
        ):
            q_leg = q[self._q_idx[i]].tolist()
            lo, hi = self._q_lo[i], self._q_hi[i]
            if any(a < b or a > c for a, b, c in zip(q_leg, lo, hi, strict=True)):
                continue  # at a joint stop: the leg's force is unobservable from torques
            if self._contact_legs == "fused" and not flags[i]:
                # A swing leg counts only when it pushes on the ground (early touch-down);
                # a straight (singular) swing leg or a pull is joint-limit or model error.
                if not ok or f0 * nx + f1 * ny + f2 * nz < f_min:
                    continue
            rx, ry, rz = cx - gx, cy - gy, cz - gz
            fx += f0
            fy += f1
            fz += f2
            tx += ry * f2 - rz * f1
            ty += rz * f0 - rx * f2
            tz += rx * f1 - ry * f0
        h += (fx, fy, fz, tx, ty, tz)
        return mu, h, p_WG, legs, origins

    def _planar_wrench(self, w: np.ndarray, p_WG: np.ndarray) -> np.ndarray:
        """(f_x, f_y, tau_z) in the heading frame, torque about O_B (scalar arithmetic)."""
        X_WB = self._plant.EvalBodyPoseInWorld(self._plant_context, self._base)
        R = X_WB.rotation().matrix()
        yaw = math.atan2(R[1, 0], R[0, 0])
        bx, by, _ = X_WB.translation().tolist()
        gx, gy, _ = p_WG.tolist()
        fx, fy, _, _, _, tz = w.tolist()
        tz += (gx - bx) * fy - (gy - by) * fx  # z of (p_WG - p_WB) × f
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([c * fx + s * fy, -s * fx + c * fy, tz])

    # -- events -----------------------------------------------------------------------
    def _update(self, context: Context, discrete_state: DiscreteValues) -> EventStatus:
        x = self._state_port.Eval(context)
        u = self._torque_port.Eval(context)
        stance = self._stance_port.Eval(context)
        v = x[self._nq :]
        first = context.get_discrete_state(self._init_index).get_value()[0] < 0.5
        vdot = None
        if self._full_dynamics and not first:
            v_prev = context.get_discrete_state(self._v_prev_index).get_value()
            vdot = (v - v_prev) / self._period
        if first:  # the robot starts standing: every foot is a foothold
            self._plant.SetPositionsAndVelocities(self._plant_context, x)
            footholds = [
                f.CalcPoseInWorld(self._plant_context).translation().tolist()
                for f in self._feet
            ]
        else:
            flat = context.get_discrete_state(self._foothold_index).get_value().tolist()
            footholds = [flat[3 * i : 3 * i + 3] for i in range(len(self._feet))]
        n_W = ground_normal_from_footholds(footholds)
        mu, h, p_WG, legs, origins = self._momentum_and_h(x, u, stance, vdot, n_W)
        # Footholds: the foot-frame origins of the legs the schedule has in stance.
        stance_flags = stance.tolist()
        for i, p in zip(legs.tolist(), origins, strict=True):
            if stance_flags[i] > 0.5:
                footholds[i] = p
        discrete_state.set_value(self._foothold_index, np.ravel(footholds))
        if first:
            rho = mu - self._period * h  # rho_0 = mu(0), so w_0 = 0
            discrete_state.set_value(self._init_index, np.ones(1))
        else:
            rho = context.get_discrete_state(self._rho_index).get_value()
        discrete_state.set_value(self._v_prev_index, v)
        w, rho_next = observer_step(rho, mu, h, self._gain, self._period)
        discrete_state.set_value(self._w_index, w)
        discrete_state.set_value(self._rho_index, rho_next)
        discrete_state.set_value(self._wrench_index, self._planar_wrench(w, p_WG))
        return EventStatus.Succeeded()


__all__ = [
    "LEGS",
    "LEG_JOINTS",
    "MomentumObserver",
    "foot_force_from_torques",
    "ground_normal_from_footholds",
    "observer_linear_model",
    "observer_step",
    "planar_wrench_in_heading_frame",
    "wrench_about_point",
    "yaw_of_rotation",
]
