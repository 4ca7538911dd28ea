"""Prints the real-time factors of physics alone and of walking alone (issue 3), as JSON.

Also the walk with the controller at 250 Hz, and the machine's load average (the numbers
are wall-clock rates: other processes on the 2 cores lower them).

Usage: ``.venv/bin/python benchmarks/walking_rtf.py [DURATION_S] [OUT.json]``
"""

import json
import os
import sys

from guide_diagram.bench import rtf_walk, run_bench


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    result = run_bench(duration)
    # the same walk with the controller at 250 Hz instead of 500 Hz
    result["rtf_walk_250hz"] = rtf_walk(duration, period=0.004)
    result["load_average_1min"] = os.getloadavg()[0]
    text = json.dumps(result, indent=2)
    print(text)
    if len(sys.argv) > 2:
        with open(sys.argv[2], "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
