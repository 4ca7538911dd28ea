"""Maths and structure of the locomotion blocks (gait, footholds, swing, forces, kinematics)."""

import math

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from guide_diagram.robot import model as robot
from guide_diagram.robot.locomotion.force_distribution import (
    distribute_wrench,
    pyramid_edges,
    tangent_basis,
    wrench_matrix,
)
from guide_diagram.robot.locomotion.gait import (
    GaitParams,
    TrotGaitScheduler,
    gait_phase,
    leg_phases,
    sample_time,
)
from guide_diagram.robot.locomotion.ground import fit_ground_plane
from guide_diagram.robot.locomotion.kinematics import RobotKinematics, rotation_from_quaternion
from guide_diagram.robot.locomotion.locomotion_controller import LocomotionController
from guide_diagram.robot.locomotion.swing import (
    lip_deadbeat_gain,
    lip_neutral_time,
    raibert_foothold,
    swing_target,
    swing_trajectory,
)
from guide_diagram.robot.locomotion.trot_controller import (
    GRAVITY,
    BodyModel,
    TrotMemory,
    TrotParams,
    trot_step,
)
from guide_diagram.robot.locomotion.trot_step import rate_limited_reference

# ----------------------------------------------------------------------------- gait


def test_trot_pairs_alternate():
    params = GaitParams(period=0.5, duty=0.5, dt=0.0)
    stance, progress = leg_phases(0.0, params)
    np.testing.assert_array_equal(stance, [True, False, False, True])  # LF, RH
    np.testing.assert_allclose(progress, [0.0, 0.0, 0.0, 0.0])
    stance, progress = leg_phases(0.3, params)
    np.testing.assert_array_equal(stance, [True, False, False, True])
    np.testing.assert_allclose(progress, [0.6, 0.6, 0.6, 0.6])
    stance, progress = leg_phases(0.75, params)
    np.testing.assert_array_equal(stance, [False, True, True, False])
    np.testing.assert_allclose(progress, [0.5, 0.5, 0.5, 0.5])


def test_duty_factor_is_the_stance_fraction():
    params = GaitParams(period=0.6, duty=0.6, dt=0.0)
    phases = np.linspace(0.0, 1.0, 6000, endpoint=False)
    flags = np.array([leg_phases(p, params)[0] for p in phases])
    np.testing.assert_allclose(flags.mean(axis=0), 0.6, atol=1e-3)
    # diagonal legs move together, the two pairs half a cycle apart
    np.testing.assert_array_equal(flags[:, 0], flags[:, 3])
    np.testing.assert_array_equal(flags[:, 1], flags[:, 2])
    assert not np.any(~flags[:, 0] & ~flags[:, 1])  # with duty > 0.5 never all in the air


def test_phase_is_sampled_at_the_controller_tick():
    params = GaitParams(period=0.5, dt=0.002)
    assert sample_time(0.0039, 0.002) == pytest.approx(0.002)
    assert sample_time(0.004, 0.002) == pytest.approx(0.004)
    assert gait_phase(0.1239, params) == pytest.approx(0.122 / 0.5)
    assert gait_phase(0.5 + 0.0011, params) == pytest.approx(0.0, abs=1e-9)
    assert gait_phase(0.5 + 0.0021, params) == pytest.approx(0.004, abs=1e-9)


def test_gait_params_validate():
    with pytest.raises(ValueError, match="duty"):
        GaitParams(duty=1.0).validate()
    with pytest.raises(ValueError, match="period"):
        GaitParams(period=0.0).validate()


def test_scheduler_ports():
    gait = TrotGaitScheduler(GaitParams(period=0.5, duty=0.5, dt=0.002))
    assert gait.num_input_ports() == 0
    context = gait.CreateDefaultContext()
    context.SetTime(0.3)
    np.testing.assert_array_equal(gait.GetOutputPort("stance").Eval(context), [0, 1, 1, 0])
    assert gait.GetOutputPort("phase").Eval(context)[0] == pytest.approx(0.6)


# ----------------------------------------------------------------------------- footholds


def test_raibert_foothold_closed_form():
    p = raibert_foothold(
        p_WB=np.array([1.0, 2.0, 0.5]),
        yaw=math.pi / 2,
        r_hip_B=np.array([0.36, 0.288]),
        v_W=np.array([0.0, 0.5]),
        v_des_W=np.array([0.0, 0.4]),
        yaw_rate_des=0.0,
        t_remaining=0.1,
        stance_duration=0.25,
        k_v=0.1,
    )
    # hip at touchdown: (1, 2) + 0.1 (0, 0.4) + Rz(90 deg) (0.36, 0.288) = (0.712, 2.4);
    # step: 0.125 (0, 0.5) + 0.1 (0, 0.1) = (0, 0.0725)
    np.testing.assert_allclose(p, [0.712, 2.4725], atol=1e-12)


