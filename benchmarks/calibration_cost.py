"""What the drives' torque-offset calibration costs: the full loop with and without it.

Usage: ``python benchmarks/calibration_cost.py [REPEATS] [DURATION_S] [OUT.json]``
(defaults 3, 10 s, ``benchmarks/results/calibration_cost.json``). Runs ``study-test-2``
(the scenario of ``guide-dog bench``'s ``rtf_full``) alternately with
``drive_calibration`` on (the default) and off, in one process, and reports each real-time
factor's median (min, max) and the ratio of the medians.
"""

import statistics
import sys
from pathlib import Path

from guide_diagram.log_format import write_json_atomic
from guide_diagram.sim.bench import FULL_LOOP_SCENARIO
from guide_diagram.sim.run import run
from guide_diagram.sim.scenario import load_scenario

CASES = {"calibrated": "drive_calibration: {enabled: true}",
         "uncalibrated": "drive_calibration: {enabled: false}"}


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    duration = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
    out = Path(sys.argv[3] if len(sys.argv) > 3 else
               Path(__file__).parent / "results" / "calibration_cost.json")
    rtf: dict[str, list[float]] = {name: [] for name in CASES}
    for _ in range(repeats):
        for name, override in CASES.items():
            _, summary = run(load_scenario(FULL_LOOP_SCENARIO, override), duration=duration)
            rtf[name].append(float(summary["rtf"]))
    result = {"scenario": FULL_LOOP_SCENARIO, "duration": duration, "repeats": repeats}
    for name, values in rtf.items():
        result[name] = {"median": statistics.median(values), "min": min(values),
                        "max": max(values)}
    result["calibrated_over_uncalibrated"] = (result["calibrated"]["median"]
                                              / result["uncalibrated"]["median"])
    write_json_atomic(out, result)
    print({k: v for k, v in result.items()})


if __name__ == "__main__":
    main()
