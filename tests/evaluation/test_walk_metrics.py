"""Tests of guide_diagram.evaluation.walk_metrics: planar pose and twist from the plant
state, and the metrics of a walk."""

import math

import numpy as np
import pytest

from guide_diagram.evaluation.walk_metrics import planar_logs, walk_summary

TARGET_SPEED = 0.5

LONG = 60.0



def test_planar_logs_rotate_velocity_into_the_heading_frame():
    yaw = 0.7
    nq = 7
    x = np.zeros((13, 1))
    x[0, 0], x[3, 0] = math.cos(yaw / 2), math.sin(yaw / 2)
    x[nq + 2, 0] = 0.25  # w_z
    x[nq + 3 : nq + 5, 0] = [0.5 * math.cos(yaw), 0.5 * math.sin(yaw)]
    logs = planar_logs(np.array([0.0]), x, nq)
    np.testing.assert_allclose(logs["p_B"][0], [0.0, 0.0, yaw], atol=1e-12)
    np.testing.assert_allclose(logs["v_B"][0], [0.5, 0.0, 0.25], atol=1e-12)


def test_walk_summary_drift_after_ten_metres():
    t = np.arange(0.0, 30.0, 0.01)
    x = 0.5 * t
    y = 0.01 * x  # drifts 1 cm per metre
    logs = {
        "t": t,
        "p_B": np.column_stack([x, y, np.zeros_like(t)]),
        "v_B": np.column_stack([np.full_like(t, 0.5), np.zeros_like(t), np.zeros_like(t)]),
        "z_B": np.full_like(t, 0.55),
        "tilt": np.zeros_like(t),
    }
    summary = walk_summary(logs, (0.5, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert summary["lateral_drift"] == pytest.approx(0.10, abs=1e-3)
    assert summary["mean_speed"] == pytest.approx(0.5)
