"""Scenario metrics (guide_diagram.evaluation.metrics) on synthetic logs built by hand."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from guide_diagram.control.admittance import AdmittanceParams
from guide_diagram.control.path_config import Line, PathConfig
from guide_diagram.evaluation.metrics import (
    COMPLETION_TOLERANCE,
    along_path_offset,
    along_path_velocity,
    generic_metrics,
    stop_force_metrics,
    user_stop_metrics,
)
from guide_diagram.sim.scenario import Scenario
from guide_diagram.world.human import HumanEvent, HumanParams
from guide_diagram.world.scripted_wrench import ScriptedWrenchConfig

DT = 0.01
ADM = AdmittanceParams(mass=52.1, inertia_zz=6.26).resolved()


def rot(yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def built_for(scenario: Scenario):
    """What the metrics read from a GuideDiagram: the scenario, the path, the admittance."""
    return SimpleNamespace(scenario=scenario, path=scenario.path.build(), admittance_params=ADM)


def logs_with_speed(t, speed, yaw_R=0.7, yaw_B=0.9, lateral=0.3):
    """Logs where the robot moves at ``speed`` along x_R plus ``lateral`` across it, its own
    yaw differing from the path's (v_B is in F_B)."""
    n = len(t)
    v_W = np.outer(speed, [math.cos(yaw_R), math.sin(yaw_R)]) + lateral * np.array(
        [-math.sin(yaw_R), math.cos(yaw_R)])
    v_B = v_W @ rot(yaw_B)  # rows: R(yaw_B)^T v_W
    return {
        "t": t,
        "v_B": np.column_stack([v_B, np.zeros(n)]),
        "p_B": np.column_stack([np.zeros((n, 2)), np.full(n, yaw_B)]),
        "p_R": np.column_stack([np.zeros((n, 2)), np.full(n, yaw_R)]),
    }


def test_along_path_velocity_and_offset_project_on_x_R():
    t = np.arange(0.0, 1.0, DT)
    speed = np.linspace(-0.2, 0.6, len(t))
    logs = logs_with_speed(t, speed)
    np.testing.assert_allclose(along_path_velocity(logs), speed, atol=1e-12)
    # p_C 0.3 m behind p_R along x_R and 0.1 m to its left: the along-path offset is -0.3.
    yaw_R = 0.7
    back, left = -0.3, 0.1
    p_C = back * np.array([math.cos(yaw_R), math.sin(yaw_R)]) + left * np.array(
        [-math.sin(yaw_R), math.cos(yaw_R)])
    logs["p_C"] = np.tile(np.concatenate([p_C, [0.0]]), (len(t), 1))
    np.testing.assert_allclose(along_path_offset(logs, "p_C", "p_R"), back, atol=1e-12)


# --------------------------------------------------------------------------- user stop


def stop_scenario(enabled=True, events=None):
    events = [HumanEvent("stop", 20.0, 3.0)] if events is None else events
    return Scenario(human=HumanParams(enabled=enabled, events=events))


def stop_profile(t):
    """0.5 m/s, from 20 s down to 0 at 0.25 m/s^2 (0.1 m/s at 21.6 s), at rest until 23.5 s,
    then up at 0.25 m/s^2 (0.1 m/s at 23.9 s), back to 0.5 m/s."""
    return np.clip(np.maximum(0.5 - 0.25 * (t - 20.0), 0.25 * (t - 23.5)), 0.0, 0.5)


def test_user_stop_metrics_by_hand():
    t = np.round(np.arange(0.0, 30.0 + DT / 2, DT), 10)
    logs = logs_with_speed(t, stop_profile(t))
    m = user_stop_metrics(built_for(stop_scenario()), logs)
    assert m["user_stop_at"] == 20.0 and m["user_resume_at"] == 23.0
    # A linear ramp is its own moving average (the kinks are > 0.25 s from the crossings);
    # the even 50-sample window is centred half a sample off, so within one sample.
    assert m["stop_time"] == pytest.approx(1.6, abs=DT + 1e-9)
    assert m["resume_time"] == pytest.approx(0.9, abs=DT + 1e-9)


def test_the_moving_average_removes_the_in_stride_oscillation():
    """A 2 Hz, 0.15 m/s trot oscillation: the raw speed dips below 0.1 m/s at once, its
    0.5 s average (one full period) does not."""
    t = np.round(np.arange(0.0, 30.0 + DT / 2, DT), 10)
    oscillation = 0.15 * np.sin(2 * math.pi * 2.0 * t)
    logs = logs_with_speed(t, stop_profile(t) + oscillation)
    m = user_stop_metrics(built_for(stop_scenario()), logs)
    assert m["stop_time"] == pytest.approx(1.6, abs=DT + 1e-9)
    assert m["resume_time"] == pytest.approx(0.9, abs=DT + 1e-9)
    raw = stop_profile(t) + oscillation
    first_raw = t[(t >= 20.0) & (np.abs(raw) < 0.1)][0] - 20.0
    assert first_raw < 1.4  # what an unfiltered threshold would have reported (1.3 s)


