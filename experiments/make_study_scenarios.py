"""Write guide_diagram/scenarios/study-test-1..9.yaml from guide_diagram.study.scenarios."""

from pathlib import Path

from guide_diagram.sim.scenario import SCENARIO_DIR
from guide_diagram.study.scenarios import scenario_yaml


def main() -> None:
    for test in range(1, 10):
        out = Path(SCENARIO_DIR) / f"study-test-{test}.yaml"
        out.write_text(scenario_yaml(test))
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
