"""The guide-dog block diagram: one builder and one ``simulate`` for tests, notebooks and the CLI.

::

    PathReference ──p_R, dp_R, ddp_R──► VariableAdmittance ──u (F_B)──► base ──p_B──┐
         ▲                                  ▲   ▲    ▲ c_k, c_d                     │
         │                        w_hat (F_B)│   │ EnergyTank ◄── SlopeScheduler ◄── slope
         └──────────────────────────── p_B ─┼───┴──────────────────────────────────┘
                                            └── DiscreteLowPass ◄── wrench source

``locomotion: ideal``: the base is :class:`~guide_diagram.robot.ideal_base.IdealBase` (it follows
u exactly) and the wrench fed to the low-pass is the applied external wrench itself (the
scripted wrench), as DESIGN.md specifies for the fast mode. ``slope_source: profile``
reads phi from the scenario as a function of the reference arc length.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np
from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    SceneGraph,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, EventStatus, OutputPort
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    LogVectorOutput,
    VectorLogSink,
)

from guide_diagram.control.admittance import AdmittanceParams, VariableAdmittance
from guide_diagram.control.path import Path, PathReference
from guide_diagram.control.policies import SlopeScheduler
from guide_diagram.control.tank import EnergyTank
from guide_diagram.estimation.low_pass import DiscreteLowPass
from guide_diagram.estimation.momentum_observer import MomentumObserver
from guide_diagram.estimation.slope_estimator import SlopeEstimator
from guide_diagram.robot.base_state import BodyForceToWorld, PlanarBaseState, PlantGrip
from guide_diagram.robot.camera import add_depth_camera_on_frame
from guide_diagram.robot.grip import PlanarGrip, grip_offset_B
from guide_diagram.robot.handle_force import HandleForce
from guide_diagram.robot.ideal_base import IdealBase
from guide_diagram.robot.ideal_scene import add_kinematic_scene
from guide_diagram.robot.model import CAMERA_FRAME, hide_robot_from_perception
from guide_diagram.sim.scenario import Scenario
from guide_diagram.world import terrain
from guide_diagram.world.ground_truth import true_slope_log
from guide_diagram.world.human import HumanModel
from guide_diagram.world.scripted_wrench import ScriptedWrench
from guide_diagram.world.slope_profile import SlopeProfile

#: Sampling period of every logged signal [s] (log.npz is at 100 Hz).
LOG_PERIOD = 0.01


@dataclass
class GuideDiagram:
    """A built diagram and what ``simulate`` needs to run and log it."""

    diagram: Diagram
    scenario: Scenario
    admittance_params: AdmittanceParams
    path: Path
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)
    walking: object | None = None


def resolve_admittance(scenario: Scenario) -> AdmittanceParams:
    """The scenario's admittance parameters with M read from the robot model where unset."""
    params = scenario.admittance
    if params.mass is None or params.inertia_zz is None:
        from guide_diagram.robot.model import mass_and_inertia_zz

        mass, inertia_zz = mass_and_inertia_zz()
        return params.resolved(mass, inertia_zz)
    return params.resolved()


def _initial_grip_position(start_pose: list[float]) -> np.ndarray:
    x, y, yaw = start_pose
    r = grip_offset_B()
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([x + c * r[0] - s * r[1], y + s * r[0] + c * r[1]])


def _add_loggers(builder: DiagramBuilder, ports: dict[str, OutputPort]) -> dict[str, VectorLogSink]:
    loggers = {}
    for key, port in ports.items():
        logger = LogVectorOutput(port, builder, publish_period=LOG_PERIOD)
        logger.set_name(f"log_{key}")
        loggers[key] = logger
    return loggers


@dataclass
class _Body:
    """What the robot branch (ideal or trot) gives the admittance loop and the loggers."""

    robot_pose: OutputPort
    base_velocity: OutputPort
    wrench_estimate: OutputPort
    wrench_true: OutputPort
    camera: object | None = None
    walking: object | None = None
    logs: dict[str, OutputPort] = field(default_factory=dict)
    scene_graph: SceneGraph | None = None


