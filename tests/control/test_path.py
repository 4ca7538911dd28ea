"""Tests of guide_diagram.control.path: the maths of Sec. IV-C over grids (one segment's pose and
projection are in test_segments.py, the LeafSystem in test_path_reference.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guide_diagram.control.path import Arc, Line, Path, wrap_angle

SPEED = 0.5


def l_turn_path(speed: float = SPEED) -> Path:
    """Line along +x, a CCW quarter arc, a CW quarter arc, final 2 m line along +x to (9, 4)."""
    return Path(
        [
            Line((0.0, 0.0), (3.0, 0.0)),
            Arc((3.0, 2.0), 2.0, -math.pi / 2, 0.0),  # CCW, ends at (5, 2) heading +y
            Arc((7.0, 2.0), 2.0, math.pi, math.pi / 2),  # CW, ends at (7, 4) heading +x
            Line((7.0, 4.0), (9.0, 4.0)),
        ],
        speed=speed,
    )


def brute_force_project(path: Path, xy, s_lo: float, s_hi: float, n: int = 20001) -> float:
    s = np.linspace(s_lo, s_hi, n)
    p = np.array([path.pose_at(si)[:2] for si in s])
    return float(np.min(np.hypot(p[:, 0] - xy[0], p[:, 1] - xy[1])))


def distance_to(path: Path, xy, s: float) -> float:
    p = path.pose_at(s)
    return math.hypot(p[0] - xy[0], p[1] - xy[1])


# --------------------------------------------------------------------------- wrap_angle


def test_wrap_angle_range_and_equivalence():
    a = np.linspace(-20.0, 20.0, 4001)
    w = wrap_angle(a)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    k = (a - w) / (2 * math.pi)
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)
    for ai, wi in zip(a[::97], w[::97], strict=True):
        assert wrap_angle(float(ai)) == pytest.approx(wi, abs=1e-12)
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert isinstance(wrap_angle(1.0), float)


# --------------------------------------------------------------------------- geometry


def test_pose_is_continuous_and_clamped():
    path = l_turn_path()
    s = np.linspace(0.0, path.length, 3001)
    p = np.array([path.pose_at(si)[:2] for si in s])
    steps = np.hypot(*np.diff(p, axis=0).T)
    # Chord never longer than the arc length step, and (tangent-continuous path) no jumps.
    assert np.all(steps <= (s[1] - s[0]) * (1 + 1e-9))
    np.testing.assert_allclose(path.pose_at(-1.0), path.pose_at(0.0))
    np.testing.assert_allclose(path.pose_at(path.length + 5.0), [9.0, 4.0, 0.0], atol=1e-12)


def test_segment_at_boundaries():
    path = l_turn_path()
    starts = path.segment_starts
    assert starts[0] == 0.0
    np.testing.assert_allclose(np.diff(starts), [3.0, math.pi, math.pi])
    assert path.segment_at(0.0) == (0, 0.0)
    assert path.segment_at(1.0) == (0, 1.0)
    i, u = path.segment_at(3.0)
    assert (i, u) == (1, 0.0)
    i, u = path.segment_at(3.0 + math.pi + 0.25)
    assert i == 2 and u == pytest.approx(0.25)
    i, u = path.segment_at(path.length)
    assert i == 3 and u == pytest.approx(2.0)
    assert path.segment_at(path.length + 1.0)[0] == 3
    assert path.segment_at(-1.0) == (0, 0.0)


# --------------------------------------------------------------------------- projection


def test_projection_on_multi_segment_path_is_the_constrained_minimum():
    path = l_turn_path()
    rng = np.random.default_rng(3)
    for _ in range(40):
        xy = rng.uniform([-1.0, -2.0], [10.0, 6.0])
        s_lo = float(rng.uniform(0.0, path.length))
        s_hi = min(path.length, s_lo + float(rng.uniform(0.0, 4.0)))
        s = path.project(xy, s_lo, s_hi)
        assert s_lo <= s <= s_hi
        d_best = brute_force_project(path, xy, s_lo, s_hi, n=4001)
        assert distance_to(path, xy, s) <= d_best + 1e-9


def test_projection_never_below_s_min():
    path = l_turn_path()
    xy = (0.5, 0.1)  # near the start
    for s_min in np.linspace(0.0, path.length, 31):
        assert path.project(xy, s_min, s_min + 1.0) >= s_min


# --------------------------------------------------------------------------- feedforward


def test_line_velocity_and_zero_acceleration_before_the_final_segment():
    path = l_turn_path(speed=0.8)
    for s in np.linspace(0.0, 2.99, 12):
        np.testing.assert_allclose(path.velocity_at(s), [0.8, 0.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(path.acceleration_at(s), np.zeros(3), atol=1e-12)


@pytest.mark.parametrize("ccw", [True, False])
@pytest.mark.parametrize("speed", [0.3, 0.5, 1.2])
def test_arc_velocity_and_centripetal_acceleration(ccw, speed):
    center, rho = np.array([-0.5, 1.0]), 0.8
    theta_i, theta_f = (0.2, 2.9) if ccw else (2.9, 0.2)
    # The arc is followed by a line so that it is not the final segment.
    arc = Arc(center, rho, theta_i, theta_f)
    end = np.array(arc.end_point)
    tangent_end = np.array([-math.sin(theta_f), math.cos(theta_f)]) * (1 if ccw else -1)
    path = Path([arc, Line(end, end + tangent_end)], speed=speed)
    sigma = 1.0 if ccw else -1.0
    h = 1e-5
    for s in np.linspace(1e-3, arc.length - 1e-3, 15):
        v = path.velocity_at(s)
        a = path.acceleration_at(s)
        p = path.pose_at(s)
        assert math.hypot(v[0], v[1]) == pytest.approx(speed)
        # Direction = tangent = derivative of eq. p_c with respect to arc length.
        dp_ds = (path.pose_at(s + h)[:2] - path.pose_at(s - h)[:2]) / (2 * h)
        np.testing.assert_allclose(v[:2], speed * dp_ds, atol=1e-8)
        assert wrap_angle(math.atan2(v[1], v[0]) - p[2]) == pytest.approx(0.0, abs=1e-9)
        assert v[2] == pytest.approx(sigma * speed / rho)
        # Centripetal: magnitude v^2 / rho, pointing from the point to the centre.
        to_center = (center - p[:2]) / rho
        np.testing.assert_allclose(a[:2], speed**2 / rho * to_center, atol=1e-12)
        assert a[2] == 0.0
        assert float(a[:2] @ v[:2]) == pytest.approx(0.0, abs=1e-12)


def test_final_line_constant_deceleration_sqrt_profile():
    speed = 0.6
    path = l_turn_path(speed=speed)
    s_end, L_f = path.length, 2.0
    s_start = s_end - L_f
    a_dec = speed**2 / (2 * L_f)
    assert path.final_deceleration == pytest.approx(a_dec)
    for s in np.linspace(s_start, s_end - 1e-9, 41):
        v = path.velocity_at(s)
        expected = speed * math.sqrt((s_end - s) / L_f)
        np.testing.assert_allclose(v, [expected, 0.0, 0.0], atol=1e-9)  # final line heads +x
        np.testing.assert_allclose(path.acceleration_at(s), [-a_dec, 0.0, 0.0], atol=1e-12)
    # v dv/ds equals the constant acceleration (kinematic consistency).
    for s in np.linspace(s_start + 0.1, s_end - 0.1, 9):
        h = 1e-6
        dv_ds = (path.speed_at(s + h) - path.speed_at(s - h)) / (2 * h)
        assert path.speed_at(s) * dv_ds == pytest.approx(-a_dec, rel=1e-5)
    # At and after the end: everything zero, pose held.
    for s in (s_end, s_end + 0.5, s_end + 10.0):
        np.testing.assert_array_equal(path.velocity_at(s), np.zeros(3))
        np.testing.assert_array_equal(path.acceleration_at(s), np.zeros(3))
        np.testing.assert_allclose(path.pose_at(s), [9.0, 4.0, 0.0], atol=1e-12)


def test_final_line_profile_is_a_constant_deceleration_in_time():
    # Along s(t) = s_0 + v t - a t^2 / 2 (constant deceleration a = v^2 / (2 L_f) from the
    # start of the final line) the profile must give v(s(t)) = v - a t, zero at t = 2 L_f / v.
    speed, L_f, s_0 = 0.5, 2.0, 1.0
    path = Path([Line((0.0, 0.0), (s_0, 0.0)), Line((s_0, 0.0), (s_0 + L_f, 0.0))], speed=speed)
    a = speed**2 / (2 * L_f)
    t_stop = 2 * L_f / speed
    for t in np.linspace(0.0, t_stop, 33):
        s = s_0 + speed * t - 0.5 * a * t**2
        assert path.speed_at(s) == pytest.approx(speed - a * t, abs=1e-7)
    assert s_0 + speed * t_stop - 0.5 * a * t_stop**2 == pytest.approx(path.length)


def test_final_arc_keeps_speed_until_the_end():
    path = Path([Line((0.0, 0.0), (1.0, 0.0)), Arc((1.0, 1.0), 1.0, -math.pi / 2, 0.0)])
    assert path.final_deceleration == 0.0
    for s in np.linspace(1.0, path.length - 1e-6, 10):
        assert np.linalg.norm(path.velocity_at(s)[:2]) == pytest.approx(SPEED)
        assert np.linalg.norm(path.acceleration_at(s)[:2]) == pytest.approx(SPEED**2)
    np.testing.assert_array_equal(path.velocity_at(path.length), np.zeros(3))
    np.testing.assert_array_equal(path.acceleration_at(path.length), np.zeros(3))


# --------------------------------------------------------------------------- invalid input


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Path([]), "Path.segments.*empty"),
        (lambda: Path([Line((0, 0), (1, 0))], speed=0.0), "Path.speed.*> 0"),
        (lambda: Path([Line((0, 0), (1, 0))], speed=-0.5), "Path.speed.*> 0"),
        (lambda: Path([Line((0, 0), (1, 0))], speed=math.nan), "Path.speed.*finite"),
        (lambda: Path(["line"]), "Path.segments\\[0\\].*Line or an Arc"),
        (
            lambda: Path([Line((0, 0), (1, 0)), Line((1.0, 2e-6), (2, 0))]),
            "Path.segments\\[1\\].*gap",
        ),
        (
            lambda: Path([Line((0, 0), (1, 0)), Arc((1.0, 1.0), 1.0, 0.0, 1.0)]),
            "Path.segments\\[1\\].*gap",
        ),
    ],
)
def test_invalid_input_raises_value_error_naming_the_field(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_gap_within_tolerance_is_accepted():
    path = Path([Line((0, 0), (1, 0)), Line((1.0, 5e-7), (2, 0))])
    assert path.length == pytest.approx(2.0, abs=1e-6)
