"""The full guide-dog diagram: both branches build, close without algebraic loops, connect
every input port, log the log.npz keys at 100 Hz, record Meshcat, reject bad scenarios
before simulating, and run deterministically.

(test_ideal_loop.py covers the ideal loop without a user: closed forms of the stop-force
test; here the structure of both branches and the runs with the simulated user.)
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, InputPortIndex

import guide_diagram.sim.run as run_module
from guide_diagram.log_format import LOG_PERIOD
from guide_diagram.sim.diagram import build_guide_diagram
from guide_diagram.sim.run import run
from guide_diagram.sim.scenario import Scenario, load_scenario

#: The log.npz keys (guide_diagram.log_format): N x 3 and N.
KEYS_N3 = ("p_B", "p_R", "p_C", "v_B", "u", "w_hat", "w_true")
KEYS_N = ("t", "phi_hat", "phi_true", "c_k", "c_d", "tank", "storage")

#: Input ports that are optional by design (left unconnected on purpose).
OPTIONAL_INPUTS = {
    "MultibodyPlant": lambda name: name in ("actuation", "applied_generalized_force")
    or name.endswith("_desired_state")
    or name in ("WorldModelInstance_actuation", "DefaultModelInstance_actuation"),
    "SceneGraph": lambda name: name.endswith("_configuration"),  # deformable bodies only
    "DepthImageToPointCloud": lambda name: name in ("color_image", "camera_pose"),
}

#: study-test-4 (the curve) on the ideal base: the camera and the user in the loop.
IDEAL_WITH_USER = "locomotion: ideal\n"
#: stop-force (the walking robot) with the simulated user holding the handle.
TROT_WITH_USER = "human: {enabled: true}\n"


def unconnected_inputs(diagram: Diagram, path: str = "") -> list[str]:
    """Every input port of every subsystem (recursively) neither connected nor exported."""
    connected = {(s.get_name(), int(i)) for (s, i) in diagram.connection_map()}
    for i in range(diagram.num_input_ports()):
        for system, index in diagram.GetInputPortLocators(InputPortIndex(i)):
            connected.add((system.get_name(), int(index)))
    missing = []
    for system in diagram.GetSystems():
        optional = OPTIONAL_INPUTS.get(type(system).__name__, lambda name: False)
        for i in range(system.num_input_ports()):
            name = system.get_input_port(i).get_name()
            if (system.get_name(), i) not in connected and not optional(name):
                missing.append(f"{path}{system.get_name()}.{name}")
        if isinstance(system, Diagram):
            missing += unconnected_inputs(system, f"{path}{system.get_name()}/")
    return missing


def check_structure(built) -> None:
    diagram = built.diagram
    assert diagram.num_input_ports() == 0  # a closed loop
    assert unconnected_inputs(diagram) == []
    # No algebraic loop: the simulator initialises and takes steps (Build() would also have
    # thrown on a loop of direct feedthroughs).
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.03)
    assert simulator.get_context().get_time() == pytest.approx(0.03)


@pytest.fixture(scope="module")
def ideal_built():
    return build_guide_diagram(load_scenario("study-test-4", overrides=IDEAL_WITH_USER))


def test_ideal_branch_with_user_and_camera_structure(ideal_built):
    check_structure(ideal_built)
    names = {s.get_name() for s in ideal_built.diagram.GetSystems()}
    for name in ("path_reference", "admittance", "energy_tank", "slope_scheduler",
                 "ideal_base", "grip", "human", "wrench_low_pass", "slope_estimator"):
        assert name in names, name
    assert "momentum_observer" not in names and "plant" not in names


def test_trot_branch_with_user_structure():
    built = build_guide_diagram(load_scenario("stop-force", overrides=TROT_WITH_USER))
    check_structure(built)
    diagram = built.diagram
    names = {s.get_name() for s in diagram.GetSystems()}
    for name in ("momentum_observer", "wrench_low_pass", "grip", "human", "handle_force",
                 "base_state", "slope_estimator", "scripted_wrench", "plant"):
        assert name in names, name
    assert "ideal_base" not in names
    # The plant is driven by the controller and pushed by the handle force.
    plant = diagram.GetSubsystemByName("plant")
    connected = {(s.get_name(), int(i)) for (s, i) in diagram.connection_map()}
    for port in ("applied_spatial_force", "guide_dog_actuation"):
        index = plant.GetInputPort(port).get_index()
        assert ("plant", int(index)) in connected, port
    # The observer never reads the applied force (only state, torques, stance).
    observer = diagram.GetSubsystemByName("momentum_observer")
    inputs = {observer.get_input_port(i).get_name() for i in range(observer.num_input_ports())}
    assert inputs == {"state", "joint_torques", "stance"}


def test_checker_finds_an_unconnected_port():
    """The connectivity check itself can fail: a diagram with a dangling input."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import Adder, ConstantVectorSource

    builder = DiagramBuilder()
    adder = builder.AddNamedSystem("adder", Adder(2, 1))
    source = builder.AddNamedSystem("one", ConstantVectorSource([1.0]))
    builder.Connect(source.get_output_port(), adder.get_input_port(0))
    builder.ExportInput(adder.get_input_port(1), "exported")
    diagram = builder.Build()
    assert unconnected_inputs(diagram) == []  # exported counts as connected
    builder = DiagramBuilder()
    adder = builder.AddNamedSystem("adder", Adder(2, 1))
    source = builder.AddNamedSystem("one", ConstantVectorSource([1.0]))
    builder.Connect(source.get_output_port(), adder.get_input_port(0))
    assert unconnected_inputs(builder.Build()) == ["adder.u1"]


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
    with pytest.raises(ValueError, match="duration must be > 0"):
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


def _systems(built) -> dict:
    return {s.get_name(): s for s in built.diagram.GetSystems()}


def test_the_senses_are_wired_by_default_and_can_be_turned_off():
    """Default: depth senses before the point cloud, drives' readings into the observer."""
    built = build_guide_diagram(load_scenario("stop-force"))
    systems = _systems(built)
    assert "front_camera_depth_senses" in systems and "proprioception" in systems
    observer = systems["momentum_observer"]
    mass = observer.mass
    ideal = build_guide_diagram(load_scenario(
        "stop-force", "senses: {depth: {enabled: false}, proprioception: {enabled: false}}"))
    names = _systems(ideal)
    assert "front_camera_depth_senses" not in names and "proprioception" not in names
    # An unmodelled payload: the simulated robot is heavier, the observer's model is not.
    heavy = build_guide_diagram(load_scenario("stop-force", "plant: {model_mismatch: 0.05}"))
    plant = heavy.walking.plant
    total = plant.CalcTotalMass(plant.CreateDefaultContext(), [heavy.walking.model])
    assert total == pytest.approx(1.05 * mass)
    assert _systems(heavy)["momentum_observer"].mass == pytest.approx(mass)