def _add_user_and_scripted_force(
    builder: DiagramBuilder, scenario: Scenario, grip_state: OutputPort
) -> tuple[OutputPort | None, OutputPort | None, dict[str, OutputPort]]:
    """The simulated user (force at the grip, F_W) and the scripted wrench (F_B).

    Either is None when the scenario has none (no user, no scripted wrench), so that a run
    pays nothing per plant step for a force that is always zero.
    """
    logs: dict[str, OutputPort] = {}
    user_force = scripted = None
    if scenario.human.enabled:
        hand0 = _initial_grip_position(scenario.start_pose)
        human = builder.AddNamedSystem("human", HumanModel(scenario.human, hand0))
        builder.Connect(grip_state, human.GetInputPort("grip_state"))
        user_force = human.GetOutputPort("force")
        logs["p_H"] = human.GetOutputPort("human_state")
        logs["f_grip"] = user_force
    if scenario.scripted_wrench:
        scripted = builder.AddNamedSystem(
            "scripted_wrench", ScriptedWrench(scenario.scripted_wrench)
        ).GetOutputPort("wrench")
    return user_force, scripted, logs


def _sum_of(builder: DiagramBuilder, name: str, ports: list[OutputPort]) -> OutputPort:
    """The sum of ``ports`` (3-vectors); a zero source when there are none."""
    if not ports:
        return builder.AddNamedSystem(name, ConstantVectorSource(np.zeros(3))).get_output_port()
    if len(ports) == 1:
        return ports[0]
    adder = builder.AddNamedSystem(name, Adder(len(ports), 3))
    for i, port in enumerate(ports):
        builder.Connect(port, adder.get_input_port(i))
    return adder.get_output_port()


def _add_ideal_body(
    builder: DiagramBuilder, scenario: Scenario, command: OutputPort, visualize: bool = False
) -> _Body:
    """IdealBase following u exactly; the admittance sees the low-passed applied wrench."""
    base = builder.AddNamedSystem(
        "ideal_base", IdealBase(scenario.start_pose, period=scenario.control_period)
    )
    builder.Connect(command, base.GetInputPort("velocity_command"))
    robot_pose = base.GetOutputPort("robot_pose")
    grip = builder.AddNamedSystem("grip", PlanarGrip())
    builder.Connect(robot_pose, grip.GetInputPort("robot_pose"))
    builder.Connect(base.GetOutputPort("base_velocity"), grip.GetInputPort("base_velocity"))
    user_force, scripted, logs = _add_user_and_scripted_force(
        builder, scenario, grip.GetOutputPort("grip_state")
    )
    builder.Connect(_sum_of(builder, "grip_force", [user_force] if user_force is not None else []),
                    grip.GetInputPort("grip_force"))
    applied = _sum_of(builder, "applied_wrench",
                      [p for p in (scripted, grip.GetOutputPort("wrench")) if p is not None])
    low_pass = builder.AddNamedSystem(
        "wrench_low_pass",
        DiscreteLowPass(scenario.observer.filter_alpha, scenario.observer.filter_period, 3),
    )
    builder.Connect(applied, low_pass.GetInputPort("raw"))
    camera = scene = None
    if scenario.slope_source == "camera" or visualize:
        scene = add_kinematic_scene(builder, scenario.terrain)
        builder.Connect(robot_pose, scene.positions.GetInputPort("robot_pose"))
    if scenario.slope_source == "camera":
        camera = add_depth_camera_on_frame(
            builder, scene.plant, scene.scene_graph,
            scene.plant.GetFrameByName(CAMERA_FRAME, scene.model), scenario.camera,
        )
    return _Body(robot_pose, base.GetOutputPort("base_velocity"),
                 low_pass.GetOutputPort("filtered"), applied,
                 camera=camera, logs=logs,
                 scene_graph=scene.scene_graph if scene is not None else None)


