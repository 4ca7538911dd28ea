"""Running the guide-dog diagram (guide_diagram.sim.run): the log.npz keys at 100 Hz, the
Meshcat recording, bad scenarios rejected before simulating, deterministic runs, and the run
monitor ending a completed path.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import guide_diagram.sim.run as run_module
from guide_diagram.evaluation.metrics import COMPLETION_TOLERANCE
from guide_diagram.log_format import LOG_PERIOD
from guide_diagram.sim.run import run
from guide_diagram.sim.run_folder import locked
from guide_diagram.sim.scenario import MAX_DURATION, Scenario, load_scenario
from guide_diagram.study.run import MAX_TRIAL_DURATION
from tests.sim.test_diagram import IDEAL_WITH_USER, TROT_WITH_USER

#: The log.npz keys (guide_diagram.log_format): N x 3 and N.
KEYS_N3 = ("p_B", "p_R", "p_C", "v_B", "u", "w_hat", "w_true")
KEYS_N = ("t", "phi_hat", "phi_true", "c_k", "c_d", "tank", "storage")


# --------------------------------------------------------------------------- logs


def check_logs(logs: dict, duration: float, extra_n3=(), extra=None) -> None:
    n = int(round(duration / LOG_PERIOD)) + 1
    np.testing.assert_allclose(logs["t"], LOG_PERIOD * np.arange(n), atol=1e-9)  # 100 Hz
    for key in KEYS_N3 + tuple(extra_n3):
        assert logs[key].shape == (n, 3), key
        assert np.all(np.isfinite(logs[key])), key
    for key in KEYS_N:
        assert logs[key].shape == (n,), key
        assert np.all(np.isfinite(logs[key])), key
    assert logs["fell"].shape == () and logs["fell"].dtype == bool
    for key, width in (extra or {}).items():
        assert logs[key].shape == (n, width), key


def test_ideal_run_with_user_logs_the_design_keys(tmp_path):
    logs, summary = run(load_scenario("study-test-4", overrides=IDEAL_WITH_USER),
                        duration=1.5, out_dir=tmp_path)
    check_logs(logs, 1.5, extra_n3=("f_grip", "p_H"), extra={"v_H": 2})
    assert not logs["fell"] and not summary["fell"]
    with np.load(tmp_path / "log.npz") as saved:
        for key in KEYS_N3 + KEYS_N + ("fell", "p_H", "f_grip"):
            np.testing.assert_array_equal(saved[key], logs[key], err_msg=key)
    # The camera sees the flat start of the path and the grip force is the user's.
    assert np.all(np.abs(logs["phi_hat"][logs["t"] > 0.5]) < np.radians(2.0))
    assert np.max(np.abs(logs["f_grip"][:, 2])) == 0.0


@pytest.mark.slow
def test_trot_run_with_user_does_not_fall_and_logs_at_100_hz(tmp_path):
    """About 20 s of wall time here: 2 s of the walking robot with camera, observer, user."""
    logs, summary = run(load_scenario("stop-force", overrides=TROT_WITH_USER), duration=2.0)
    check_logs(logs, 2.0, extra_n3=("f_grip", "w_raw"), extra={"p_H": 3, "v_H": 2, "stance": 4})
    assert not logs["fell"] and not summary["fell"]
    # It walks off along the path, the user following behind the grip.
    assert logs["p_B"][-1, 0] > 0.3
    assert logs["p_H"][-1, 0] < logs["p_B"][-1, 0]
    assert abs(logs["p_B"][-1, 1]) < 0.2


def test_record_writes_a_self_contained_html(tmp_path):
    out = tmp_path / "sub" / "a.html"
    run(load_scenario("stop-force-ideal"), duration=0.3, record=out)
    text = out.read_text()
    assert len(text) > 10_000
    assert text.lstrip().lower().startswith("<!doctype html")
    assert "set_animation" in text  # the recorded frames are embedded


# --------------------------------------------------------------------------- bad scenarios


@pytest.fixture
def no_simulation(monkeypatch):
    """Any attempt to simulate fails the test: errors must come before."""

    def forbidden(*args, **kwargs):
        raise AssertionError("a Simulator was created for an invalid scenario")

    monkeypatch.setattr(run_module, "Simulator", forbidden)


@pytest.mark.parametrize(
    "text, field, rule",
    [
        ("human: {enabled: true, walk_speed: 1.0}\n", "walk_speed", "unknown"),
        ("human: {mass: heavy}\n", "human.mass", "float"),
        ("duration: soon\n", "duration", "float"),
        ("human: {events: [{kind: stop, start: 20.0, duration: -3.0}]}\n",
         r"human.events\[0\].duration", "> 0"),
        ("human: {events: [{kind: sit}]}\n", r"human.events\[0\].kind", "must be one of"),
        ("human: {reaction_delay: -0.1}\n", "human.reaction_delay", "in [0, 2]"),
        ("tank: {e_min: 1.0, e_init: 0.5}\n", "tank", "e_min < e_init"),
        ("walk_command: [0.5, 0.0, 0.0]\nlocomotion: ideal\n", "walk_command",
         "needs locomotion: trot"),
    ],
)
def test_bad_scenario_file_fails_before_simulating(tmp_path, no_simulation, text, field, rule):
    f = tmp_path / "broken-trial.yaml"
    f.write_text(text)
    with pytest.raises(ValueError) as info:
        run(load_scenario(f), duration=1.0)
    message = str(info.value)
    assert "broken-trial.yaml" in message
    assert re.search(field, message), message
    assert rule in message, message


def test_invalid_scenario_object_fails_in_the_builder(no_simulation):
    """A Scenario edited in Python (no file) is validated by build_guide_diagram / run."""
    bad = Scenario(locomotion="ideal", slope_source="profile")
    bad.tank.e_init = 9.0  # edited after construction: the builder validates again
    with pytest.raises(ValueError, match=r"tank must satisfy e_min < e_init <= e_max"):
        run(bad, duration=1.0)
    with pytest.raises(ValueError, match=r"duration must be a finite number in \(0, 3600\]"):
        run(load_scenario("stop-force-ideal"), duration=0.0)
    trot = load_scenario("stop-force", overrides="scripted_wrench: [{wrench_B: [0, 0, 5.0]}]\n")
    with pytest.raises(ValueError, match=r"scripted_wrench\[\*\]\.wrench_B\[2\]"):
        run(trot, duration=1.0)


# --------------------------------------------------------------------------- determinism


def test_ideal_run_with_user_and_camera_is_deterministic():
    """Same scenario and seed: value-for-value identical logs (seeded RANSAC, user state in
    the Context, no wall clock)."""
    text = IDEAL_WITH_USER + "human: {events: [{kind: stop, start: 1.0, duration: 0.8}]}\n"
    a, _ = run(load_scenario("study-test-4", overrides=text), duration=2.5)
    b, _ = run(load_scenario("study-test-4", overrides=text), duration=2.5)
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert np.ptp(a["p_H"][:, 0]) > 0.1  # the user moved: not trivially equal


def test_walking_run_with_user_camera_and_observer_is_deterministic():
    """The default closed loop (walking robot, observer, camera, user): two runs of the same
    scenario give the same logs value for value."""
    a, _ = run(load_scenario("study-test-2"), duration=1.2)
    b, _ = run(load_scenario("study-test-2"), duration=1.2)
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert np.ptp(a["w_raw"][:, 0]) > 0.0 and np.ptp(a["p_B"][:, 0]) > 0.01  # it moved


# --------------------------------------------------------------------------- run monitor


def test_monitor_ends_a_completed_path_after_lingering():
    """A 1 m path on the ideal base: the arc length reaches the end of the path (within the
    completion tolerance) and the run stops LINGER_AFTER_COMPLETION s later, long before
    the requested 20 s, without a fall."""
    text = ("duration: 20.0\nscripted_wrench: []\n"
            "path: {speed: 0.5, segments: [!Line {start: [0, 0], end: [1, 0]}]}\n")
    logs, summary = run(load_scenario("stop-force-ideal", overrides=text))
    end_s = 1.0 - COMPLETION_TOLERANCE
    reached = logs["t"][logs["s"] >= end_s]
    assert reached.size > 0
    t_completed, t_end = reached[0], logs["t"][-1]
    # Not before the feedforward profile (0.5 m/s, constant deceleration over the final
    # line, the only one: s(t) = v t - v^2 t^2 / (4 L)) gets there.
    v, L = 0.5, 1.0
    t_feedforward = (1.0 - (1.0 - end_s / L) ** 0.5) * 2.0 * L / v
    assert t_completed >= t_feedforward - LOG_PERIOD
    assert t_end == pytest.approx(t_completed + run_module.LINGER_AFTER_COMPLETION,
                                  abs=2 * LOG_PERIOD)
    assert t_end < 10.0
    assert summary["simulated_time"] == pytest.approx(t_end)
    assert summary["completed"] and summary["time_to_complete"] == pytest.approx(t_completed)
    assert not logs["fell"] and not summary["fell"]


# ----- reliability (merged)
@pytest.mark.parametrize("bad", [0, -1.0, math.nan, math.inf, MAX_DURATION + 1, "5", True])
def test_check_duration_refuses_nonsense(bad):
    with pytest.raises(ValueError, match=r"duration must be a finite number in \(0, 3600\]"):
        run_module.check_duration(bad)


def test_check_duration_accepts_and_the_study_bound_is_the_same():
    assert run_module.check_duration(2) == 2.0
    assert run_module.check_duration(MAX_DURATION) == MAX_DURATION
    assert MAX_TRIAL_DURATION == MAX_DURATION


def test_run_refuses_a_locked_or_foreign_folder_before_building(tmp_path, monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("built the diagram")

    monkeypatch.setattr(run_module, "build_guide_diagram", never)
    scenario = load_scenario("stop-force-ideal")
    with locked(tmp_path / "busy"), pytest.raises(ValueError, match="in use"):
        run_module.run(scenario, duration=1.0, out_dir=tmp_path / "busy")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "data.csv").write_text("x")
    with pytest.raises(ValueError, match="did not write"):
        run_module.run(scenario, duration=1.0, out_dir=tmp_path / "foreign")
    with pytest.raises(ValueError, match="is a folder"):
        run_module.run(scenario, duration=1.0, record=tmp_path)
    with pytest.raises(ValueError, match="--record animates at most 300 s"):
        run_module.run(scenario, duration=301.0, record=tmp_path / "r.html")


def test_a_normal_ideal_run_is_not_a_runaway():
    _, summary = run_module.run(load_scenario("stop-force-ideal"), duration=3.0)
    assert summary["runaway"] is False and summary["end_reason"] == "duration"
    assert summary["simulated_time"] == pytest.approx(3.0)


def test_a_walk_runs_at_the_scenarios_plant_step_and_trot_parameters():
    """Walk scenarios build the robot from the scenario's plant step and trot parameters
    (a robot's tick reaches walks too: ANYmal C fell on the ramp with its 400 Hz
    controller on the 5 ms plant)."""
    from guide_diagram.sim.run import _walk_robot

    scenario = load_scenario("walk-flat", overrides="plant: {time_step: 0.0025}\n"
                             "trot: {period: 0.0025}")
    args = _walk_robot(scenario)
    assert args["time_step"] == 0.0025 and args["params"].period == 0.0025
    assert "description" not in args  # the guide dog: the project's own model
