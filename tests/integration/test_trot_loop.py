"""The closed loop with the walking robot: the paper's stopping test (Fig. 3) on a short horizon.

Walking quadruped, momentum observer + low-pass, depth camera and slope estimator,
admittance and tank, with 50 N opposing the motion at the handle from t = 3 s.
"""

import numpy as np
import pytest

from guide_diagram.evaluation.metrics import along_path_velocity
from guide_diagram.sim.run import run
from guide_diagram.sim.scenario import load_scenario

FORCE_AT = 3.0


@pytest.fixture(scope="module")
def stop_force_run():
    scenario = load_scenario(
        "stop-force", overrides=f"scripted_wrench: [{{start: {FORCE_AT}, wrench_B: [-50, 0, 0]}}]"
    )
    return run(scenario, duration=11.0)


def test_walks_then_stops_under_the_force(stop_force_run):
    logs, summary = stop_force_run
    assert not summary["fell"]
    assert summary["simulated_time"] == pytest.approx(11.0)
    t = logs["t"]
    speed = along_path_velocity(logs)
    # Walking at about the nominal speed before the force (in-stride sway averaged out).
    assert np.mean(speed[(t > 1.5) & (t < FORCE_AT)]) == pytest.approx(0.5, abs=0.08)
    # 50 N > d_N v_nom = 45.7 N: the robot comes to rest.
    assert abs(np.mean(speed[t > 9.0])) < 0.05


def test_observer_estimate_before_and_after_the_force(stop_force_run):
    logs, _ = stop_force_run
    t, w = logs["t"], logs["w_hat"]
    # No external force before: the estimate stays small (paper Fig. 3: friction only).
    assert np.max(np.abs(w[(t > 1.0) & (t < FORCE_AT), 0])) < 10.0
    # The filtered estimate follows the true -50 N with the chain's time constant (~1 s).
    assert np.mean(w[t > 10.0, 0]) == pytest.approx(-50.0, rel=0.1)
    np.testing.assert_allclose(logs["w_true"][t > FORCE_AT + 0.01, 0], -50.0, rtol=1e-9)


def test_flat_ground_reads_zero_slope(stop_force_run):
    logs, _ = stop_force_run
    np.testing.assert_array_equal(logs["phi_hat"], 0.0)
    assert np.all(logs["c_k"] == 1.0) and np.all(logs["c_d"] == 1.0)
