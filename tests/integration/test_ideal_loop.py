"""Closed loop with ``locomotion: ideal``: structure, the stop-force steady state in closed form.

With the base tracking u exactly (eq. 4) on a straight path at v_nom and a force F opposing
the motion, eq. (1) at steady state gives:

- F >= d_N v_nom: the robot stops, with p_C (= p_B) a distance (F - d_N v_nom) / k_N behind
  p_R (the reference cannot move backwards and keeps its feedforward velocity v_nom);
- F < d_N v_nom: it keeps moving at v_nom - F / d_N. The sampled loop adds an
  O(k_N dt / 2 d_N) ~ 0.2 % term: the admittance reads the reference the PathReference
  computed one tick earlier from p_B, i.e. v dt behind, and p_C moves by v dt within the
  step, so the spring sees on average -v dt / 2 and the balance
  d (v - v_nom) - k v dt / 2 = -F gives v = (v_nom - F / d) / (1 + k dt / (2 d)).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from guide_diagram.control.admittance import VariableAdmittance
from guide_diagram.control.path_reference import PathReference
from guide_diagram.control.policies import scaling_factor
from guide_diagram.control.tank import EnergyTank
from guide_diagram.estimation.low_pass import DiscreteLowPass
from guide_diagram.robot.ideal_base import IdealBase
from guide_diagram.sim.diagram import build_guide_diagram
from guide_diagram.sim.run import run, simulate
from guide_diagram.sim.scenario import load_scenario

ALPHA = 0.99
LOG_DT = 0.01
N3_KEYS = ("p_B", "p_R", "p_C", "v_B", "u", "w_hat", "w_true")
N_KEYS = ("t", "phi_hat", "phi_true", "c_k", "c_d", "tank", "storage")


def stop_force(force: float, start: float, duration: float, extra: str = ""):
    """stop-force-ideal with a force of ``force`` N opposing the motion from ``start`` s."""
    text = (f"duration: {duration}\n"
            f"scripted_wrench: [{{start: {start}, wrench_B: [{-force}, 0.0, 0.0]}}]\n" + extra)
    return load_scenario("stop-force-ideal", overrides=text)


def along(logs, key, heading):
    """Component of logs[key][:, :2] along the unit heading (F_W)."""
    return logs[key][:, 0] * math.cos(heading) + logs[key][:, 1] * math.sin(heading)


def tail(logs, seconds=1.0):
    return logs["t"] >= logs["t"][-1] - seconds + 1e-9


# --------------------------------------------------------------------------- structure


def test_ideal_base_structure_and_exact_integration():
    base = IdealBase((1.0, 2.0, 0.3))
    assert base.GetInputPort("velocity_command").size() == 3
    assert base.GetOutputPort("robot_pose").size() == 3
    assert base.GetOutputPort("base_velocity").size() == 3
    ctx = base.CreateDefaultContext()
    base.GetInputPort("velocity_command").FixValue(ctx, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(base.GetOutputPort("robot_pose").Eval(ctx), [1.0, 2.0, 0.3])
    # The pose is the exact motion under the command held now (feedthrough); the loop
    # admittance -> base -> admittance is broken by the admittance's state output.
    cmd = base.GetInputPort("velocity_command").get_index()
    assert base.HasDirectFeedthrough(cmd, base.GetOutputPort("robot_pose").get_index())
    with pytest.raises(ValueError, match="initial_pose"):
        IdealBase((0.0, 0.0))

    # A constant body twist (vx, vy, w) traces a circle: integrate by hand.
    vx, vy, w = 0.5, 0.1, 0.2
    builder = DiagramBuilder()
    base = builder.AddSystem(IdealBase((1.0, 2.0, 0.3)))
    src = builder.AddSystem(ConstantVectorSource([vx, vy, w]))
    builder.Connect(src.get_output_port(), base.GetInputPort("velocity_command"))
    simulator = Simulator(builder.Build())
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    simulator.AdvanceTo(3.0)
    pose = base.GetOutputPort("robot_pose").Eval(
        base.GetMyContextFromRoot(simulator.get_context()))
    psi0, psi = 0.3, 0.3 + w * 3.0
    x = 1.0 + (vx * (math.sin(psi) - math.sin(psi0)) + vy * (math.cos(psi) - math.cos(psi0))) / w
    y = 2.0 + (-vx * (math.cos(psi) - math.cos(psi0)) + vy * (math.sin(psi) - math.sin(psi0))) / w
    np.testing.assert_allclose(pose, [x, y, psi], atol=1e-7)


def test_loop_builds_without_algebraic_loops():
    built = build_guide_diagram(load_scenario("stop-force-ideal"))
    diagram = built.diagram  # Build() throws on an algebraic loop
    systems = diagram.GetSystems()
    for kind in (PathReference, VariableAdmittance, EnergyTank, IdealBase):
        assert sum(isinstance(s, kind) for s in systems) == 1, kind.__name__
    assert any(isinstance(s, DiscreteLowPass) for s in systems)
    assert diagram.num_input_ports() == 0  # closed: nothing left unconnected outside
    # Every logged signal evaluates in a default context (the state at t = 0).
    context = diagram.CreateDefaultContext()
    values = built.logged_values(context)
    for key in ("p_B", "p_R", "p_C"):
        np.testing.assert_array_equal(values[key], [0.0, 0.0, 0.0], err_msg=key)
    np.testing.assert_array_equal(values["w_hat"], 0.0)
    assert values["c_k"][0] == 1.0 and values["tank"][0] == 0.5


# --------------------------------------------------------------------------- logs


def test_log_keys_shapes_and_files(tmp_path):
    scenario = stop_force(50.0, 1.0, 3.0)
    logs = simulate(scenario, out_dir=tmp_path)
    n = round(3.0 / LOG_DT) + 1
    for key in N3_KEYS:
        assert logs[key].shape == (n, 3), key
    for key in N_KEYS:
        assert logs[key].shape == (n,), key
    assert logs["fell"].shape == () and logs["fell"].dtype == bool and not logs["fell"]
    np.testing.assert_allclose(logs["t"], LOG_DT * np.arange(n), atol=1e-12)
    # The files of the contract.
    with np.load(tmp_path / "log.npz") as saved:
        for key in N3_KEYS + N_KEYS + ("fell",):
            assert key in saved.files, key
            np.testing.assert_array_equal(saved[key], logs[key])
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("scenario", "duration", "fell", "wall_time_s", "rtf", "admittance"):
        assert key in summary, key
    assert summary["scenario"] == "stop-force-ideal" and summary["duration"] == 3.0
    for key in ("mass", "inertia_zz", "k_nominal", "k_yaw", "d_nominal", "d_yaw"):
        assert summary["admittance"][key] > 0, key
    assert summary["admittance"]["k_nominal"] == 40.0


def test_same_scenario_twice_gives_identical_logs():
    a = simulate(stop_force(50.0, 1.0, 4.0))
    b = simulate(stop_force(50.0, 1.0, 4.0))
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


# --------------------------------------------------------------------------- steady states


@pytest.fixture(scope="module")
def paper_run():
    """The shipped scenario unchanged: 50 N from t = 12 s, 30 s."""
    logs, summary = run(load_scenario("stop-force-ideal"))
    return logs, summary


def test_paper_stop_force_test(paper_run):
    logs, summary = paper_run
    adm = summary["admittance"]
    k_N, d_N, m = adm["k_nominal"], adm["d_nominal"], adm["mass"]
    assert d_N == pytest.approx(2 * math.sqrt(k_N * m), rel=1e-12)
    v_nom, F, t_force = 0.5, 50.0, 12.0
    assert F > d_N * v_nom  # the paper's 50 N is enough to stop a ~52 kg robot
    t = logs["t"]

    # Before the force: no wrench, the robot on the path at the nominal speed.
    before = t <= t_force
    np.testing.assert_array_equal(logs["w_hat"][before], 0.0)
    np.testing.assert_array_equal(logs["w_true"][before & (t < t_force)], 0.0)
    cruise = (t > t_force - 1.0) & (t < t_force)
    np.testing.assert_allclose(logs["v_B"][cruise, 0], v_nom, rtol=0.01)
    np.testing.assert_allclose(logs["p_B"][cruise, 0] - logs["p_R"][cruise, 0], 0.0,
                               atol=0.01 * v_nom)
    np.testing.assert_array_equal(logs["p_B"][:, 1:], 0.0)  # straight along x, no yaw

    # The force enters through the low-pass: w_hat = -F (1 - alpha^k), k samples after t_force.
    i0 = int(np.argmin(np.abs(t - t_force)))
    k = np.arange(0, 300)
    np.testing.assert_allclose(logs["w_hat"][i0 + k, 0], -F * (1.0 - ALPHA**k), rtol=1e-9,
                               atol=1e-12)
    np.testing.assert_array_equal(logs["w_true"][t >= t_force, 0], -F)

    # At rest, p_C a distance (F - d_N v_nom) / k_N behind p_R, and p_B on p_C.
    end = tail(logs)
    offset = (F - d_N * v_nom) / k_N
    measured = np.mean(logs["p_R"][end, 0] - logs["p_C"][end, 0])
    assert measured == pytest.approx(offset, rel=0.01)
    assert np.max(np.abs(logs["v_B"][end, 0])) < 0.002 * v_nom
    np.testing.assert_allclose(logs["p_B"][end, 0], logs["p_C"][end, 0], atol=1e-4)
    # The reference stays put (monotone arc length) but keeps its feedforward speed, so the
    # stored energy (eq. 7) is the kinetic term of dp_C - dp_R = -v_nom plus the spring.
    V = 0.5 * m * v_nom**2 + 0.5 * k_N * offset**2
    np.testing.assert_allclose(logs["storage"][end], V, rtol=0.01)
    # Nominal policies: the scales never move and the tank only fills (dissipation).
    np.testing.assert_array_equal(logs["c_k"], 1.0)
    np.testing.assert_array_equal(logs["c_d"], 1.0)
    assert np.all(np.diff(logs["tank"]) >= 0.0)
    assert logs["tank"][0] == 0.5 and np.max(logs["tank"]) <= 3.0
    # Eq. (5) tick by tick: the tank stores dt d_N |dp_C - dp_R|^2 (read at the same tick),
    # saturated at e_max.
    ev = logs["dp_C"][:, :2] - logs["dp_R"][:, :2]
    stored = np.minimum(logs["tank"][:-1] + LOG_DT * d_N * np.sum(ev[:-1] ** 2, axis=1), 3.0)
    np.testing.assert_allclose(logs["tank"][1:], stored, rtol=0, atol=1e-12)


def test_paper_summary_metrics_agree_with_the_closed_form(paper_run):
    _, summary = paper_run
    sf = summary["stop_force"]
    assert sf["stops_closed_form"] is True
    assert sf["offset_relative_error"] < 0.01


def sampled_speed(force, k, d, v_nom=0.5, dt=0.01):
    """Steady speed of the 100 Hz loop (module docstring): the paper's form plus O(k dt/2d)."""
    return (v_nom - force / d) / (1.0 + k * dt / (2.0 * d))


