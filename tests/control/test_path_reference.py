"""The path reference LeafSystem (guide_diagram.control.path_reference): ports, state, the
monotone arc length in its look-ahead window, and its outputs against the closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from guide_diagram.control.path import Arc, Line, Path
from guide_diagram.control.path_reference import PathReference
from tests.control.test_path import l_turn_path


def hairpin_path() -> Path:
    """Out along y = 0, a tight U-turn, back along y = 0.6: the far leg is close to the first."""
    return Path(
        [
            Line((0.0, 0.0), (5.0, 0.0)),
            Arc((5.0, 0.3), 0.3, -math.pi / 2, math.pi / 2),
            Line((5.0, 0.6), (0.0, 0.6)),
        ]
    )


def test_ports_and_state():
    system = PathReference(l_turn_path())
    assert system.num_input_ports() == 1
    assert system.GetInputPort("robot_pose").size() == 3
    sizes = {
        "reference_pose": 3,
        "reference_velocity": 3,
        "reference_acceleration": 3,
        "arc_length": 1,
    }
    assert system.num_output_ports() == len(sizes)
    for name, size in sizes.items():
        assert system.GetOutputPort(name).size() == size
    context = system.CreateDefaultContext()
    assert context.num_discrete_state_groups() == 1
    assert context.get_discrete_state(0).size() == 1
    assert context.num_continuous_states() == 0
    assert context.num_abstract_states() == 0
    assert not system.HasAnyDirectFeedthrough()
    assert system.GetOutputPort("arc_length").Eval(context)[0] == 0.0


def test_periodic_update_period():
    system = PathReference(l_turn_path(), period=0.02)
    timing = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert timing is not None
    assert timing.period_sec() == pytest.approx(0.02)
    assert timing.offset_sec() == 0.0


def _advance_with_pose(system, simulator, context, xy, k):
    """Fix the robot pose, then advance to the middle of period k: k + 1 updates done."""
    system.GetInputPort("robot_pose").FixValue(context, np.array([xy[0], xy[1], 0.0]))
    simulator.AdvanceTo((k + 0.5) * system.period)
    return system.GetOutputPort("arc_length").Eval(context)[0]


def test_arc_length_is_monotone_when_the_robot_moves_back():
    path = Path([Line((0.0, 0.0), (5.0, 0.0)), Line((5.0, 0.0), (6.0, 0.0))])
    system = PathReference(path, period=0.01, lookahead=1.0)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    xs = np.concatenate([np.linspace(0.0, 3.0, 61), np.linspace(3.0, 0.5, 30)])
    history = [
        _advance_with_pose(system, simulator, context, (x, 0.2), k) for k, x in enumerate(xs)
    ]
    history = np.array(history)
    assert np.all(np.diff(history) >= 0.0)
    assert history[60] == pytest.approx(3.0)
    assert history[-1] == pytest.approx(3.0)  # did not follow the robot back


def test_lookahead_window_limits_the_step_per_update():
    path = Path([Line((0.0, 0.0), (10.0, 0.0)), Line((10.0, 0.0), (12.0, 0.0))])
    system = PathReference(path, period=0.01, lookahead=0.5)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    s = [_advance_with_pose(system, simulator, context, (4.0, 0.0), k) for k in range(12)]
    # Updates at t = 0, 0.01, ...: s grows by the window length until it reaches the robot.
    np.testing.assert_allclose(s[:8], 0.5 * np.arange(1, 9))
    np.testing.assert_allclose(s[8:], 4.0)


def test_hairpin_does_not_skip_to_the_near_far_leg():
    path = hairpin_path()
    # The robot walks along the first leg but 0.31 m to its left: the return leg (y = 0.6) is
    # closer than the leg it is on, so an unconstrained projection would jump ahead.
    y = 0.31
    s_far = path.project((2.0, y))
    assert s_far > 5.0, "the test path must make the global projection skip ahead"
    system = PathReference(path, period=0.01, lookahead=0.5)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    for k, x in enumerate(np.linspace(0.0, 4.5, 91)):
        s = _advance_with_pose(system, simulator, context, (x, y), k)
        assert s == pytest.approx(x, abs=1e-9)
        pose = system.GetOutputPort("reference_pose").Eval(context)
        np.testing.assert_allclose(pose, [x, 0.0, 0.0], atol=1e-9)


def test_simulation_outputs_after_one_update_equal_the_closed_form():
    center, rho, speed = np.array([2.0, 1.0]), 1.0, 0.7
    path = Path(
        [
            Line((0.0, 0.0), (2.0, 0.0)),
            Arc(center, rho, -math.pi / 2, math.pi / 2),
            Line((2.0, 2.0), (0.0, 2.0)),
        ],
        speed=speed,
    )
    # Robot at 1.5 m from the centre at angle -0.4 rad: closest point on the arc at that angle.
    angle = -0.4
    robot = np.array([*(center + 1.5 * np.array([math.cos(angle), math.sin(angle)])), 0.3])
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource(robot))
    reference = builder.AddSystem(
        PathReference(path, period=0.01, lookahead=2.0, initial_arc_length=1.5)
    )
    builder.Connect(source.get_output_port(), reference.GetInputPort("robot_pose"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.005)  # exactly one update, at t = 0
    context = reference.GetMyContextFromRoot(simulator.get_context())

    s_expected = 2.0 + rho * (angle + math.pi / 2)
    assert reference.GetOutputPort("arc_length").Eval(context)[0] == pytest.approx(s_expected)
    p_R = center + rho * np.array([math.cos(angle), math.sin(angle)])
    np.testing.assert_allclose(
        reference.GetOutputPort("reference_pose").Eval(context), [*p_R, angle + math.pi / 2]
    )
    tangent = np.array([-math.sin(angle), math.cos(angle)])
    np.testing.assert_allclose(
        reference.GetOutputPort("reference_velocity").Eval(context),
        [*(speed * tangent), speed / rho],
    )
    np.testing.assert_allclose(
        reference.GetOutputPort("reference_acceleration").Eval(context),
        [*(speed**2 / rho * (center - p_R) / rho), 0.0],
        atol=1e-12,
    )


def test_closed_loop_feedback_builds_without_algebraic_loop():
    # Feed the reference pose back as the robot pose: legal only without direct feedthrough.
    path = Path([Line((0.0, 0.0), (1.0, 0.0)), Line((1.0, 0.0), (2.0, 0.0))])
    builder = DiagramBuilder()
    reference = builder.AddSystem(PathReference(path))
    builder.Connect(reference.GetOutputPort("reference_pose"), reference.GetInputPort("robot_pose"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.05)
    context = reference.GetMyContextFromRoot(simulator.get_context())
    assert reference.GetOutputPort("arc_length").Eval(context)[0] == 0.0


# --------------------------------------------------------------------------- invalid input


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: PathReference(Path([Line((0, 0), (1, 0))]), period=0.0), "period.*> 0"),
        (lambda: PathReference(Path([Line((0, 0), (1, 0))]), period=-0.01), "period.*> 0"),
        (lambda: PathReference(Path([Line((0, 0), (1, 0))]), period=math.inf), "period.*finite"),
        (lambda: PathReference(Path([Line((0, 0), (1, 0))]), lookahead=0.0), "lookahead.*> 0"),
        (
            lambda: PathReference(Path([Line((0, 0), (1, 0))]), lookahead=math.nan),
            "lookahead.*finite",
        ),
        (
            lambda: PathReference(Path([Line((0, 0), (1, 0))]), initial_arc_length=2.0),
            "initial_arc_length",
        ),
        (lambda: PathReference("not a path"), "PathReference.path"),
    ],
)
def test_invalid_input_raises_value_error_naming_the_field(make, match):
    with pytest.raises(ValueError, match=match):
        make()
