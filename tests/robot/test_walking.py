"""Walking runs: the fall check, the planar logs, and closed-loop walks (the handle-force
block is in test_handle_force.py, the benchmark in tests/sim/test_bench.py).

The fast test walks 5 s on flat ground; the 60 s scenarios of issue 3 run with
``pytest -m slow``.
"""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant

from guide_diagram.robot import model as robot
from guide_diagram.robot.walking import (
    SETTLE_TIME,
    has_fallen,
    planar_logs,
    simulate_walk,
    walk_summary,
)

TARGET_SPEED = 0.5


def _state(z: float, roll: float) -> np.ndarray:
    q = np.zeros(7)
    q[:4] = [math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0]
    q[6] = z
    return q


def test_fall_check():
    assert not has_fallen(_state(0.55, 0.0), 0.0)
    assert has_fallen(_state(0.20, 0.0), 0.0)
    assert not has_fallen(_state(1.55, 0.0), 1.0)  # on a plateau 1 m high
    assert has_fallen(_state(1.20, 0.0), 1.0)
    assert not has_fallen(_state(0.55, math.radians(40)), 0.0)
    assert has_fallen(_state(0.55, math.radians(50)), 0.0)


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


def _check_straight(summary: dict, duration: float) -> None:
    assert not summary["fell"]
    assert summary["duration"] == pytest.approx(duration)
    assert abs(summary["mean_speed"] - TARGET_SPEED) < 0.05
    assert summary["lateral_drift"] < 0.2


def test_short_walk_tracks_the_speed():
    duration = 5.0
    logs, summary = simulate_walk((TARGET_SPEED, 0.0, 0.0), duration=duration)
    _check_straight(summary, duration)
    assert logs["fell"] is False
    assert logs["p_B"].shape == (len(logs["t"]), 3) and logs["u"].shape == logs["p_B"].shape
    assert logs["t"][1] - logs["t"][0] == pytest.approx(0.01)
    assert logs["t"][-1] >= SETTLE_TIME
    # it moved forward by about the commanded distance (accelerating in the first second)
    assert 0.8 * TARGET_SPEED * duration < logs["p_B"][-1, 0] < 1.1 * TARGET_SPEED * duration


def test_command_steps_follow_the_schedule():
    logs, summary = simulate_walk(
        (0.3, 0.0, 0.0), duration=3.0, command_steps=[(1.5, (0.5, 0.0, 0.0))]
    )
    assert not summary["fell"]
    t, u, v = logs["t"], logs["u"], logs["v_B"][:, 0]
    assert np.all(u[t < 1.5 - 1e-9] == [0.3, 0.0, 0.0])
    assert np.all(u[t >= 1.5] == [0.5, 0.0, 0.0])
    # the speed follows the step (stride means: 1 to 1.5 s, then 2.5 to 3 s)
    assert np.mean(v[(t >= 1.0) & (t < 1.5)]) == pytest.approx(0.3, abs=0.05)
    assert np.mean(v[t >= 2.5]) == pytest.approx(0.5, abs=0.05)
    with pytest.raises(ValueError, match="command_steps"):
        simulate_walk((0.3, 0.0, 0.0), duration=1.0, command_steps=[(0.5, (1.0, 0.0))])


# ----------------------------------------------------------------------------- slow

LONG = 60.0


def _playground():
    from guide_diagram.world.terrain import TerrainParams

    return TerrainParams(layout="playground")


@pytest.mark.slow
def test_walk_flat_60s():
    _, summary = simulate_walk((TARGET_SPEED, 0.0, 0.0), duration=LONG)
    _check_straight(summary, LONG)


@pytest.mark.slow
def test_walk_uphill_60s():
    _, summary = simulate_walk(
        (TARGET_SPEED, 0.0, 0.0), terrain=_playground(), duration=LONG, start_pose=(0, 0, 0)
    )
    _check_straight(summary, LONG)


@pytest.mark.slow
def test_walk_downhill_60s():
    _, summary = simulate_walk(
        (TARGET_SPEED, 0.0, 0.0), terrain=_playground(), duration=LONG, start_pose=(29, 0, 0)
    )
    _check_straight(summary, LONG)


@pytest.mark.slow
def test_walk_turn_60s():
    yaw_rate = TARGET_SPEED / 2.0  # 2 m radius
    _, summary = simulate_walk((TARGET_SPEED, 0.0, yaw_rate), duration=LONG)
    assert not summary["fell"]
    assert summary["yaw_rate_error"] < 0.05
    assert abs(summary["mean_speed"] - TARGET_SPEED) < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("force", [(-50.0, 0.0, 0.0), (0.0, 50.0, 0.0)], ids=["behind", "side"])
def test_handle_pull_does_not_topple(force):
    _, summary = simulate_walk((TARGET_SPEED, 0.0, 0.0), duration=LONG, handle_force_W=force)
    assert not summary["fell"]


def test_start_pose_on_the_plateau_is_standing_on_it():
    from guide_diagram.world import terrain

    params = _playground()
    x0 = 29.0
    ground = terrain.height_at(params, x0, 0.0)
    assert ground > 2.0
    plant = MultibodyPlant(1e-3)
    model = robot.add_guide_dog(plant)
    robot.set_default_standing_pose(plant, model, x=x0, ground_z=ground)
    plant.Finalize()
    X_WB: RigidTransform = plant.GetBodyByName("base", model).EvalPoseInWorld(
        plant.CreateDefaultContext()
    )
    assert X_WB.translation()[2] == pytest.approx(ground + robot.NOMINAL_BASE_HEIGHT)
