"""The guide-dog block diagram: one builder and one ``simulate`` for tests, notebooks and the CLI.

::

    PathReference ──p_R, dp_R, ddp_R──► VariableAdmittance ──u (F_B)──► base ──p_B──┐
         ▲                                  ▲   ▲    ▲ c_k, c_d                     │
         │                        w_hat (F_B)│   │ EnergyTank ◄── SlopeScheduler ◄── slope
         └──────────────────────────── p_B ─┼───┴──────────────────────────────────┘
                                            └── DiscreteLowPass ◄── wrench source

``locomotion: ideal``: the base is :class:`~guide_diagram.robot.ideal_base.IdealBase` (it follows
u exactly) and the wrench fed to the low-pass is the applied external wrench itself (the
scripted wrench): the fast mode of docs/design.md. ``slope_source: profile``
reads phi from the scenario as a function of the reference arc length.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Meshcat, SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import Adder, ConstantVectorSource, LogVectorOutput, VectorLogSink

from guide_diagram.control.admittance import AdmittanceParams, VariableAdmittance
from guide_diagram.control.path import Path
from guide_diagram.control.path_reference import PathReference
from guide_diagram.control.policies import SlopeScheduler
from guide_diagram.control.tank import EnergyTank
from guide_diagram.control.yaw_policies import add_yaw_scheduler
from guide_diagram.estimation.low_pass import DiscreteLowPass
from guide_diagram.estimation.momentum_observer import MomentumObserver
from guide_diagram.estimation.slope_estimator import SlopeEstimator, SlopeParams
from guide_diagram.evaluation.metrics import COMPLETION_TOLERANCE
from guide_diagram.log_format import LOG_PERIOD
from guide_diagram.planar import rotate_xy
from guide_diagram.robot.base_state import BodyForceToWorld, PlanarBaseState, PlantGrip
from guide_diagram.robot.camera import CameraParams, DepthCameraPorts, add_depth_camera_on_frame
from guide_diagram.robot.depth_senses import DepthSensesParams
from guide_diagram.robot.grip import PlanarGrip, grip_offset_B
from guide_diagram.robot.handle_force import HandleForce
from guide_diagram.robot.ideal_base import IdealBase
from guide_diagram.robot.ideal_scene import add_kinematic_scene
from guide_diagram.robot.model import (
    CAMERA_FRAME,
    hide_robot_from_perception,
    mass_and_inertia_zz,
    nominal_model_plant,
)
from guide_diagram.robot.proprioception import Proprioception
from guide_diagram.robot.walking import add_walking_robot
from guide_diagram.sim.run_monitor import ProgressReporter, add_run_monitor
from guide_diagram.sim.scenario import Scenario
from guide_diagram.sim.scene_overlay import add_scene_overlay
from guide_diagram.sim.visualization import add_visualization
from guide_diagram.world.human import HumanModel
from guide_diagram.world.scripted_wrench import ScriptedWrench
from guide_diagram.world.slope_profile import SlopeProfile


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
        mass, inertia_zz = mass_and_inertia_zz()
        return params.resolved(mass, inertia_zz)
    return params.resolved()


def _initial_grip_position(start_pose: list[float]) -> np.ndarray:
    x, y, yaw = start_pose
    r = grip_offset_B()
    dx, dy = rotate_xy(r[0], r[1], yaw)
    return np.array([x + dx, y + dy])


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
    #: (plant, scene graph, frame) the depth camera is mounted on, or None.
    camera: tuple | None = None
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
        human = builder.AddNamedSystem("human",
                                       HumanModel(scenario.human, hand0, scenario.terrain))
        builder.Connect(grip_state, human.GetInputPort("grip_state"))
        user_force = human.GetOutputPort("force")
        logs.update(p_H=human.GetOutputPort("human_state"),  # (x, y, z): on the terrain
                    v_H=human.GetOutputPort("human_velocity"), grade_H=human.GetOutputPort("grade"))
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
        camera = (scene.plant, scene.scene_graph,
                  scene.plant.GetFrameByName(CAMERA_FRAME, scene.model))
    return _Body(robot_pose, base.GetOutputPort("base_velocity"),
                 low_pass.GetOutputPort("filtered"), applied,
                 camera=camera, logs=logs,
                 scene_graph=scene.scene_graph if scene is not None else None)


def _add_proprioception(
    builder: DiagramBuilder, scenario: Scenario, walking
) -> tuple[OutputPort, OutputPort]:
    """The drives' readings (``senses.proprioception``, seeded with the scenario's seed) of
    state and torques, or the exact ones. Only the observer reads them (the locomotion
    controller is wired to the plant state inside ``add_walking_robot``)."""
    params = scenario.senses.proprioception
    if not params.enabled:
        return walking.state, walking.joint_torques
    drives = builder.AddNamedSystem("proprioception", Proprioception(
        walking.plant, params, seed=scenario.seed, period=walking.plant.time_step()))
    builder.Connect(walking.state, drives.GetInputPort("state"))
    builder.Connect(walking.joint_torques, drives.GetInputPort("joint_torques"))
    return drives.GetOutputPort("measured_state"), drives.GetOutputPort("measured_torques")


def _add_trot_body(builder: DiagramBuilder, scenario: Scenario, command: OutputPort) -> _Body:
    """The walking quadruped; the admittance sees the momentum observer's filtered wrench."""
    if any(abs(w.wrench_B[2]) > 0 for w in scenario.scripted_wrench):
        raise ValueError("scripted_wrench[*].wrench_B[2] (tau_z) must be 0 with locomotion: "
                         "trot (the force is applied at the handle grip)")
    walking = add_walking_robot(builder, scenario.terrain, start_pose=scenario.start_pose,
                                plant_params=scenario.plant)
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
        "momentum_observer", MomentumObserver(
            nominal_model_plant(plant.time_step()) if scenario.plant.model_mismatch > 0
            else plant, scenario.observer))
    measured_state, measured_torques = _add_proprioception(builder, scenario, walking)
    builder.Connect(measured_state, observer.GetInputPort("state"))
    builder.Connect(measured_torques, observer.GetInputPort("joint_torques"))
    builder.Connect(walking.stance, observer.GetInputPort("stance"))
    low_pass = builder.AddNamedSystem(
        "wrench_low_pass",
        DiscreteLowPass(scenario.observer.filter_alpha, scenario.observer.filter_period, 3),
    )
    builder.Connect(observer.GetOutputPort("wrench"), low_pass.GetInputPort("raw"))
    camera = None
    if scenario.slope_source == "camera":
        hide_robot_from_perception(plant, walking.scene_graph, model)
        camera = (plant, walking.scene_graph, plant.GetFrameByName(CAMERA_FRAME, model))
    logs["w_raw"] = observer.GetOutputPort("wrench")
    logs["stance"] = walking.stance
    return _Body(robot_pose, base_state.GetOutputPort("base_velocity"),
                 low_pass.GetOutputPort("filtered"), grip.GetOutputPort("wrench"),
                 camera=camera, walking=walking, logs=logs, scene_graph=walking.scene_graph)


