"""Geometric reference path and the path-following reference generator (paper Sec. IV-C).

The desired path is a chain of straight lines and circular arcs in the world frame F_W.
:class:`Path` holds the geometry and the feedforward speed profile as pure functions of the
arc length s (tested without a Context); :class:`PathReference` is the thin Drake LeafSystem
that keeps s as its discrete state and turns it into the reference pose p_R, its velocity and
its acceleration for the admittance filter (eq. 1).

Conventions: points are 2-D (x, y) in F_W in metres, angles in radians, poses are
(x, y, yaw) with yaw wrapped to (-pi, pi] (see :func:`wrap_angle`), arc length in metres.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, Context, DiscreteValues, LeafSystem

__all__ = [
    "GAP_TOLERANCE",
    "Arc",
    "Line",
    "Path",
    "PathReference",
    "Segment",
    "wrap_angle",
]

TAU = 2.0 * math.pi

#: Largest allowed distance between the end of a segment and the start of the next (m).
GAP_TOLERANCE = 1e-6

#: Lines shorter than this and arcs whose length is shorter than this are rejected (m).
_MIN_LENGTH = 1e-9


def wrap_angle(angle):
    r"""Wrap an angle (rad, scalar or numpy array) to the interval (-pi, pi].

    .. math:: \operatorname{wrap}(a) = \pi - ((\pi - a) \bmod 2\pi)

    Use it for every yaw difference, e.g. ``wrap_angle(yaw_C - yaw_R)``. A Python or numpy
    scalar gives a ``float``; an array gives an array of the same shape.
    """
    if isinstance(angle, (float, int, np.floating, np.integer)):
        a = math.pi - ((math.pi - float(angle)) % TAU)
        # Float rounding can make the modulo return exactly 2*pi; keep -pi out of the range.
        return a + TAU if a <= -math.pi else a
    a = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), TAU)
    return np.where(a <= -np.pi, a + TAU, a)


def _finite(value, field: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{field} must be a finite number (got {value!r})") from exc
    if not math.isfinite(x):
        raise ValueError(f"{field} must be finite (got {x})")
    return x


def _point(value, field: str) -> tuple[float, float]:
    try:
        p = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{field} must be a 2-vector of finite numbers (got {value!r})") from exc
    if p.shape != (2,):
        raise ValueError(f"{field} must be a 2-vector (x, y) (got shape {p.shape})")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{field} must be finite (got {p.tolist()})")
    return float(p[0]), float(p[1])


@dataclass(frozen=True, init=False)
class Line:
    r"""Straight segment from ``start`` to ``end`` (2-D points in F_W, m).

    With the normalized arc length :math:`s_l \in [0, 1]` (paper Sec. IV-C)

    .. math:: \bar p_R(s_l) = \bar p_{R,l,i} + s_l (\bar p_{R,l,f} - \bar p_{R,l,i}),

    and the yaw is constant, the direction of the line. Raises ``ValueError`` for non-finite
    points or a zero-length line.
    """

    start: tuple[float, float]
    end: tuple[float, float]

    def __init__(self, start: Sequence[float], end: Sequence[float]) -> None:
        p_i = _point(start, "Line.start")
        p_f = _point(end, "Line.end")
        dx, dy = p_f[0] - p_i[0], p_f[1] - p_i[1]
        length = math.hypot(dx, dy)
        if length <= _MIN_LENGTH:
            raise ValueError(
                f"Line.end must differ from Line.start (zero-length line, length {length:g} m)"
            )
        object.__setattr__(self, "start", p_i)
        object.__setattr__(self, "end", p_f)
        object.__setattr__(self, "_length", length)
        object.__setattr__(self, "_ux", dx / length)
        object.__setattr__(self, "_uy", dy / length)
        object.__setattr__(self, "_yaw", math.atan2(dy, dx))

    @property
    def length(self) -> float:
        """Length of the line (m)."""
        return self._length

    @property
    def start_point(self) -> tuple[float, float]:
        return self.start

    @property
    def end_point(self) -> tuple[float, float]:
        return self.end

    def local_pose(self, u: float) -> tuple[float, float, float]:
        """Pose (x, y, yaw) at the distance ``u`` (m, in [0, length]) from the start."""
        return self.start[0] + u * self._ux, self.start[1] + u * self._uy, self._yaw

    def tangent(self, u: float) -> tuple[float, float]:
        """Unit tangent (direction of travel) at ``u``."""
        return self._ux, self._uy

    def local_project(self, x: float, y: float, u_lo: float, u_hi: float) -> tuple[float, float]:
        r"""Closest point to (x, y) with u in [u_lo, u_hi]: returns (u, squared distance).

        Closed form: :math:`u = \operatorname{clamp}((p - p_i)\cdot\hat t, u_{lo}, u_{hi})`.
        """
        rx, ry = x - self.start[0], y - self.start[1]
        u = rx * self._ux + ry * self._uy
        u = u_lo if u < u_lo else (u_hi if u > u_hi else u)
        ex, ey = rx - u * self._ux, ry - u * self._uy
        return u, ex * ex + ey * ey


@dataclass(frozen=True, init=False)
class Arc:
    r"""Circular arc about ``center`` (2-D, F_W, m) of ``radius`` (m) from ``theta_start`` to
    ``theta_end`` (rad, angles of the points about the centre measured from x_W).

    The arc runs in the direction of ``theta_end - theta_start``: counter-clockwise (CCW) when
    it is positive, clockwise (CW) when negative; its length is
    :math:`\rho |\theta_{c,f} - \theta_{c,i}|`. With :math:`s_c \in [0, 1]` (eq. p_c)

    .. math::
        \bar p_R(s_c) = \bar p_{R,c} + \rho
        \begin{bmatrix} \cos(\theta_{c,i} + s_c(\theta_{c,f} - \theta_{c,i})) \\
                         \sin(\theta_{c,i} + s_c(\theta_{c,f} - \theta_{c,i})) \end{bmatrix},

    and the yaw is the tangent, :math:`\theta + \pi/2` on CCW arcs and
    :math:`\theta - \pi/2` on CW arcs (wrapped). Raises ``ValueError`` for non-finite
    numbers, ``radius <= 0``, a zero sweep, or a sweep larger than a full turn (the closest
    point would not be unique along the arc).
    """

    center: tuple[float, float]
    radius: float
    theta_start: float
    theta_end: float

    def __init__(
        self, center: Sequence[float], radius: float, theta_start: float, theta_end: float
    ) -> None:
        c = _point(center, "Arc.center")
        rho = _finite(radius, "Arc.radius")
        th_i = _finite(theta_start, "Arc.theta_start")
        th_f = _finite(theta_end, "Arc.theta_end")
        if rho <= 0.0:
            raise ValueError(f"Arc.radius must be > 0 (got {rho})")
        sweep = th_f - th_i
        if sweep == 0.0 or rho * abs(sweep) <= _MIN_LENGTH:
            raise ValueError(
                "Arc.theta_end must differ from Arc.theta_start (zero-angle arc, "
                f"theta_start={th_i}, theta_end={th_f})"
            )
        if abs(sweep) > TAU + 1e-12:
            raise ValueError(
                f"Arc.theta_end - Arc.theta_start must be within [-2 pi, 2 pi] (got {sweep})"
            )
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius", rho)
        object.__setattr__(self, "theta_start", th_i)
        object.__setattr__(self, "theta_end", th_f)
        object.__setattr__(self, "_sign", 1.0 if sweep > 0.0 else -1.0)
        object.__setattr__(self, "_sweep", abs(sweep))
        object.__setattr__(self, "_length", rho * abs(sweep))

    @property
    def length(self) -> float:
        """Arc length (m)."""
        return self._length

    @property
    def direction(self) -> float:
        """+1 for a counter-clockwise arc, -1 for a clockwise one."""
        return self._sign

    def _point_at_angle(self, theta: float) -> tuple[float, float]:
        return (
            self.center[0] + self.radius * math.cos(theta),
            self.center[1] + self.radius * math.sin(theta),
        )

    @property
    def start_point(self) -> tuple[float, float]:
        return self._point_at_angle(self.theta_start)

    @property
    def end_point(self) -> tuple[float, float]:
        return self._point_at_angle(self.theta_end)

    def angle(self, u: float) -> float:
        """Angle theta of the point at the distance ``u`` (m) from the arc's start."""
        return self.theta_start + self._sign * u / self.radius

    def local_pose(self, u: float) -> tuple[float, float, float]:
        """Pose (x, y, yaw) at the distance ``u`` (m, in [0, length]) from the start."""
        theta = self.angle(u)
        x, y = self._point_at_angle(theta)
        return x, y, wrap_angle(theta + self._sign * 0.5 * math.pi)

    def tangent(self, u: float) -> tuple[float, float]:
        """Unit tangent (direction of travel) at ``u``: sign * (-sin theta, cos theta)."""
        theta = self.angle(u)
        return -self._sign * math.sin(theta), self._sign * math.cos(theta)

    def local_project(self, x: float, y: float, u_lo: float, u_hi: float) -> tuple[float, float]:
        """Closest point to (x, y) with u in [u_lo, u_hi]: returns (u, squared distance).

        Closed form: the angle of the point about the centre, measured from ``theta_start`` in
        the arc's direction, clamped to the angular window ``[u_lo, u_hi] / radius``; outside
        the window the nearer window end (in distance) wins. A point on the centre is
        equidistant from the whole arc and projects onto ``u_lo``.
        """
        rx, ry = x - self.center[0], y - self.center[1]
        d_lo = self._dist2(rx, ry, u_lo)
        if rx == 0.0 and ry == 0.0:
            return u_lo, d_lo
        # Angle from the start in the direction of travel, in [0, 2 pi).
        delta = (self._sign * (math.atan2(ry, rx) - self.theta_start)) % TAU
        u = delta * self.radius
        if u_lo <= u <= u_hi:
            return u, self._dist2(rx, ry, u)
        d_hi = self._dist2(rx, ry, u_hi)
        return (u_lo, d_lo) if d_lo <= d_hi else (u_hi, d_hi)

    def _dist2(self, rx: float, ry: float, u: float) -> float:
        theta = self.angle(u)
        ex = rx - self.radius * math.cos(theta)
        ey = ry - self.radius * math.sin(theta)
        return ex * ex + ey * ey


