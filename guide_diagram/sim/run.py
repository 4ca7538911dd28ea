"""Running a scenario: simulate the built diagram, end it on a fall or a completed path,
collect the logs, summarise them and write the outputs.

``run`` and ``simulate`` are what the CLI, the study workers, the notebooks and the tests
call; a scenario with ``walk_command`` (the ``walk-*`` scenarios) runs the walking robot
alone (:func:`guide_diagram.robot.walking.simulate_walk`).
"""

from __future__ import annotations

import time
from pathlib import Path as FilePath

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from guide_diagram.evaluation.metrics import COMPLETION_TOLERANCE, summarize
from guide_diagram.log_format import LOG_PERIOD
from guide_diagram.robot.walking import has_fallen, simulate_walk
from guide_diagram.sim.console import Progress, add_progress_monitor
from guide_diagram.sim.diagram import GuideDiagram, build_guide_diagram
from guide_diagram.sim.outputs import write_outputs, write_text_atomic, write_walk_outputs
from guide_diagram.sim.scenario import Scenario
from guide_diagram.sim.visualization import local_meshcat, recording_html
from guide_diagram.world import terrain
from guide_diagram.world.ground_truth import true_slope_log

#: A guided run ends this long after the reference reaches the end of the path [s].
LINGER_AFTER_COMPLETION = 2.0


def collect_logs(built: GuideDiagram, context) -> dict[str, np.ndarray]:
    """The loggers' samples as arrays keyed like log.npz (N, or N x size)."""
    logs: dict[str, np.ndarray] = {}
    t = None
    for key, logger in built.loggers.items():
        log = logger.FindLog(context)
        data = log.data().T.copy()
        if t is None:
            t = log.sample_times().copy()
        logs[key] = data[:, 0] if data.shape[1] == 1 else data
    logs["t"] = t
    return logs


def add_run_monitor(simulator: Simulator, built: GuideDiagram) -> dict[str, str]:
    """Ends the run when the robot falls (walking robot) or LINGER s after the path is done.

    Checked every LOG_PERIOD of simulated time. Returns a dict that receives ``reason``
    ("fell" or "completed") when the run ends early. The fall check reads ground truth
    (torso height over the true terrain, and tilt): it only stops the run, it feeds
    nothing back.
    """
    diagram = simulator.get_system()
    reference = diagram.GetSubsystemByName("path_reference")
    arc_length = reference.GetOutputPort("arc_length")
    end_s = built.path.length - COMPLETION_TOLERANCE
    walking = built.walking
    terrain_params = built.scenario.terrain
    outcome: dict[str, str] = {}
    completed_at: list[float] = []
    next_check = [0.0]

    def monitor(root_context) -> EventStatus:
        t = root_context.get_time()
        if t < next_check[0]:
            return EventStatus.Succeeded()
        next_check[0] = t + LOG_PERIOD
        if walking is not None:
            x = walking.plant.GetPositions(walking.plant.GetMyContextFromRoot(root_context))
            if has_fallen(x, float(terrain.height_at(terrain_params, x[4], x[5]))):
                outcome["reason"] = "fell"
                return EventStatus.ReachedTermination(diagram, "the robot fell")
        s = arc_length.Eval(reference.GetMyContextFromRoot(root_context))[0]
        if s >= end_s:
            if not completed_at:
                completed_at.append(t)
            elif t >= completed_at[0] + LINGER_AFTER_COMPLETION:
                outcome["reason"] = "completed"
                return EventStatus.ReachedTermination(diagram, "path completed")
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    return outcome


def run(
    scenario: Scenario,
    duration: float | None = None,
    out_dir: str | FilePath | None = None,
    meshcat: Meshcat | None = None,
    record: str | FilePath | None = None,
    progress: Progress | None = None,
) -> tuple[dict[str, np.ndarray], dict]:
    """Run ``scenario`` for ``duration`` (default: the scenario's); returns (logs, summary).

    With ``out_dir`` it also writes ``log.npz``, ``summary.json`` and the figures;
    ``meshcat`` shows the run live; ``record`` writes a self-contained HTML animation
    (a local Meshcat is created for it if none is given); ``progress`` receives the
    simulated time every 0.1 s of it (:mod:`guide_diagram.sim.console`).
    """
    duration = scenario.duration if duration is None else float(duration)
    if not duration > 0:
        raise ValueError(f"duration must be > 0 (got {duration})")
    if scenario.walk_command:
        return _run_walk(scenario, duration, out_dir)
    if record is not None and meshcat is None:
        meshcat = local_meshcat()
    built = build_guide_diagram(scenario, meshcat=meshcat)
    simulator = Simulator(built.diagram)
    simulator.set_target_realtime_rate(0.0)
    end_reason = add_run_monitor(simulator, built)
    if progress is not None:
        add_progress_monitor(simulator, progress)
    simulator.Initialize()
    if record is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    wall_time_start = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall_time_s = time.perf_counter() - wall_time_start
    if progress is not None:
        progress.finish(simulator.get_context().get_time(), end_reason.get("reason", ""))
    if record is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        write_text_atomic(FilePath(record), recording_html(meshcat, scenario))
    logs = collect_logs(built, simulator.get_context())
    if "phi_true" not in logs:
        logs["phi_true"] = true_slope_log(scenario.terrain, logs["p_B"])
    logs["fell"] = np.array(end_reason.get("reason") == "fell")
    summary = summarize(built, logs, duration=duration, wall_time_s=wall_time_s)
    if out_dir is not None:
        write_outputs(built, logs, summary, FilePath(out_dir))
    return logs, summary


def _run_walk(
    scenario: Scenario, duration: float, out_dir: str | FilePath | None
) -> tuple[dict[str, np.ndarray], dict]:
    """The walking robot alone under a constant command (the ``walk-*`` scenarios)."""
    scenario.validate()
    terrain_params = scenario.terrain if scenario.terrain.layout != "flat" else None
    logs, summary = simulate_walk(
        command=scenario.walk_command,
        terrain=terrain_params,
        duration=duration,
        start_pose=scenario.start_pose,
        handle_force_W=scenario.walk_handle_force_W or None,
    )
    logs["fell"] = np.array(bool(logs["fell"]))
    summary = {"scenario": scenario.name, "locomotion": "trot",
               "requested_duration": duration, **summary}
    if out_dir is not None:
        write_walk_outputs(logs, summary, FilePath(out_dir))
    return logs, summary


def simulate(
    scenario: Scenario,
    duration: float | None = None,
    out_dir: str | FilePath | None = None,
    meshcat: Meshcat | None = None,
) -> dict[str, np.ndarray]:
    """Run ``scenario`` and return the logs of ``log.npz`` as a dict (see :func:`run`)."""
    logs, _ = run(scenario, duration=duration, out_dir=out_dir, meshcat=meshcat)
    return logs
