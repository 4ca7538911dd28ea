"""Momentum observer vs ground truth (the paper's supplementary comparison, Sec. V).

The guide dog trots at 0.5 m/s on flat ground while a scripted force acts at the handle grip:
nothing, then 50 N pulling back (from behind), then 20 N from the side (+y_W), then nothing.
The observer (:class:`~guide_diagram.estimation.momentum_observer.MomentumObserver`) sees
only q, v, the
commanded torques and the stance flags; its ``wrench`` output goes through the paper's
low-pass (alpha 0.99 at 100 Hz). The true planar wrench at O_B in the heading frame is
computed from the applied force for the comparison only.

Writes ``observer_ground_truth.png`` (f_x, f_y, tau_z: truth, raw estimate, filtered) and
``observer_ground_truth.json`` (steady-state mean errors per phase) to ``--out``.

    .venv/bin/python experiments/observer_ground_truth.py --out out/observer
    .venv/bin/python experiments/observer_ground_truth.py --out out/observer --quick
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    LogVectorOutput,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from guide_diagram.estimation.low_pass import DiscreteLowPass
from guide_diagram.estimation.momentum_observer import (
    MomentumObserver,
    ObserverParams,
    planar_wrench_in_heading_frame,
    yaw_of_rotation,
)
from guide_diagram.robot import model as robot
from guide_diagram.robot.handle_force import HandleForce
from guide_diagram.robot.walking import add_walking_robot

#: (start time [s], force at the grip in F_W [N]); each phase lasts until the next one.
PHASES: tuple[tuple[float, tuple[float, float, float]], ...] = (
    (0.0, (0.0, 0.0, 0.0)),
    (4.0, (-50.0, 0.0, 0.0)),
    (12.0, (0.0, 20.0, 0.0)),
    (20.0, (0.0, 0.0, 0.0)),
)
#: The steady-state window of a phase starts this long after the phase does [s].
SETTLE = 5.0


def run(
    duration: float = 26.0,
    speed: float = 0.5,
    params: ObserverParams | None = None,
    phases=PHASES,
    **observer_options,
) -> dict[str, np.ndarray]:
    """Simulates the scripted pull and returns the 100 Hz logs (t, raw, filtered, w_true)."""
    params = ObserverParams() if params is None else params
    builder = DiagramBuilder()
    walker = add_walking_robot(builder)
    plant = walker.plant
    command = builder.AddSystem(ConstantVectorSource(np.array([speed, 0.0, 0.0])))
    builder.Connect(command.get_output_port(), walker.velocity_command)
    times = [t for t, _ in phases] + [max(duration, phases[-1][0]) + 1.0]
    forces = np.array([f for _, f in phases] + [phases[-1][1]], dtype=float).T
    profile = builder.AddSystem(
        TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, forces))
    )
    handle = builder.AddSystem(HandleForce(plant, walker.model))
    builder.Connect(profile.get_output_port(), handle.GetInputPort("force"))
    builder.Connect(handle.GetOutputPort("spatial_forces"), walker.applied_spatial_force)
    observer = builder.AddSystem(MomentumObserver(plant, params, **observer_options))
    builder.Connect(walker.state, observer.GetInputPort("state"))
    builder.Connect(walker.joint_torques, observer.GetInputPort("joint_torques"))
    builder.Connect(walker.stance, observer.GetInputPort("stance"))
    low_pass = builder.AddSystem(DiscreteLowPass(params.filter_alpha, params.filter_period, 3))
    builder.Connect(observer.GetOutputPort("wrench"), low_pass.GetInputPort("raw"))
    loggers = {
        "raw": LogVectorOutput(observer.GetOutputPort("wrench"), builder, 0.01),
        "filtered": LogVectorOutput(low_pass.GetOutputPort("filtered"), builder, 0.01),
        "x": LogVectorOutput(walker.state, builder, 0.01),
        "force_W": LogVectorOutput(profile.get_output_port(), builder, 0.01),
    }
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    wall = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - wall
    context = simulator.get_context()
    logs = {key: log.FindLog(context).data().T for key, log in loggers.items()}
    logs["t"] = loggers["raw"].FindLog(context).sample_times()
    logs["wall_time_s"] = np.array(wall)
    # Ground truth (comparison only): the grip force about O_B, in the heading frame.
    plant_context = plant.CreateDefaultContext()
    base = plant.GetBodyByName(robot.BASE_BODY)
    grip = plant.GetFrameByName(robot.HANDLE_GRIP_FRAME)
    truth = np.zeros((len(logs["t"]), 3))
    for k, (x, f) in enumerate(zip(logs["x"], logs["force_W"], strict=True)):
        plant.SetPositionsAndVelocities(plant_context, x)
        X_WB = plant.EvalBodyPoseInWorld(plant_context, base)
        r = grip.CalcPoseInWorld(plant_context).translation() - X_WB.translation()
        yaw = yaw_of_rotation(X_WB.rotation().matrix())
        truth[k] = planar_wrench_in_heading_frame(f, np.cross(r, f), yaw)
    logs["w_true"] = truth
    return logs


def phase_errors(logs: dict[str, np.ndarray], phases=PHASES, settle: float = SETTLE) -> list:
    """Mean and max |filtered - true| (f_x, f_y, tau_z) in each phase's settled window
    (from ``settle`` after the phase starts, or its last second if it is shorter)."""
    t = logs["t"]
    ends = [p[0] for p in phases[1:]] + [t[-1] + 1e-9]
    rows = []
    for (start, force), end in zip(phases, ends, strict=True):
        start_window = start + min(settle, end - start - 1.0)
        window = (t >= start_window) & (t < end)
        if not window.any():
            continue
        err = logs["filtered"][window] - logs["w_true"][window]
        rows.append(
            {
                "force_W": list(force),
                "window_s": [start_window, float(min(end, t[-1]))],
                "mean_true": logs["w_true"][window].mean(axis=0).round(3).tolist(),
                "mean_filtered": logs["filtered"][window].mean(axis=0).round(3).tolist(),
                "mean_error": err.mean(axis=0).round(3).tolist(),
                "max_abs_error": np.abs(err).max(axis=0).round(3).tolist(),
            }
        )
    return rows


def plot(logs: dict[str, np.ndarray], path: Path) -> None:
    fig = Figure(figsize=(8, 7))
    axes = fig.subplots(3, 1, sharex=True)
    labels = ["$f_x$ [N]", "$f_y$ [N]", r"$\tau_z$ [N m]"]
    for i, ax in enumerate(axes):
        ax.plot(logs["t"], logs["w_true"][:, i], "k", lw=1.5, label="true")
        ax.plot(logs["t"], logs["raw"][:, i], color="0.6", lw=0.8, label="observer")
        ax.plot(logs["t"], logs["filtered"][:, i], "C0", lw=1.5, label="observer + low-pass")
        ax.set_ylabel(labels[i])
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="lower right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("Interaction wrench in $F_B$ (heading frame): estimate vs ground truth")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/observer"))
    parser.add_argument("--duration", type=float, default=26.0)
    parser.add_argument("--quick", action="store_true", help="6 s with a pull from t = 1 s")
    args = parser.parse_args(argv)
    phases = PHASES
    duration = args.duration
    if args.quick:
        phases = ((0.0, (0.0, 0.0, 0.0)), (1.0, (-50.0, 0.0, 0.0)))
        duration = 6.0
    logs = run(duration=duration, phases=phases)
    args.out.mkdir(parents=True, exist_ok=True)
    plot(logs, args.out / "observer_ground_truth.png")
    summary = {
        "duration": duration,
        "wall_time_s": float(logs["wall_time_s"]),
        "phases": phase_errors(logs, phases, settle=4.0 if args.quick else SETTLE),
    }
    (args.out / "observer_ground_truth.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
