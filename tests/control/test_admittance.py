"""Tests of guide_diagram.control.admittance: eq. (1), (4), (7) against closed forms and by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from guide_diagram.control.admittance import (
    AdmittanceParams,
    VariableAdmittance,
    admittance_step,
    pose_difference,
    rotate_planar,
    storage,
    velocity_command,
)

DT = 0.01
INPUTS = {
    "reference_pose": 3,
    "reference_velocity": 3,
    "reference_acceleration": 3,
    "wrench": 3,
    "robot_pose": 3,
    "stiffness_scale": 1,
    "yaw_stiffness_scale": 1,
    "yaw_damping_scale": 1,
    "damping_scale": 1,
}
OUTPUTS = {
    "compliant_pose": 3,
    "compliant_velocity": 3,
    "pose_error": 3,
    "velocity_error": 3,
    "velocity_command": 3,
    "storage": 1,
}


def step_response(t, F, m, k, d):
    """x(t) of m x'' + d x' + k x = F from rest, any damping ratio (closed form)."""
    t = np.asarray(t, dtype=float)
    wn = math.sqrt(k / m)
    zeta = d / (2.0 * math.sqrt(k * m))
    if abs(zeta - 1.0) < 1e-12:
        return F / k * (1.0 - (1.0 + wn * t) * np.exp(-wn * t))
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta**2)
        return F / k * (1.0 - np.exp(-zeta * wn * t) * (
            np.cos(wd * t) + zeta / math.sqrt(1.0 - zeta**2) * np.sin(wd * t)))
    r1 = wn * (-zeta + math.sqrt(zeta**2 - 1.0))
    r2 = wn * (-zeta - math.sqrt(zeta**2 - 1.0))
    return F / k * (1.0 + (r2 * np.exp(r1 * t) - r1 * np.exp(r2 * t)) / (r1 - r2))


def critical_velocity(t, F, m, k):
    """dx/dt of the critically damped step response: F/k w^2 t e^(-w t)."""
    w = math.sqrt(k / m)
    return F / k * w**2 * t * np.exp(-w * t)


def diagonals(params: AdmittanceParams, c_k: float = 1.0, c_d: float = 1.0):
    M = np.array([params.mass, params.mass, params.inertia_zz])
    K = np.array([c_k * params.k_nominal, c_k * params.k_nominal, params.k_yaw])
    D = np.array([c_d * params.d_nominal, c_d * params.d_nominal, params.d_yaw])
    return M, K, D


def run_steps(n, w_W, params, c_k=1.0, c_d=1.0, p_C0=(0, 0, 0), dp_C0=(0, 0, 0),
              p_R=(0, 0, 0), dp_R=(0, 0, 0), ddp_R=(0, 0, 0)):
    """n pure-function steps with held inputs; returns arrays (n+1) x 3 of p_C and dp_C."""
    M, K, D = diagonals(params, c_k, c_d)
    p, v = np.array(p_C0, dtype=float), np.array(dp_C0, dtype=float)
    P, V = [p.copy()], [v.copy()]
    for _ in range(n):
        p, v = admittance_step(p, v, p_R, dp_R, ddp_R, w_W, M, K, D, DT)
        P.append(p.copy())
        V.append(v.copy())
    return np.array(P), np.array(V)


def build_with_constant_inputs(params, values, period=DT, initial_pose=(0.0, 0.0, 0.0)):
    """VariableAdmittance fed by ConstantVectorSources; returns (diagram, admittance)."""
    builder = DiagramBuilder()
    adm = builder.AddSystem(VariableAdmittance(params, period=period, initial_pose=initial_pose))
    for name, size in INPUTS.items():
        value = values.get(name, [1.0] if size == 1 else [0.0, 0.0, 0.0])
        src = builder.AddSystem(ConstantVectorSource(np.asarray(value, dtype=float)))
        builder.Connect(src.get_output_port(), adm.GetInputPort(name))
    return builder.Build(), adm


# --------------------------------------------------------------------------- structure


