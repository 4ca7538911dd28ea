"""The ideal base (exact SE(2) integration of a body twist); the terrain-following scene is in
test_ideal_scene.py.

Closed form of a constant body twist (v_x, v_y, w) from (x, y, psi): the base turns about the
fixed centre c = p + R(psi) (-v_y, v_x) / w at radius |v| / |w|, so p(t) is p rotated about
c by w t. (test_ideal_loop.py checks the integral form over 3 s in a diagram; here the
rotation about the centre, the group property and the limit w -> 0.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, DiagramBuilder, LeafSystem

from guide_diagram.robot.ideal_base import IdealBase, integrate_body_twist

TWISTS = [(0.5, 0.0, 0.3), (0.5, 0.2, -0.8), (-0.3, 0.1, 2.0), (0.0, 0.4, 1.0)]
POSES = [(0.0, 0.0, 0.0), (1.0, -2.0, 0.7), (-3.0, 4.0, -2.9)]


def rot(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def arc_closed_form(pose, twist, t):
    x, y, psi = pose
    vx, vy, w = twist
    p = np.array([x, y])
    centre = p + rot(psi) @ np.array([-vy, vx]) / w
    return np.concatenate([centre + rot(w * t) @ (p - centre), [psi + w * t]])


# --------------------------------------------------------------------------- integrate_body_twist


@pytest.mark.parametrize("pose", POSES)
@pytest.mark.parametrize("twist", TWISTS)
@pytest.mark.parametrize("dt", [0.001, 0.37, 4.0])
def test_constant_twist_is_an_arc_about_the_instant_centre(pose, twist, dt):
    out = integrate_body_twist(pose, twist, dt)
    np.testing.assert_allclose(out, arc_closed_form(pose, twist, dt), atol=1e-12)
    # On the circle of radius |v| / |w| about the centre.
    vx, vy, w = twist
    centre = np.array(pose[:2]) + rot(pose[2]) @ np.array([-vy, vx]) / w
    assert np.linalg.norm(out[:2] - centre) == pytest.approx(math.hypot(vx, vy) / abs(w),
                                                             rel=1e-12)


@pytest.mark.parametrize("twist", TWISTS + [(0.5, -0.2, 0.0)])
def test_two_half_steps_are_one_step(twist):
    pose = (0.4, -1.2, 0.9)
    for dt in (0.01, 0.5, 3.0):
        half = integrate_body_twist(integrate_body_twist(pose, twist, dt / 2), twist, dt / 2)
        np.testing.assert_allclose(half, integrate_body_twist(pose, twist, dt), atol=1e-12)
    # And a step back undoes a step.
    there = integrate_body_twist(pose, twist, 0.8)
    np.testing.assert_allclose(integrate_body_twist(there, twist, -0.8), pose, atol=1e-12)


def test_straight_line_limit():
    pose = (1.0, 2.0, 0.6)
    v = np.array([0.5, -0.2])
    straight = np.concatenate([np.array(pose[:2]) + rot(0.6) @ v * 2.0, [0.6]])
    np.testing.assert_array_equal(integrate_body_twist(pose, (*v, 0.0), 2.0), straight)
    # Across the series branch (|w dt| < 1e-9) the result is continuous: w dt just below and
    # just above the threshold agree with the arc closed form and with each other.
    for theta in (1e-12, 5e-10, 0.99e-9, 1.01e-9, 1e-7, 1e-5):
        w = theta / 2.0
        out = integrate_body_twist(pose, (*v, w), 2.0)
        np.testing.assert_allclose(out[:2], straight[:2], atol=2.0 * 0.55 * theta + 1e-15)
        if theta >= 1e-7:
            np.testing.assert_allclose(out, arc_closed_form(pose, (*v, w), 2.0), atol=1e-9)
        # Second order: the lateral drift of an almost straight arc is v dt * theta / 2 (the
        # series branch keeps it; just above the branch 1 - cos(theta) rounds to 0 or eps,
        # an error below 1e-7 m, so it is checked there to that accuracy only).
        lateral = rot(0.6).T @ (out[:2] - straight[:2])
        tol = 2e-15 if theta < 1e-9 or theta > 1e-6 else 1e-7
        assert lateral[1] == pytest.approx(v[0] * 2.0 * theta / 2.0, rel=1e-5, abs=tol)


def test_pure_rotation_and_pure_sideways_motion():
    np.testing.assert_allclose(integrate_body_twist((1.0, 1.0, 0.2), (0.0, 0.0, 0.5), 2.0),
                               [1.0, 1.0, 1.2], atol=1e-15)
    # Sideways in F_B at yaw 90 deg is along -x_W.
    np.testing.assert_allclose(
        integrate_body_twist((0.0, 0.0, math.pi / 2), (0.0, 0.3, 0.0), 2.0),
        [-0.6, 0.0, math.pi / 2], atol=1e-15)


# --------------------------------------------------------------------------- IdealBase


class _CommandSchedule(LeafSystem):
    """Discrete state u = commands[k] from the update at k T on (held like the admittance).

    Like the admittance's command, the value is state: an update at k T sets it, and a
    consumer updating at the same instant still reads the previous command.
    """

    def __init__(self, commands, hold: float) -> None:
        super().__init__()
        self._commands = np.asarray(commands, float)
        self._k = self.DeclareDiscreteState(1)
        self._u = self.DeclareDiscreteState(3)
        self.DeclarePeriodicDiscreteUpdateEvent(hold, 0.0, self._update)
        self.DeclareStateOutputPort("command", self._u)

    def _update(self, context: Context, state) -> None:
        k = int(context.get_discrete_state(self._k).GetAtIndex(0))
        state.get_mutable_vector(self._u).SetFromVector(
            self._commands[min(k, len(self._commands) - 1)])
        state.get_mutable_vector(self._k).SetAtIndex(0, k + 1)


@pytest.mark.parametrize("period", [1e-3, 0.01, 0.1])
def test_ideal_base_follows_a_held_command_sequence_exactly(period):
    """A new command every 0.1 s: the pose at any instant is the composition of exact arcs,
    whatever the base's update period."""
    commands = [(0.5, 0.0, 0.0), (0.4, 0.1, 0.8), (0.0, 0.0, -1.5), (0.6, -0.2, 0.3)]
    start = (1.0, -1.0, 0.4)
    builder = DiagramBuilder()
    base = builder.AddSystem(IdealBase(start, period=period))
    source = builder.AddSystem(_CommandSchedule(commands, hold=0.1))
    builder.Connect(source.get_output_port(), base.GetInputPort("velocity_command"))
    simulator = Simulator(builder.Build())
    ctx = base.GetMyContextFromRoot(simulator.get_context())
    t_end = 0.4 - 0.0137  # between updates: the output integrates the command held now
    simulator.AdvanceTo(t_end)
    pose = base.GetOutputPort("robot_pose").Eval(ctx)
    expected = np.array(start)
    for i, u in enumerate(commands):
        expected = integrate_body_twist(expected, u, min(0.1, t_end - 0.1 * i))
    np.testing.assert_allclose(pose, expected, atol=1e-9)
    np.testing.assert_array_equal(base.GetOutputPort("base_velocity").Eval(ctx), commands[-1])