def _closed_loop(force, start=4.0, duration=22.0, extra=""):
    logs, summary = run(stop_force(force, start, duration, extra))
    adm = summary["admittance"]
    return logs, adm["k_nominal"], adm["d_nominal"]


# A pinned mass makes the threshold d_N v_nom known before running: m = 52.1 kg gives
# d_N = 2 sqrt(40 * 52.1) = 91.30 N s/m and d_N v_nom = 45.65 N.
PINNED = "admittance: {mass: 52.1, inertia_zz: 6.26}\n"
THRESHOLD = 2.0 * math.sqrt(40.0 * 52.1) * 0.5


@pytest.mark.parametrize("force", [30.0, 0.9 * THRESHOLD])
def test_smaller_force_keeps_moving_at_v_nom_minus_F_over_d(force):
    logs, k_N, d_N = _closed_loop(force, extra=PINNED)
    assert d_N * 0.5 == pytest.approx(THRESHOLD, rel=1e-12)
    v_nom = 0.5
    expected = v_nom - force / d_N
    end = tail(logs)
    speed = np.mean(logs["v_B"][end, 0])
    assert speed == pytest.approx(expected, rel=0.01)
    # The deviation is the sampled loop's O(k dt / 2 d) term (module docstring), nothing else.
    assert speed == pytest.approx(sampled_speed(force, k_N, d_N), rel=1e-3)
    # Still on the path, with p_C on p_B (no spring force while moving at steady speed).
    assert np.ptp(logs["v_B"][end, 0]) < 1e-4
    np.testing.assert_allclose(logs["p_C"][end, 0] - logs["p_B"][end, 0], 0.0,
                               atol=LOG_DT * v_nom)
    np.testing.assert_allclose(logs["p_R"][end, 0] - logs["p_B"][end, 0], 0.0,
                               atol=LOG_DT * v_nom)