def test_ports_state_and_feedthrough(admittance_params):
    system = VariableAdmittance(admittance_params)
    assert system.num_input_ports() == len(INPUTS)
    assert system.num_output_ports() == len(OUTPUTS)
    for name, size in INPUTS.items():
        assert system.GetInputPort(name).size() == size
    for name, size in OUTPUTS.items():
        assert system.GetOutputPort(name).size() == size
    context = system.CreateDefaultContext()
    assert context.num_continuous_states() == 0
    assert context.num_abstract_states() == 0
    total = sum(context.get_discrete_state(i).size()
                for i in range(context.num_discrete_state_groups()))
    assert total == 9  # p_C, dp_C and the held command u
    timing = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert timing.period_sec() == pytest.approx(DT) and timing.offset_sec() == 0.0

    def feeds(inp, out):
        return system.HasDirectFeedthrough(system.GetInputPort(inp).get_index(),
                                           system.GetOutputPort(out).get_index())

    # State outputs: nothing feeds through (that is what breaks the base <-> admittance loop).
    for out in ("compliant_pose", "compliant_velocity", "velocity_command"):
        assert not system.HasDirectFeedthrough(system.GetOutputPort(out).get_index())
    # The error outputs depend on the state and the reference only.
    allowed = {
        "pose_error": {"reference_pose"},
        "velocity_error": {"reference_velocity"},
        "storage": {"reference_pose", "reference_velocity", "stiffness_scale",
                    "yaw_stiffness_scale"},
    }
    for out, ins in allowed.items():
        for inp in INPUTS:
            assert feeds(inp, out) == (inp in ins), (inp, out)


def test_initial_outputs(admittance_params):
    system = VariableAdmittance(admittance_params, initial_pose=(1.0, -2.0, 0.5))
    context = system.CreateDefaultContext()
    for name, size in INPUTS.items():
        system.GetInputPort(name).FixValue(context, np.ones(size) if size == 1 else np.zeros(3))
    np.testing.assert_array_equal(system.GetOutputPort("compliant_pose").Eval(context),
                                  [1.0, -2.0, 0.5])
    np.testing.assert_array_equal(system.GetOutputPort("compliant_velocity").Eval(context), 0.0)
    np.testing.assert_array_equal(system.GetOutputPort("velocity_command").Eval(context), 0.0)


def test_constructor_rejects_bad_arguments(admittance_params):
    with pytest.raises(ValueError, match="resolved"):
        VariableAdmittance(AdmittanceParams())
    with pytest.raises(ValueError, match="period"):
        VariableAdmittance(admittance_params, period=0.0)


# --------------------------------------------------------------------------- step responses


@pytest.mark.parametrize("axis, F", [(0, 50.0), (1, -20.0), (2, 3.0)])
def test_critically_damped_step_response(admittance_params, axis, F):
    """x(t) = F/k (1 - (1 + w t) e^(-w t)), w = sqrt(k/m), at the sample instants (exact ZOH)."""
    n = 2000
    w = np.zeros(3)
    w[axis] = F
    P, V = run_steps(n, w, admittance_params)
    M, K, D = diagonals(admittance_params)
    m, k = M[axis], K[axis]
    assert D[axis] == pytest.approx(2 * math.sqrt(k * m), rel=1e-14)  # critical damping
    t = DT * np.arange(n + 1)
    np.testing.assert_allclose(P[:, axis], step_response(t, F, m, k, D[axis]),
                               rtol=1e-9, atol=1e-12 * abs(F / k))
    np.testing.assert_allclose(V[:, axis], critical_velocity(t, F, m, k),
                               rtol=1e-8, atol=1e-11 * abs(F / k))
    # The other axes are not excited.
    others = [i for i in range(3) if i != axis]
    np.testing.assert_array_equal(P[:, others], 0.0)
    # Static gain: x -> F/k (after 20 s, (1 + w t) e^(-w t) < 1e-6).
    assert P[-1, axis] == pytest.approx(F / k, rel=1e-6)


