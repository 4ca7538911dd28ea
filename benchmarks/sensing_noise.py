"""The depth senses' effect on the slope estimate (issue: realism), as JSON and a figure.

Runs ``slope-tank-ideal`` (ideal base, depth camera, the playground hill: flat, 8.5 deg
up, plateau, 8.5 deg down, flat) with the default senses (``senses.depth``: the D435
model) and with exact depth (``senses.depth.enabled: false``), and reports for each the
slope error on the slope (:func:`~guide_diagram.evaluation.metrics.slope_error_summary`)
and the share of flat frames inside the 0.025 rad deadband
(:func:`~guide_diagram.evaluation.metrics.flat_deadband_share`).

Usage: ``python benchmarks/sensing_noise.py [DURATION_S] [OUT_DIR]`` (defaults: the
scenario's 200 s, ``benchmarks/results``); writes ``sensing_noise.json`` and
``sensing_noise.png``.
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

from guide_diagram.evaluation.metrics import flat_deadband_share, slope_error_summary
from guide_diagram.sim.run import run
from guide_diagram.sim.scenario import load_scenario

CASES = {"default_senses": None, "exact_depth": "senses: {depth: {enabled: false}}"}


def measure(duration: float | None) -> tuple[dict, dict]:
    results, traces = {}, {}
    for name, overrides in CASES.items():
        scenario = load_scenario("slope-tank-ideal", overrides)
        start = time.perf_counter()
        logs, _ = run(scenario, duration=duration)
        wall = time.perf_counter() - start
        t, phi_hat, phi_true = logs["t"], logs["phi_hat"], logs["phi_true"]
        # the logged estimate at t is that of the frame before (SlopeEstimator, Timing)
        shifted_true = np.interp(t - scenario.camera.period, t, phi_true)
        results[name] = {
            "senses_depth": scenario.senses.depth.__dict__,
            "slope_error": slope_error_summary(t, phi_hat, shifted_true),
            "flat_deadband": flat_deadband_share(t, phi_hat, shifted_true,
                                                 period=scenario.camera.period),
            "valid_share": float(np.mean(logs["slope_valid"])),
            "wall_time_s": wall,
            "simulated_time": float(t[-1]),
        }
        traces[name] = (t, phi_hat, shifted_true)
        print(name, json.dumps(results[name]["slope_error"]),
              json.dumps(results[name]["flat_deadband"]), flush=True)
    return results, traces


def plot(traces: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for ax, (name, (t, phi_hat, phi_true)) in zip(axes, traces.items(), strict=True):
        ax.plot(t, np.degrees(phi_true), "k-", lw=1, label="true (frame before)")
        ax.plot(t, np.degrees(phi_hat), "C0-", lw=0.8, label="estimate")
        ax.set_ylabel("slope [deg]")
        ax.set_title(name.replace("_", " "))
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else None
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(__file__).parent / "results"
    out.mkdir(parents=True, exist_ok=True)
    results, traces = measure(duration)
    (out / "sensing_noise.json").write_text(json.dumps(results, indent=2) + "\n")
    plot(traces, out / "sensing_noise.png")
    print(f"wrote {out / 'sensing_noise.json'} and {out / 'sensing_noise.png'}")


if __name__ == "__main__":
    main()
