"""Cost of the momentum observer's update on a trotting guide dog, as JSON.

The trot controller walks at 0.5 m/s on flat ground with the ``MomentumObserver`` reading
its state, joint torques and stance flags (as in the closed loop). Every call of the
observer's periodic update is timed with ``time.perf_counter`` (a wrapper around
``MomentumObserver._update``, so Drake's event dispatch and the port evaluations are out
of the number but the pydrake calls inside the update are in it). Reported: the median,
mean and 90th percentile per tick [µs] of wall time, the median and mean of the thread's
CPU time (not inflated by preemption on a busy machine), the ticks per simulated second,
the observer's cost per simulated second [ms], and the run's real-time factor (wall and CPU).

Usage: ``PYTHONPATH=. .venv/bin/python benchmarks/observer_cost.py [DURATION_S] [PERIOD_S]
[REPEATS]`` (defaults 4 s, ``ObserverParams().period``, 1; the run with the lowest median is
printed). Other processes on the machine inflate the numbers (the caches are shared):
compare runs made under the same load, or alternate them in one process with
``measure(..., observer_class=...)``.
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from guide_diagram.estimation.momentum_observer import MomentumObserver
from guide_diagram.estimation.observer_math import ObserverParams
from guide_diagram.robot.walking import add_walking_robot


def measure(
    duration: float = 4.0, period: float | None = None, observer_class: type = MomentumObserver
) -> dict[str, float]:
    """Times every observer update over ``duration`` s of trotting (first 0.5 s excluded)."""
    samples: list[tuple[float, float, float]] = []  # (simulated time, wall s, CPU s)
    original = observer_class._update

    def timed(self, context, discrete_state):
        start, cpu = time.perf_counter(), time.thread_time()
        status = original(self, context, discrete_state)
        samples.append(
            (context.get_time(), time.perf_counter() - start, time.thread_time() - cpu)
        )
        return status

    observer_class._update = timed  # bound at construction by DeclarePeriodic...Event
    try:
        builder = DiagramBuilder()
        walker = add_walking_robot(builder)
        command = builder.AddSystem(ConstantVectorSource(np.array([0.5, 0.0, 0.0])))
        builder.Connect(command.get_output_port(), walker.velocity_command)
        params = ObserverParams()
        obs = builder.AddSystem(observer_class(walker.plant, params, period))
        builder.Connect(walker.state, obs.GetInputPort("state"))
        builder.Connect(walker.joint_torques, obs.GetInputPort("joint_torques"))
        builder.Connect(walker.stance, obs.GetInputPort("stance"))
        simulator = Simulator(builder.Build())
        simulator.Initialize()
        start, cpu = time.perf_counter(), time.process_time()
        simulator.AdvanceTo(duration)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    finally:
        observer_class._update = original
    t = np.array([s[0] for s in samples])
    us = 1e6 * np.array([s[1] for s in samples])[t >= 0.5]
    cpu_us = 1e6 * np.array([s[2] for s in samples])[t >= 0.5]
    ticks_per_s = 1.0 / obs.period
    return {
        "duration_s": duration,
        "period_s": obs.period,
        "ticks": int(us.size),
        "median_us": float(np.median(us)),
        "mean_us": float(us.mean()),
        "p90_us": float(np.percentile(us, 90)),
        "cpu_median_us": float(np.median(cpu_us)),
        "cpu_mean_us": float(cpu_us.mean()),
        "ticks_per_sim_s": ticks_per_s,
        "observer_ms_per_sim_s": float(us.mean() * ticks_per_s / 1e3),
        "observer_cpu_ms_per_sim_s": float(cpu_us.mean() * ticks_per_s / 1e3),
        "rtf_walk_with_observer": duration / wall,
        "cpu_rtf_walk_with_observer": duration / cpu,
        "load_average_1min": os.getloadavg()[0],
    }


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 4.0
    period = float(sys.argv[2]) if len(sys.argv) > 2 else None
    repeats = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    runs = [measure(duration, period) for _ in range(repeats)]
    best = min(runs, key=lambda r: r["median_us"])
    best["repeats"] = repeats
    best["median_us_all"] = [round(r["median_us"], 1) for r in runs]
    print(json.dumps(best, indent=2))


if __name__ == "__main__":
    main()