def test_user_stop_metrics_none_when_it_never_happens():
    t = np.round(np.arange(0.0, 30.0 + DT / 2, DT), 10)
    # Never slows down.
    m = user_stop_metrics(built_for(stop_scenario()), logs_with_speed(t, np.full(len(t), 0.5)))
    assert m["stop_time"] is None
    # Stops and never moves again (or the run ends first).
    speed = np.clip(0.5 - 0.25 * (t - 20.0), 0.0, 0.5)
    m = user_stop_metrics(built_for(stop_scenario()), logs_with_speed(t, speed))
    assert m["stop_time"] == pytest.approx(1.6, abs=DT + 1e-9) and m["resume_time"] is None
    # Slowing down to 0.3 m/s is not stopping.
    speed = np.where(t < 20.0, 0.5, 0.3)
    m = user_stop_metrics(built_for(stop_scenario()), logs_with_speed(t, speed))
    assert m["stop_time"] is None
    # Backing away at 0.2 m/s after the stop is not resuming (moving along +x_R is).
    speed = np.clip(0.5 - 0.25 * (t - 20.0), -0.2, 0.5)
    m = user_stop_metrics(built_for(stop_scenario()), logs_with_speed(t, speed))
    assert m["stop_time"] == pytest.approx(1.6, abs=DT + 1e-9) and m["resume_time"] is None


def test_user_stop_metrics_only_for_a_user_who_stops():
    t = np.round(np.arange(0.0, 5.0, DT), 10)
    logs = logs_with_speed(t, np.full(len(t), 0.5))
    assert user_stop_metrics(built_for(stop_scenario(enabled=False)), logs) == {}
    hold = [HumanEvent("hold_back", 1.0, 2.0, factor=0.5)]
    assert user_stop_metrics(built_for(stop_scenario(events=hold)), logs) == {}
    assert user_stop_metrics(built_for(Scenario()), logs) == {}  # default: no user


# --------------------------------------------------------------------------- stop force


def stop_force_logs(force, t_force=12.0, duration=30.0, v_nom=0.5):
    """A run on the closed form: v_nom until t_force, then at rest (F >= d v) with p_C the
    closed-form distance behind p_R, or at v_nom - F/d (F < d v); w_hat = -F after t_force."""
    t = np.round(np.arange(0.0, duration + DT / 2, DT), 10)
    n = len(t)
    stops = force >= ADM.d_nominal * v_nom
    after = t >= t_force
    speed = np.where(after, 0.0 if stops else v_nom - force / ADM.d_nominal, v_nom)
    x_B = np.concatenate([[0.0], np.cumsum(speed[:-1] * DT)])
    offset = (force - ADM.d_nominal * v_nom) / ADM.k_nominal if stops else 0.0
    w = np.zeros((n, 3))
    w[after, 0] = -force
    zeros = np.zeros(n)
    return {
        "t": t,
        "p_B": np.column_stack([x_B, zeros, zeros]),
        "p_C": np.column_stack([x_B, zeros, zeros]),
        "p_R": np.column_stack([x_B + np.where(after, offset, 0.0), zeros, zeros]),
        "v_B": np.column_stack([speed, zeros, zeros]),
        "w_hat": w,
        "w_true": w.copy(),
    }


def stop_force_scenario(force, start=12.0):
    return Scenario(scripted_wrench=[ScriptedWrenchConfig(start=start,
                                                          wrench_B=[-force, 0.0, 0.0])])


def test_stop_force_metrics_when_the_force_stops_the_robot():
    force = 50.0
    built = built_for(stop_force_scenario(force))
    logs = stop_force_logs(force)
    m = stop_force_metrics(built, logs)
    d, k = ADM.d_nominal, ADM.k_nominal
    assert d == pytest.approx(2 * math.sqrt(40.0 * 52.1))
    assert m["force_applied"] == 50.0 and m["force_time"] == 12.0
    assert m["force_to_stop_closed_form"] == pytest.approx(d * 0.5)
    assert m["stops_closed_form"] is True
    assert m["offset_closed_form"] == pytest.approx((50.0 - d * 0.5) / k)
    assert m["final_offset_C_behind_R"] == pytest.approx(m["offset_closed_form"], rel=1e-12)
    assert m["offset_relative_error"] == pytest.approx(0.0, abs=1e-12)
    assert m["final_speed"] == 0.0 and m["final_position_drift"] == 0.0
    assert m["w_hat_x_mean_before"] == 0.0
    assert m["w_hat_x_final"] == -50.0 and m["w_true_x_final"] == -50.0
    assert "speed_closed_form" not in m
    # A robot 10 % short of the closed-form offset reads a 10 % error.
    logs["p_R"][:, 0] -= np.where(logs["t"] >= 12.0, 0.1 * m["offset_closed_form"], 0.0)
    m = stop_force_metrics(built, logs)
    assert m["offset_relative_error"] == pytest.approx(0.1, rel=1e-9)