def test_raibert_foothold_turning_and_step_limit():
    # a yaw rate rotates the hip offset by w t_rem
    p = raibert_foothold(
        np.zeros(3), 0.0, np.array([1.0, 0.0]), np.zeros(2), np.zeros(2), 0.5, 0.2, 0.25, 0.1
    )
    np.testing.assert_allclose(p, [math.cos(0.1), math.sin(0.1)], atol=1e-12)
    p = raibert_foothold(
        np.zeros(3), 0.0, np.zeros(2), np.array([4.0, 0.0]), np.zeros(2), 0.0, 0.0, 0.25, 0.1,
        max_step=0.2,
    )
    np.testing.assert_allclose(p, [0.2, 0.0], atol=1e-12)


def test_swing_trajectory_ends_apex_and_velocity():
    p0, pf = np.array([0.0, 0.1, 0.0]), np.array([0.2, 0.1, 0.05])
    p, v = swing_trajectory(p0, pf, 0.0, 0.25, 0.08)
    np.testing.assert_allclose(p, p0)
    np.testing.assert_allclose(v, 0.0)
    p, v = swing_trajectory(p0, pf, 1.0, 0.25, 0.08)
    np.testing.assert_allclose(p, pf)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    p, _ = swing_trajectory(p0, pf, 0.5, 0.25, 0.08)
    np.testing.assert_allclose(p, 0.5 * (p0 + pf) + [0, 0, 0.08])
    # the velocity is the time derivative of the position
    T, s, h = 0.25, 0.3, 1e-6
    _, v = swing_trajectory(p0, pf, s, T, 0.08)
    pa, _ = swing_trajectory(p0, pf, s - h, T, 0.08)
    pb, _ = swing_trajectory(p0, pf, s + h, T, 0.08)
    np.testing.assert_allclose(v, (pb - pa) / (2 * h * T), rtol=1e-6)


# ----------------------------------------------------------------------------- ground


def _lip_end_state(x0: float, v0: float, omega: float, T: float) -> tuple[float, float]:
    """Closed form of the inverted pendulum x'' = omega^2 x after T."""
    ch, sh = math.cosh(omega * T), math.sinh(omega * T)
    return x0 * ch + v0 / omega * sh, x0 * omega * sh + v0 * ch


def test_lip_neutral_time_gives_a_symmetric_stance():
    h, T = 0.5, 0.25
    omega = math.sqrt(9.81 / h)
    v0 = 0.4
    x0 = -0.5 * lip_neutral_time(T, h) * v0  # CoM behind the foothold by T_n v / 2
    x1, v1 = _lip_end_state(x0, v0, omega, T)
    assert x1 == pytest.approx(-x0, rel=1e-12)
    assert v1 == pytest.approx(v0, rel=1e-12)
    # Raibert's T_st in the limit of a short stance (or a tall pendulum)
    assert lip_neutral_time(1e-3, h) == pytest.approx(1e-3, rel=1e-5)
    assert lip_neutral_time(T, h) < T


@pytest.mark.parametrize("v0, v_d", [(0.3, 0.5), (0.5, 0.0), (-0.2, 0.1)])
def test_lip_deadbeat_gain_reaches_the_target_in_one_stance(v0, v_d):
    h, T = 0.55, 0.25
    omega = math.sqrt(9.81 / h)
    k = lip_deadbeat_gain(T, h)
    x0 = -(0.5 * lip_neutral_time(T, h) * v0 + k * (v0 - v_d))
    _, v1 = _lip_end_state(x0, v0, omega, T)
    assert v1 == pytest.approx(v_d, abs=1e-12)
    assert k == pytest.approx(1.0 / (omega * math.sinh(omega * T)))


def test_swing_target_equals_the_vectorised_trajectory():
    rng = np.random.default_rng(3)
    for _ in range(10):
        p0, pf = rng.normal(size=3), rng.normal(size=3)
        s = float(rng.uniform(-0.1, 1.1))
        p, v = swing_trajectory(p0, pf, s, 0.25, 0.08)
        np.testing.assert_allclose(
            swing_target(tuple(p0), tuple(pf), s, 0.25, 0.08), np.concatenate([p, v]), atol=1e-14
        )


