"""Grip kinematics and wrench (guide_diagram.robot.grip), against hand computations (the
plant's base state and grip, guide_diagram.robot.base_state, are in test_base_state.py).

Conventions: R(psi) the planar rotation by the yaw, r_BG the grip offset in F_B; a force f_W
at the grip is the wrench (R^T f_W, (R r_BG) x f_W) at the base, in F_B.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from guide_diagram.robot.grip import PlanarGrip, grip_offset_B, wrench_at_base
from guide_diagram.robot.ideal_base import integrate_body_twist

YAWS = np.linspace(-math.pi, math.pi, 13)
FORCES = [np.array([10.0, 0.0, 0.0]), np.array([-3.0, 7.0, 0.0]), np.array([0.0, -5.0, 2.0])]


def rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def cross_z(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


# --------------------------------------------------------------------------- wrench_at_base


@pytest.mark.parametrize("yaw", YAWS)
def test_wrench_at_base_rotates_the_force_and_takes_r_cross_f(yaw):
    r = np.array([-0.58, 0.07, 0.32])
    for f_W in FORCES:
        w = wrench_at_base(f_W, yaw, r)
        f_B = rot(yaw).T @ f_W[:2]
        np.testing.assert_allclose(w[:2], f_B, atol=1e-12)
        assert np.linalg.norm(w[:2]) == pytest.approx(np.linalg.norm(f_W[:2]), abs=1e-12)
        # The moment is frame independent: r x f in F_B equals (R r) x f in F_W.
        assert w[2] == pytest.approx(cross_z(r, f_B), abs=1e-12)
        assert w[2] == pytest.approx(cross_z(rot(yaw) @ r[:2], f_W), abs=1e-12)


def test_wrench_at_base_special_cases():
    # A force straight back along -x_B at a grip on the base's x axis makes no moment; a
    # sideways push at a grip 0.5 m behind the base turns it: tau = (-0.5) * f_y.
    assert wrench_at_base([-50.0, 0.0, 0.0], 0.0, [-0.5, 0.0])[2] == 0.0
    np.testing.assert_allclose(wrench_at_base([0.0, 10.0, 0.0], 0.0, [-0.5, 0.0]),
                               [0.0, 10.0, -5.0])
    # Robot facing +y (yaw 90 deg): a world force along +y is along +x_B.
    np.testing.assert_allclose(wrench_at_base([0.0, 10.0, 0.0], math.pi / 2, [0.0, 0.0]),
                               [10.0, 0.0, 0.0], atol=1e-12)


def test_grip_offset_is_the_end_of_the_handle_bar():
    """models/guide_dog.sdf: a 0.40 m bar from (-0.25, 0, 0.09) rising backwards at 35 deg."""
    x, y, z = grip_offset_B()
    a = math.radians(35.0)
    assert x == pytest.approx(-0.25 - 0.40 * math.cos(a), abs=1e-6)
    assert y == pytest.approx(0.0, abs=1e-12)
    assert z == pytest.approx(0.09 + 0.40 * math.sin(a), abs=1e-6)


# --------------------------------------------------------------------------- PlanarGrip


def planar_grip_outputs(system: PlanarGrip, pose, twist, force=(0.0, 0.0, 0.0)):
    ctx = system.CreateDefaultContext()
    system.GetInputPort("robot_pose").FixValue(ctx, np.asarray(pose, float))
    system.GetInputPort("base_velocity").FixValue(ctx, np.asarray(twist, float))
    system.GetInputPort("grip_force").FixValue(ctx, np.asarray(force, float))
    return (system.GetOutputPort("grip_state").Eval(ctx).copy(),
            system.GetOutputPort("wrench").Eval(ctx).copy())


@pytest.mark.parametrize("yaw", YAWS[::2])
def test_planar_grip_is_a_point_on_a_planar_rigid_body(yaw):
    r = np.array([-0.6, 0.1])
    system = PlanarGrip(r_BG=r)
    pose = np.array([2.0, -1.0, yaw])
    twist_B = np.array([0.4, -0.1, 0.7])  # v_x, v_y in F_B, yaw rate
    state, _ = planar_grip_outputs(system, pose, twist_B)
    R = rot(yaw)
    np.testing.assert_allclose(state[:2], pose[:2] + R @ r, atol=1e-12)
    # v_G = R (v_B + w z x r), z x r = (-r_y, r_x).
    w = twist_B[2]
    np.testing.assert_allclose(state[2:4], R @ (twist_B[:2] + w * np.array([-r[1], r[0]])),
                               atol=1e-12)
    assert state[4] == pytest.approx(yaw, abs=1e-15)  # the handle's heading is the base's
    # Independent check: finite difference of the grip position along the exact motion.
    h = 1e-6
    later = integrate_body_twist(pose, twist_B, h)
    earlier = integrate_body_twist(pose, twist_B, -h)
    p_later, _ = planar_grip_outputs(system, later, twist_B)
    p_earlier, _ = planar_grip_outputs(system, earlier, twist_B)
    np.testing.assert_allclose(state[2:4], (p_later[:2] - p_earlier[:2]) / (2 * h), atol=1e-7)


def test_planar_grip_wrench_and_ports():
    system = PlanarGrip()  # default: the model's grip offset
    r = np.array(grip_offset_B())
    for yaw in YAWS[::3]:
        for f in FORCES:
            _, wrench = planar_grip_outputs(system, [1.0, 2.0, yaw], [0.0, 0.0, 0.0], f)
            np.testing.assert_allclose(wrench, wrench_at_base(f, yaw, r), atol=1e-12)
    # The grip state does not depend on the grip force (no algebraic loop through the user).
    force = system.GetInputPort("grip_force").get_index()
    assert not system.HasDirectFeedthrough(force, system.GetOutputPort("grip_state").get_index())
    velocity = system.GetInputPort("base_velocity").get_index()
    assert not system.HasDirectFeedthrough(velocity, system.GetOutputPort("wrench").get_index())
