r"""Velocity tracking of the trot controller: step responses, slope speed errors, handle pulls.

Usage: ``.venv/bin/python benchmarks/velocity_tracking.py [--out DIR] [--period S]
[--time-step S] [PART ...]`` with parts ``steps``, ``slopes``, ``pulls`` (default all).
Writes ``DIR/velocity_tracking.json`` and ``DIR/velocity_tracking.png`` (default DIR:
``benchmarks/out``; ``benchmarks/results`` keeps those of the default loop).

**Step responses, measured while walking.** The robot trots at the base command
u_0 = (0.3 m/s, 0, 0) and, from t = 2 s, the command of one axis alternates every
1.3125 s between its base value and base + delta (forward 0.3 -> 0.5 m/s, lateral
0 -> 0.2 m/s, yaw rate 0 -> 0.3 rad/s), 8 steps (4 up, 4 down) per axis. The trot makes
the base velocity ripple with the gait (period T = 0.5 s; forward speed mostly at 2/T,
lateral speed and yaw rate at 1/T). A causal low-pass strong enough to remove that ripple
would lag by about as much as the rise time we want to measure, and a stride average
rises over a whole stride by construction, so neither is used. Instead the 8 step times
are 1.3125 s = 2.625 T apart: step k starts at gait phase k/8, so the 8 steps sample the
gait phase uniformly. Each step's response is normalised,

.. math::

    y_k(\tau) = \frac{v(t_k + \tau) - \bar v_k}{u_k^+ - u_k^-},

with :math:`\bar v_k` the measured mean over the stride (0.5 s) before the step (the
measured level the step starts from) and :math:`u^\pm` the command after and before,
and the ensemble mean :math:`\bar y(\tau) = \frac18 \sum_k y_k(\tau)` cancels the phase-
locked ripple's harmonics up to the 7th of 1/T (the phases are uniform over the period).
Reported: the time :math:`\bar y` first reaches 0.63 (``rise_63_s``) and the time from which
it stays above 0.63 for the rest of the window (``rise_63_stay_s``, the stricter number: a
fast partial rise that sags back below 0.63 does not count; both by linear interpolation
between the 100 Hz log samples), the overshoot :math:`\max_\tau \bar y - 1` (0 if none) over
the 1.2 s after the step, and the same for the up-steps' and down-steps' ensembles alone (4
phases each, which still cancel the first 3 harmonics).

**Speed errors at 0.5 m/s.** Stride-averaged speed (the mean of the heading-frame forward
speed over a whole number of gait periods) on flat ground (t in [3, 15) s), on the
8.5 deg part of the playground's up ramp (start at x = 0, window x_B in [6, 25] m) and of
its down ramp (start on the plateau at x = 29.5, window x_B in [36, 55] m); the error is
``|mean - 0.5| / 0.5``.

**Pulls.** A constant horizontal force at the handle grip, 50 N from behind (-x_W) and
30 N from the left side (+y_W), while commanded 0.5 m/s on flat ground for 15 s: fell or
not, and the stride-averaged speeds.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from typing import Any

import numpy as np

from guide_diagram.robot.locomotion.trot_controller import TrotParams
from guide_diagram.sim.walk import simulate_walk
from guide_diagram.world.terrain import TerrainParams

GAIT_PERIOD = 0.5
BASE_COMMAND = (0.3, 0.0, 0.0)
#: axis index into (v_x, v_y, w_z), step size
STEP_AXES = {"forward": (0, 0.2), "lateral": (1, 0.2), "yaw_rate": (2, 0.3)}
N_STEPS = 8
FIRST_STEP = 2.0
STEP_SPACING = 2.5 * GAIT_PERIOD + GAIT_PERIOD / N_STEPS  # phase advances by T / 8
WINDOW = (-0.25, 1.2)
SPEED = 0.5
#: Plant step (s); ``--time-step`` sets it.
TIME_STEP = 1e-3


def _crossing(ta: np.ndarray, ya: np.ndarray, k: int) -> float:
    """Time ya crosses 0.63 between samples k - 1 and k (linear interpolation)."""
    if k == 0:
        return float(ta[0])
    return float(ta[k - 1] + (0.63 - ya[k - 1]) / (ya[k] - ya[k - 1]) * (ta[k] - ta[k - 1]))


def _rise_and_overshoot(tau: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """(first time y >= 0.63, time from which y stays >= 0.63, overshoot max(y) - 1)."""
    after = tau >= 0.0
    ta, ya = tau[after], y[after]
    above = ya >= 0.63
    if not above.any():
        return math.inf, math.inf, max(0.0, float(np.max(ya)) - 1.0)
    first = _crossing(ta, ya, int(np.argmax(above)))
    below = np.flatnonzero(~above)
    if below.size and below[-1] == ya.size - 1:
        stay = math.inf
    else:
        stay = (
            first
            if below.size == 0 or below[-1] < np.argmax(above)
            else _crossing(ta, ya, int(below[-1]) + 1)
        )
    return first, stay, max(0.0, float(np.max(ya)) - 1.0)


def step_response(axis: str, params: TrotParams | None = None) -> dict[str, Any]:
    """One walk with N_STEPS alternating steps on ``axis``; ensemble rise time/overshoot."""
    index, delta = STEP_AXES[axis]
    base = np.array(BASE_COMMAND, float)
    up = base.copy()
    up[index] += delta
    times = [FIRST_STEP + k * STEP_SPACING for k in range(N_STEPS)]
    steps = [(t, up if k % 2 == 0 else base) for k, t in enumerate(times)]
    duration = times[-1] + WINDOW[1] + 0.05
    logs, summary = simulate_walk(base, duration=duration, command_steps=steps, params=params,
                                  time_step=TIME_STEP)
    t, v = logs["t"], logs["v_B"][:, index]
    dt = t[1] - t[0]
    n0, n1 = round(WINDOW[0] / dt), round(WINDOW[1] / dt)
    tau = np.arange(n0, n1 + 1) * dt
    ys = []
    for k, t_k in enumerate(times):
        i = int(round(t_k / dt))
        u_before = base[index] if k % 2 == 0 else up[index]
        u_after = up[index] if k % 2 == 0 else base[index]
        pre = v[i - round(GAIT_PERIOD / dt) : i]
        ys.append((v[i + n0 : i + n1 + 1] - np.mean(pre)) / (u_after - u_before))
    ys = np.array(ys)
    mean = ys.mean(axis=0)
    rise, stay, overshoot = _rise_and_overshoot(tau, mean)
    rise_up, stay_up, over_up = _rise_and_overshoot(tau, ys[0::2].mean(axis=0))
    rise_down, stay_down, over_down = _rise_and_overshoot(tau, ys[1::2].mean(axis=0))
    single = [_rise_and_overshoot(tau, y) for y in ys]
    return {
        "axis": axis,
        "delta": delta,
        "fell": bool(summary["fell"]),
        "rise_63_s": rise,
        "rise_63_stay_s": stay,
        "overshoot": overshoot,
        "rise_63_up_s": rise_up,
        "rise_63_stay_up_s": stay_up,
        "overshoot_up": over_up,
        "rise_63_down_s": rise_down,
        "rise_63_stay_down_s": stay_down,
        "overshoot_down": over_down,
        "rise_63_single_s": [r[0] for r in single],
        "final_level": float(np.mean(mean[tau > 0.7])),
        "tau": tau.tolist(),
        "y_mean": mean.tolist(),
        "y_single": ys.tolist(),
        "rtf": summary["rtf"],
    }


def _stride_mean(t: np.ndarray, v: np.ndarray, mask: np.ndarray) -> float:
    idx = np.flatnonzero(mask)
    if idx.size < 2:
        return math.nan
    dt = t[1] - t[0]
    n = int(round(GAIT_PERIOD / dt))
    count = (idx.size // n) * n
    return float(np.mean(v[idx[:count]]))


def slope_walk(name: str, params: TrotParams | None = None) -> dict[str, Any]:
    if name == "flat":
        logs, summary = simulate_walk((SPEED, 0, 0), duration=15.0, params=params,
                                      time_step=TIME_STEP)
        mask = logs["t"] >= 3.0
    else:
        terrain = TerrainParams(layout="playground")
        x0, window = (0.0, (6.0, 25.0)) if name == "uphill" else (29.5, (36.0, 55.0))
        logs, summary = simulate_walk(
            (SPEED, 0, 0),
            terrain=terrain,
            duration=26.0,
            start_pose=(x0, 0.0, 0.0),
            params=params,
            time_step=TIME_STEP,
        )
        x = logs["p_B"][:, 0]
        mask = (x >= window[0]) & (x <= window[1])
    mean = _stride_mean(logs["t"], logs["v_B"][:, 0], mask)
    return {
        "fell": bool(summary["fell"]),
        "mean_speed": mean,
        "speed_error_rel": abs(mean - SPEED) / SPEED,
        "window_s": float(np.sum(mask) * (logs["t"][1] - logs["t"][0])),
        "t": logs["t"].tolist(),
        "v": logs["v_B"][:, 0].tolist(),
    }


def pull(name: str, params: TrotParams | None = None) -> dict[str, Any]:
    force = (-50.0, 0.0, 0.0) if name == "behind_50N" else (0.0, 30.0, 0.0)
    logs, summary = simulate_walk((SPEED, 0, 0), duration=15.0, handle_force_W=force, params=params,
                                  time_step=TIME_STEP)
    mask = logs["t"] >= 3.0
    return {
        "fell": bool(summary["fell"]),
        "duration": summary["duration"],
        "mean_speed": _stride_mean(logs["t"], logs["v_B"][:, 0], mask),
        "mean_lateral_speed": _stride_mean(logs["t"], logs["v_B"][:, 1], mask),
        "max_tilt_deg": summary["max_tilt_deg"],
        "t": logs["t"].tolist(),
        "v": logs["v_B"][:, 0].tolist(),
    }


def plot(results: dict[str, Any], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(14, 7))
    for ax, (axis, r) in zip(axes[0], results.get("steps", {}).items(), strict=False):
        tau = np.array(r["tau"])
        for y in r["y_single"]:
            ax.plot(tau, y, color="0.8", lw=0.7)
        ax.plot(tau, r["y_mean"], "k", lw=2, label="phase ensemble")
        ax.axhline(0.63, color="C1", ls="--", lw=0.8)
        ax.axhline(1.2, color="C3", ls=":", lw=0.8)
        ax.axvline(r["rise_63_stay_s"], color="C1", lw=0.8)
        ax.set_title(
            f"{axis}: t63 {r['rise_63_s']:.3f} s (stays above from {r['rise_63_stay_s']:.3f} s),"
            f" overshoot {r['overshoot']:.0%}",
            fontsize=9,
        )
        ax.set_xlabel("time after step (s)")
        ax.set_ylabel("normalised response")
    for ax, part in zip(axes[1], ("slopes", "pulls"), strict=False):
        for name, r in results.get(part, {}).items():
            t, v = np.array(r["t"]), np.array(r["v"])
            n = int(round(GAIT_PERIOD / (t[1] - t[0])))
            v_avg = np.convolve(v, np.ones(n) / n, mode="valid")
            label = f"{name} (stride avg {r['mean_speed']:.3f})"
            ax.plot(t[n // 2 : n // 2 + v_avg.size], v_avg, label=label)
        ax.axhline(SPEED, color="k", ls="--", lw=0.8)
        ax.set_ylim(0.0, 0.7)
        ax.set_title(f"{part}: forward speed, 0.5 s moving average")
        ax.set_xlabel("t (s)")
        ax.legend(fontsize=8)
    axes[1][2].axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("parts", nargs="*", default=["steps", "slopes", "pulls"])
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "out"))
    parser.add_argument("--period", type=float, default=None, help="controller tick (s)")
    parser.add_argument("--time-step", type=float, default=None, help="plant step (s)")
    parser.add_argument("--axes", nargs="*", default=list(STEP_AXES))
    args = parser.parse_args()
    global TIME_STEP
    if args.time_step is not None:
        TIME_STEP = args.time_step
    os.makedirs(args.out, exist_ok=True)
    params = None if args.period is None else TrotParams(period=args.period)
    results: dict[str, Any] = {}
    if "steps" in args.parts:
        results["steps"] = {a: step_response(a, params) for a in args.axes}
    if "slopes" in args.parts:
        results["slopes"] = {n: slope_walk(n, params) for n in ("flat", "uphill", "downhill")}
    if "pulls" in args.parts:
        results["pulls"] = {n: pull(n, params) for n in ("behind_50N", "side_30N")}
    heavy = {"tau", "y_mean", "y_single", "t", "v"}
    numbers = {
        part: {name: {k: v for k, v in r.items() if k not in heavy} for name, r in rs.items()}
        for part, rs in results.items()
    }
    print(json.dumps(numbers, indent=1))
    with open(os.path.join(args.out, "velocity_tracking.json"), "w") as f:
        json.dump(numbers, f, indent=2)
    plot(results, os.path.join(args.out, "velocity_tracking.png"))


if __name__ == "__main__":
    main()