def test_yaw_uses_k_psi_and_inertia(admittance_params):
    p = admittance_params
    tau = 2.0
    P, _ = run_steps(300, [0.0, 0.0, tau], p)
    t = DT * np.arange(301)
    k_psi = p.k_nominal * p.inertia_zz / p.mass
    w = math.sqrt(k_psi / p.inertia_zz)
    np.testing.assert_allclose(P[:, 2], tau / k_psi * (1 - (1 + w * t) * np.exp(-w * t)),
                               rtol=1e-9, atol=1e-14)


@pytest.mark.parametrize("c_k, c_d", [(2.0, 1.0), (1.0, 2.0), (0.5, 0.7), (1.7, 1.7)])
def test_scaled_stiffness_and_damping_step_response(admittance_params, c_k, c_d):
    """K and D use c_k k_N and c_d d_N on x, y (under- and over-damped closed forms)."""
    F = np.array([30.0, -10.0, 1.0])
    n = 800
    P, _ = run_steps(n, F, admittance_params, c_k=c_k, c_d=c_d)
    t = DT * np.arange(n + 1)
    p = admittance_params
    for axis in (0, 1):
        want = step_response(t, F[axis], p.mass, c_k * p.k_nominal, c_d * p.d_nominal)
        np.testing.assert_allclose(P[:, axis], want, rtol=1e-9, atol=1e-12)
    # Yaw is not scaled.
    want = step_response(t, F[2], p.inertia_zz, p.k_yaw, p.d_yaw)
    np.testing.assert_allclose(P[:, 2], want, rtol=1e-9, atol=1e-13)


def test_response_is_relative_to_the_reference(admittance_params):
    """Eq. (1) is in p_C - p_R: a constant reference offset shifts the response."""
    p_R = np.array([3.0, -1.0, 0.4])
    F = np.array([20.0, 5.0, -0.5])
    n = 400
    P, _ = run_steps(n, F, admittance_params, p_C0=p_R, p_R=p_R)
    P0, _ = run_steps(n, F, admittance_params)
    np.testing.assert_allclose(P - p_R, P0, rtol=1e-9, atol=1e-12)
    # Free response from an initial offset e0: e(t) = e0 (1 + w t) e^(-w t).
    e0 = np.array([0.5, -0.2, 0.3])
    P, _ = run_steps(n, np.zeros(3), admittance_params, p_C0=p_R + e0, p_R=p_R)
    t = DT * np.arange(n + 1)
    M, K, _ = diagonals(admittance_params)
    for i in range(3):
        w = math.sqrt(K[i] / M[i])
        np.testing.assert_allclose(P[:, i] - p_R[i], e0[i] * (1 + w * t) * np.exp(-w * t),
                                   rtol=1e-9, atol=1e-13)


def test_stopped_equilibrium_is_a_fixed_point(admittance_params):
    """Held inputs: at rest with dp_R = v, p_C - p_R = (w + D dp_R) / K exactly."""
    M, K, D = diagonals(admittance_params)
    p_R = np.array([5.0, 0.0, 0.0])
    dp_R = np.array([0.5, 0.0, 0.0])
    w = np.array([-50.0, 0.0, 0.0])
    p_C = p_R + (w + D * dp_R) / K
    p_next, dp_next = admittance_step(p_C, np.zeros(3), p_R, dp_R, np.zeros(3), w, M, K, D, DT)
    np.testing.assert_allclose(p_next, p_C, atol=1e-13)
    np.testing.assert_allclose(dp_next, 0.0, atol=1e-13)
    assert p_C[0] - p_R[0] == pytest.approx(-(50.0 - D[0] * 0.5) / K[0])


def test_reference_feedforward_terms(admittance_params):
    """m ddp_R + d dp_R enter as forces: a pure reference velocity acts like w = D dp_R."""
    dp_R = np.array([0.4, -0.3, 0.2])
    ddp_R = np.array([0.1, 0.05, -0.1])
    M, K, D = diagonals(admittance_params)
    P1, _ = run_steps(200, np.zeros(3), admittance_params, dp_R=dp_R, ddp_R=ddp_R)
    P2, _ = run_steps(200, M * ddp_R + D * dp_R, admittance_params)
    np.testing.assert_allclose(P1, P2, rtol=1e-12, atol=1e-15)


# --------------------------------------------------------------------------- eq. (4), eq. (7)


