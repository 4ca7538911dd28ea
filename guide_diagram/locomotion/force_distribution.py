r"""Distribution of a desired body wrench over the stance feet, inside friction pyramids.

Pure functions, no Drake system: the stance controller
(:mod:`guide_diagram.locomotion.controller`) calls :func:`distribute_wrench` every tick.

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
:math:`d \cdot M = d \cdot (r_1 \times F)`; its row is down-weighted by ``line_weight`` so
that an unreachable moment there does not bend the force (the other pair corrects it half a
period later).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import nnls

#: Default ground normal (F_W).
UP = np.array([0.0, 0.0, 1.0])
#: Default weights of the (force, moment) rows: 1 N weighs like 0.1 N m.
DEFAULT_WEIGHTS = np.array([1.0, 1.0, 1.0, 10.0, 10.0, 10.0])


def skew(r: np.ndarray) -> np.ndarray:
    """The cross-product matrix [r]x with [r]x f = r x f."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def tangent_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (t1, t2) with (t1, t2, n) right-handed; t1 is along x_W projected."""
    nx, ny, nz = (float(a) for a in normal)
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    nx, ny, nz = nx / norm, ny / norm, nz / norm
    t = (1.0 - nx * nx, -nx * ny, -nx * nz)
    if t[0] < 1e-9:  # n along x: use y projected instead
        t = (-ny * nx, 1.0 - ny * ny, -ny * nz)
    tn = math.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
    t1 = np.array(t) / tn
    t2 = np.array(
        [ny * t1[2] - nz * t1[1], nz * t1[0] - nx * t1[2], nx * t1[1] - ny * t1[0]]
    )
    return t1, t2


def pyramid_edges(normal: np.ndarray, mu: float) -> np.ndarray:
    """3 x 4 matrix of the friction-pyramid edges n +- mu t1, n +- mu t2 (unit normal part)."""
    if not mu > 0:
        raise ValueError(f"mu must be > 0, got {mu}")
    n = np.asarray(normal, float)
    n = n / math.sqrt(float(n @ n))
    t1, t2 = tangent_basis(n)
    return np.column_stack([n + mu * t1, n - mu * t1, n + mu * t2, n - mu * t2])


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
    line_weight: float = 1.0,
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
        line_weight: with two stance feet, the factor on the weight of the moment component
            along the line through them (which only their total force can make).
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
    E = pyramid_edges(normal, mu)
    n_beta = 4 * legs.size
    AE = np.empty((6, n_beta))
    for j, i in enumerate(legs):
        AE[:3, 4 * j : 4 * j + 4] = E
        AE[3:, 4 * j : 4 * j + 4] = skew(r[i]) @ E
    beta_min = f_min / 4.0
    b = np.asarray(wrench, float) - AE.sum(axis=1) * beta_min
    S = np.diag(np.asarray(weights, float))
    if legs.size == 2 and line_weight != 1.0:
        # Two point feet cannot make a moment about the line through them that differs from
        # the one their total force makes: down-weight that component instead of bending the
        # force to chase it.
        d = r[legs[1]] - r[legs[0]]
        d = d / math.sqrt(float(d @ d))
        S[3:, 3:] = S[3:, 3:] @ (np.eye(3) - (1.0 - line_weight) * np.outer(d, d))
    M = np.vstack([S @ AE, np.sqrt(regularization) * np.eye(n_beta)])
    rhs = np.concatenate([S @ b, -np.sqrt(regularization) * beta_min * np.ones(n_beta)])
    beta, _ = nnls(M, rhs)
    beta = beta.reshape(-1, 4) + beta_min
    f[legs] = beta @ E.T
    return f
