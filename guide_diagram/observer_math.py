"""Pure functions of the momentum-based wrench observer (paper Sec. IV-D); no Context.

:class:`guide_diagram.momentum_observer.MomentumObserver` is the LeafSystem around them; the
equations and the modelling choices are in that module's docstring. Everything here is plain
arithmetic on floats, lists and small arrays, tested against closed forms without a plant.
The per-tick functions take and return Python floats and lists: on 3- and 6-vectors numpy's
per-call cost is several times the arithmetic.

Discrete observer (period dt_k between ticks k-1 and k; dt_k = the period unless the plant's
step does not divide it, see :func:`elapsed_plant_time`). With the integral estimate
:math:`\\rho_k = \\mu_0 + \\sum_{j=1}^{k} dt_j (h_j + \\hat w_{j-1})`:

.. math::

    \\rho_k = \\rho_{k-1} + dt_k\\, (h_k + \\hat w_{k-1}), \\qquad
    \\hat w_k = K_o (\\mu_k - \\rho_k), \\qquad \\rho_0 = \\mu_0,\\ \\hat w_0 = 0,

the rectangle rule of :math:`\\int (h + \\hat w)` with each term held over the step it acts
on. For a true wrench w and an exact h this is
:math:`\\hat w_k = (1 - dt_k K_o)\\, \\hat w_{k-1} + dt_k K_o\\, w_k`
(:func:`observer_linear_model`), for a constant period
:math:`\\hat w_k = w (1 - (1 - dt K_o)^k)` (:func:`step_response`), and the steady state
is exact for any sequence of dt_k.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction

import numpy as np
from pydrake.systems.primitives import LinearSystem

SINGULAR_DET = 1e-5  # |det J| below which a leg counts as singular [m^3]
DAMPING_SQ = 4e-4  # lambda^2 of the damped least-squares fallback, lambda = 0.02 m [m^2]
_Z_W = (0.0, 0.0, 1.0)


# --------------------------------------------------------------------------------------
# The discrete observer.
# --------------------------------------------------------------------------------------


def observer_update(
    rho_prev: Sequence[float],
    w_prev: Sequence[float],
    mu: Sequence[float],
    h: Sequence[float],
    gain: float | Sequence[float],
    dt: float,
) -> tuple[list[float], list[float]]:
    """One tick k: :math:`\\rho_k = \\rho_{k-1} + dt (h_k + \\hat w_{k-1})`,
    :math:`\\hat w_k = K_o (\\mu_k - \\rho_k)`; returns (w_hat_k, rho_k) as 6-lists.

    rho (integral estimate) and mu (measured centroidal momentum) in N·s, N·m·s; h (gravity
    + ground reactions over the step that led to mu_k) and w_hat in N, N·m; K_o ``gain``
    scalar or 6 diagonal entries [1/s]; dt the plant time between ticks k-1 and k [s].
    """
    rho = [r + dt * (a + b) for r, a, b in zip(rho_prev, h, w_prev, strict=True)]
    if isinstance(gain, float | int):
        return [gain * (m - r) for m, r in zip(mu, rho, strict=True)], rho
    return [g * (m - r) for g, m, r in zip(gain, mu, rho, strict=True)], rho


def step_response(gain: float, period: float, k: int | np.ndarray) -> np.ndarray:
    """Fraction of a constant wrench read after k ticks: :math:`1 - (1 - dt K_o)^k`
    (:math:`\\approx 1 - e^{-K_o t}` up to O(dt K_o))."""
    return 1.0 - (1.0 - gain * period) ** np.asarray(k, dtype=float)


def elapsed_plant_time(
    t: float, period: float, plant_step: float, sampled_output_ports: bool = True
) -> float:
    """Plant time covered by the states an observer ticking every ``period`` reads at
    t - period and at t [s].

    A consumer's update at t reads the state after N(t) steps of a plant of step h: those
    at or before t with sampled output ports (Drake's default), N = floor(t/h) + 1, those
    strictly before t without, N = ceil(t/h). The period when h divides it (or h = 0); else
    it alternates (2.5 ms ticks on a 1 ms plant: 2, 3, 2, 3 ms), and integrating h + w_hat
    over it keeps the observer exact.
    """
    if not plant_step > 0:
        return period
    ratio = period / plant_step
    if abs(ratio - round(ratio)) < 1e-9:
        return period

    def steps(time: float) -> int:
        if time < 0:
            return 0
        if sampled_output_ports:
            return math.floor(time / plant_step + 1e-6) + 1
        return math.ceil(time / plant_step - 1e-6)

    return (steps(t) - steps(t - period)) * plant_step


def plant_steps_cycle(
    period: float, plant_step: float, sampled_output_ports: bool = True
) -> list[float]:
    """:func:`elapsed_plant_time` of tick k as ``cycle[k % n]``, n the denominator of
    period / plant_step ([period] when the step divides the period or is 0). 2.5 ms on a
    1 ms plant with sampled ports: [3 ms, 2 ms], ticks 1, 2, 3, 4 cover 2, 3, 2, 3 ms."""
    if not plant_step > 0:
        return [period]
    n = Fraction(period / plant_step).limit_denominator(1000).denominator
    if n == 1:
        return [period]
    return [
        elapsed_plant_time(k * period, period, plant_step, sampled_output_ports)
        for k in range(n, 2 * n)
    ]


def observer_linear_model(gain: float | Sequence[float] = 5.0, period: float = 0.001):
    """Discrete state-space model of the observer from the true to the estimated wrench.

    .. math::

        x_{k+1} = (I - dt K_o) x_k + dt K_o w_k, \\qquad \\hat w_k = x_k

    (6 inputs, 6 states, 6 outputs; exact for :func:`observer_update` with a constant period
    on a plant whose h is modelled exactly). Returned as a Drake ``LinearSystem`` with
    ``time_period = period``, for Bode plots and ``Linearize``-style analysis.
    """
    K = np.diag(np.broadcast_to(np.asarray(gain, dtype=float), (6,)))
    check_gain(np.diag(K), period)
    A = np.eye(6) - period * K
    B = period * K
    return LinearSystem(A, B, np.eye(6), np.zeros((6, 6)), period)


def check_gain(gain: np.ndarray, period: float) -> None:
    """Raises ValueError unless period > 0, K_o > 0 and K_o dt < 1 (monotone response)."""
    if not period > 0:
        raise ValueError(f"period must be > 0 (got {period})")
    if np.any(~np.isfinite(gain)) or np.any(gain <= 0):
        raise ValueError(f"gain must be > 0 (got {gain})")
    if np.any(gain * period >= 1.0):
        raise ValueError(
            f"gain * period must be < 1 for a monotone discrete response (got {gain * period})"
        )


def check_options(
    gain: float,
    period: float,
    foot_contact_offset: float,
    leg_dynamics: str,
    contact_legs: str,
    contact_force_min: float,
    joint_limit_margin: float,
) -> None:
    """Raises ValueError on an invalid MomentumObserver option (see its Args)."""
    check_gain(np.full(6, float(gain)), period)
    if not np.isfinite(foot_contact_offset) or foot_contact_offset < 0:
        raise ValueError(f"foot_contact_offset must be >= 0 (got {foot_contact_offset})")
    if leg_dynamics not in ("gravity", "full"):
        raise ValueError(f"leg_dynamics must be 'gravity' or 'full' (got {leg_dynamics!r})")
    if contact_legs not in ("stance", "fused", "all"):
        raise ValueError(f"contact_legs must be 'stance', 'fused' or 'all' (got {contact_legs!r})")
    if not contact_force_min >= 0:
        raise ValueError(f"contact_force_min must be >= 0 (got {contact_force_min})")
    if not joint_limit_margin >= 0:
        raise ValueError(f"joint_limit_margin must be >= 0 (got {joint_limit_margin})")


# --------------------------------------------------------------------------------------
# Ground reaction forces from joint torques.
# --------------------------------------------------------------------------------------


def solve_transposed_3x3(J: Sequence[Sequence[float]], b: Sequence[float]) -> list | None:
    """f with J^T f = b for a 3×3 J given as nested lists, by cofactors (scalar Python,
    about 10× cheaper than numpy on 3×3); None when |det J| <= 1e-5 m³.

    With the rows r_i of J and c_0 = r_1 × r_2, c_1 = r_2 × r_0, c_2 = r_0 × r_1:
    J^{-1} = [c_0 c_1 c_2] / det J, so f_k = c_k · b / det J.
    """
    (a0, a1, a2), (b0, b1, b2), (d0, d1, d2) = J
    c00, c01, c02 = b1 * d2 - b2 * d1, b2 * d0 - b0 * d2, b0 * d1 - b1 * d0
    det = a0 * c00 + a1 * c01 + a2 * c02
    if abs(det) <= SINGULAR_DET:
        return None
    c10, c11, c12 = d1 * a2 - d2 * a1, d2 * a0 - d0 * a2, d0 * a1 - d1 * a0
    c20, c21, c22 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    x, y, z = b
    return [
        (c00 * x + c01 * y + c02 * z) / det,
        (c10 * x + c11 * y + c12 * z) / det,
        (c20 * x + c21 * y + c22 * z) / det,
    ]


def foot_force_from_torques(
    J_leg: np.ndarray,
    tau_leg: np.ndarray,
    tau_g_leg: np.ndarray,
    bias_leg: np.ndarray | None = None,
) -> np.ndarray:
    """Ground reaction force on a stance foot from its leg's joint torques.

    Solves :math:`J^T f = b = C v - \\tau_g - \\tau` (C v omitted when ``bias_leg`` is None),
    exactly when :math:`|\\det J| > 10^{-5}` m³, else by damped least squares
    :math:`f = (J J^T + \\lambda^2 I)^{-1} J b`, :math:`\\lambda = 0.02` m, which keeps the
    force bounded (about :math:`|b| / 2\\lambda`). ``J_leg``: the 3×3 translational Jacobian
    of the contact point in F_W w.r.t. the leg's joint speeds [m/rad]; ``tau_leg`` the applied
    joint torques, ``tau_g_leg`` the generalized gravity forces (Drake's sign), ``bias_leg``
    C v (or M v̇ + C v) [N·m]. Batched: a leading leg axis on every argument (n×3×3, n×3).
    Returns f (3 or n×3), the force of the ground on the foot in F_W [N].
    """
    J = np.asarray(J_leg, dtype=float)
    b = -np.asarray(tau_leg, dtype=float) - tau_g_leg
    if bias_leg is not None:
        b = b + bias_leg
    Jt = np.swapaxes(J, -1, -2)
    singular = np.abs(np.linalg.det(J)) <= SINGULAR_DET
    if not np.any(singular):
        return np.linalg.solve(Jt, b[..., None])[..., 0]
    # Damped least squares where singular (and an identity placeholder in the exact solve).
    A = J @ Jt + DAMPING_SQ * np.eye(3)
    damped = np.linalg.solve(A, (J @ b[..., None]))[..., 0]
    Jt_safe = np.where(singular[..., None, None], np.eye(3), Jt)
    exact = np.linalg.solve(Jt_safe, b[..., None])[..., 0]
    return np.where(singular[..., None], damped, exact)


def leg_forces(
    J: Sequence[Sequence[Sequence[float]]], b: Sequence[Sequence[float]]
) -> tuple[list[list[float]], list[bool]]:
    """Ground reaction forces of several legs, J_i^T f_i = b_i (J_i 3×3, b_i 3, lists).

    Returns (forces, regular): per leg the exact :func:`solve_transposed_3x3` force when
    |det J_i| > 1e-5 m³ (regular), else the damped least-squares force of
    :func:`foot_force_from_torques`.
    """
    forces, regular = [], []
    for J_i, b_i in zip(J, b, strict=True):
        f = solve_transposed_3x3(J_i, b_i)
        regular.append(f is not None)
        if f is None:
            f = foot_force_from_torques(np.array(J_i), -np.asarray(b_i), np.zeros(3)).tolist()
        forces.append(f)
    return forces, regular


def counted_legs(
    mode: str,
    flags: Sequence[bool],
    forces: Sequence[Sequence[float]],
    regular: Sequence[bool],
    at_stop: Sequence[bool],
    normal: Sequence[float],
    force_min: float,
) -> list[bool]:
    """Which reconstructed legs enter h (one bool per leg of ``forces``).

    A leg at a joint stop never counts (the stop's torque is not in the commanded torques).
    ``"stance"``: the legs the schedule's ``flags`` put in stance; ``"all"``: every leg;
    ``"fused"``: the stance legs plus a swing leg that pushes on the ground by more than
    ``force_min`` along ``normal`` with a regular Jacobian (an early touch-down; a straight
    swing leg or a pull is joint-limit or model error).
    """
    nx, ny, nz = normal
    out = []
    for flag, (f0, f1, f2), ok, stop in zip(flags, forces, regular, at_stop, strict=True):
        if stop or (mode == "stance" and not flag):
            out.append(False)
        elif mode == "fused" and not flag:
            out.append(ok and f0 * nx + f1 * ny + f2 * nz >= force_min)
        else:
            out.append(True)
    return out


def at_joint_stops(
    q: Sequence[float],
    limits: Sequence[tuple[Sequence[int], Sequence[float], Sequence[float]]],
) -> list[bool]:
    """Per leg (rows, lower, upper): whether some q[rows[j]] < lower[j] or > upper[j]
    (the leg is at a joint stop, whose torque the commanded torques do not show)."""
    out = []
    for rows, lower, upper in limits:
        stop = False
        for j, lo, hi in zip(rows, lower, upper, strict=True):
            if not lo <= q[j] <= hi:
                stop = True
                break
        out.append(stop)
    return out


def centroidal_h(
    h_gravity: Sequence[float],
    p_WG: Sequence[float],
    points: Sequence[Sequence[float]],
    forces: Sequence[Sequence[float]],
    counted: Sequence[bool] | None = None,
) -> list[float]:
    """:math:`h = [m g; 0] + \\sum_i [f_i; (p_i - p_{WG}) \\times f_i]` as a list of 6
    over the legs with ``counted`` true (default all); scalar form of
    :func:`wrench_about_point`, points and forces n×3 in F_W."""
    gx, gy, gz = p_WG
    fx = fy = fz = tx = ty = tz = 0.0
    counted = [True] * len(forces) if counted is None else counted
    for (cx, cy, cz), (f0, f1, f2), c in zip(points, forces, counted, strict=True):
        if not c:
            continue
        rx, ry, rz = cx - gx, cy - gy, cz - gz
        fx += f0
        fy += f1
        fz += f2
        tx += ry * f2 - rz * f1
        ty += rz * f0 - rx * f2
        tz += rx * f1 - ry * f0
    return [a + b for a, b in zip(h_gravity, (fx, fy, fz, tx, ty, tz), strict=True)]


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
    n = len(flat) // 3
    if n < 3:
        return list(_Z_W)
    x0 = y0 = 0.0
    for k in range(0, 3 * n, 3):
        x0 += flat[k]
        y0 += flat[k + 1]
    x0, y0 = x0 / n, y0 / n
    sxx = syy = sxy = sxz = syz = 0.0
    for k in range(0, 3 * n, 3):
        dx, dy, z = flat[k] - x0, flat[k + 1] - y0, flat[k + 2]
        sxx += dx * dx
        syy += dy * dy
        sxy += dx * dy
        sxz += dx * z
        syz += dy * z
    det = sxx * syy - sxy * sxy
    if det < 1e-10:  # collinear (fit_ground_plane's threshold)
        return list(_Z_W)
    b = (syy * sxz - sxy * syz) / det
    c = (sxx * syz - sxy * sxz) / det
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


__all__ = [
    "DAMPING_SQ", "SINGULAR_DET", "at_joint_stops", "centroidal_h", "check_gain", "check_options",
    "counted_legs", "elapsed_plant_time", "foot_force_from_torques", "ground_normal_flat",
    "ground_normal_from_footholds", "leg_forces", "observer_linear_model", "observer_update",
    "planar_wrench_at_base", "planar_wrench_in_heading_frame", "plant_steps_cycle",
    "solve_transposed_3x3", "step_response", "wrench_about_point", "yaw_of_quaternion",
    "yaw_of_rotation",
]