def _add_trot_body(builder: DiagramBuilder, scenario: Scenario, command: OutputPort) -> _Body:
    """The walking quadruped; the admittance sees the momentum observer's filtered wrench."""
    from guide_diagram.robot.walking import add_walking_robot

    if any(abs(w.wrench_B[2]) > 0 for w in scenario.scripted_wrench):
        raise ValueError("scripted_wrench[*].wrench_B[2] (tau_z) must be 0 with locomotion: "
                         "trot (the force is applied at the handle grip)")
    walking = add_walking_robot(builder, scenario.terrain, start_pose=scenario.start_pose)
    plant, model = walking.plant, walking.model
    builder.Connect(command, walking.velocity_command)
    base_state = builder.AddNamedSystem("base_state", PlanarBaseState(plant))
    builder.Connect(walking.state, base_state.GetInputPort("state"))
    robot_pose = base_state.GetOutputPort("robot_pose")
    grip = builder.AddNamedSystem("grip", PlantGrip(plant, model))
    builder.Connect(walking.state, grip.GetInputPort("state"))
    user_force, scripted, logs = _add_user_and_scripted_force(
        builder, scenario, grip.GetOutputPort("grip_state")
    )
    forces = [user_force] if user_force is not None else []
    if scripted is not None:
        scripted_W = builder.AddNamedSystem("scripted_force_world", BodyForceToWorld())
        builder.Connect(scripted, scripted_W.GetInputPort("wrench"))
        builder.Connect(robot_pose, scripted_W.GetInputPort("robot_pose"))
        forces.append(scripted_W.GetOutputPort("force"))
    total = _sum_of(builder, "grip_force", forces)
    builder.Connect(total, grip.GetInputPort("grip_force"))
    handle = builder.AddNamedSystem("handle_force", HandleForce(plant, model))
    builder.Connect(total, handle.GetInputPort("force"))
    builder.Connect(handle.GetOutputPort("spatial_forces"), walking.applied_spatial_force)

    observer = builder.AddNamedSystem(
        "momentum_observer", MomentumObserver(plant, scenario.observer)
    )
    builder.Connect(walking.state, observer.GetInputPort("state"))
    builder.Connect(walking.joint_torques, observer.GetInputPort("joint_torques"))
    builder.Connect(walking.stance, observer.GetInputPort("stance"))
    low_pass = builder.AddNamedSystem(
        "wrench_low_pass",
        DiscreteLowPass(scenario.observer.filter_alpha, scenario.observer.filter_period, 3),
    )
    builder.Connect(observer.GetOutputPort("wrench"), low_pass.GetInputPort("raw"))
    camera = None
    if scenario.slope_source == "camera":
        hide_robot_from_perception(plant, walking.scene_graph, model)
        camera = add_depth_camera_on_frame(
            builder, plant, walking.scene_graph,
            plant.GetFrameByName(CAMERA_FRAME, model), scenario.camera,
        )
    logs["w_raw"] = observer.GetOutputPort("wrench")
    logs["stance"] = walking.stance
    return _Body(robot_pose, base_state.GetOutputPort("base_velocity"),
                 low_pass.GetOutputPort("filtered"), grip.GetOutputPort("wrench"),
                 camera=camera, walking=walking, logs=logs, scene_graph=walking.scene_graph)


def _add_visualization(
    builder: DiagramBuilder, scene_graph: SceneGraph, meshcat: Meshcat, scenario: Scenario,
    path: Path,
) -> None:
    """Meshcat: the scene (illustration geometry) and the reference path drawn on the ground."""
    MeshcatVisualizer.AddToBuilder(
        builder, scene_graph, meshcat, MeshcatVisualizerParams(publish_period=1.0 / 30.0)
    )
    s = np.linspace(0.0, path.length, max(50, int(path.length * 10)))
    xy = np.array([path.pose_at(si)[:2] for si in s])
    z = np.asarray(terrain.height_at(scenario.terrain, xy[:, 0], xy[:, 1])) + 0.02
    meshcat.SetLine("path", np.vstack([xy.T, z]), line_width=3.0, rgba=Rgba(0.1, 0.4, 0.9, 1.0))


