r"""Distribution of a desired body wrench over the stance feet, inside friction pyramids.

Pure functions, no Drake system: the stance controller
(:mod:`guide_diagram.robot.locomotion.trot_controller`) calls :func:`distribute_wrench` every tick.

With the contact points :math:`r_i` (relative to the CoM, expressed in F_W) of the stance
feet, the ground reaction forces :math:`f_i` give the wrench about the CoM

.. math::

    w = \begin{bmatrix} \sum_i f_i \\ \sum_i r_i \times f_i \end{bmatrix} = A f .

Each force is parameterised by the non-negative weights :math:`\beta_{ik}` of the four edges
of a friction pyramid around the ground normal :math:`n` with tangents :math:`t_1, t_2`,

.. math::

    f_i = \sum_{k=1}^{4} \beta_{ik} e_k, \quad
    e_{1,2} = n \pm \mu t_1, \; e_{3,4} = n \pm \mu t_2, \quad
    \beta_{ik} \ge \beta_{\min} = f_{\min} / 4,

so every feasible :math:`\beta` gives a force with a normal component of at least
:math:`f_{\min}` and :math:`|f \cdot t_j| \le \mu\, f \cdot n` (the pyramid is inscribed in
the cone of coefficient :math:`\sqrt{2}\mu`). The weights solve the bounded least-squares
problem

.. math::

    \min_{\beta \ge \beta_{\min}} \; \lVert S (A E \beta - w_d) \rVert^2
    + \lambda \lVert \beta \rVert^2 ,

a non-negative least-squares problem after the shift :math:`\beta = \beta_{\min} + \beta'`,
solved exactly by the Lawson–Hanson active-set method (``scipy.optimize.nnls``, about
20 us for four feet): no MathematicalProgram per tick. When the requested wrench is
reachable the solution meets it up to the small regularisation :math:`\lambda`; when it is
not (two stance feet cannot make a moment about the line through them), it is the closest
reachable wrench in the weighted norm :math:`S`. With two stance feet (a trot pair) the
moment about the line :math:`d` through them is fixed by their total force,
:math:`d \cdot M = d \cdot (r_1 \times F)`; the controller keeps it consistent by leaning
(footholds offset against a sustained horizontal force, :mod:`.swing`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import nnls

try:  # the compiled Lawson-Hanson solver without the wrapper's checks (about 30 us a call)
    from scipy.optimize._slsqplib import nnls as _nnls_raw

    def _nnls(A: np.ndarray, b: np.ndarray) -> np.ndarray:
        x, _, info = _nnls_raw(A, b, 3 * A.shape[1])
        if info == 3:
            raise RuntimeError("nnls: maximum number of iterations reached")
        return x

    _nnls(np.eye(2), np.array([1.0, -1.0]))  # the private signature still holds
except Exception:  # pragma: no cover - other SciPy versions

    def _nnls(A: np.ndarray, b: np.ndarray) -> np.ndarray:
        return nnls(A, b)[0]

#: Default ground normal (F_W).
UP = np.array([0.0, 0.0, 1.0])
#: Default weights of the (force, moment) rows: 1 N weighs like 0.1 N m.
DEFAULT_WEIGHTS = np.array([1.0, 1.0, 1.0, 10.0, 10.0, 10.0])


def skew(r: np.ndarray) -> np.ndarray:
    """The cross-product matrix [r]x with [r]x f = r x f."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _basis(normal: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    nx, ny, nz = (float(a) for a in normal)
    k = 1.0 / math.sqrt(nx * nx + ny * ny + nz * nz)
    nx, ny, nz = nx * k, ny * k, nz * k
    tx, ty, tz = 1.0 - nx * nx, -nx * ny, -nx * nz  # x_W projected on the tangent plane
    if tx < 1e-9:  # n along x_W: project y_W instead
        tx, ty, tz = -ny * nx, 1.0 - ny * ny, -ny * nz
    k = 1.0 / math.sqrt(tx * tx + ty * ty + tz * tz)
    tx, ty, tz = tx * k, ty * k, tz * k
    t2 = (ny * tz - nz * ty, nz * tx - nx * tz, nx * ty - ny * tx)
    return (nx, ny, nz), (tx, ty, tz), t2


