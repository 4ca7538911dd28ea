"""Tests of guide_diagram.robot.locomotion.ground."""


import numpy as np
import pytest

from guide_diagram.robot.locomotion.ground import fit_ground_plane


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


def test_plane_fit_recovers_a_plane_and_refuses_collinear_points():
    """The shared plain-float fit (controller and observer): an exact plane's slopes and
    mean height; None for collinear points or fewer than three."""
    from guide_diagram.robot.locomotion.ground import plane_fit

    pts = [(0.3, 0.2), (0.3, -0.2), (-0.3, 0.2), (-0.4, -0.2)]
    flat = [v for x, y in pts for v in (x, y, 0.1 + 0.15 * x - 0.05 * y)]
    x0, y0, z0, b, c = plane_fit(flat)
    assert (b, c) == pytest.approx((0.15, -0.05), abs=1e-12)
    assert z0 == pytest.approx(0.1 + 0.15 * x0 - 0.05 * y0, abs=1e-12)
    assert plane_fit([0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 2.0, 2.0, 0.0]) is None
    assert plane_fit([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]) is None
