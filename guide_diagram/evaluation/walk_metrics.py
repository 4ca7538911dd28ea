"""Metrics of a walk of the robot alone (the ``walk-*`` scenarios and the walking
benchmarks), from its logged plant state: planar pose and twist, mean speeds, drift.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

#: Speeds are averaged from this time on (s).
SETTLE_TIME = 3.0


def planar_logs(t: np.ndarray, x: np.ndarray, nq: int) -> dict[str, np.ndarray]:
    """``p_B`` (x, y, yaw), ``v_B`` (heading-frame v_x, v_y, w_z) and ``z_B`` from states.

    ``x`` is nx x N (as LogVectorOutput stores it), floating base first.
    """
    q, v = x[:nq], x[nq:]
    w, qx, qy, qz = q[0], q[1], q[2], q[3]
    yaw = np.arctan2(2 * (w * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    c, s = np.cos(yaw), np.sin(yaw)
    vx_W, vy_W = v[3], v[4]
    tilt = np.arccos(np.clip(1 - 2 * (qx * qx + qy * qy), -1.0, 1.0))
    return {
        "t": t,
        "p_B": np.column_stack([q[4], q[5], yaw]),
        "v_B": np.column_stack([c * vx_W + s * vy_W, -s * vx_W + c * vy_W, v[2]]),
        "z_B": q[6].copy(),
        "tilt": tilt,
    }


def walk_summary(
    logs: dict[str, np.ndarray], command: Sequence[float], start_pose: Sequence[float]
) -> dict[str, float | bool]:
    """Metrics of a walk: mean speeds from SETTLE_TIME on, lateral drift, yaw-rate error.

    ``lateral_drift`` is the distance from the start line (through the start pose along the
    start heading) after 10 m travelled along it (or at the end if the walk is shorter);
    ``lateral_drift_max`` the largest such distance during the run.
    """
    t, p, v = logs["t"], logs["p_B"], logs["v_B"]
    settled = t >= SETTLE_TIME
    if not settled.any():
        settled = np.ones_like(t, bool)
    x0, y0, yaw0 = (float(a) for a in start_pose)
    c, s = math.cos(yaw0), math.sin(yaw0)
    along = c * (p[:, 0] - x0) + s * (p[:, 1] - y0)
    lateral = -s * (p[:, 0] - x0) + c * (p[:, 1] - y0)
    reached = np.flatnonzero(along >= 10.0)
    k = int(reached[0]) if reached.size else len(t) - 1
    mean_speed = float(np.mean(v[settled, 0]))
    mean_yaw_rate = float(np.mean(v[settled, 2]))
    return {
        "mean_speed": mean_speed,
        "mean_lateral_speed": float(np.mean(v[settled, 1])),
        "speed_error": abs(mean_speed - float(command[0])),
        "lateral_drift": float(abs(lateral[k])),
        "lateral_drift_max": float(np.max(np.abs(lateral[: k + 1]))),
        "distance": float(along[-1]),
        "mean_yaw_rate": mean_yaw_rate,
        "yaw_rate_error": abs(mean_yaw_rate - float(command[2])),
        "min_height": float(np.min(logs.get("height", logs["z_B"]))),
        "max_tilt_deg": float(np.degrees(np.max(logs["tilt"]))),
    }