def test_stop_force_metrics_when_the_robot_keeps_moving():
    force = 30.0
    m = stop_force_metrics(built_for(stop_force_scenario(force)), stop_force_logs(force))
    assert m["stops_closed_form"] is False
    assert m["speed_closed_form"] == pytest.approx(0.5 - 30.0 / ADM.d_nominal)
    assert m["final_speed"] == pytest.approx(m["speed_closed_form"], rel=1e-12)
    assert m["speed_relative_error"] == pytest.approx(0.0, abs=1e-12)
    # Moving: the last 2 s cover (v_nom - F/d) * 2 m.
    assert m["final_position_drift"] == pytest.approx(m["speed_closed_form"] * 2.0, rel=1e-9)
    assert "offset_closed_form" not in m


def test_stop_force_metrics_sum_the_events_and_average_before():
    """Two events from 10 s and 12 s: their forces add up; the 'before' window is 3 s up to
    the first one, where a bias of w_hat shows."""
    scenario = Scenario(scripted_wrench=[
        ScriptedWrenchConfig(start=12.0, wrench_B=[-30.0, 0.0, 0.0]),
        ScriptedWrenchConfig(start=10.0, wrench_B=[-20.0, 0.0, 0.0]),
    ])
    logs = stop_force_logs(50.0, t_force=10.0)
    t = logs["t"]
    logs["w_hat"][t < 10.0, 0] = np.where(t[t < 10.0] < 3.0, 100.0, 4.0)  # settling, then bias
    m = stop_force_metrics(built_for(scenario), logs)
    assert m["force_applied"] == 50.0 and m["force_time"] == 10.0
    assert m["w_hat_x_mean_before"] == pytest.approx(4.0)  # t in [3, 10): the settled bias


# --------------------------------------------------------------------------- generic


def test_generic_metrics_by_hand():
    scenario = Scenario(path=PathConfig(speed=0.5, segments=[Line([0.0, 0.0], [10.0, 0.0])]))
    t = np.round(np.arange(0.0, 25.0 + DT / 2, DT), 10)
    n = len(t)
    s = np.minimum(0.5 * t, 10.0)
    zeros = np.zeros(n)
    p_R = np.column_stack([s, zeros, zeros])
    p_B = p_R + np.column_stack([zeros - 0.03, np.full(n, 0.04), zeros])  # 5 cm off
    p_B[t >= 20.0, 1] = 0.12  # 0.13 m off at the end
    w_hat = np.column_stack([np.full(n, 3.0), np.full(n, -4.0), np.full(n, 9.0)])  # |f| = 5
    w_hat[n // 2, :2] = [12.0, 0.0]
    tank = np.linspace(0.5, 2.5, n)
    w_true = w_hat.copy()
    w_true[n // 3, :2] = [0.0, -200.0]  # a push the low-pass smooths away
    logs = {"t": t, "s": s, "p_R": p_R, "p_B": p_B, "w_hat": w_hat, "w_true": w_true,
            "tank": tank}
    m = generic_metrics(built_for(scenario), logs)
    assert m["path_length"] == 10.0 and m["final_arc_length"] == 10.0
    assert m["completed"] is True
    # The reference is within the tolerance of the end 0.1 s before reaching it.
    assert m["time_to_complete"] == pytest.approx(20.0 - COMPLETION_TOLERANCE / 0.5, abs=1e-9)
    late = t >= 20.0
    expected_tracking = (0.05 * np.sum(~late) + math.hypot(0.03, 0.12) * np.sum(late)) / n
    assert m["tracking_error_mean"] == pytest.approx(expected_tracking, rel=1e-12)
    assert m["tracking_error_max"] == pytest.approx(math.hypot(0.03, 0.12), rel=1e-12)
    # Interaction: the mean norm of the linear part of w_hat (tau_z left out).
    assert m["interaction"] == pytest.approx((5.0 * (n - 1) + 12.0) / n, rel=1e-12)
    assert m["max_force"] == 200.0  # the true handle force
    assert m["max_force_estimate"] == 12.0  # the estimate's peak
    assert m["tank_min"] == 0.5 and m["tank_max"] == 2.5
    # Not completed: the reference stops 1 m short.
    logs["s"] = np.minimum(0.5 * t, 9.0)
    m = generic_metrics(built_for(scenario), logs)
    assert m["completed"] is False and m["time_to_complete"] is None
    assert m["final_arc_length"] == 9.0


def test_flat_deadband_share_counts_one_sample_per_frame_on_flat_ground():
    from guide_diagram.evaluation.metrics import flat_deadband_share

    t = np.arange(0.0, 20.0, 0.01)
    phi_true = np.where((t >= 10.0), 0.15, 0.0)  # flat, then a slope from 10 s
    phi_hat = np.zeros_like(t)
    phi_hat[(t >= 2.0) & (t < 3.0)] = 0.03  # 10 frames outside the deadband
    phi_hat[t >= 10.0] = 0.15
    out = flat_deadband_share(t, phi_hat, phi_true, period=0.1, window=1.0)
    # flat frames: 0 .. 9 s (the last second before the change is left out) = 90 frames
    assert out["count"] == 90
    assert out["share"] == pytest.approx(80 / 90)
    assert out["max_abs"] == pytest.approx(0.03)
