"""Prints the real-time factors of physics alone and of walking alone (issue 3), as JSON.

Also the walk with the controller at 250 Hz, and the machine's load average (the numbers
are wall-clock rates: other processes on the 2 cores lower them).

Usage: ``.venv/bin/python benchmarks/walking_rtf.py [DURATION_S] [REPEATS] [OUT.json]``
(the best of REPEATS alternating runs of each).
"""

import json
import os
import sys

from guide_diagram.sim.bench import rtf_walk, run_bench


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    result = run_bench(duration, repeats=repeats)
    # the same walk with the controller at 250 Hz instead of 500 Hz
    result["rtf_walk_250hz"] = max(rtf_walk(duration, period=0.004) for _ in range(repeats))
    result["load_average_1min"] = os.getloadavg()[0]
    text = json.dumps(result, indent=2)
    print(text)
    if len(sys.argv) > 3:
        with open(sys.argv[3], "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