def test_velocity_command_by_hand():
    p_C = np.array([1.0, 2.0, 0.3])
    dp_C = np.array([0.1, -0.2, 0.05])
    p_B = np.array([0.8, 2.1, 0.5])
    kp = np.array([5.0, 4.0, 3.0])
    # u_W = dp_C + K_P (p_C - p_B) = (0.1 + 1.0, -0.2 - 0.4, 0.05 - 0.6)
    u_W = np.array([1.1, -0.6, -0.55])
    c, s = math.cos(0.5), math.sin(0.5)
    u_B = np.array([c * u_W[0] + s * u_W[1], -s * u_W[0] + c * u_W[1], u_W[2]])
    np.testing.assert_allclose(velocity_command(p_C, dp_C, p_B, kp), u_B, atol=1e-15)
    # At the compliant pose the command is dp_C rotated into F_B.
    c, s = math.cos(0.3), math.sin(0.3)
    np.testing.assert_allclose(velocity_command(p_C, dp_C, p_C, kp),
                               [c * 0.1 + s * -0.2, -s * 0.1 + c * -0.2, 0.05], atol=1e-15)


@pytest.mark.parametrize("yaw", np.linspace(-3.1, 3.1, 9))
def test_velocity_command_rotation_grid(yaw):
    """The command expressed in F_B, rotated back to F_W, is dp_C + K_P (p_C - p_B)."""
    rng = np.random.default_rng(int(1000 * (yaw + 4)))
    p_C, dp_C = rng.normal(size=3), rng.normal(size=3)
    p_B = np.array([rng.normal(), rng.normal(), yaw])
    p_C[2] = yaw + 0.2
    kp = np.array([5.0, 5.0, 5.0])
    u_B = velocity_command(p_C, dp_C, p_B, kp)
    u_W = rotate_planar(u_B, yaw)
    np.testing.assert_allclose(u_W[:2], dp_C[:2] + 5.0 * (p_C[:2] - p_B[:2]), atol=1e-12)
    assert u_W[2] == pytest.approx(dp_C[2] + 5.0 * 0.2, abs=1e-12)
    assert np.linalg.norm(u_B[:2]) == pytest.approx(np.linalg.norm(u_W[:2]), rel=1e-12)


def test_rotate_planar_by_hand():
    v = rotate_planar([1.0, 0.0, 0.7], math.pi / 2)
    np.testing.assert_allclose(v, [0.0, 1.0, 0.7], atol=1e-15)
    v = rotate_planar([1.0, 2.0, -1.0], 0.3)
    c, s = math.cos(0.3), math.sin(0.3)
    np.testing.assert_allclose(v, [c - 2 * s, s + 2 * c, -1.0], atol=1e-15)


def test_storage_by_hand():
    ep = np.array([0.1, -0.2, 0.05])
    ev = np.array([0.3, 0.1, -0.2])
    M = np.array([50.0, 50.0, 6.0])
    K = np.array([40.0, 40.0, 4.8])
    kinetic = 0.5 * (50 * 0.09 + 50 * 0.01 + 6 * 0.04)
    potential = 0.5 * (40 * 0.01 + 40 * 0.04 + 4.8 * 0.0025)
    assert storage(ep, ev, M, K) == pytest.approx(kinetic + potential, abs=1e-14)
    assert storage(np.zeros(3), np.zeros(3), M, K) == 0.0
    rng = np.random.default_rng(3)
    for _ in range(50):
        assert storage(rng.normal(size=3), rng.normal(size=3), M, K) >= 0.0


# --------------------------------------------------------------------------- yaw wrapping


def test_pose_difference_wraps_yaw():
    d = pose_difference([1.0, 2.0, math.pi - 0.05], [0.5, 1.0, -math.pi + 0.05])
    np.testing.assert_allclose(d, [0.5, 1.0, -0.1], atol=1e-12)
    d = pose_difference([0.0, 0.0, -math.pi + 0.05], [0.0, 0.0, math.pi - 0.05])
    assert d[2] == pytest.approx(0.1, abs=1e-12)
    for a in np.linspace(-10, 10, 41):
        for b in np.linspace(-10, 10, 17):
            e = pose_difference([0, 0, a], [0, 0, b])[2]
            assert -math.pi < e <= math.pi
            assert math.cos(e) == pytest.approx(math.cos(a - b), abs=1e-9)
            assert math.sin(e) == pytest.approx(math.sin(a - b), abs=1e-9)


