"""Tests of guide_diagram.robot.locomotion.force_distribution."""


import numpy as np
import pytest

from guide_diagram.robot.locomotion.force_distribution import (
    distribute_wrench,
    pyramid_edges,
    tangent_basis,
    wrench_matrix,
)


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
