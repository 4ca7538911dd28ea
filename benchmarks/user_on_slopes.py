"""The simulated user on the hill: speeds and handle forces up and down, feeling the slope or not.

Runs ``slope-tank-ideal`` (ideal base, the playground hill, the default user) with the
user who feels the slope (``human.feels_slope: true``, the default) and with the planar
user of before (``false``), and reports on the constant 8.5 deg sections (uphill, downhill)
and on the flat start: the user's mean speed, the robot's, the mean handle force along
the path (+ pulls the user forward) and the mean |w_hat|.

Usage: ``python benchmarks/user_on_slopes.py [OUT.json]`` (default
``benchmarks/results/user_on_slopes.json``).
"""

import json
import sys
from pathlib import Path

import numpy as np

from guide_diagram.sim.run import run
from guide_diagram.sim.scenario import load_scenario
from guide_diagram.world.terrain import slope_sections


def sections(scenario) -> dict[str, tuple[float, float]]:
    s = slope_sections(scenario.terrain)
    x_up, x_down = s["ramp_up_constant"], s["ramp_down_constant"]
    return {"flat_start": (1.0, s["ramp_up"][0] - 0.5), "uphill": x_up, "downhill": x_down}


def measure(feels: bool) -> dict:
    scenario = load_scenario("slope-tank-ideal", f"human: {{feels_slope: {str(feels).lower()}}}")
    logs, summary = run(scenario)
    x_H = logs["p_H"][:, 0]
    out = {"summary": {k: summary.get(k) for k in (
        "interaction", "peak_force", "force_rate_rms", "user_work", "user_path_error_max",
        "time_to_complete")}}
    for name, (lo, hi) in sections(scenario).items():
        on = (x_H >= lo) & (x_H <= hi) & (logs["t"] > 12.0)  # after the pull back
        out[name] = {
            "user_speed": float(np.mean(np.linalg.norm(logs["v_H"][on], axis=1))),
            "robot_speed": float(np.mean(logs["v_B"][on, 0])),
            # the hand's force on the grip along +x (the path): - means the user holds back
            "handle_force_x": float(np.mean(logs["f_grip"][on, 0])),
            "interaction": float(np.mean(np.linalg.norm(logs["w_hat"][on, :2], axis=1))),
            "grade_deg": float(np.degrees(np.mean(logs["grade_H"][on]))),
            "samples": int(on.sum()),
        }
    return out


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else (
        Path(__file__).parent / "results" / "user_on_slopes.json")
    results = {"feels_slope": measure(True), "planar_user": measure(False)}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