def test_rate_limited_reference_ramps_then_holds():
    dt, a_max = 0.0025, 3.0
    v = (0.3, 0.0)
    ramp = []
    for _ in range(40):
        *v_new, ax, ay = rate_limited_reference(v, (0.5, 0.2), a_max, dt)
        ramp.append((ax, ay))
        v = tuple(v_new)
    # the acceleration has norm a_max along the error until the reference arrives
    assert math.hypot(*ramp[0]) == pytest.approx(a_max)
    assert ramp[0][1] / ramp[0][0] == pytest.approx(1.0)
    n_ramp = math.ceil(math.hypot(0.2, 0.2) / (a_max * dt))
    assert v == pytest.approx((0.5, 0.2), abs=1e-12)
    assert ramp[n_ramp + 1] == (0.0, 0.0)
    # the accelerations sum to the velocity change
    assert sum(a[0] for a in ramp) * dt == pytest.approx(0.2)
    # accel_max = 0: the reference is the command, no feedforward
    assert rate_limited_reference((0.0, 0.0), (0.5, -0.1), 0.0, dt) == (0.5, -0.1, 0.0, 0.0)


def test_ground_plane_recovers_a_slope():
    rng = np.random.default_rng(1)
    xy = rng.uniform(-1, 1, (4, 2)) + [10.0, 3.0]
    z = 0.3 + 0.15 * xy[:, 0] - 0.05 * xy[:, 1]
    plane = fit_ground_plane(np.column_stack([xy, z]))
    assert plane.height(12.0, 1.0) == pytest.approx(0.3 + 1.8 - 0.05)
    np.testing.assert_allclose(plane.gradient, [0.15, -0.05])
    n = plane.normal
    assert np.linalg.norm(n) == pytest.approx(1.0) and n[2] > 0
    np.testing.assert_allclose(np.cross(n, [-0.15, 0.05, 1.0]), 0.0, atol=1e-12)
    with pytest.raises(ValueError, match="collinear"):
        fit_ground_plane(np.array([[0, 0, 0], [1, 1, 0], [2, 2, 0], [3, 3, 1.0]]))


# ----------------------------------------------------------------------------- forces


def _in_pyramid(f, normal, mu, f_min, tol=1e-6):
    t1, t2 = tangent_basis(normal)
    fn = f @ normal
    return fn >= f_min - tol and abs(f @ t1) <= mu * fn + tol and abs(f @ t2) <= mu * fn + tol


def test_tangent_basis_is_orthonormal():
    for n in ([0, 0, 1.0], [0.3, -0.2, 1.0], [1.0, 0, 0]):
        n = np.array(n) / np.linalg.norm(n)
        t1, t2 = tangent_basis(n)
        B = np.column_stack([t1, t2, n])
        np.testing.assert_allclose(B.T @ B, np.eye(3), atol=1e-12)
        assert np.linalg.det(B) == pytest.approx(1.0)


@pytest.mark.parametrize("seed", range(20))
def test_force_distribution_meets_reachable_wrench(seed):
    rng = np.random.default_rng(seed)
    mu, f_min = 0.5, 5.0
    normal = np.array([rng.uniform(-0.15, 0.15), rng.uniform(-0.15, 0.15), 1.0])
    normal /= np.linalg.norm(normal)
    r = np.array([[0.36, 0.29, -0.55], [0.36, -0.29, -0.55], [-0.36, 0.29, -0.55],
                  [-0.36, -0.29, -0.55]]) + rng.uniform(-0.1, 0.1, (4, 3))
    stance = np.ones(4, bool)
    if seed % 2:
        stance[rng.integers(4)] = False  # three feet
    # a reachable wrench: forces strictly inside the pyramids
    E = pyramid_edges(normal, mu)
    f_true = np.zeros((4, 3))
    for i in np.flatnonzero(stance):
        f_true[i] = E @ (f_min / 4 + rng.uniform(5.0, 60.0, 4))
    w = wrench_matrix(r) @ f_true.ravel()
    f = distribute_wrench(r, stance, w, normal=normal, mu=mu, f_min=f_min)
    np.testing.assert_allclose(wrench_matrix(r) @ f.ravel(), w, atol=0.05)
    for i in range(4):
        if stance[i]:
            assert _in_pyramid(f[i], normal, mu, f_min)
        else:
            np.testing.assert_array_equal(f[i], 0.0)


