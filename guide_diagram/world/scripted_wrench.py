"""A wrench scripted in time, for the paper's stopping test (Fig. 3)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from guide_diagram.sim.scenario import ScriptedWrenchConfig


def scripted_wrench_at(events: Sequence[ScriptedWrenchConfig], t: float) -> np.ndarray:
    """Sum of the wrenches (f_x, f_y, tau_z in F_B) active at time t (start <= t < end)."""
    w = np.zeros(3)
    for event in events:
        if event.start <= t < event.end:
            w += np.asarray(event.wrench_B, dtype=float)
    return w


class ScriptedWrench(LeafSystem):
    """Outputs the sum of the scripted wrenches active at the current time.

    .. pydrake_system::

        name: ScriptedWrench
        output_ports:
        - wrench

    ``wrench`` is (f_x, f_y, tau_z) in F_B [N, N, N m]: e.g. the stop-force test's
    (-50, 0, 0) from t = 12 s, opposing the motion.
    """

    def __init__(self, events: Sequence[ScriptedWrenchConfig]) -> None:
        super().__init__()
        for i, event in enumerate(events):
            event.validate(f"scripted_wrench[{i}]")
        self._events = list(events)
        self.DeclareVectorOutputPort(
            "wrench", 3, self._calc_wrench, prerequisites_of_calc={self.time_ticket()}
        )

    def _calc_wrench(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(scripted_wrench_at(self._events, context.get_time()))