def add_slope_estimator(
    builder: DiagramBuilder,
    plant: MultibodyPlant,
    scene_graph: SceneGraph,
    camera_frame: Frame,
    robot_pose: OutputPort | None = None,
    camera_params: CameraParams | None = None,
    params: SlopeParams | None = None,
    name: str = "slope_estimator",
    senses: DepthSensesParams | None = None,
) -> tuple[SlopeEstimator, DepthCameraPorts]:
    """Adds the depth camera on ``camera_frame`` and a :class:`SlopeEstimator` fed by it.

    The estimator runs at ``camera_params.period`` and reads the camera's point cloud and
    pose directly (no ZeroOrderHold). ``robot_pose`` (x, y, yaw), when given, is
    connected to the estimator's ``robot_pose`` input; otherwise that input is left for
    the caller. Hide the robot's own geometry from the camera first
    (``robot.hide_robot_from_perception``): it costs about 0.27 ms per plant step
    otherwise. ``senses``: the camera's depth senses (None: exact depth). Returns
    (estimator, camera ports).
    """
    camera_params = camera_params or CameraParams()
    camera_params.validate()
    camera = add_depth_camera_on_frame(builder, plant, scene_graph, camera_frame, camera_params,
                                       senses=senses)
    estimator = builder.AddNamedSystem(name, SlopeEstimator(params, camera_params.period))
    builder.Connect(camera.point_cloud, estimator.GetInputPort("point_cloud"))
    builder.Connect(camera.camera_pose, estimator.GetInputPort("camera_pose"))
    if robot_pose is not None:
        builder.Connect(robot_pose, estimator.GetInputPort("robot_pose"))
    return estimator, camera