@pytest.mark.parametrize("force", [1.1 * THRESHOLD, 70.0])
def test_larger_force_stops_with_p_C_behind_p_R(force):
    logs, k_N, d_N = _closed_loop(force, extra=PINNED)
    v_nom = 0.5
    end = tail(logs)
    offset = (force - d_N * v_nom) / k_N
    assert np.mean(logs["p_R"][end, 0] - logs["p_C"][end, 0]) == pytest.approx(offset, rel=0.01)
    assert np.max(np.abs(logs["v_B"][end, 0])) < 0.002 * v_nom
    np.testing.assert_allclose(logs["p_B"][end, 0], logs["p_C"][end, 0], atol=1e-4)


def test_stop_on_a_rotated_path():
    """Path and start pose at yaw 0.7, force along -x_B: the same closed form along x_R."""
    yaw = 0.7
    c, s = math.cos(yaw), math.sin(yaw)
    extra = PINNED + (
        f"start_pose: [0.0, 0.0, {yaw}]\n"
        "path:\n  speed: 0.5\n  segments:\n"
        f"  - !Line {{start: [0.0, 0.0], end: [{30 * c}, {30 * s}]}}\n"
        f"  - !Line {{start: [{30 * c}, {30 * s}], end: [{32 * c}, {32 * s}]}}\n"
    )
    logs, k_N, d_N = _closed_loop(50.0, extra=extra)
    end = tail(logs)
    offset = (50.0 - d_N * 0.5) / k_N
    behind = along(logs, "p_R", yaw) - along(logs, "p_C", yaw)
    assert np.mean(behind[end]) == pytest.approx(offset, rel=0.01)
    # No sideways drift or turning: the pose stays on the line at the path's yaw.
    lateral = -s * logs["p_B"][:, 0] + c * logs["p_B"][:, 1]
    assert np.max(np.abs(lateral)) < 1e-9
    np.testing.assert_allclose(logs["p_B"][:, 2], yaw, atol=1e-9)
    # The command and base twist are in F_B: along x_B only.
    np.testing.assert_allclose(logs["u"][:, 1:], 0.0, atol=1e-9)
    assert np.max(np.abs(logs["v_B"][end, 0])) < 0.002 * 0.5