@pytest.mark.parametrize("seed", range(10))
def test_force_distribution_stays_in_cones_when_unreachable(seed):
    rng = np.random.default_rng(100 + seed)
    r = np.array([[0.36, 0.29, -0.55], [0.36, -0.29, -0.55], [-0.36, 0.29, -0.55],
                  [-0.36, -0.29, -0.55]])
    stance = np.array([True, False, False, True])  # one trot pair
    w = np.concatenate([rng.normal(0, 100, 3) + [0, 0, 500], rng.normal(0, 50, 3)])
    f = distribute_wrench(r, stance, w)
    for i in (0, 3):
        assert _in_pyramid(f[i], np.array([0, 0, 1.0]), 0.5, 5.0)
    np.testing.assert_array_equal(f[[1, 2]], 0.0)
    # the solution is no worse than any feasible alternative: e.g. the minimal forces
    S = np.array([1, 1, 1, 10, 10, 10.0])
    A = wrench_matrix(r)
    base = np.zeros((4, 3))
    base[[0, 3], 2] = 5.0
    assert np.linalg.norm(S * (A @ f.ravel() - w)) <= np.linalg.norm(S * (A @ base.ravel() - w))


def test_force_distribution_validates():
    with pytest.raises(ValueError, match="r must be 4 x 3"):
        distribute_wrench(np.zeros((3, 3)), np.ones(4, bool), np.zeros(6))
    with pytest.raises(ValueError, match="mu"):
        pyramid_edges(np.array([0, 0, 1.0]), 0.0)
    np.testing.assert_array_equal(
        distribute_wrench(np.ones((4, 3)), np.zeros(4, bool), np.ones(6)), 0.0
    )


# ----------------------------------------------------------------------------- kinematics


@pytest.fixture(scope="module")
def plant_model():
    plant = MultibodyPlant(1e-3)
    model = robot.add_guide_dog(plant)
    plant.Finalize()
    return plant, model


def _random_state(plant, rng):
    context = plant.CreateDefaultContext()
    x = plant.GetPositionsAndVelocities(context).copy()
    nq = plant.num_positions()
    quat = np.array([1.0, *rng.normal(0, 0.1, 3)])
    x[:4] = quat / np.linalg.norm(quat)
    x[4:7] += rng.normal(0, 0.1, 3)
    x[7:nq] += rng.normal(0, 0.2, 12)
    x[nq:] = rng.normal(0, 0.5, plant.num_velocities())
    return x


def test_quaternion_rotation_matches_drake(plant_model):
    plant, model = plant_model
    x = _random_state(plant, np.random.default_rng(3))
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, x)
    R = plant.GetBodyByName("base", model).EvalPoseInWorld(context).rotation().matrix()
    np.testing.assert_allclose(rotation_from_quaternion(x[:4]), R, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_leg_jacobian_matches_finite_differences(plant_model, seed):
    plant, model = plant_model
    kin = RobotKinematics(plant, model)
    x = _random_state(plant, np.random.default_rng(seed))
    ks = kin.compute(x)
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, x)
    q_idx = kin.joint_position_indices
    h = 1e-6
    for i, name in enumerate(robot.FOOT_FRAMES):
        frame = plant.GetFrameByName(name, model)
        # the shank-fixed point at the bottom of the sphere at x
        X_WF = frame.CalcPoseInWorld(context)
        p_FC = X_WF.inverse() @ ks.p_WC[i]
        J_fd = np.empty((3, 3))
        for j in range(3):
            col = q_idx[3 * i + j]
            xp, xm = x.copy(), x.copy()
            xp[col] += h
            xm[col] -= h
            plant.SetPositionsAndVelocities(context, xp)
            pp = frame.CalcPoseInWorld(context) @ p_FC
            plant.SetPositionsAndVelocities(context, xm)
            pm = frame.CalcPoseInWorld(context) @ p_FC
            J_fd[:, j] = (pp - pm) / (2 * h)
        plant.SetPositionsAndVelocities(context, x)
        np.testing.assert_allclose(ks.J_C[i], J_fd, atol=1e-7)
        np.testing.assert_allclose(ks.p_WC[i], X_WF.translation() - [0, 0, robot.FOOT_RADIUS])


def test_kinematic_state_base_terms(plant_model):
    plant, model = plant_model
    kin = RobotKinematics(plant, model)
    x = _random_state(plant, np.random.default_rng(7))
    ks = kin.compute(x)
    nq = plant.num_positions()
    np.testing.assert_allclose(ks.p_WB, x[4:7])
    np.testing.assert_allclose(ks.w_WB, x[nq : nq + 3])
    np.testing.assert_allclose(ks.v_WB, x[nq + 3 : nq + 6])
    assert ks.yaw == pytest.approx(math.atan2(ks.R_WB[1, 0], ks.R_WB[0, 0]))


# ----------------------------------------------------------------------------- controller


