"""The benchmarks (guide_diagram.sim.bench): they run and validate their arguments.

The speed itself is never asserted (it depends on the machine).
"""

from __future__ import annotations

import pytest

from guide_diagram.sim import bench


def test_rtf_physics_runs_and_validates():
    # the benchmark runs and returns a rate; the speed itself is never asserted
    assert bench.rtf_physics(duration=0.2) > 0.0
    with pytest.raises(ValueError, match="duration"):
        bench.rtf_physics(duration=0.0)
    with pytest.raises(ValueError, match="repeats"):
        bench.run_bench(repeats=0)