@pytest.mark.parametrize("force", [30.0, 10.0])
def test_slope_policies_in_the_loop(force):
    """U stiffness / D damping on a constant 0.15 rad slope: the same closed forms with
    c_k k_N and c_d d_N; the scheduler feeds the admittance directly, the tank one tick later."""
    phi = 0.15
    extra = PINNED + (
        "stiffness_policy: U\ndamping_policy: D\n"
        f"slope_profile: [{{s: 0.0, phi: 0.0}}, {{s: 1.5, phi: 0.0}}, {{s: 2.0, phi: {phi}}}]\n"
    )
    logs, k_N, d_N = _closed_loop(force, start=7.0, duration=25.0, extra=extra)
    c_k, c_d = scaling_factor("U", phi), scaling_factor("D", phi)
    np.testing.assert_array_equal(logs["c_d"], scaling_factor("D", logs["phi_hat"]))
    # The tank applies the request of the previous tick or holds the previous scale.
    requested = scaling_factor("U", logs["phi_hat"])
    applied = np.abs(logs["c_k"][1:] - requested[:-1]) < 1e-14
    held = logs["c_k"][1:] == logs["c_k"][:-1]
    assert np.all(applied | held)
    assert logs["c_k"][-1] == c_k and logs["c_d"][-1] == c_d
    assert np.all((logs["tank"] >= 0.1) & (logs["tank"] <= 3.0))
    end = tail(logs)
    k, d = c_k * k_N, c_d * d_N
    if force >= d * 0.5:
        offset = (force - d * 0.5) / k
        assert np.mean(logs["p_R"][end, 0] - logs["p_C"][end, 0]) == pytest.approx(offset,
                                                                                   rel=0.01)
        assert np.max(np.abs(logs["v_B"][end, 0])) < 0.002 * 0.5
    else:
        speed = np.mean(logs["v_B"][end, 0])
        # c_k / c_d ~ 4 here, so the sampling term k dt / 2 d is ~0.9 %: check the sampled form.
        assert speed == pytest.approx(sampled_speed(force, k, d), rel=1e-3)
        assert speed == pytest.approx(0.5 - force / d, rel=0.02)