def tangent_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (t1, t2) with (t1, t2, n) right-handed; t1 is along x_W projected."""
    _, t1, t2 = _basis(normal)
    return np.array(t1), np.array(t2)


def pyramid_edges(normal: np.ndarray, mu: float) -> np.ndarray:
    """3 x 4 matrix of the friction-pyramid edges n +- mu t1, n +- mu t2 (unit normal part)."""
    if not mu > 0:
        raise ValueError(f"mu must be > 0, got {mu}")
    n, t1, t2 = _basis(normal)
    return np.array(
        [
            [n[k] + mu * t1[k], n[k] - mu * t1[k], n[k] + mu * t2[k], n[k] - mu * t2[k]]
            for k in range(3)
        ]
    )


_EDGE_CACHE: dict[tuple[float, float, float, float], np.ndarray] = {}


def _edges_cached(normal: np.ndarray, mu: float) -> np.ndarray:
    """pyramid_edges for the last few (normal, mu) (the ground estimate changes rarely)."""
    key = (float(normal[0]), float(normal[1]), float(normal[2]), float(mu))
    E = _EDGE_CACHE.get(key)
    if E is None:
        if len(_EDGE_CACHE) > 64:
            _EDGE_CACHE.clear()
        E = _EDGE_CACHE[key] = pyramid_edges(normal, mu)
    return E


def wrench_matrix(r: np.ndarray) -> np.ndarray:
    """6 x 3n map A from stacked forces to (force, moment about the CoM); r is n x 3."""
    r = np.atleast_2d(r)
    return np.vstack([np.hstack([np.eye(3)] * len(r)), np.hstack([skew(ri) for ri in r])])


def distribute_wrench(
    r: np.ndarray,
    stance: np.ndarray,
    wrench: np.ndarray,
    normal: np.ndarray = UP,
    mu: float = 0.5,
    weights: np.ndarray = DEFAULT_WEIGHTS,
    f_min: float = 5.0,
    regularization: float = 1e-4,
) -> np.ndarray:
    """Ground reaction forces (4 x 3, F_W, N) of the feet realising ``wrench`` about the CoM.

    Args:
        r: 4 x 3 contact points relative to the CoM (m, F_W), order LF RF LH RH.
        stance: 4 flags; swing feet get zero force.
        wrench: desired (force, moment) about the CoM, 6 (N, N m, F_W), gravity included.
        normal: ground normal (F_W) the pyramids are built around.
        mu: pyramid coefficient (<= the real friction / sqrt(2) to stay inside the cone).
        weights: diagonal of S, the weights of the wrench rows.
        f_min: least normal force of a stance foot (N), >= 0.
        regularization: lambda, the weight of the edge forces' squared norm.
    """
    r = np.asarray(r, float)
    stance = np.asarray(stance, bool)
    if r.shape != (4, 3):
        raise ValueError(f"r must be 4 x 3, got {r.shape}")
    if stance.shape != (4,):
        raise ValueError(f"stance must have 4 flags, got {stance.shape}")
    if f_min < 0:
        raise ValueError(f"f_min must be >= 0, got {f_min}")
    f = np.zeros((4, 3))
    legs = np.flatnonzero(stance)
    if legs.size == 0:
        return f
    E = _edges_cached(normal, mu)
    n_beta = 4 * legs.size
    M = np.zeros((6 + n_beta, n_beta))
    R = r[legs]
    rx, ry, rz = R[:, 0:1], R[:, 1:2], R[:, 2:3]
    M[0:3].reshape(3, legs.size, 4)[:] = E[:, None, :]
    M[3] = (ry * E[2] - rz * E[1]).ravel()  # moments r x e_k of the edges
    M[4] = (rz * E[0] - rx * E[2]).ravel()
    M[5] = (rx * E[1] - ry * E[0]).ravel()
    beta_min = f_min / 4.0
    S = np.asarray(weights, float)
    rhs = np.empty(6 + n_beta)
    rhs[:6] = S * (np.asarray(wrench, float) - beta_min * M[:6].sum(axis=1))
    M[:6] *= S[:, None]
    sqrt_reg = math.sqrt(regularization)
    np.fill_diagonal(M[6:], sqrt_reg)
    rhs[6:] = -sqrt_reg * beta_min
    beta = _nnls(M, rhs)
    beta = beta.reshape(-1, 4) + beta_min
    f[legs] = beta @ E.T
    return f