Segment = Line | Arc


class Path:
    r"""A continuous chain of :class:`Line` and :class:`Arc` segments with a speed profile.

    The arc length s (m) runs from 0 at the start of the first segment to :attr:`length` at
    the end of the last; every helper clamps s into ``[0, length]``. Consecutive segments must
    meet within ``GAP_TOLERANCE`` (1e-6 m); their tangents need not match (at a corner the yaw
    steps).

    Feedforward (Sec. IV-C, "velocity and acceleration chosen to match the path's shape"),
    with :math:`v` = ``speed``, :math:`\hat t` the unit tangent and, on an arc of radius
    :math:`\rho`, direction :math:`\sigma = \pm 1` (CCW/CW) and centre :math:`\bar p_{R,c}`:

    - lines: :math:`\dot p_R = (v \hat t, 0)`, :math:`\ddot p_R = 0`;
    - arcs: the derivatives of eq. p_c rescaled to the speed :math:`v`,
      :math:`\dot p_R = (v \hat t, \sigma v / \rho)` and the centripetal
      :math:`\ddot p_R = (-(v^2/\rho)(\bar p_R - \bar p_{R,c})/\rho, 0)`;
    - final line (only when the last segment is a Line, of length :math:`L_f` ending at
      :math:`s_{end}`): constant deceleration :math:`a = v^2 / (2 L_f)` over the whole line,
      so the speed reaches zero exactly at its end,

      .. math:: v(s) = v \sqrt{(s_{end} - s) / L_f}, \qquad \ddot{\bar p}_R = -a \hat t;

    - at and after the end (s >= length): velocity and acceleration zero, pose held at the
      end.

    Choices where the paper is silent: when the last segment is an arc there is no
    deceleration (speed ``speed`` until the end, zero at the end); the deceleration covers the
    whole final line (the paper: "acceleration held constant until then"), so a straight path
    made of one line decelerates from its start; split it into two collinear lines to get a
    constant-speed part. At a boundary between segments the helpers use the segment that
    starts there.

    Raises ``ValueError`` for an empty path, a segment that is not a Line or Arc, a gap
    between consecutive segments larger than 1e-6 m, and ``speed`` not finite and > 0.
    """

    def __init__(self, segments: Sequence[Segment], speed: float = 0.5) -> None:
        segments = tuple(segments)
        if len(segments) == 0:
            raise ValueError("Path.segments must not be empty (empty path)")
        for i, seg in enumerate(segments):
            if not isinstance(seg, (Line, Arc)):
                raise ValueError(
                    f"Path.segments[{i}] must be a Line or an Arc (got {type(seg).__name__})"
                )
        for i in range(1, len(segments)):
            (xa, ya), (xb, yb) = segments[i - 1].end_point, segments[i].start_point
            gap = math.hypot(xb - xa, yb - ya)
            if gap > GAP_TOLERANCE:
                raise ValueError(
                    f"Path.segments[{i}] must start where segments[{i - 1}] ends "
                    f"(gap {gap:g} m > {GAP_TOLERANCE:g} m)"
                )
        v = _finite(speed, "Path.speed")
        if v <= 0.0:
            raise ValueError(f"Path.speed must be > 0 (got {v})")
        self._segments = segments
        self._speed = v
        starts = [0.0]
        for seg in segments:
            starts.append(starts[-1] + seg.length)
        self._starts = starts  # starts[i] = arc length at the start of segment i; [-1] = length
        self._length = starts[-1]
        last = segments[-1]
        self._final_line = isinstance(last, Line)
        self._final_start = starts[-2]
        self._final_length = last.length
        self._final_decel = v * v / (2.0 * last.length) if self._final_line else 0.0

    @property
    def segments(self) -> tuple[Segment, ...]:
        return self._segments

    @property
    def speed(self) -> float:
        """Nominal path speed (m/s)."""
        return self._speed

    @property
    def length(self) -> float:
        """Total arc length (m)."""
        return self._length

    @property
    def segment_starts(self) -> tuple[float, ...]:
        """Arc length at the start of each segment (m)."""
        return tuple(self._starts[:-1])

    @property
    def final_deceleration(self) -> float:
        """Magnitude of the constant deceleration on the final line (m/s^2); 0 if it is an arc."""
        return self._final_decel

    def segment_at(self, s: float) -> tuple[int, float]:
        """Index of the segment holding arc length ``s`` and the distance into it (m).

        ``s`` is clamped to ``[0, length]``; at a boundary the segment that starts there is
        returned, at the very end the last segment.
        """
        s = self._clamp(s)
        i = min(bisect_right(self._starts, s) - 1, len(self._segments) - 1)
        return i, s - self._starts[i]

    def _clamp(self, s: float) -> float:
        s = float(s)
        if s != s:
            raise ValueError("s must not be NaN")
        return 0.0 if s < 0.0 else (self._length if s > self._length else s)

    def pose_at(self, s: float) -> np.ndarray:
        """Reference pose p_R(s) = (x, y, yaw) in F_W (m, m, rad; yaw in (-pi, pi])."""
        i, u = self.segment_at(s)
        return np.array(self._segments[i].local_pose(u))

    def speed_at(self, s: float) -> float:
        """Feedforward speed |v| at ``s`` (m/s): the profile of the class docstring."""
        if s >= self._length:
            return 0.0
        if self._final_line and s > self._final_start:
            return self._speed * math.sqrt((self._length - s) / self._final_length)
        return self._speed

    def velocity_at(self, s: float) -> np.ndarray:
        """Reference velocity (xdot, ydot, yawdot) in F_W at ``s`` (m/s, m/s, rad/s)."""
        s = self._clamp(s)
        v = self.speed_at(s)
        if v == 0.0:
            return np.zeros(3)
        i, u = self.segment_at(s)
        seg = self._segments[i]
        tx, ty = seg.tangent(u)
        yaw_rate = seg.direction * v / seg.radius if isinstance(seg, Arc) else 0.0
        return np.array((v * tx, v * ty, yaw_rate))

    def acceleration_at(self, s: float) -> np.ndarray:
        """Reference acceleration (xddot, yddot, yawddot) in F_W at ``s`` (m/s^2, rad/s^2)."""
        s = self._clamp(s)
        if s >= self._length:
            return np.zeros(3)
        i, u = self.segment_at(s)
        seg = self._segments[i]
        if isinstance(seg, Arc):
            theta = seg.angle(u)
            a_c = self._speed * self._speed / seg.radius
            return np.array((-a_c * math.cos(theta), -a_c * math.sin(theta), 0.0))
        if self._final_line and i == len(self._segments) - 1:
            tx, ty = seg.tangent(u)
            return np.array((-self._final_decel * tx, -self._final_decel * ty, 0.0))
        return np.zeros(3)

    def project(self, xy: Sequence[float], s_min: float = 0.0, s_max: float | None = None) -> float:
        """Arc length of the point of the path closest to ``xy`` with s in [s_min, s_max].

        Closed form on each segment that intersects the window (clamped projection on lines,
        clamped angle on arcs), then the best over those segments; ties go to the smaller s.
        ``s_max`` defaults to the path length; both bounds are clamped to ``[0, length]``.
        """
        x, y = float(xy[0]), float(xy[1])
        lo = self._clamp(s_min)
        hi = self._length if s_max is None else max(lo, self._clamp(s_max))
        starts = self._starts
        i = min(bisect_right(starts, lo) - 1, len(self._segments) - 1)
        best_s, best_d2 = lo, math.inf
        while i < len(self._segments) and starts[i] <= hi:
            s0 = starts[i]
            seg = self._segments[i]
            u_lo = max(lo - s0, 0.0)
            u_hi = min(hi - s0, seg.length)
            u, d2 = seg.local_project(x, y, u_lo, u_hi)
            if d2 < best_d2:
                best_s, best_d2 = s0 + u, d2
            i += 1
        return min(max(best_s, lo), hi)


