"""Planar poses and yaw rotations (guide_diagram.planar), against hand computations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guide_diagram.planar import TAU, pose_difference, rotate_planar, rotate_xy, wrap_angle

GRID = np.linspace(-4.0 * TAU, 4.0 * TAU, 2001)


# --------------------------------------------------------------------------- wrap_angle


def test_wrap_angle_on_a_grid_is_in_range_and_a_multiple_of_two_pi_away():
    w = wrap_angle(GRID)
    assert isinstance(w, np.ndarray) and w.shape == GRID.shape
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    k = (GRID - w) / TAU
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)
    # Inside the range it is the identity.
    inside = GRID[(GRID > -math.pi) & (GRID <= math.pi)]
    np.testing.assert_allclose(wrap_angle(inside), inside, atol=1e-15)


@pytest.mark.parametrize("n", [-3, -1, 1, 2, 5])
def test_wrap_angle_is_two_pi_periodic(n):
    a, b = wrap_angle(GRID + n * TAU), wrap_angle(GRID)
    # The same angle; compared on the circle, since at the seam rounding of GRID + n 2 pi
    # may put one just above -pi and the other at +pi.
    np.testing.assert_allclose(np.abs(np.exp(1j * a) - np.exp(1j * b)), 0.0, atol=1e-9)
    away = np.abs(b) < math.pi - 1e-6
    np.testing.assert_allclose(a[away], b[away], atol=1e-9)


def test_wrap_angle_scalars_and_the_ends_of_the_range():
    for a in GRID[::83]:
        w = wrap_angle(float(a))
        assert isinstance(w, float)
        assert w == pytest.approx(float(wrap_angle(np.array([a]))[0]), abs=1e-12)
    assert isinstance(wrap_angle(np.float64(1.0)), float)
    assert isinstance(wrap_angle(3), float)
    # pi is kept, -pi and every odd multiple of pi map to +pi.
    for a in (math.pi, -math.pi, 3 * math.pi, -3 * math.pi):
        assert wrap_angle(a) == pytest.approx(math.pi, abs=1e-12)
        assert wrap_angle(np.array([a]))[0] == pytest.approx(math.pi, abs=1e-12)
    assert wrap_angle(0.5 * math.pi + TAU) == pytest.approx(0.5 * math.pi, abs=1e-12)
    assert wrap_angle(-0.5 * math.pi - TAU) == pytest.approx(-0.5 * math.pi, abs=1e-12)
    # Just below -pi wraps to just below +pi.
    assert wrap_angle(-math.pi - 1e-3) == pytest.approx(math.pi - 1e-3, abs=1e-12)
    # The 2-D shape of an array is kept.
    assert wrap_angle(np.zeros((4, 3))).shape == (4, 3)


# --------------------------------------------------------------------------- rotations


def test_rotate_xy_by_a_quarter_turn_and_back():
    x, y = rotate_xy(1.0, 0.0, math.pi / 2)
    assert isinstance(x, float) and isinstance(y, float)
    assert (x, y) == (pytest.approx(0.0, abs=1e-15), pytest.approx(1.0))
    x, y = rotate_xy(0.0, 1.0, math.pi / 2)
    assert (x, y) == (pytest.approx(-1.0), pytest.approx(0.0, abs=1e-15))
    x, y = rotate_xy(2.0, -3.0, math.pi)
    assert (x, y) == (pytest.approx(-2.0), pytest.approx(3.0))
    rng = np.random.default_rng(7)
    for _ in range(20):
        px, py, yaw = rng.uniform(-5.0, 5.0, 3)
        qx, qy = rotate_xy(px, py, yaw)
        assert math.hypot(qx, qy) == pytest.approx(math.hypot(px, py), rel=1e-12)
        back = rotate_xy(qx, qy, -yaw)
        np.testing.assert_allclose(back, (px, py), atol=1e-12)


def test_rotate_xy_on_arrays_is_elementwise():
    yaw = np.array([0.0, math.pi / 2, math.pi, -math.pi / 2])
    x, y = rotate_xy(np.ones(4), np.zeros(4), yaw)
    np.testing.assert_allclose(x, [1.0, 0.0, -1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(y, [0.0, 1.0, 0.0, -1.0], atol=1e-15)


def test_rotate_planar_keeps_the_z_rotation_and_inverts_by_minus_yaw():
    v = np.array([3.0, 4.0, 0.7])
    np.testing.assert_allclose(rotate_planar(v, math.pi / 2), [-4.0, 3.0, 0.7], atol=1e-15)
    for yaw in np.linspace(-3.0, 3.0, 7):
        r = rotate_planar(v, yaw)
        assert r.shape == (3,)
        assert r[2] == 0.7
        assert np.linalg.norm(r[:2]) == pytest.approx(5.0, rel=1e-12)
        np.testing.assert_allclose(rotate_planar(r, -yaw), v, atol=1e-12)


def test_rotate_planar_rows_match_single_vectors():
    rng = np.random.default_rng(11)
    rows = rng.uniform(-2.0, 2.0, (6, 3))
    yaws = rng.uniform(-math.pi, math.pi, 6)
    out = rotate_planar(rows, yaws)
    assert out.shape == (6, 3)
    for row, yaw, got in zip(rows, yaws, out, strict=True):
        np.testing.assert_allclose(got, rotate_planar(row, float(yaw)), atol=1e-15)
    # One yaw for every row.
    same = rotate_planar(rows, 0.4)
    for row, got in zip(rows, same, strict=True):
        np.testing.assert_allclose(got, rotate_planar(row, 0.4), atol=1e-15)
    # The input is not modified.
    copy = rows.copy()
    rotate_planar(rows, yaws)
    np.testing.assert_array_equal(rows, copy)


# --------------------------------------------------------------------------- pose_difference


def test_pose_difference_wraps_the_yaw_only():
    d = pose_difference([1.0, 2.0, 3.0], [0.5, -1.0, -3.0])
    np.testing.assert_allclose(d, [0.5, 3.0, 6.0 - TAU], atol=1e-15)
    assert -math.pi < d[2] <= math.pi
    # Across the +-pi seam the difference is small, not about 2 pi.
    d = pose_difference([0.0, 0.0, math.pi - 0.1], [0.0, 0.0, -math.pi + 0.1])
    assert d[2] == pytest.approx(-0.2, abs=1e-12)
    # x and y are not wrapped, however large.
    d = pose_difference([100.0, -50.0, 0.0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(d, [100.0, -50.0, 0.0])


def test_pose_difference_on_rows_and_inputs_untouched():
    a = np.array([[1.0, 1.0, 3.0], [0.0, 0.0, -3.0], [2.0, 0.0, 0.1]])
    b = np.array([[0.0, 0.0, -3.0], [0.0, 0.0, 3.0], [1.0, 1.0, 0.2]])
    a0, b0 = a.copy(), b.copy()
    d = pose_difference(a, b)
    np.testing.assert_allclose(d[:, :2], a[:, :2] - b[:, :2], atol=1e-15)
    np.testing.assert_allclose(d[:, 2], [6.0 - TAU, TAU - 6.0, -0.1], atol=1e-12)
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(b, b0)
