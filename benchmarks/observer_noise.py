"""The drives' senses' effect on the momentum observer's wrench estimate, as JSON.

Short walking runs of ``stop-force`` (trot at 0.5 m/s on flat ground; a scripted force at
the grip from 12 s) with the default senses (``senses.proprioception`` on: joint encoder
and velocity noise, torque bias and noise; the depth senses on too) and with exact
proprioception, for a 50 N pull from behind (the paper's Fig. 3) and a 20 N side pull.
Reported per run: the trotting bias (mean low-passed estimate 5-12 s, no force), the
read of the force (mean low-passed estimate over the last ``TAIL`` s against the true
force, and the ratio; the same for the raw observer output ``w_raw``), and the raw
estimate's ripple (std over the same window). The low-pass (1 s time constant) needs
about 5 s to settle within 1 %: with the force from 12 s, runs of 20 s (the default)
average 18-20 s.

Usage: ``python benchmarks/observer_noise.py [DURATION_S] [OUT.json] [CASE,...]``
(defaults: 20 s, ``benchmarks/results/observer_noise.json``, every case of ``SENSES``;
the cases run are merged into an existing OUT.json).
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

from guide_diagram.sim.run import run
from guide_diagram.sim.scenario import load_scenario

SENSES = {"default_senses": "", "exact_proprioception":
          "senses: {proprioception: {enabled: false}}\n",
          # default senses and a 5 % payload the observer's model does not know
          "default_senses_payload_5pct": "plant: {model_mismatch: 0.05}\n"}
PULLS = {"pull_50N_back": ([-50.0, 0.0, 0.0], 0), "pull_20N_side": ([0.0, 20.0, 0.0], 1)}
#: Window (s) at the end of the run over which the read is averaged.
TAIL = 2.0


def measure_one(overrides: str, wrench: list[float], axis: int, duration: float) -> dict:
    scenario = load_scenario("stop-force", overrides + (
        f"scripted_wrench:\n- {{start: 12.0, wrench_B: {wrench}}}\n"))
    start = time.perf_counter()
    logs, summary = run(scenario, duration=duration)
    wall = time.perf_counter() - start
    t = logs["t"]
    before = (t >= 5.0) & (t < 12.0)
    tail = t >= t[-1] - TAIL
    read = float(np.mean(logs["w_hat"][tail, axis]))
    raw = float(np.mean(logs["w_raw"][tail, axis]))
    truth = float(np.mean(logs["w_true"][tail, axis]))
    return {
        "trotting_bias_xy": [float(np.mean(logs["w_hat"][before, i])) for i in (0, 1)],
        "trotting_raw_std_xy": [float(np.std(logs["w_raw"][before, i])) for i in (0, 1)],
        "read": read,
        "true": truth,
        "read_ratio": read / truth if truth else None,
        "read_error_percent": 100.0 * abs(read - truth) / abs(truth) if truth else None,
        "raw_read": raw,
        "raw_read_error_percent": 100.0 * abs(raw - truth) / abs(truth) if truth else None,
        "raw_std_tail": float(np.std(logs["w_raw"][tail, axis])),
        "fell": bool(summary["fell"]),
        "wall_time_s": wall,
    }


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else (
        Path(__file__).parent / "results" / "observer_noise.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    cases = sys.argv[3].split(",") if len(sys.argv) > 3 else list(SENSES)
    results: dict = json.loads(out.read_text()) if out.exists() else {}
    results.update(duration=duration, tail_s=TAIL)
    for sense_name in cases:
        overrides = SENSES[sense_name]
        results[sense_name] = {}
        for pull_name, (wrench, axis) in PULLS.items():
            r = measure_one(overrides, wrench, axis, duration)
            results.setdefault(sense_name, {})[pull_name] = r
            print(sense_name, pull_name, json.dumps(r), flush=True)
            out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
