"""Frames of the momentum observer's output (paper Sec. IV-D, eq. 1): wrenches about a
point, the ground normal from the footholds, the planar wrench in the heading frame of F_B.

Pure functions on floats, lists and small arrays (no Context), used by
:class:`guide_diagram.estimation.momentum_observer.MomentumObserver`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from guide_diagram.robot.locomotion.ground import plane_fit

_Z_W = (0.0, 0.0, 1.0)


def wrench_about_point(p_WP: np.ndarray, p_WF: np.ndarray, f_W: np.ndarray) -> np.ndarray:
    """Wrench [force; torque about P] (6) of point forces f_W (n×3) applied at p_WF (n×3)."""
    p_WF = np.reshape(p_WF, (-1, 3))
    f_W = np.reshape(f_W, (-1, 3))
    out = np.empty(6)
    out[:3] = f_W.sum(axis=0)
    out[3:] = np.cross(p_WF - p_WP, f_W).sum(axis=0)
    return out


# --------------------------------------------------------------------------------------
# Ground normal and output frame.
# --------------------------------------------------------------------------------------


def ground_normal_from_footholds(footholds: np.ndarray | Sequence[Sequence[float]]) -> list:
    """Upward unit normal (3-list) of the least-squares plane z = a + b x + c y through the
    footholds (n×3, F_W): :math:`n \\propto (-b, -c, 1)`, the plane (and the collinearity
    test) of :func:`guide_diagram.locomotion.ground.fit_ground_plane`, the trot controller's.

    The footholds are the foot-frame origins (sphere centres) of the last stance of each
    foot, so the plane is parallel to the ground the robot stands on. Fewer than three or
    collinear footholds give z_W. :func:`ground_normal_flat` takes them as one flat list.
    """
    rows = footholds.tolist() if isinstance(footholds, np.ndarray) else list(footholds)
    if any(len(r) != 3 for r in rows):
        return list(_Z_W)
    return ground_normal_flat([c for r in rows for c in r])


def ground_normal_flat(flat: Sequence[float]) -> list:
    """:func:`ground_normal_from_footholds` of footholds given as [x0, y0, z0, x1, ...]."""
    fit = plane_fit(flat)
    if fit is None:  # fewer than 3 or collinear (fit_ground_plane's threshold)
        return list(_Z_W)
    b, c = fit[3], fit[4]
    k = 1.0 / math.sqrt(1.0 + b * b + c * c)
    return [-b * k, -c * k, k]


def planar_wrench_in_heading_frame(
    force_W: np.ndarray, torque_W: np.ndarray, yaw: float
) -> np.ndarray:
    """(f_x, f_y, tau_z) of a wrench in the gravity-aligned heading frame of yaw ``yaw``.

    ``torque_W`` must already be taken about the point the planar wrench refers to (the origin
    of F_B for w_hat and w_true). Rotating about z_W leaves tau_z unchanged.

    .. math::

        \\begin{bmatrix} f_x \\\\ f_y \\end{bmatrix}_H = R_z(\\psi)^T
        \\begin{bmatrix} f_x \\\\ f_y \\end{bmatrix}_W
    """
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array(
        [c * force_W[0] + s * force_W[1], -s * force_W[0] + c * force_W[1], torque_W[2]]
    )


def planar_wrench_at_base(
    w_com: Sequence[float], p_WG: Sequence[float], p_WB: Sequence[float], yaw: float
) -> list[float]:
    """(f_x, f_y, tau_z) of w_com = [f_W; tau_G] moved to O_B (tau_B = tau_G + (p_WG - p_WB)
    × f) and expressed in the heading frame of yaw ``yaw`` (scalar arithmetic)."""
    fx, fy, _, _, _, tz = w_com
    tz += (p_WG[0] - p_WB[0]) * fy - (p_WG[1] - p_WB[1]) * fx  # z of (p_WG - p_WB) × f
    c, s = math.cos(yaw), math.sin(yaw)
    return [c * fx + s * fy, -s * fx + c * fy, tz]


def yaw_of_quaternion(qw: float, qx: float, qy: float, qz: float) -> float:
    """Heading angle of the rotation of quaternion (qw, qx, qy, qz), any norm > 0: the
    :func:`yaw_of_rotation` of its matrix, atan2(R_10, R_00) [rad]."""
    return math.atan2(2.0 * (qx * qy + qw * qz), qw * qw + qx * qx - qy * qy - qz * qz)


def yaw_of_rotation(R_WB: np.ndarray) -> float:
    """Heading angle of F_B: the yaw of its x axis projected on the horizontal plane [rad]."""
    return float(math.atan2(R_WB[1][0], R_WB[0][0]))
