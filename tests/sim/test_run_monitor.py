"""Tests of guide_diagram.sim.run_monitor: the monitor ends a run on a fall, a runaway or a
completed path, from inside the diagram (one check per 10 ms)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from guide_diagram.sim.run_monitor import (
    LINGER_AFTER_COMPLETION,
    ProgressReporter,
    RunMonitor,
    end_reason,
)


def _run(monitor: RunMonitor, inputs: dict[str, list[float]], duration: float = 5.0):
    builder = DiagramBuilder()
    system = builder.AddSystem(monitor)
    for name, value in inputs.items():
        source = builder.AddSystem(ConstantVectorSource(np.asarray(value, float)))
        builder.Connect(source.get_output_port(), system.GetInputPort(name))
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    status = simulator.AdvanceTo(duration)
    return end_reason(status), simulator.get_context().get_time()


IDEAL = {"robot_pose": [0.0, 0.0, 0.0], "reference_pose": [0.1, 0.0, 0.0],
         "base_velocity": [0.5, 0.0, 0.0]}


def test_completed_path_ends_after_lingering():
    reason, t = _run(RunMonitor(1.0, LINGER_AFTER_COMPLETION, max_speed=1.5,
                                max_tracking_error=5.0), {"arc_length": [2.0], **IDEAL})
    assert reason == "completed"
    assert t == pytest.approx(LINGER_AFTER_COMPLETION, abs=0.011)


def test_runs_the_whole_duration_when_nothing_happens():
    reason, t = _run(RunMonitor(10.0, 2.0, max_speed=1.5, max_tracking_error=5.0),
                     {"arc_length": [0.5], **IDEAL}, duration=1.0)
    assert (reason, t) == ("duration", 1.0)


@pytest.mark.parametrize("changes", [{"base_velocity": [2.0, 0.0, 0.0]},
                                     {"reference_pose": [6.0, 0.0, 0.0]}])
def test_runaway_of_the_ideal_base(changes):
    reason, t = _run(RunMonitor(10.0, 2.0, max_speed=1.5, max_tracking_error=5.0),
                     {"arc_length": [0.5], **IDEAL, **changes})
    assert reason == "runaway" and t == 0.0


@pytest.mark.parametrize("height, tilt, fell", [(0.55, 0.0, False), (0.2, 0.0, True),
                                                (0.55, math.radians(50.0), True)])
def test_fall_of_the_walking_robot(height, tilt, fell):
    # Floating base first: quaternion (w, x, y, z), then position; 19 entries in all.
    x = [math.cos(tilt / 2), math.sin(tilt / 2), 0.0, 0.0, 0.0, 0.0, height] + [0.0] * 12
    reason, _ = _run(RunMonitor(10.0, 2.0, plant_state_size=len(x)),
                     {"arc_length": [0.0], "plant_state": x}, duration=0.5)
    assert reason == ("fell" if fell else "duration")


def test_progress_reporter_reports_every_tenth_of_a_second():
    class Recorder:
        def __init__(self):
            self.times = []

        def update(self, t):
            self.times.append(t)

    recorder = Recorder()
    simulator = Simulator(ProgressReporter(recorder))
    simulator.AdvanceTo(1.0)
    np.testing.assert_allclose(recorder.times, np.arange(11) * 0.1, atol=1e-12)
