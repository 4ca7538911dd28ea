"""Draw the closed-loop diagram of a scenario (Graphviz) into docs/diagram_<name>.svg/png.

Needs Graphviz's ``dot`` (Debian: ``apt-get install graphviz``).
    python experiments/draw_diagram.py stop-force slope-tank-ideal
"""

import shutil
import subprocess
import sys
from pathlib import Path

from guide_diagram.sim.diagram import build_guide_diagram
from guide_diagram.sim.scenario import load_scenario


def main(names: list[str]) -> int:
    if shutil.which("dot") is None:
        print("Graphviz 'dot' is missing: apt-get install -y graphviz", file=sys.stderr)
        return 1
    out_dir = Path(__file__).resolve().parent.parent / "docs"
    out_dir.mkdir(exist_ok=True)
    for name in names:
        built = build_guide_diagram(load_scenario(name), with_loggers=False)
        dot = built.diagram.GetGraphvizString(max_depth=1)
        for fmt in ("svg", "png"):
            out = out_dir / f"diagram_{name}.{fmt}"
            subprocess.run(["dot", f"-T{fmt}", "-Gdpi=80", "-o", str(out)], input=dot.encode(),
                           check=True)
            print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:] or ["stop-force", "slope-tank-ideal"]))
