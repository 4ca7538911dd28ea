"""Tests of guide_diagram.estimation.observer_frames: ground normal, yaw, wrenches about a
point and in the heading frame, against hand computations."""


from __future__ import annotations

import numpy as np
import pytest
from pydrake.math import RollPitchYaw

from guide_diagram.estimation.observer_frames import (
    ground_normal_from_footholds,
    planar_wrench_at_base,
    planar_wrench_in_heading_frame,
    wrench_about_point,
    yaw_of_quaternion,
    yaw_of_rotation,
)
from guide_diagram.robot.locomotion.ground import fit_ground_plane

GAIN = 5.0
DT = 0.001


def test_ground_normal_matches_the_controller_plane_fit():
    rng = np.random.default_rng(4)
    for _ in range(10):
        P = rng.uniform(-0.5, 0.5, (4, 3))
        np.testing.assert_allclose(
            ground_normal_from_footholds(P), fit_ground_plane(P).normal, atol=1e-12
        )


def test_yaw_of_quaternion_and_planar_wrench_at_base():
    for rpy in ((0.1, 0.3, -2.0), (-0.4, 0.2, 3.0), (0.0, 0.0, 0.5)):
        rot = RollPitchYaw(*rpy).ToRotationMatrix()
        q = rot.ToQuaternion()
        yaw = yaw_of_rotation(rot.matrix())
        assert yaw_of_quaternion(q.w(), q.x(), q.y(), q.z()) == pytest.approx(yaw, abs=1e-12)
        # Any norm: the homogeneous form.
        assert yaw_of_quaternion(2 * q.w(), 2 * q.x(), 2 * q.y(), 2 * q.z()) == pytest.approx(
            yaw, abs=1e-12
        )
    w = [3.0, -4.0, 10.0, 0.1, 0.2, 0.5]
    p_WG, p_WB = [1.0, 2.0, 0.5], [0.9, 2.1]
    tau_B = np.array(w[3:]) + np.cross(np.array(p_WG) - [*p_WB, 0.3], w[:3])
    np.testing.assert_allclose(
        planar_wrench_at_base(w, p_WG, p_WB, 0.7),
        planar_wrench_in_heading_frame(np.array(w[:3]), tau_B, 0.7),
        atol=1e-12,
    )


def test_ground_normal_from_footholds():
    angle = np.radians(8.5)
    n = np.array([-np.sin(angle), 0.0, np.cos(angle)])  # uphill along +x
    P = np.array([[0.4, 0.2, 0.0], [0.4, -0.2, 0.0], [-0.4, 0.2, 0.0], [-0.4, -0.2, 0.0]])
    P[:, 2] = np.tan(angle) * P[:, 0] + 0.03
    np.testing.assert_allclose(ground_normal_from_footholds(P), n, atol=1e-12)
    line = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.1], [2.0, 0.0, 0.2]])
    np.testing.assert_allclose(ground_normal_from_footholds(line), [0, 0, 1])
    np.testing.assert_allclose(ground_normal_from_footholds(P[:2]), [0, 0, 1])


def test_wrench_about_point_by_hand():
    p_WP = np.array([1.0, 0.0, 0.0])
    p_WF = np.array([[1.0, 1.0, 0.0], [2.0, 0.0, 0.0]])
    f_W = np.array([[0.0, 0.0, 10.0], [0.0, 5.0, 0.0]])
    w = wrench_about_point(p_WP, p_WF, f_W)
    # (0,1,0) x (0,0,10) = (10,0,0); (1,0,0) x (0,5,0) = (0,0,5)
    np.testing.assert_allclose(w, [0.0, 5.0, 10.0, 10.0, 0.0, 5.0])


def test_planar_wrench_in_heading_frame_by_hand():
    # A force along +y_W seen from a robot heading +90 deg is straight ahead (+x_H).
    w = planar_wrench_in_heading_frame(np.array([0.0, 7.0, 3.0]), np.array([1.0, 2.0, -4.0]),
                                       np.pi / 2)
    np.testing.assert_allclose(w, [7.0, 0.0, -4.0], atol=1e-12)
    R = RollPitchYaw(0.1, 0.3, -2.0).ToRotationMatrix().matrix()
    assert yaw_of_rotation(R) == pytest.approx(-2.0)
