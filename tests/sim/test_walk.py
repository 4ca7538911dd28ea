"""Tests of guide_diagram.sim.walk: the robot alone under velocity commands (the walk-*
scenarios), ended by the run monitor if it falls."""


import numpy as np
import pytest

from guide_diagram.evaluation.walk_metrics import SETTLE_TIME
from guide_diagram.sim.walk import simulate_walk

TARGET_SPEED = 0.5

LONG = 60.0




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