@pytest.mark.parametrize("yaw_C, yaw_R", [(math.pi - 0.05, -math.pi + 0.05),
                                          (-math.pi + 0.05, math.pi - 0.05),
                                          (3 * math.pi - 0.05, -math.pi + 0.05)])
def test_admittance_takes_the_short_way_across_pi(admittance_params, yaw_C, yaw_R):
    """Free response from a yaw error across +-pi: the wrapped error decays, yaw is continuous."""
    n = 500
    P, _ = run_steps(n, np.zeros(3), admittance_params, p_C0=(0, 0, yaw_C), p_R=(0, 0, yaw_R))
    e0 = pose_difference([0, 0, yaw_C], [0, 0, yaw_R])[2]
    assert abs(e0) == pytest.approx(0.1, abs=1e-12)
    t = DT * np.arange(n + 1)
    _, K, _ = diagonals(admittance_params)
    w = math.sqrt(K[2] / admittance_params.inertia_zz)
    want = yaw_C - e0 + e0 * (1 + w * t) * np.exp(-w * t)  # continuous, ends at yaw_C - e0
    np.testing.assert_allclose(P[:, 2], want, rtol=0, atol=1e-12)
    assert np.max(np.abs(np.diff(P[:, 2]))) < 0.01  # no 2 pi jumps


def test_command_and_storage_use_wrapped_yaw_errors(admittance_params):
    kp = np.array([5.0, 5.0, 5.0])
    u = velocity_command([0, 0, math.pi + 0.05], [0, 0, 0.1], [0, 0, -math.pi + 0.02], kp)
    assert u[2] == pytest.approx(0.1 + 5.0 * 0.03, abs=1e-12)
    M, K, _ = diagonals(admittance_params)
    ep = pose_difference([0, 0, math.pi - 0.05], [0, 0, -math.pi + 0.05])
    assert storage(ep, np.zeros(3), M, K) == pytest.approx(0.5 * K[2] * 0.01, rel=1e-12)


# --------------------------------------------------------------------------- the system


def test_system_step_response_with_rotated_base(admittance_params):
    """Wrench in F_B, base yaw 0.7: p_C moves in F_W along the rotated direction."""
    yaw = 0.7
    F = 40.0
    tau = 1.5
    p_B = np.array([0.0, 0.0, yaw])
    diagram, adm = build_with_constant_inputs(
        admittance_params, {"wrench": [F, 0.0, tau], "robot_pose": p_B}
    )
    simulator = Simulator(diagram)
    simulator.Initialize()
    ctx = adm.GetMyContextFromRoot(simulator.get_context())
    p = admittance_params
    for k in (1, 10, 100, 250, 600):
        simulator.AdvanceTo(k * DT)  # k updates, at t = 0, DT, ..., (k - 1) DT
        t = k * DT
        x = step_response(t, F, p.mass, p.k_nominal, p.d_nominal)
        p_C = adm.GetOutputPort("compliant_pose").Eval(ctx)
        np.testing.assert_allclose(p_C[:2], x * np.array([math.cos(yaw), math.sin(yaw)]),
                                   rtol=1e-9, atol=1e-13)
        psi = step_response(t, tau, p.inertia_zz, p.k_yaw, p.d_yaw)
        assert p_C[2] == pytest.approx(float(psi), rel=1e-9)
        dp_C = adm.GetOutputPort("compliant_velocity").Eval(ctx)
        v = critical_velocity(t, F, p.mass, p.k_nominal)
        np.testing.assert_allclose(dp_C[:2], v * np.array([math.cos(yaw), math.sin(yaw)]),
                                   rtol=1e-8, atol=1e-13)
        # Eq. (4) in F_B: along x_B only, since p_C - p_B and dp_C are along the force.
        u = adm.GetOutputPort("velocity_command").Eval(ctx)
        np.testing.assert_allclose(u, velocity_command(p_C, dp_C, p_B, p.kp), atol=1e-12)
        assert u[1] == pytest.approx(0.0, abs=1e-12)
        # Errors and storage against the zero reference.
        np.testing.assert_allclose(adm.GetOutputPort("pose_error").Eval(ctx), p_C, atol=1e-15)
        np.testing.assert_allclose(adm.GetOutputPort("velocity_error").Eval(ctx), dp_C,
                                   atol=1e-15)
        M, K, _ = diagonals(p)
        assert adm.GetOutputPort("storage").Eval(ctx)[0] == pytest.approx(
            0.5 * np.sum(M * dp_C**2) + 0.5 * np.sum(K * p_C**2), rel=1e-12)


