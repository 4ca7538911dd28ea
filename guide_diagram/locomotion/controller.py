r"""Trot controller: stance-leg body-wrench control and swing-leg tracking, at 500 Hz.

Pure core :func:`trot_step` (tested without a Context) and the thin discrete system
:class:`TrotController`.

**Inputs a real robot has.** Joint positions and velocities, the base pose and twist from a
state estimator (here read from the plant state: an *ideal* estimator), the gait schedule
and the velocity command. Contact and terrain are never read: the ground is estimated from
the robot's own footholds (:mod:`.ground`). The handle force is not measured; it is a
disturbance the velocity loop rejects.

**Stance legs** (body-wrench PD plus gravity compensation). In F_W, with the commanded
twist :math:`u = (v_x, v_y, \omega_z)` in the heading frame (yaw of F_B only; this is how the
admittance's planar command is meant), :math:`v_d = R_z(\psi) (v_x, v_y)`:

.. math::

    F = m \begin{bmatrix}
        k_v (v_d - v_{xy}) + k_i R_z(\psi) \textstyle\int (u_{xy} - v_H)\,dt
            + \omega_z e_z \times v_d \\
        k_{p,z} (z_d - z) + k_{d,z} (\dot z_d - \dot z) + g
    \end{bmatrix},
    \qquad
    \tau = I_W \left( K_{p,R}\, e_R + K_{d,R} (\omega_d - \omega) \right),

with the height target :math:`z_d` = estimated ground under the base + ``base_height``,
:math:`\dot z_d = \nabla h \cdot v_d`, the orientation target
:math:`R_d = R_z(\psi_d) R_y(\theta_d) R_x(\phi_d)` whose yaw :math:`\psi_d` integrates
:math:`\omega_z` (held within ``yaw_error_max`` of the yaw) and whose pitch and roll follow
the estimated ground by the fraction ``pitch_follow``, and
:math:`e_R = \tfrac12 (R_d R^T - R R_d^T)^\vee`. The wrench is distributed over the stance
feet inside friction pyramids (:mod:`.force_distribution`) and mapped to the joints by

.. math::

    \tau_{leg} = -J_{C}^T f - \tau_{g},

(:math:`J_C` the leg's block of the foot-point Jacobian, :math:`\tau_g` the gravity
generalised forces of the leg joints, so the leg's own weight is compensated as well).

**Swing legs.** Raibert foothold and a smooth swing trajectory (:mod:`.swing`) tracked by a
Cartesian PD, :math:`\tau_{leg} = J_C^T (K_p (p_d - p) + K_d (v_d - v)) - \tau_g`.

**Slopes.** The feet find the ground through the leg state alone: the plane through the
last stance contact points sets the height target, the swing targets (a little below the
estimated ground, so that a late touchdown still presses in; a foot scheduled to stance
before it touches is pushed down by its stance force) and the friction pyramids' normal.
The body follows half of the estimated inclination (``pitch_follow = 0.5``): a level torso
would leave the hind legs near full extension on 8.5 deg, a fully pitched one shifts the CoM
towards the downhill feet; half keeps both margins.

**Rate.** 500 Hz (``period = 0.002``), the torques held between ticks. The controller costs
about as much CPU as the SAP plant at 1 ms; ``period = 0.004`` (250 Hz) walks the same
scenarios within the same targets at nearly twice the speed (see the issue-3 report).

**Near-zero command.** The gait never stops: with u = 0 the robot trots in place (the
footholds are under the hips). This keeps one behaviour for every command, so the
admittance sees the same closed-loop dynamics when the user stops and restarts, at the
cost of a small periodic sway in the estimated wrench.

The torques leave unsaturated; :class:`~guide_diagram.locomotion.locomotion_controller.
LocomotionController` saturates them at the effort limits (80 N m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from guide_diagram.locomotion.force_distribution import distribute_wrench
from guide_diagram.locomotion.gait import GaitParams, gait_phase, leg_phases
from guide_diagram.locomotion.ground import fit_ground_plane
from guide_diagram.locomotion.kinematics import KinematicState, RobotKinematics
from guide_diagram.locomotion.swing import raibert_foothold, swing_trajectory
from guide_diagram.robot import (
    BASE_BODY,
    JOINT_NAMES,
    KNEE_OUTBOARD,
    NOMINAL_BASE_HEIGHT,
    NOMINAL_JOINT_POSITIONS,
    P_B_HFE,
)

GRAVITY = 9.81


@dataclass
class TrotParams:
    """Gains and settings of the trot controller (SI units; PD gains are per unit mass or
    inertia, i.e. in 1/s^2 and 1/s).

    Attributes:
        gait: trot timing (its ``dt`` is set to ``period``).
        period: controller tick (s).
        base_height: base height above the estimated ground (m).
        kp_height, kd_height: vertical PD (1/s^2, 1/s).
        kv_xy: horizontal velocity gain (1/s).
        ki_xy: gain of the integral of the horizontal velocity error (1/s^2).
        v_int_max: bound of that integral (m).
        kp_roll_pitch, kd_roll_pitch: attitude PD (1/s^2, 1/s).
        kp_yaw, kd_yaw: yaw PD (1/s^2, 1/s).
        yaw_error_max: bound of the yaw-target lead over the yaw (rad).
        pitch_follow: fraction of the estimated ground inclination the body follows (0 keeps
            the torso level, 1 parallel to the ground).
        mu: friction-pyramid coefficient of the force distribution (the ground has 0.8; the
            pyramid with 0.5 lies inside the cone of 0.8).
        f_min: least normal force of a stance foot (N).
        wrench_weights: weights of the (force, moment) rows in the distribution.
        swing_height: apex of the swing bump (m).
        swing_kp, swing_kd: Cartesian swing PD (N/m, N s/m).
        touchdown_depth: the swing target lies this far below the estimated ground (m).
        raibert_kv: velocity feedback gain of the foothold (s).
        force_lean: gain of the foothold offset -h F_xy / F_z against a sustained
            horizontal body force (0 disables it; see :mod:`.swing`).
        max_step: largest foothold offset from the hip (m).
        stance_width: lateral distance of the nominal footholds from the body axis (m).
    """

    gait: GaitParams = field(default_factory=GaitParams)
    period: float = 0.002
    base_height: float = NOMINAL_BASE_HEIGHT
    kp_height: float = 300.0
    kd_height: float = 35.0
    kv_xy: float = 8.0
    ki_xy: float = 2.0
    v_int_max: float = 0.6
    kp_roll_pitch: float = 300.0
    kd_roll_pitch: float = 35.0
    kp_yaw: float = 40.0
    kd_yaw: float = 12.0
    yaw_error_max: float = 0.3
    pitch_follow: float = 0.5
    mu: float = 0.5
    f_min: float = 5.0
    wrench_weights: tuple[float, ...] = (1.0, 1.0, 1.0, 10.0, 10.0, 10.0)
    line_weight: float = 1.0
    tilt_budget: float = 0.0
    tip_fraction: float = 0.0
    accel_max: float = 3.0
    ff_tip: float = 1.0
    lean_kv: float = 0.0
    lean_ff: float = 0.0
    lip_neutral: bool = True
    swing_height: float = 0.08
    swing_kp: float = 700.0
    swing_kd: float = 20.0
    touchdown_depth: float = 0.01
    raibert_kv: float = 0.17
    force_lean: float = 1.0
    max_step: float = 0.2
    stance_width: float = abs(P_B_HFE[0, 1]) + KNEE_OUTBOARD

    def validate(self) -> TrotParams:
        if not (math.isfinite(self.period) and self.period > 0):
            raise ValueError(f"period must be > 0, got {self.period}")
        self.gait.validate()
        for name in (
            "base_height",
            "kp_height",
            "kd_height",
            "kv_xy",
            "kp_roll_pitch",
            "kd_roll_pitch",
            "kp_yaw",
            "kd_yaw",
            "mu",
            "swing_kp",
            "swing_kd",
            "max_step",
            "stance_width",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be > 0, got {value}")
        for name in (
            "ki_xy",
            "v_int_max",
            "yaw_error_max",
            "f_min",
            "swing_height",
            "force_lean",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0, got {value}")
        if not 0.0 <= self.pitch_follow <= 1.0:
            raise ValueError(f"pitch_follow must be in [0, 1], got {self.pitch_follow}")
        if len(self.wrench_weights) != 6 or min(self.wrench_weights) <= 0:
            raise ValueError(f"wrench_weights must be 6 numbers > 0, got {self.wrench_weights}")
        return self


@dataclass
class BodyModel:
    """Rigid-body numbers of the whole robot the controller uses.

    Attributes:
        mass: total mass (kg).
        I_B: 3 x 3 rotational inertia about the CoM in F_B at the nominal pose (kg m^2).
        r_hip_B: 4 x 2 nominal foothold (x, y) of each leg in F_B (m).
    """

    mass: float
    I_B: np.ndarray
    r_hip_B: np.ndarray

    @staticmethod
    def from_plant(
        plant: MultibodyPlant, model: ModelInstanceIndex, stance_width: float
    ) -> BodyModel:
        context = plant.CreateDefaultContext()
        for name, q in zip(JOINT_NAMES, NOMINAL_JOINT_POSITIONS, strict=True):
            plant.GetJointByName(name, model).set_angle(context, q)
        bodies = plant.GetBodyIndices(model)
        mass = plant.CalcTotalMass(context, [model])
        p_WCcm = plant.CalcCenterOfMassPositionInWorld(context, [model])
        I_W = (
            plant.CalcSpatialInertia(context, plant.world_frame(), bodies)
            .Shift(p_WCcm)
            .CalcRotationalInertia()
            .CopyToFullMatrix3()
        )
        R_WB = plant.GetBodyByName(BASE_BODY, model).EvalPoseInWorld(context).rotation().matrix()
        r_hip = np.column_stack([P_B_HFE[:, 0], np.sign(P_B_HFE[:, 1]) * stance_width])
        return BodyModel(float(mass), R_WB.T @ I_W @ R_WB, r_hip)


@dataclass
class TrotMemory:
    """The controller's discrete state besides the torques (F_W, m, rad).

    Attributes:
        footholds: 4 x 3 last contact point of each foot while in stance.
        liftoff: 4 x 3 lift-off point of each foot's current (or last) swing.
        was_stance: 4 stance flags of the previous tick.
        yaw_des: yaw target (rad).
        v_int: integral of the horizontal velocity error in the heading frame (m).
    """

    footholds: np.ndarray
    liftoff: np.ndarray
    was_stance: np.ndarray
    yaw_des: float
    v_int: np.ndarray
    v_ref: np.ndarray = field(default_factory=lambda: np.zeros(2))

    SIZE = 33

    def to_vector(self) -> np.ndarray:
        return np.concatenate(
            [
                self.footholds.ravel(),
                self.liftoff.ravel(),
                self.was_stance.astype(float),
                [self.yaw_des],
                self.v_int,
                self.v_ref,
            ]
        )

    @staticmethod
    def from_vector(x: np.ndarray) -> TrotMemory:
        x = np.array(x)  # one copy; the fields are views of it
        return TrotMemory(
            footholds=x[0:12].reshape(4, 3),
            liftoff=x[12:24].reshape(4, 3),
            was_stance=x[24:28] > 0.5,
            yaw_des=float(x[28]),
            v_int=x[29:31],
            v_ref=x[31:33],
        )

    @staticmethod
    def initial(ks: KinematicState, stance: np.ndarray) -> TrotMemory:
        return TrotMemory(
            footholds=ks.p_WC.copy(),
            liftoff=ks.p_WC.copy(),
            was_stance=np.asarray(stance, bool).copy(),
            yaw_des=ks.yaw,
            v_int=np.zeros(2),
            v_ref=np.array(
                [
                    math.cos(ks.yaw) * ks.v_WB[0] + math.sin(ks.yaw) * ks.v_WB[1],
                    -math.sin(ks.yaw) * ks.v_WB[0] + math.cos(ks.yaw) * ks.v_WB[1],
                ]
            ),
        )


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _rot_zyx(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """R_z(yaw) R_y(pitch) R_x(roll)."""
    cz, sz = math.cos(yaw), math.sin(yaw)
    cy, sy = math.cos(pitch), math.sin(pitch)
    cx, sx = math.cos(roll), math.sin(roll)
    return np.array(
        [
            [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
            [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
            [-sy, cy * sx, cy * cx],
        ]
    )


def trot_step(
    ks: KinematicState,
    command: np.ndarray,
    stance: np.ndarray,
    progress: np.ndarray,
    memory: TrotMemory,
    params: TrotParams,
    body: BodyModel,
) -> tuple[np.ndarray, TrotMemory, np.ndarray]:
    """One controller tick.

    Args:
        ks: measured kinematic state.
        command: (v_x, v_y, w_z), heading frame (m/s, rad/s).
        stance: 4 stance flags of the schedule.
        progress: 4 stance or swing progress values in [0, 1).
        memory: the previous tick's memory.
        params: gains.
        body: mass, inertia and nominal footholds.

    Returns:
        (12 joint torques in N m, order JOINT_NAMES, unsaturated; the new memory; the 4 x 3
        ground reaction forces requested from the stance feet, F_W, N).
    """
    dt = params.period
    stance = np.asarray(stance, bool)
    gait = params.gait
    # --- footholds and lift-off points from the leg state and the schedule
    footholds = memory.footholds.copy()
    liftoff = memory.liftoff.copy()
    footholds[stance] = ks.p_WC[stance]
    lifted = memory.was_stance & ~stance
    liftoff[lifted] = ks.p_WC[lifted]
    plane = fit_ground_plane(footholds)
    # --- command in F_W (plain floats: these are 2-vectors)
    vx, vy, wz = (float(c) for c in command)
    afx = afy = 0.0
    if params.accel_max > 0.0:
        # rate-limited reference: |dv_ref/dt| <= accel_max, fed forward as an acceleration
        rx, ry = float(memory.v_ref[0]), float(memory.v_ref[1])
        ex, ey = vx - rx, vy - ry
        n_e = math.hypot(ex, ey)
        step = params.accel_max * dt
        if n_e > step:
            ex, ey = ex * step / n_e, ey * step / n_e
        vx, vy = rx + ex, ry + ey
        afx, afy = ex / dt, ey / dt
    yaw = ks.yaw
    c, s = math.cos(yaw), math.sin(yaw)
    x_B, y_B, z_B = ks.p_WB.tolist()
    vbx, vby, vbz = ks.v_WB.tolist()
    vdx, vdy = c * vx - s * vy, s * vx + c * vy
    v_des = np.array([vdx, vdy])
    # integral of the velocity error in the heading frame, bounded
    i0 = float(memory.v_int[0]) + (vx - (c * vbx + s * vby)) * dt
    i1 = float(memory.v_int[1]) + (vy - (-s * vbx + c * vby)) * dt
    n_int = math.hypot(i0, i1)
    if n_int > params.v_int_max:
        i0, i1 = i0 * params.v_int_max / n_int, i1 * params.v_int_max / n_int
    yaw_err = _wrap(memory.yaw_des + wz * dt - yaw)
    yaw_err = min(max(yaw_err, -params.yaw_error_max), params.yaw_error_max)
    yaw_des = yaw + yaw_err
    # --- targets from the estimated ground
    gx, gy = plane.b, plane.c
    pitch_d = -params.pitch_follow * math.atan(c * gx + s * gy)
    roll_d = params.pitch_follow * math.atan(-s * gx + c * gy)
    R_d = _rot_zyx(yaw_des, pitch_d, roll_d)
    z_d = plane.height(x_B, y_B) + params.base_height
    zdot_d = gx * vdx + gy * vdy
    # --- desired body wrench about the CoM (F_W)
    ki, kv = params.ki_xy, params.kv_xy
    awx, awy = c * afx - s * afy, s * afx + c * afy
    ax = kv * (vdx - vbx) + ki * (c * i0 - s * i1) - wz * vdy + awx
    ay = kv * (vdy - vby) + ki * (s * i0 + c * i1) + wz * vdx + awy
    az = params.kp_height * (z_d - z_B) + params.kd_height * (zdot_d - vbz)
    m = body.mass
    force = np.array([m * ax, m * ay, m * (az + GRAVITY)])
    R = ks.R_WB
    E = R_d @ R.T
    e_R = 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    w_err = np.array([0.0, 0.0, wz]) - ks.w_WB
    kp = np.array([params.kp_roll_pitch, params.kp_roll_pitch, params.kp_yaw])
    kd = np.array([params.kd_roll_pitch, params.kd_roll_pitch, params.kd_yaw])
    moment = R @ (body.I_B @ (R.T @ (kp * e_R + kd * w_err)))
    v_xy = ks.v_WB[:2]
    v_int = np.array([i0, i1])
    lw = params.line_weight
    if params.tilt_budget > 0.0:
        lw += (1.0 - lw) * min(1.0, math.hypot(e_R[0], e_R[1]) / params.tilt_budget)
    legs = np.flatnonzero(stance)
    if params.tip_fraction > 0.0 and legs.size == 2:
        r1 = ks.p_WC[legs[0]] - ks.p_WCcm
        d = ks.p_WC[legs[1]] - ks.p_WC[legs[0]]
        d = d / math.sqrt(float(d @ d))
        fvx = m * (kv * (vdx - vbx) - wz * vdy)
        fvy = m * (kv * (vdy - vby) + wz * vdx)
        # moment of the velocity-loop force about the support line: r1 x (fvx, fvy, 0)
        tip = d[0] * (-r1[2] * fvy) + d[1] * (r1[2] * fvx) + d[2] * (r1[0] * fvy - r1[1] * fvx)
        moment = moment + (params.tip_fraction * tip) * d
    if params.ff_tip > 0.0 and legs.size == 2 and (afx or afy):
        r1 = ks.p_WC[legs[0]] - ks.p_WCcm
        d = ks.p_WC[legs[1]] - ks.p_WC[legs[0]]
        d = d / math.sqrt(float(d @ d))
        fvx, fvy = m * awx, m * awy
        tip = d[0] * (-r1[2] * fvy) + d[1] * (r1[2] * fvx) + d[2] * (r1[0] * fvy - r1[1] * fvx)
        moment = moment + (params.ff_tip * tip) * d
    # --- stance forces
    f = distribute_wrench(
        ks.p_WC - ks.p_WCcm,
        stance,
        np.concatenate([force, moment]),
        normal=plane.normal,
        mu=params.mu,
        weights=np.asarray(params.wrench_weights, float),
        f_min=params.f_min,
        line_weight=lw,
    )
    # --- joint torques: tau = -J_C^T F - tau_g, F the force a leg pushes the ground back with
    F_leg = f.copy()
    swing = np.flatnonzero(~stance)
    if swing.size:
        T_sw = gait.swing_duration
        # lean against the horizontal body force: centre of pressure behind the CoM by
        # h F_xy / F_z
        h_com = ks.p_WCcm[2] - plane.height(ks.p_WCcm[0], ks.p_WCcm[1])
        t_neutral = gait.stance_duration
        if params.lip_neutral:
            omega = math.sqrt(GRAVITY / max(h_com, 0.1))
            t_neutral = 2.0 * math.tanh(0.5 * omega * t_neutral) / omega
        f_lean = force[:2] - (1.0 - params.lean_kv) * m * kv * np.array([vdx - vbx, vdy - vby])
        f_lean -= (1.0 - params.lean_ff) * m * np.array([awx, awy])
        lean = -params.force_lean * h_com / max(force[2], 0.2 * m * GRAVITY) * f_lean
        p_f = raibert_foothold(
            ks.p_WB,
            yaw,
            body.r_hip_B[swing],
            v_xy,
            v_des,
            wz,
            (1.0 - progress[swing]) * T_sw,
            t_neutral,
            params.raibert_kv,
            params.max_step,
            lean,
        )
        z_f = plane.height(p_f[:, 0], p_f[:, 1]) - params.touchdown_depth
        p_d, v_d = swing_trajectory(
            liftoff[swing],
            np.column_stack([p_f, z_f]),
            progress[swing],
            T_sw,
            params.swing_height,
        )
        F_leg[swing] = -(
            params.swing_kp * (p_d - ks.p_WC[swing]) + params.swing_kd * (v_d - ks.v_WC[swing])
        )
    tau = -np.einsum("kij,ki->kj", ks.J_C, F_leg).ravel() - ks.tau_g
    new_memory = TrotMemory(footholds, liftoff, stance.copy(), yaw_des, v_int, np.array([vx, vy]))
    return tau, new_memory, f


class TrotController(LeafSystem):
    """Discrete trot controller (stance body-wrench control + swing tracking).

    @system
    name: TrotController
    input_ports:
    - state (plant state q, v)
    - velocity_command (3: v_x, v_y m/s, w_z rad/s; heading frame of F_B)
    output_ports:
    - joint_torques (12 N m, order JOINT_NAMES, unsaturated; held between ticks)
    @endsystem

    State: the torques (12, output) and :class:`TrotMemory` (31), updated every
    ``params.period`` by a periodic discrete update (and once at initialization).

    The gait schedule is the clock of :mod:`.gait`, evaluated at the update time with the
    same pure functions as :class:`~.gait.TrotGaitScheduler` (whose ``stance`` and ``phase``
    outputs are therefore exactly the schedule these torques were computed with); reading
    it through ports would cost a Python output evaluation per tick for nothing.
    """

    def __init__(
        self,
        plant: MultibodyPlant,
        model: ModelInstanceIndex,
        params: TrotParams | None = None,
    ) -> None:
        super().__init__()
        self._params = (params or TrotParams()).validate()
        self._kin = RobotKinematics(plant, model)
        self._body = BodyModel.from_plant(plant, model, self._params.stance_width)
        nx = plant.num_multibody_states()
        self._state_port = self.DeclareVectorInputPort("state", nx)
        self._command_port = self.DeclareVectorInputPort("velocity_command", 3)
        self._tau_index = self.DeclareDiscreteState(12)
        self._memory_index = self.DeclareDiscreteState(TrotMemory.SIZE)
        self._torque_port = self.DeclareStateOutputPort("joint_torques", self._tau_index)
        self.DeclarePeriodicDiscreteUpdateEvent(self._params.period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)

    @property
    def params(self) -> TrotParams:
        return self._params

    @property
    def body(self) -> BodyModel:
        return self._body

    def _schedule(self, context: Context) -> tuple[np.ndarray, np.ndarray]:
        gait = self._params.gait
        return leg_phases(gait_phase(context.get_time(), gait), gait)

    def _step(
        self, context: Context, ks: KinematicState, memory: TrotMemory, out: DiscreteValues
    ) -> None:
        stance, progress = self._schedule(context)
        tau, new_memory, _ = trot_step(
            ks,
            self._command_port.Eval(context),
            stance,
            progress,
            memory,
            self._params,
            self._body,
        )
        out.get_mutable_vector(self._tau_index).SetFromVector(tau)
        out.get_mutable_vector(self._memory_index).SetFromVector(new_memory.to_vector())

    def _initialize(self, context: Context, out: DiscreteValues) -> None:
        ks = self._kin.compute(self._state_port.Eval(context))
        stance, _ = self._schedule(context)
        self._step(context, ks, TrotMemory.initial(ks, stance), out)

    def _update(self, context: Context, out: DiscreteValues) -> None:
        memory = TrotMemory.from_vector(context.get_discrete_state(self._memory_index).value())
        self._step(context, self._kin.compute(self._state_port.Eval(context)), memory, out)
