"""Tests of guide_diagram.control.path: structure first, then the maths of Sec. IV-C over grids."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from guide_diagram.control.path import Arc, Line, Path, wrap_angle
from guide_diagram.control.path_reference import PathReference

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


def hairpin_path() -> Path:
    """Out along y = 0, a tight U-turn, back along y = 0.6: the far leg is close to the first."""
    return Path(
        [
            Line((0.0, 0.0), (5.0, 0.0)),
            Arc((5.0, 0.3), 0.3, -math.pi / 2, math.pi / 2),
            Line((5.0, 0.6), (0.0, 0.6)),
        ]
    )


def brute_force_project(path: Path, xy, s_lo: float, s_hi: float, n: int = 20001) -> float:
    s = np.linspace(s_lo, s_hi, n)
    p = np.array([path.pose_at(si)[:2] for si in s])
    return float(np.min(np.hypot(p[:, 0] - xy[0], p[:, 1] - xy[1])))


def distance_to(path: Path, xy, s: float) -> float:
    p = path.pose_at(s)
    return math.hypot(p[0] - xy[0], p[1] - xy[1])


# --------------------------------------------------------------------------- structure


def test_ports_and_state():
    system = PathReference(l_turn_path())
    assert system.num_input_ports() == 1
    assert system.GetInputPort("robot_pose").size() == 3
    sizes = {
        "reference_pose": 3,
        "reference_velocity": 3,
        "reference_acceleration": 3,
        "arc_length": 1,
    }
    assert system.num_output_ports() == len(sizes)
    for name, size in sizes.items():
        assert system.GetOutputPort(name).size() == size
    context = system.CreateDefaultContext()
    assert context.num_discrete_state_groups() == 1
    assert context.get_discrete_state(0).size() == 1
    assert context.num_continuous_states() == 0
    assert context.num_abstract_states() == 0
    assert not system.HasAnyDirectFeedthrough()
    assert system.GetOutputPort("arc_length").Eval(context)[0] == 0.0


def test_periodic_update_period():
    system = PathReference(l_turn_path(), period=0.02)
    timing = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert timing is not None
    assert timing.period_sec() == pytest.approx(0.02)
    assert timing.offset_sec() == 0.0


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


def test_line_pose_is_linear_interpolation_with_constant_yaw():
    start, end = np.array([1.0, -2.0]), np.array([-3.0, 1.0])
    path = Path([Line(start, end)])
    length = float(np.linalg.norm(end - start))
    assert path.length == pytest.approx(5.0)
    yaw = math.atan2(end[1] - start[1], end[0] - start[0])
    for s_l in np.linspace(0.0, 1.0, 21):
        pose = path.pose_at(s_l * length)
        np.testing.assert_allclose(pose[:2], start + s_l * (end - start), atol=1e-12)
        assert pose[2] == pytest.approx(yaw)


@pytest.mark.parametrize(
    "theta_i, theta_f", [(0.3, 2.0), (2.0, 0.3), (-3.0, 3.0), (3.0, -3.0), (1.0, 1.0 + 2 * math.pi)]
)
def test_arc_pose_is_eq_p_c_with_tangent_yaw(theta_i, theta_f):
    center, rho = np.array([0.5, -1.0]), 1.7
    path = Path([Arc(center, rho, theta_i, theta_f)])
    assert path.length == pytest.approx(rho * abs(theta_f - theta_i))
    ccw = theta_f > theta_i
    for s_c in np.linspace(0.0, 1.0, 25):
        theta = theta_i + s_c * (theta_f - theta_i)
        pose = path.pose_at(s_c * path.length)
        np.testing.assert_allclose(
            pose[:2], center + rho * np.array([math.cos(theta), math.sin(theta)]), atol=1e-12
        )
        expected_yaw = theta + (math.pi / 2 if ccw else -math.pi / 2)
        assert -math.pi < pose[2] <= math.pi
        assert wrap_angle(pose[2] - expected_yaw) == pytest.approx(0.0, abs=1e-12)
        # The yaw is the direction of motion: compare with a finite difference of the position.
        if 0.0 < s_c < 1.0:
            h = 1e-6
            d = path.pose_at(s_c * path.length + h)[:2] - path.pose_at(s_c * path.length - h)[:2]
            assert wrap_angle(math.atan2(d[1], d[0]) - pose[2]) == pytest.approx(0.0, abs=1e-6)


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


def test_projection_onto_line_matches_clamped_closed_form():
    a, b = np.array([-1.0, 0.5]), np.array([3.0, 3.5])
    path = Path([Line(a, b)])
    length = path.length
    t_hat = (b - a) / length
    for x in np.linspace(-3.0, 5.0, 17):
        for y in np.linspace(-2.0, 6.0, 17):
            p = np.array([x, y])
            u = float(np.clip((p - a) @ t_hat, 0.0, length))
            assert path.project(p) == pytest.approx(u, abs=1e-12)
            # Restricted window: the closed form clamps to it.
            lo, hi = 1.0, 3.0
            assert path.project(p, lo, hi) == pytest.approx(float(np.clip(u, lo, hi)), abs=1e-12)


@pytest.mark.parametrize("theta_i, theta_f", [(-0.5, 2.5), (2.5, -0.5), (1.0, 1.0 + 1.8 * math.pi)])
def test_projection_onto_arc_matches_closed_form(theta_i, theta_f):
    center, rho = np.array([1.0, 2.0]), 1.5
    path = Path([Arc(center, rho, theta_i, theta_f)])
    sign = 1.0 if theta_f > theta_i else -1.0
    sweep = abs(theta_f - theta_i)
    end_points = [path.pose_at(0.0)[:2], path.pose_at(path.length)[:2]]
    for x in np.linspace(-2.0, 4.0, 13):
        for y in np.linspace(-1.0, 5.0, 13):
            p = np.array([x, y])
            if np.allclose(p, center):
                continue
            phi = math.atan2(p[1] - center[1], p[0] - center[0])
            delta = (sign * (phi - theta_i)) % (2 * math.pi)
            if delta <= sweep:
                expected = rho * delta
            else:  # outside the angular window: the nearer end point
                d0, d1 = (np.linalg.norm(p - e) for e in end_points)
                expected = 0.0 if d0 <= d1 else path.length
            assert path.project(p) == pytest.approx(expected, abs=1e-9)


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


def test_projection_from_the_centre_of_an_arc_stays_at_the_window_start():
    path = Path([Arc((0.0, 0.0), 1.0, 0.0, math.pi)])
    assert path.project((0.0, 0.0), 0.7, 2.0) == pytest.approx(0.7)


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


# --------------------------------------------------------------------------- the LeafSystem


def _advance_with_pose(system, simulator, context, xy, k):
    """Fix the robot pose, then advance to the middle of period k: k + 1 updates done."""
    system.GetInputPort("robot_pose").FixValue(context, np.array([xy[0], xy[1], 0.0]))
    simulator.AdvanceTo((k + 0.5) * system.period)
    return system.GetOutputPort("arc_length").Eval(context)[0]


def test_arc_length_is_monotone_when_the_robot_moves_back():
    path = Path([Line((0.0, 0.0), (5.0, 0.0)), Line((5.0, 0.0), (6.0, 0.0))])
    system = PathReference(path, period=0.01, lookahead=1.0)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    xs = np.concatenate([np.linspace(0.0, 3.0, 61), np.linspace(3.0, 0.5, 30)])
    history = [
        _advance_with_pose(system, simulator, context, (x, 0.2), k) for k, x in enumerate(xs)
    ]
    history = np.array(history)
    assert np.all(np.diff(history) >= 0.0)
    assert history[60] == pytest.approx(3.0)
    assert history[-1] == pytest.approx(3.0)  # did not follow the robot back


def test_lookahead_window_limits_the_step_per_update():
    path = Path([Line((0.0, 0.0), (10.0, 0.0)), Line((10.0, 0.0), (12.0, 0.0))])
    system = PathReference(path, period=0.01, lookahead=0.5)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    s = [_advance_with_pose(system, simulator, context, (4.0, 0.0), k) for k in range(12)]
    # Updates at t = 0, 0.01, ...: s grows by the window length until it reaches the robot.
    np.testing.assert_allclose(s[:8], 0.5 * np.arange(1, 9))
    np.testing.assert_allclose(s[8:], 4.0)


def test_hairpin_does_not_skip_to_the_near_far_leg():
    path = hairpin_path()
    # The robot walks along the first leg but 0.31 m to its left: the return leg (y = 0.6) is
    # closer than the leg it is on, so an unconstrained projection would jump ahead.
    y = 0.31
    s_far = path.project((2.0, y))
    assert s_far > 5.0, "the test path must make the global projection skip ahead"
    system = PathReference(path, period=0.01, lookahead=0.5)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    for k, x in enumerate(np.linspace(0.0, 4.5, 91)):
        s = _advance_with_pose(system, simulator, context, (x, y), k)
        assert s == pytest.approx(x, abs=1e-9)
        pose = system.GetOutputPort("reference_pose").Eval(context)
        np.testing.assert_allclose(pose, [x, 0.0, 0.0], atol=1e-9)


def test_simulation_outputs_after_one_update_equal_the_closed_form():
    center, rho, speed = np.array([2.0, 1.0]), 1.0, 0.7
    path = Path(
        [
            Line((0.0, 0.0), (2.0, 0.0)),
            Arc(center, rho, -math.pi / 2, math.pi / 2),
            Line((2.0, 2.0), (0.0, 2.0)),
        ],
        speed=speed,
    )
    # Robot at 1.5 m from the centre at angle -0.4 rad: closest point on the arc at that angle.
    angle = -0.4
    robot = np.array([*(center + 1.5 * np.array([math.cos(angle), math.sin(angle)])), 0.3])
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource(robot))
    reference = builder.AddSystem(
        PathReference(path, period=0.01, lookahead=2.0, initial_arc_length=1.5)
    )
    builder.Connect(source.get_output_port(), reference.GetInputPort("robot_pose"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.005)  # exactly one update, at t = 0
    context = reference.GetMyContextFromRoot(simulator.get_context())

    s_expected = 2.0 + rho * (angle + math.pi / 2)
    assert reference.GetOutputPort("arc_length").Eval(context)[0] == pytest.approx(s_expected)
    p_R = center + rho * np.array([math.cos(angle), math.sin(angle)])
    np.testing.assert_allclose(
        reference.GetOutputPort("reference_pose").Eval(context), [*p_R, angle + math.pi / 2]
    )
    tangent = np.array([-math.sin(angle), math.cos(angle)])
    np.testing.assert_allclose(
        reference.GetOutputPort("reference_velocity").Eval(context),
        [*(speed * tangent), speed / rho],
    )
    np.testing.assert_allclose(
        reference.GetOutputPort("reference_acceleration").Eval(context),
        [*(speed**2 / rho * (center - p_R) / rho), 0.0],
        atol=1e-12,
    )


def test_closed_loop_feedback_builds_without_algebraic_loop():
    # Feed the reference pose back as the robot pose: legal only without direct feedthrough.
    path = Path([Line((0.0, 0.0), (1.0, 0.0)), Line((1.0, 0.0), (2.0, 0.0))])
    builder = DiagramBuilder()
    reference = builder.AddSystem(PathReference(path))
    builder.Connect(reference.GetOutputPort("reference_pose"), reference.GetInputPort("robot_pose"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.05)
    context = reference.GetMyContextFromRoot(simulator.get_context())
    assert reference.GetOutputPort("arc_length").Eval(context)[0] == 0.0


# --------------------------------------------------------------------------- invalid input


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Line((0.0, 0.0), (0.0, 0.0)), "Line.end.*zero-length"),
        (lambda: Line((0.0, math.nan), (1.0, 0.0)), "Line.start.*finite"),
        (lambda: Line((0.0, 0.0), (math.inf, 0.0)), "Line.end.*finite"),
        (lambda: Line((0.0, 0.0, 0.0), (1.0, 0.0)), "Line.start.*2-vector"),
        (lambda: Arc((0.0, 0.0), 0.0, 0.0, 1.0), "Arc.radius.*> 0"),
        (lambda: Arc((0.0, 0.0), -1.0, 0.0, 1.0), "Arc.radius.*> 0"),
        (lambda: Arc((0.0, 0.0), math.nan, 0.0, 1.0), "Arc.radius.*finite"),
        (lambda: Arc((0.0, 0.0), 1.0, 0.5, 0.5), "Arc.theta_end.*zero-angle"),
        (lambda: Arc((0.0, 0.0), 1.0, 0.0, math.inf), "Arc.theta_end.*finite"),
        (lambda: Arc((0.0, 0.0), 1.0, math.nan, 1.0), "Arc.theta_start.*finite"),
        (lambda: Arc((math.nan, 0.0), 1.0, 0.0, 1.0), "Arc.center.*finite"),
        (lambda: Arc((0.0, 0.0), 1.0, 0.0, 7.0), "Arc.theta_end - Arc.theta_start"),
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
        (lambda: PathReference(Path([Line((0, 0), (1, 0))]), period=0.0), "period.*> 0"),
        (lambda: PathReference(Path([Line((0, 0), (1, 0))]), period=-0.01), "period.*> 0"),
        (lambda: PathReference(Path([Line((0, 0), (1, 0))]), period=math.inf), "period.*finite"),
        (lambda: PathReference(Path([Line((0, 0), (1, 0))]), lookahead=0.0), "lookahead.*> 0"),
        (
            lambda: PathReference(Path([Line((0, 0), (1, 0))]), lookahead=math.nan),
            "lookahead.*finite",
        ),
        (
            lambda: PathReference(Path([Line((0, 0), (1, 0))]), initial_arc_length=2.0),
            "initial_arc_length",
        ),
        (lambda: PathReference("not a path"), "PathReference.path"),
    ],
)
def test_invalid_input_raises_value_error_naming_the_field(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_gap_within_tolerance_is_accepted():
    path = Path([Line((0, 0), (1, 0)), Line((1.0, 5e-7), (2, 0))])
    assert path.length == pytest.approx(2.0, abs=1e-6)