def build_guide_diagram(
    scenario: Scenario, with_loggers: bool = True, meshcat: Meshcat | None = None
) -> GuideDiagram:
    """Wire the closed loop of DESIGN.md for ``scenario`` (validated first).

    ``with_loggers=False`` leaves out the 100 Hz loggers (e.g. to draw the diagram);
    ``meshcat`` adds a MeshcatVisualizer (30 Hz) and draws the path.
    """
    scenario.validate()
    adm = resolve_admittance(scenario)
    period = scenario.control_period
    path = scenario.path.build()

    builder = DiagramBuilder()
    reference = builder.AddNamedSystem("path_reference", PathReference(path, period=period))
    scheduler = builder.AddNamedSystem(
        "slope_scheduler",
        SlopeScheduler(scenario.stiffness_policy, scenario.damping_policy, scenario.policy),
    )
    tank = builder.AddNamedSystem("energy_tank", EnergyTank(scenario.tank, adm, period=period))
    admittance = builder.AddNamedSystem(
        "admittance", VariableAdmittance(adm, period=period, initial_pose=scenario.start_pose)
    )
    command = admittance.GetOutputPort("velocity_command")
    if scenario.locomotion == "ideal":
        body = _add_ideal_body(builder, scenario, command, visualize=meshcat is not None)
    else:
        body = _add_trot_body(builder, scenario, command)
    if meshcat is not None:
        _add_visualization(builder, body.scene_graph, meshcat, scenario, path)
    robot_pose = body.robot_pose
    extra_logs = dict(body.logs)

    # Slope: RANSAC on the depth camera (Sec. V), or a profile phi(s) from the scenario.
    if body.camera is not None:
        estimator = builder.AddNamedSystem(
            "slope_estimator", SlopeEstimator(scenario.slope, period=scenario.camera.period)
        )
        builder.Connect(body.camera.point_cloud, estimator.GetInputPort("point_cloud"))
        builder.Connect(body.camera.camera_pose, estimator.GetInputPort("camera_pose"))
        builder.Connect(robot_pose, estimator.GetInputPort("robot_pose"))
        slope = estimator.GetOutputPort("slope")
        extra_logs["slope_valid"] = estimator.GetOutputPort("valid")
        # phi_true (ground truth) is computed from the logged pose after the run.
    else:
        profile = builder.AddNamedSystem(
            "slope_profile", SlopeProfile(scenario.slope_profile)
        )
        builder.Connect(reference.GetOutputPort("arc_length"),
                        profile.GetInputPort("arc_length"))
        slope = profile.GetOutputPort("slope")
        extra_logs["phi_true"] = slope
    builder.Connect(slope, scheduler.GetInputPort("slope"))

    # Admittance loop.
    builder.Connect(robot_pose, reference.GetInputPort("robot_pose"))
    builder.Connect(robot_pose, admittance.GetInputPort("robot_pose"))
    for name in ("reference_pose", "reference_velocity", "reference_acceleration"):
        builder.Connect(reference.GetOutputPort(name), admittance.GetInputPort(name))
    builder.Connect(body.wrench_estimate, admittance.GetInputPort("wrench"))
    builder.Connect(tank.GetOutputPort("stiffness_scale"),
                    admittance.GetInputPort("stiffness_scale"))
    builder.Connect(scheduler.GetOutputPort("damping_scale"),
                    admittance.GetInputPort("damping_scale"))
    builder.Connect(scheduler.GetOutputPort("damping_scale"), tank.GetInputPort("damping_scale"))
    builder.Connect(scheduler.GetOutputPort("requested_stiffness_scale"),
                    tank.GetInputPort("requested_stiffness_scale"))
    builder.Connect(admittance.GetOutputPort("pose_error"), tank.GetInputPort("pose_error"))
    builder.Connect(admittance.GetOutputPort("velocity_error"),
                    tank.GetInputPort("velocity_error"))

    log_ports = {
        "p_B": robot_pose,
        "p_R": reference.GetOutputPort("reference_pose"),
        "dp_R": reference.GetOutputPort("reference_velocity"),
        "s": reference.GetOutputPort("arc_length"),
        "p_C": admittance.GetOutputPort("compliant_pose"),
        "dp_C": admittance.GetOutputPort("compliant_velocity"),
        "v_B": body.base_velocity,
        "u": command,
        "w_hat": body.wrench_estimate,
        "w_true": body.wrench_true,
        "phi_hat": slope,
        "c_k": tank.GetOutputPort("stiffness_scale"),
        "c_d": scheduler.GetOutputPort("damping_scale"),
        "tank": tank.GetOutputPort("energy"),
        "storage": admittance.GetOutputPort("storage"),
        **extra_logs,
    }
    loggers = _add_loggers(builder, log_ports) if with_loggers else {}
    diagram = builder.Build()
    diagram.set_name(f"guide_dog[{scenario.name}]")
    return GuideDiagram(diagram, scenario, adm, path, loggers, walking=body.walking)