class PathReference(LeafSystem):
    r"""Path-following reference generator (paper Sec. IV-C), discrete at ``period``.

    .. code-block:: text

        @system
        name: PathReference
        input_ports:
        - robot_pose
        output_ports:
        - reference_pose
        - reference_velocity
        - reference_acceleration
        - arc_length
        @endsystem

    - ``robot_pose`` (3): p_B = (x, y, yaw) of the base in F_W (m, m, rad); only (x, y) used.
    - ``reference_pose`` (3): p_R = (x, y, yaw) in F_W, yaw in (-pi, pi].
    - ``reference_velocity`` (3): dp_R/dt in F_W (m/s, m/s, rad/s).
    - ``reference_acceleration`` (3): d^2 p_R/dt^2 in F_W (m/s^2, m/s^2, rad/s^2).
    - ``arc_length`` (1): the state s (m).

    State: one discrete variable, the arc length s (m), initially ``initial_arc_length``
    (default 0). Every ``period`` seconds (first at t = 0) it is replaced by the arc length of
    the point of the path closest to the robot's (x, y) among those with arc length not
    smaller than the current s, searched in the window ``[s, s + lookahead]``:

    .. math:: s_{k+1} = \arg\min_{s \in [s_k,\, s_k + \ell]}
              \lVert \bar p_R(s) - \bar p_B \rVert ,

    so s never decreases (the reference never moves back when the user pauses or pulls) and a
    path that passes near itself cannot make s jump to a far leg. Every output is a function of
    the state only (:meth:`Path.pose_at`, :meth:`Path.velocity_at`,
    :meth:`Path.acceleration_at`): no direct feedthrough, so feeding the base pose back makes
    no algebraic loop. The reference therefore lags the robot's pose by up to one period.

    Args:
        path: the :class:`Path`.
        period: update period (s), > 0; 0.01 is the paper's 100 Hz.
        lookahead: length of the search window ahead of s (m), > 0. It must exceed the distance
            the robot can travel in one period and stay below the along-path distance to any
            part of the path that comes back near itself.
        initial_arc_length: s at t = 0 (m), in [0, path.length].
    """

    def __init__(
        self,
        path: Path,
        period: float = 0.01,
        lookahead: float = 1.0,
        initial_arc_length: float = 0.0,
    ) -> None:
        super().__init__()
        if not isinstance(path, Path):
            raise ValueError(f"PathReference.path must be a Path (got {type(path).__name__})")
        period = _finite(period, "PathReference.period")
        if period <= 0.0:
            raise ValueError(f"PathReference.period must be > 0 (got {period})")
        lookahead = _finite(lookahead, "PathReference.lookahead")
        if lookahead <= 0.0:
            raise ValueError(f"PathReference.lookahead must be > 0 (got {lookahead})")
        s0 = _finite(initial_arc_length, "PathReference.initial_arc_length")
        if not 0.0 <= s0 <= path.length:
            raise ValueError(
                f"PathReference.initial_arc_length must be in [0, {path.length}] (got {s0})"
            )
        self._path = path
        self._period = period
        self._lookahead = lookahead

        self._robot_pose_port = self.DeclareVectorInputPort("robot_pose", 3)
        self._s_index = self.DeclareDiscreteState(np.array([s0]))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period, offset_sec=0.0, update=self._update_arc_length
        )
        state_only = {self.discrete_state_ticket(self._s_index)}
        self._reference_pose_port = self.DeclareVectorOutputPort(
            "reference_pose", 3, self._calc_pose, prerequisites_of_calc=state_only
        )
        self._reference_velocity_port = self.DeclareVectorOutputPort(
            "reference_velocity", 3, self._calc_velocity, prerequisites_of_calc=state_only
        )
        self._reference_acceleration_port = self.DeclareVectorOutputPort(
            "reference_acceleration", 3, self._calc_acceleration, prerequisites_of_calc=state_only
        )
        self._arc_length_port = self.DeclareStateOutputPort("arc_length", self._s_index)

    @property
    def path(self) -> Path:
        return self._path

    @property
    def period(self) -> float:
        return self._period

    @property
    def lookahead(self) -> float:
        return self._lookahead

    def _arc_length(self, context: Context) -> float:
        return context.get_discrete_state(self._s_index).GetAtIndex(0)

    def _update_arc_length(self, context: Context, discrete_state: DiscreteValues) -> None:
        s_prev = self._arc_length(context)
        p_B = self._robot_pose_port.Eval(context)
        s_next = self._path.project(p_B[:2], s_prev, s_prev + self._lookahead)
        discrete_state.get_mutable_vector(self._s_index).SetAtIndex(0, max(s_next, s_prev))

    def _calc_pose(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._path.pose_at(self._arc_length(context)))

    def _calc_velocity(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._path.velocity_at(self._arc_length(context)))

    def _calc_acceleration(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._path.acceleration_at(self._arc_length(context)))