def test_trot_step_supports_the_weight_at_rest(plant_model):
    plant, model = plant_model
    params = TrotParams()
    kin = RobotKinematics(plant, model)
    body = BodyModel.from_plant(plant, model, params.stance_width)
    assert body.mass == pytest.approx(52.1, abs=0.05)
    ks = kin.compute(plant.GetPositionsAndVelocities(plant.CreateDefaultContext()))
    stance = np.array([True, False, False, True])
    memory = TrotMemory.initial(ks, stance)
    tau, new_memory, f = trot_step(
        ks, np.zeros(3), stance, np.zeros(4), memory, params, body
    )
    # standing at the nominal height: the pair carries the weight, no net horizontal force
    assert f[:, 2].sum() == pytest.approx(body.mass * GRAVITY, rel=0.02)
    # (a diagonal pair cannot cancel the small moment of the CoM offset about its line)
    np.testing.assert_allclose(f[:, :2].sum(axis=0), 0.0, atol=5.0)
    np.testing.assert_array_equal(f[[1, 2]], 0.0)
    for i in (0, 3):
        np.testing.assert_allclose(
            tau[3 * i : 3 * i + 3], -ks.J_C[i].T @ f[i] - ks.tau_g[3 * i : 3 * i + 3]
        )
    # swing legs at progress 0 track their lift-off point: only gravity compensation
    for i in (1, 2):
        np.testing.assert_allclose(tau[3 * i : 3 * i + 3], -ks.tau_g[3 * i : 3 * i + 3])
    np.testing.assert_allclose(new_memory.footholds[[0, 3]], ks.p_WC[[0, 3]])
    # round trip of the memory vector
    again = TrotMemory.from_vector(new_memory.to_vector())
    np.testing.assert_allclose(again.to_vector(), new_memory.to_vector())


def test_trot_step_feeds_the_reference_acceleration_forward(plant_model):
    plant, model = plant_model
    params = TrotParams()
    kin = RobotKinematics(plant, model)
    body = BodyModel.from_plant(plant, model, params.stance_width)
    ks = kin.compute(plant.GetPositionsAndVelocities(plant.CreateDefaultContext()))
    stance = np.ones(4, bool)  # four feet: the horizontal force is reachable
    memory = TrotMemory.initial(ks, stance)
    np.testing.assert_allclose(memory.v_ref, 0.0)
    _, new_memory, f = trot_step(
        ks, np.array([0.5, 0.0, 0.0]), stance, np.zeros(4), memory, params, body
    )
    dt, a = params.period, params.accel_max
    # the reference moves by a_max dt towards the command ...
    np.testing.assert_allclose(new_memory.v_ref, [a * dt, 0.0], atol=1e-15)
    # ... and F_x = m (a_max + k_v v_r + k_i v_r dt) at rest
    expected = body.mass * (a + params.kv_xy * a * dt + params.ki_xy * a * dt * dt)
    assert f[:, 0].sum() == pytest.approx(expected, rel=0.02)
    assert abs(f[:, 1].sum()) < 1.0


def test_trot_params_validate():
    with pytest.raises(ValueError, match="pitch_follow"):
        TrotParams(pitch_follow=2.0).validate()
    with pytest.raises(ValueError, match="kv_xy"):
        TrotParams(kv_xy=-1.0).validate()
    with pytest.raises(ValueError, match="accel_max"):
        TrotParams(accel_max=-1.0).validate()
    with pytest.raises(ValueError, match="raibert_kv"):
        TrotParams(raibert_kv=-0.1).validate()


def test_locomotion_controller_ports():
    builder = DiagramBuilder()
    plant, _, model = robot.add_plant(builder)
    controller = LocomotionController(plant, model)
    assert controller.GetInputPort("state").size() == plant.num_multibody_states()
    assert controller.GetInputPort("velocity_command").size() == 3
    assert controller.GetOutputPort("joint_torques").size() == 12
    assert controller.GetOutputPort("stance").size() == 4
    assert controller.GetOutputPort("phase").size() == 1
    assert controller.params.gait.dt == controller.params.period


def test_rotation_zyx_matches_drake():
    from pydrake.math import RollPitchYaw

    from guide_diagram.robot.locomotion.trot_step import _rot_zyx

    for yaw, pitch, roll in [(0.3, -0.2, 0.1), (-2.0, 0.5, -0.4)]:
        np.testing.assert_allclose(
            _rot_zyx(yaw, pitch, roll),
            RollPitchYaw(roll, pitch, yaw).ToRotationMatrix().matrix(),
            atol=1e-14,
        )