def _collect_logs(built: GuideDiagram, context) -> dict[str, np.ndarray]:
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


#: The path counts as completed when the reference is this close to its end [m].
COMPLETION_TOLERANCE = 0.05
#: A guided run ends this long after the reference reaches the end of the path [s].
LINGER_AFTER_COMPLETION = 2.0


def _add_monitor(simulator: Simulator, built: GuideDiagram) -> dict[str, str]:
    """Ends the run when the robot falls (trot) or LINGER s after the path is completed.

    Returns a dict that receives ``reason`` ("fell" or "completed") when the run ends early.
    The fall check is ground truth (torso height and tilt), used only to stop the run.
    """
    from guide_diagram.robot.walking import has_fallen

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
) -> tuple[dict[str, np.ndarray], dict]:
    """Run ``scenario`` for ``duration`` (default: the scenario's); returns (logs, summary).

    With ``out_dir`` it also writes ``log.npz``, ``summary.json`` and the figures;
    ``meshcat`` shows the run live; ``record`` writes a self-contained HTML animation
    (a Meshcat is created for it if none is given).
    """
    from guide_diagram.evaluation.metrics import summarize

    duration = scenario.duration if duration is None else float(duration)
    if not duration > 0:
        raise ValueError(f"duration must be > 0 (got {duration})")
    if scenario.walk_command:
        return _run_walk(scenario, duration, out_dir)
    if record is not None and meshcat is None:
        meshcat = Meshcat()
    built = build_guide_diagram(scenario, meshcat=meshcat)
    simulator = Simulator(built.diagram)
    simulator.set_target_realtime_rate(0.0)
    end_reason = _add_monitor(simulator, built)
    simulator.Initialize()
    if record is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    wall_time_start = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall_time_s = time.perf_counter() - wall_time_start
    if record is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        FilePath(record).parent.mkdir(parents=True, exist_ok=True)
        FilePath(record).write_text(meshcat.StaticHtml())
    logs = _collect_logs(built, simulator.get_context())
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
    from guide_diagram.evaluation import plots
    from guide_diagram.robot.walking import simulate_walk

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
        out = FilePath(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(out / "log.npz", **{
            k: v for k, v in logs.items() if isinstance(v, np.ndarray)
        })
        (out / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
        plots.plot_walk(logs, out / "walk.png")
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


def write_outputs(
    built: GuideDiagram, logs: dict[str, np.ndarray], summary: dict, out_dir: FilePath
) -> None:
    """``log.npz``, ``summary.json`` and the scenario's figures in ``out_dir``."""
    from guide_diagram.evaluation import plots

    out_dir.mkdir(parents=True, exist_ok=True)
    arrays = {k: v for k, v in logs.items() if isinstance(v, np.ndarray)}
    np.savez_compressed(out_dir / "log.npz", **arrays)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    plots.plot_run(built, logs, out_dir)
