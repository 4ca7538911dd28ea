"""The scripted wrench of the stopping test (guide_diagram.world.scripted_wrench)."""

from __future__ import annotations

import numpy as np
import pytest

from guide_diagram.world.scripted_wrench import (
    ScriptedWrench,
    ScriptedWrenchConfig,
    scripted_wrench_at,
)


def test_scripted_wrench_sums_active_events_start_inclusive_end_exclusive():
    events = [ScriptedWrenchConfig(start=1.0, end=3.0, wrench_B=[-10.0, 0.0, 0.5]),
              ScriptedWrenchConfig(start=2.0, wrench_B=[0.0, 4.0, 0.0])]
    cases = {0.0: [0, 0, 0], 0.999: [0, 0, 0], 1.0: [-10, 0, 0.5], 2.0: [-10, 4, 0.5],
             2.999: [-10, 4, 0.5], 3.0: [0, 4, 0], 100.0: [0, 4, 0]}
    system = ScriptedWrench(events)
    assert system.num_input_ports() == 0
    assert system.GetOutputPort("wrench").size() == 3
    context = system.CreateDefaultContext()
    for t, want in cases.items():
        np.testing.assert_array_equal(scripted_wrench_at(events, t), want)
        context.SetTime(t)
        np.testing.assert_array_equal(system.GetOutputPort("wrench").Eval(context), want)
    with pytest.raises(ValueError, match=r"scripted_wrench\.end"):
        ScriptedWrench([ScriptedWrenchConfig(start=2.0, end=1.0)])
    event = ScriptedWrenchConfig(start=2.0)
    event.end = 1.0  # edited after construction: the system validates again
    with pytest.raises(ValueError, match=r"scripted_wrench\[0\]\.end"):
        ScriptedWrench([event])