def build_guide_diagram(
    scenario: Scenario, with_loggers: bool = True, meshcat: Meshcat | None = None,
    progress=None,
) -> GuideDiagram:
    """Wire the closed loop for ``scenario`` (validated first); see docs/design.md.

    ``with_loggers=False`` leaves out the 100 Hz loggers (e.g. to draw the diagram);
    ``meshcat`` adds a MeshcatVisualizer (30 Hz), draws the path and adds a
    :class:`~guide_diagram.sim.scene_overlay.SceneOverlay` (user, forces, p_R, p_C, slope).

    .. pydrake_system::

        name: guide_dog[scenario]
        output_ports:
        - robot_pose
        - velocity_command
        - wrench_estimate
        - slope_estimate
        - stiffness_scale
        - damping_scale
        - tank_energy
        - truth_wrench_B
        - truth_plant_state (walking robot only)

    Ports named ``truth_*`` are ground truth that no block of the robot reads (as Drake's
    ManipulationStation marks its "cheat" ports): they exist for logs, comparison plots
    and tests. Everything the controller and estimators use comes from the robot's own
    senses.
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
        add_visualization(builder, body.scene_graph, meshcat, scenario, path)
    robot_pose = body.robot_pose
    extra_logs = dict(body.logs)

    # Slope: RANSAC on the depth camera (Sec. V), or a profile phi(s) from the scenario.
    if body.camera is not None:
        estimator, _ = add_slope_estimator(
            builder, *body.camera, robot_pose, scenario.camera, scenario.slope,
            senses=scenario.senses.depth,
        )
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
    extra_logs.update(add_yaw_scheduler(  # angular variable admittance (c_k_yaw, c_d_yaw)
        builder, path, scenario.yaw_stiffness_policy, scenario.yaw_damping_policy,
        scenario.policy, scenario.yaw_policy, slope, reference, tank, admittance))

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
    if meshcat is not None:
        add_scene_overlay(builder, meshcat, scenario.terrain, log_ports)
    loggers = _add_loggers(builder, log_ports) if with_loggers else {}
    add_run_monitor(  # ends the run on a fall, a runaway or a completed path
        builder, path.length - COMPLETION_TOLERANCE, path.speed, scenario.terrain,
        reference.GetOutputPort("arc_length"),
        plant_state=body.walking.state if body.walking is not None else None,
        robot_pose=robot_pose, reference_pose=reference.GetOutputPort("reference_pose"),
        base_velocity=body.base_velocity)
    if progress is not None:  # a display of the simulated time (sim.console.Progress)
        builder.AddNamedSystem("progress", ProgressReporter(progress))
    exported = {
        "robot_pose": robot_pose,
        "velocity_command": command,
        "wrench_estimate": body.wrench_estimate,
        "slope_estimate": slope,
        "stiffness_scale": tank.GetOutputPort("stiffness_scale"),
        "damping_scale": scheduler.GetOutputPort("damping_scale"),
        "tank_energy": tank.GetOutputPort("energy"),
        "truth_wrench_B": body.wrench_true,
    }
    if body.walking is not None:
        exported["truth_plant_state"] = body.walking.state
    for name, port in exported.items():
        builder.ExportOutput(port, name)
    diagram = builder.Build()
    diagram.set_name(f"guide_dog[{scenario.name}]")
    return GuideDiagram(diagram, scenario, adm, path, loggers, walking=body.walking)
