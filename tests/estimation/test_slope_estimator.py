"""estimate_slope on synthetic planes, and the SlopeEstimator system's update and hold logic."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.perception import PointCloud

from guide_diagram.estimation.slope_estimator import (
    SlopeEstimator,
    SlopeParams,
    estimate_slope,
    slope_from_normal,
)
from guide_diagram.robot.camera import look_rotation


def plane_points_C(
    along, cross, yaw, X_WC, n=19200, noise=0.0, outliers=0.0, seed=1, extent=(0.5, 3.0)
):
    """Points in camera frame C of a world plane through the ground point the camera sees.

    The plane rises at ``along`` (rad) in the heading ``yaw`` and at ``cross`` (rad) to
    its left: z = tan(along) s + tan(cross) l with s, l the heading-frame coordinates.
    """
    rng = np.random.default_rng(seed)
    s = rng.uniform(*extent, n)
    lateral = rng.uniform(-1.5, 1.5, n)
    c, si = math.cos(yaw), math.sin(yaw)
    p_C0 = X_WC.translation()
    x = p_C0[0] + c * s - si * lateral
    y = p_C0[1] + si * s + c * lateral
    z = p_C0[2] - 0.6 + math.tan(along) * s + math.tan(cross) * lateral
    p_W = np.column_stack([x, y, z + rng.normal(0.0, noise, n) if noise else z])
    n_out = int(outliers * n)
    if n_out:
        idx = rng.choice(n, n_out, replace=False)
        p_W[idx] = p_C0 + rng.uniform([-1, -1, -1.0], [3, 3, 0.5], (n_out, 3))
    return X_WC.inverse().multiply(p_W.T).T


PITCH = math.radians(30.0)


def camera_pose(yaw=0.0, pitch_down=PITCH, roll=0.0, p=(0.3, -0.2, 0.55)):
    R = look_rotation(yaw, pitch_down) @ RotationMatrix.MakeZRotation(roll)
    return RigidTransform(R, p)


@pytest.mark.parametrize("along", [0.148, -0.148, 0.1, -0.05, 0.3])
@pytest.mark.parametrize("yaw", [0.0, 2.0, -1.2])
def test_known_angle_both_signs(along, yaw):
    X_WC = camera_pose(yaw)
    phi, ok = estimate_slope(plane_points_C(along, 0.0, yaw, X_WC), X_WC, yaw)
    assert ok
    assert phi == pytest.approx(along, abs=1e-6)


def test_noise_and_outliers():
    X_WC = camera_pose(0.4)
    P = plane_points_C(0.148, 0.0, 0.4, X_WC, noise=0.003)
    phi, ok = estimate_slope(P, X_WC, 0.4)
    assert ok and phi == pytest.approx(0.148, abs=0.01)
    P = plane_points_C(-0.148, 0.0, 0.4, X_WC, noise=0.002, outliers=0.3)
    phi, ok = estimate_slope(P, X_WC, 0.4)
    assert ok and phi == pytest.approx(-0.148, abs=0.01)


def test_non_finite_points_are_dropped_before_downsampling():
    X_WC = camera_pose()
    clean = plane_points_C(0.12, 0.0, 0.0, X_WC, noise=0.003)
    dirty = clean.copy()
    rng = np.random.default_rng(3)
    bad = rng.choice(len(clean), 5000, replace=False)
    dirty = np.insert(dirty, np.sort(bad), np.nan, axis=0)
    dirty[::97] = np.inf  # invalid pixels also come as inf
    kept = dirty[np.isfinite(dirty).all(axis=1)]
    assert estimate_slope(dirty, X_WC, 0.0) == estimate_slope(kept, X_WC, 0.0)
    phi, ok = estimate_slope(dirty, X_WC, 0.0)
    assert ok and phi == pytest.approx(0.12, abs=0.01)


@pytest.mark.parametrize(
    "points",
    [
        np.zeros((0, 3)),
        np.full((19200, 3), np.nan),
        np.ones((25 * 29, 3)),  # 29 points after downsampling < min_points = 30
        np.zeros((5, 4)),
        np.zeros((3, 100)),
        "not a cloud",
    ],
)
def test_too_few_or_bad_points(points):
    assert estimate_slope(points, RigidTransform(), 0.0) == (0.0, False)


def test_no_plane_in_scattered_points():
    rng = np.random.default_rng(0)
    P = rng.uniform(-5.0, 5.0, (19200, 3))
    P[:, 2] += 8.0
    assert estimate_slope(P, RigidTransform(), 0.0) == (0.0, False)


def test_colinear_points_never_raise():
    t = np.linspace(0.5, 3.0, 19200)
    P = np.column_stack([0 * t, 0.3 * t, t])
    phi, ok = estimate_slope(P, camera_pose(), 0.0)
    assert isinstance(phi, float) and isinstance(ok, bool)


@pytest.mark.parametrize("cross", [0.15, -0.3])
def test_cross_slope_reads_zero_along_heading(cross):
    X_WC = camera_pose(0.8)
    phi, ok = estimate_slope(plane_points_C(0.0, cross, 0.8, X_WC), X_WC, 0.8)
    assert ok and phi == 0.0
    # With both, only the component along the heading counts: z = tan(a) s + tan(b) l.
    phi, ok = estimate_slope(plane_points_C(0.1, cross, 0.8, X_WC), X_WC, 0.8)
    assert ok and phi == pytest.approx(0.1, abs=1e-6)


@pytest.mark.parametrize("pitch_deg, roll", [(10.0, 0.0), (30.0, 0.0), (50.0, 0.0), (30.0, 0.2)])
def test_body_pitch_and_roll_do_not_bias(pitch_deg, roll):
    X_WC = camera_pose(0.3, math.radians(pitch_deg), roll)
    phi, ok = estimate_slope(plane_points_C(0.148, 0.0, 0.3, X_WC), X_WC, 0.3)
    assert ok and phi == pytest.approx(0.148, abs=1e-6)


def test_heading_selects_the_direction():
    # A plane rising along +x_W: facing +x reads +a, facing +y reads 0, facing -x reads -a.
    X_WC = camera_pose(0.0)
    P_W_rising_x = plane_points_C(0.148, 0.0, 0.0, X_WC)
    for yaw, expected in [(0.0, 0.148), (math.pi / 2, 0.0), (math.pi, -0.148)]:
        X = camera_pose(yaw)
        P = X.inverse().multiply(X_WC.multiply(P_W_rising_x.T)).T
        phi, ok = estimate_slope(P, X, yaw)
        assert ok and phi == pytest.approx(expected, abs=1e-6)


def test_deadband():
    X_WC = camera_pose()
    small = plane_points_C(0.02, 0.0, 0.0, X_WC)
    assert estimate_slope(small, X_WC, 0.0) == (0.0, True)
    phi, ok = estimate_slope(small, X_WC, 0.0, SlopeParams(deadband=0.0))
    assert ok and phi == pytest.approx(0.02, abs=1e-6)
    phi, ok = estimate_slope(plane_points_C(-0.03, 0.0, 0.0, X_WC), X_WC, 0.0)
    assert ok and phi == pytest.approx(-0.03, abs=1e-6)


def test_deterministic_with_seed():
    X_WC = camera_pose()
    P = plane_points_C(0.1, 0.05, 0.0, X_WC, noise=0.004, outliers=0.3)
    results = {estimate_slope(P, X_WC, 0.0) for _ in range(3)}
    assert len(results) == 1


def test_slope_from_normal_makes_normal_upward():
    a = 0.2
    n = np.array([-math.sin(a), 0.0, math.cos(a)])
    assert slope_from_normal(n, 0.0) == pytest.approx(a)
    assert slope_from_normal(-n, 0.0) == pytest.approx(a)
    assert slope_from_normal(n, math.pi) == pytest.approx(-a)
    assert slope_from_normal(n, 0.0, deadband=0.25) == 0.0


@pytest.mark.parametrize(
    "field, value, rule",
    [
        ("downsample", 0, r"slope\.downsample must be >= 1"),
        ("downsample", 2.5, r"slope\.downsample must be an integer"),
        ("inlier_threshold", 0.0, r"slope\.inlier_threshold must be a finite number > 0"),
        ("deadband", -0.1, r"slope\.deadband must be in \[0, pi/2\)"),
        ("ransac_n", 2, r"slope\.ransac_n must be >= 3"),
        ("iterations", 0, r"slope\.iterations must be >= 1"),
        ("seed", -1, r"slope\.seed must be >= 0"),
        ("seed", 99999999999, r"slope\.seed must be <= 2147483647"),
        ("min_points", 2, r"slope\.min_points must be >= slope\.ransac_n"),
        ("max_tilt", 0.0, r"slope\.max_tilt must be in \(0, pi/2\]"),
    ],
)
def test_params_validation(field, value, rule):
    with pytest.raises(ValueError, match=rule):
        SlopeParams(**{field: value})
    params = SlopeParams()  # mutated after construction: validate() catches it
    setattr(params, field, value)
    with pytest.raises(ValueError, match=rule):
        params.validate()
    with pytest.raises(ValueError, match=rule):
        SlopeEstimator(params)


def test_estimator_rejects_bad_period():
    with pytest.raises(ValueError, match="period must be > 0"):
        SlopeEstimator(period=0.0)


def _cloud(points_C):
    cloud = PointCloud(len(points_C))
    cloud.mutable_xyzs()[:] = np.asarray(points_C, np.float32).T
    return cloud


def test_estimator_structure():
    system = SlopeEstimator(period=0.1)
    assert [system.get_input_port(i).get_name() for i in range(3)] == [
        "point_cloud",
        "camera_pose",
        "robot_pose",
    ]
    assert system.GetInputPort("robot_pose").size() == 3
    assert system.GetOutputPort("slope").size() == 1
    assert system.GetOutputPort("valid").size() == 1
    context = system.CreateDefaultContext()
    assert context.num_discrete_state_groups() == 2
    assert system.GetOutputPort("slope").Eval(context)[0] == 0.0
    assert system.GetOutputPort("valid").Eval(context)[0] == 0.0
    (period, offset) = (system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec(), 0.0)
    assert period == 0.1 and offset == 0.0


def test_estimator_updates_and_holds_last_good_value():
    yaw = 0.5
    X_WC = camera_pose(yaw)
    system = SlopeEstimator()
    context = system.CreateDefaultContext()
    system.GetInputPort("camera_pose").FixValue(context, AbstractValue.Make(X_WC))
    system.GetInputPort("robot_pose").FixValue(context, [1.0, 2.0, yaw])
    cloud_port = system.GetInputPort("point_cloud")

    def step(points_C):
        cloud_port.FixValue(context, AbstractValue.Make(_cloud(points_C)))
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
        slope = system.GetOutputPort("slope").Eval(context)[0]
        return slope, system.GetOutputPort("valid").Eval(context)[0]

    up = plane_points_C(0.148, 0.0, yaw, X_WC)
    slope, valid = step(up)
    assert slope == pytest.approx(0.148, abs=1e-5) and valid == 1.0  # float32 cloud
    slope, valid = step(np.zeros((0, 3)))  # empty: hold, flag invalid
    assert slope == pytest.approx(0.148, abs=1e-5) and valid == 0.0
    slope, valid = step(np.full((100, 3), np.nan))
    assert slope == pytest.approx(0.148, abs=1e-5) and valid == 0.0
    slope, valid = step(plane_points_C(-0.1, 0.0, yaw, X_WC))  # recovers
    assert slope == pytest.approx(-0.1, abs=1e-5) and valid == 1.0
    slope, valid = step(plane_points_C(0.01, 0.0, yaw, X_WC))  # flat within the deadband
    assert slope == 0.0 and valid == 1.0


def test_params_load_from_yaml():
    from pydrake.common.yaml import yaml_load_typed

    params = yaml_load_typed(schema=SlopeParams, data="downsample: 10\ndeadband: 0.03\n")
    assert params == SlopeParams(downsample=10, deadband=0.03)


def test_slope_error_summary_excludes_flat_and_transitions():
    from guide_diagram.evaluation.metrics import slope_error_summary

    t = np.arange(0.0, 10.0, 0.1)
    phi_true = np.where(t < 3.0, 0.0, np.where(t < 6.0, 0.1, 0.15))
    phi_hat = phi_true + np.where(t < 4.0, 0.05, 0.002)  # big error only near t = 3
    phi_hat[(t > 6.0) & (t < 7.0)] = 0.1  # lag at the second transition
    phi_hat[t > 8.95] = 0.15 + 0.01  # the last second off by 0.01
    summary = slope_error_summary(t, phi_hat, phi_true, window=1.0)
    # Kept: 4.1 <= t <= 4.9 (0.002) and 7.1 <= t (0.002, or 0.01 from t = 9.0).
    kept = ((t > 4.0 + 1e-9) & (t < 5.0 - 1e-9)) | (t > 7.0 + 1e-9)
    assert summary["count"] == kept.sum()
    expected = np.abs(phi_hat - phi_true)[kept]
    assert summary["median"] == pytest.approx(np.median(expected))
    assert summary["max"] == pytest.approx(0.01)
    assert slope_error_summary(t, 0 * t, 0 * t)["count"] == 0
    with pytest.raises(ValueError, match="same length"):
        slope_error_summary(t, phi_hat[:-1], phi_true)


def test_slope_error_summary_ignores_heading_wobble():
    from guide_diagram.evaluation.metrics import slope_error_summary

    t = np.arange(0.0, 10.0, 0.1)
    wobble = 1e-5 * np.sin(7.0 * t)
    phi_true = np.where(t < 3.0, 0.0, 0.148) + wobble
    phi_hat = np.where(t < 3.0, 0.0, 0.148 + 0.004)
    summary = slope_error_summary(t, phi_hat, phi_true)
    assert summary["count"] == np.sum(t > 4.0 + 1e-9)
    assert summary["median"] == pytest.approx(0.004, abs=2e-5)


def test_wall_in_view_gives_no_estimate():
    # A vertical wall 1.5 m ahead filling the view: not terrain, so ok is False.
    rng = np.random.default_rng(0)
    n = 19200
    p_W = np.column_stack([np.full(n, 2.0), rng.uniform(-2, 2, n), rng.uniform(0.0, 2.0, n)])
    X_WC = camera_pose(0.0, math.radians(10.0), p=(0.5, 0.0, 0.55))
    P_C = X_WC.inverse().multiply(p_W.T).T
    assert estimate_slope(P_C, X_WC, 0.0) == (0.0, False)
    # A 30 deg ramp (steep, but below max_tilt) still reads.
    X_WC = camera_pose(0.0)
    phi, ok = estimate_slope(plane_points_C(math.radians(30.0), 0.0, 0.0, X_WC), X_WC, 0.0)
    assert ok and phi == pytest.approx(math.radians(30.0), abs=1e-6)
    phi, ok = estimate_slope(
        plane_points_C(0.3, 0.0, 0.0, X_WC), X_WC, 0.0, SlopeParams(max_tilt=0.2)
    )
    assert (phi, ok) == (0.0, False)


def test_invalid_params_raise_in_the_pure_function():
    params = SlopeParams()
    params.downsample = 0
    with pytest.raises(ValueError, match="downsample must be >= 1"):
        estimate_slope(np.zeros((100, 3)), RigidTransform(), 0.0, params)
