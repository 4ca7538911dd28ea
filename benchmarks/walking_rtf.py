"""Prints the real-time factors of physics alone and of walking alone (issue 3), as JSON.

Usage: ``.venv/bin/python benchmarks/walking_rtf.py [DURATION_S] [OUT.json]``
"""

import json
import sys

from guide_diagram.bench import run_bench


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    result = run_bench(duration)
    text = json.dumps(result, indent=2)
    print(text)
    if len(sys.argv) > 2:
        with open(sys.argv[2], "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    main()