def test_ideal_base_state_outputs_and_validation():
    base = IdealBase((0.0, 0.0, 0.0), period=2e-3)
    ctx = base.CreateDefaultContext()
    base.GetInputPort("velocity_command").FixValue(ctx, [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(base.GetOutputPort("base_velocity").Eval(ctx), 0.0)
    base.GetInputPort("velocity_command").FixValue(ctx, [1.0, 0.0, 0.5])
    # One discrete update by hand, 2 ms after the last: the pose moves by one exact arc
    # and the update time is stored.
    ctx.SetTime(2e-3)
    state = base.EvalUniquePeriodicDiscreteUpdate(ctx)
    expected = integrate_body_twist((0, 0, 0), (1.0, 0.0, 0.5), 2e-3)
    np.testing.assert_allclose(state.get_vector(0).CopyToVector(), np.r_[expected, 2e-3],
                               atol=1e-15)
    # Between updates the output is the exact motion since the last one.
    np.testing.assert_allclose(base.GetOutputPort("robot_pose").Eval(ctx), expected,
                               atol=1e-15)
    for bad in (0.0, -1e-3):
        with pytest.raises(ValueError, match="period"):
            IdealBase((0.0, 0.0, 0.0), period=bad)
    with pytest.raises(ValueError, match="initial_pose"):
        IdealBase((0.0, math.nan, 0.0))