def test_lateral_force_in_rotated_base(admittance_params):
    yaw = -2.4
    F = 25.0
    diagram, adm = build_with_constant_inputs(
        admittance_params, {"wrench": [0.0, F, 0.0], "robot_pose": [1.0, 1.0, yaw]}
    )
    simulator = Simulator(diagram)
    simulator.AdvanceTo(3.0)
    p_C = adm.GetOutputPort("compliant_pose").Eval(adm.GetMyContextFromRoot(
        simulator.get_context()))
    p = admittance_params
    x = step_response(3.0, F, p.mass, p.k_nominal, p.d_nominal)
    # y_B in F_W is (-sin yaw, cos yaw).
    np.testing.assert_allclose(p_C, [-x * math.sin(yaw), x * math.cos(yaw), 0.0], rtol=1e-9,
                               atol=1e-13)


def test_system_reproduces_admittance_step(admittance_params):
    """Every input in use (moving reference, scales, rotated base) against the pure function."""
    values = {
        "reference_pose": [2.0, -1.0, 0.3],
        "reference_velocity": [0.4, 0.1, 0.05],
        "reference_acceleration": [0.02, -0.01, 0.0],
        "wrench": [-30.0, 12.0, 0.8],
        "robot_pose": [1.5, -0.5, 0.9],
        "stiffness_scale": [1.6],
        "damping_scale": [0.8],
    }
    p0 = np.array([1.8, -0.9, 0.1])
    diagram, adm = build_with_constant_inputs(admittance_params, values, initial_pose=p0)
    simulator = Simulator(diagram)
    simulator.Initialize()
    ctx = adm.GetMyContextFromRoot(simulator.get_context())
    w_W = rotate_planar(values["wrench"], 0.9)
    n = 150
    P, V = run_steps(n, w_W, admittance_params, c_k=1.6, c_d=0.8, p_C0=p0,
                     p_R=values["reference_pose"], dp_R=values["reference_velocity"],
                     ddp_R=values["reference_acceleration"])
    for k in (1, 2, 37, n):
        simulator.AdvanceTo(k * DT)
        np.testing.assert_allclose(adm.GetOutputPort("compliant_pose").Eval(ctx), P[k],
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(adm.GetOutputPort("compliant_velocity").Eval(ctx), V[k],
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(
            adm.GetOutputPort("velocity_command").Eval(ctx),
            velocity_command(P[k], V[k], values["robot_pose"], admittance_params.kp),
            rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(
            adm.GetOutputPort("pose_error").Eval(ctx),
            pose_difference(P[k], values["reference_pose"]), atol=1e-12)
        M, K, _ = diagonals(admittance_params, c_k=1.6)
        ev = V[k] - np.array(values["reference_velocity"])
        assert adm.GetOutputPort("storage").Eval(ctx)[0] == pytest.approx(
            storage(pose_difference(P[k], values["reference_pose"]), ev, M, K), rel=1e-12)


def test_system_pose_error_is_wrapped(admittance_params):
    system = VariableAdmittance(admittance_params, initial_pose=(0.0, 0.0, math.pi - 0.05))
    context = system.CreateDefaultContext()
    system.GetInputPort("reference_pose").FixValue(context, [0.0, 0.0, -math.pi + 0.05])
    e = system.GetOutputPort("pose_error").Eval(context)
    assert e[2] == pytest.approx(-0.1, abs=1e-12)
