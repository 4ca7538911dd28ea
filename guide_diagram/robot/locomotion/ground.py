r"""Ground estimate from the robot's own footholds (no terrain map).

A real robot does not know the terrain; it knows where its stance feet are. The controller
keeps the last contact point of each foot (updated while the leg is in stance) and fits the
plane

.. math::

    z = a + b\,(x - \bar x) + c\,(y - \bar y)

through the four points by least squares (:math:`\bar x, \bar y` their centroid). The plane
gives the ground height under the base (body-height target), under a planned foothold
(swing-foot target) and the ground normal :math:`n \propto (-b, -c, 1)` (friction pyramids
and the body-pitch target on slopes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GroundPlane:
    """z = a + b (x - x0) + c (y - y0) in F_W (m)."""

    a: float
    b: float
    c: float
    x0: float
    y0: float

    def height(self, x: float, y: float) -> float:
        """Ground height (m) at (x, y) in F_W."""
        return self.a + self.b * (x - self.x0) + self.c * (y - self.y0)

    @property
    def normal(self) -> np.ndarray:
        """Upward unit normal in F_W."""
        k = 1.0 / math.sqrt(1.0 + self.b * self.b + self.c * self.c)
        return np.array([-self.b * k, -self.c * k, k])

    @property
    def gradient(self) -> np.ndarray:
        """(dz/dx, dz/dy) in F_W."""
        return np.array([self.b, self.c])


def plane_fit(flat: list[float]) -> tuple[float, float, float, float, float] | None:
    """Least-squares plane z = z0 + b (x - x0) + c (y - y0) through points given flat as
    [x0, y0, z0, x1, ...] (plain floats: run every tick on four points, where numpy's
    per-call cost dominates). Returns (x0, y0, z0, b, c), or None when the points are
    collinear or fewer than 3."""
    n = len(flat) // 3
    if n < 3:
        return None
    x0 = y0 = z0 = 0.0
    for k in range(0, 3 * n, 3):
        x0 += flat[k]
        y0 += flat[k + 1]
        z0 += flat[k + 2]
    x0, y0, z0 = x0 / n, y0 / n, z0 / n
    # Centred normal equations: z0 is the mean height, (b, c) solve a 2 x 2 system.
    sxx = syy = sxy = sxz = syz = 0.0
    for k in range(0, 3 * n, 3):
        dx, dy, z = flat[k] - x0, flat[k + 1] - y0, flat[k + 2]
        sxx += dx * dx
        syy += dy * dy
        sxy += dx * dy
        sxz += dx * z
        syz += dy * z
    det = sxx * syy - sxy * sxy
    if det < 1e-10:
        return None
    return x0, y0, z0, (syy * sxz - sxy * syz) / det, (sxx * syz - sxy * sxz) / det


def fit_ground_plane(points: np.ndarray) -> GroundPlane:
    """Least-squares plane through >= 3 contact points (n x 3, F_W, m), not all collinear."""
    P = np.asarray(points, float)
    if P.ndim != 2 or P.shape[1] != 3 or P.shape[0] < 3:
        raise ValueError(f"points must be n x 3 with n >= 3, got {P.shape}")
    fit = plane_fit(P.ravel().tolist())
    if fit is None:
        raise ValueError("points must not be collinear")
    x0, y0, z0, b, c = fit
    return GroundPlane(z0, b, c, x0, y0)
