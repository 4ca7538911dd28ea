"""Walking runs: the plant with the trot controller, a fall check, and ``simulate_walk``.

``add_walking_robot`` is the piece the closed-loop builder reuses; ``simulate_walk`` runs the
issue-3 scenarios (walk-flat, walk-uphill, walk-downhill, walk-turn) and the handle-pull
checks, returning logs sampled at 100 Hz and a summary.

Conventions of the logs: ``p_B`` = (x, y, yaw) of F_B in F_W; ``v_B`` = (v_x, v_y, w_z), the
base's horizontal velocity in the heading frame (F_W rotated by the yaw of F_B; the planar
frame the admittance's command is expressed in) and the yaw rate; ``u`` the command.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import (
    Context,
    DiagramBuilder,
    EventStatus,
    InputPort,
    OutputPort,
)
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from guide_diagram.robot import model as robot
from guide_diagram.robot.handle_force import HandleForce
from guide_diagram.robot.locomotion.locomotion_controller import LocomotionController
from guide_diagram.robot.locomotion.trot_controller import TrotParams
from guide_diagram.world import terrain as terrain_module

#: A fall: the torso below this height above the ground (m) ...
FALL_HEIGHT = 0.25
#: ... or tilted past this angle (rad).
FALL_TILT = math.radians(45.0)
#: Log sample period (s).
LOG_PERIOD = 0.01
#: Speeds are averaged from this time on (s).
SETTLE_TIME = 3.0


@dataclass
class WalkingRobot:
    """The walking robot inside a builder, and the ports the closed loop connects."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    model: ModelInstanceIndex
    controller: LocomotionController
    velocity_command: InputPort
    state: OutputPort
    joint_torques: OutputPort
    stance: OutputPort
    applied_spatial_force: InputPort


def _ground_height(terrain: Any, x: float, y: float) -> float:
    if terrain is None:
        return 0.0
    return float(terrain_module.height_at(terrain, x, y))


def _ground_height_array(terrain: Any, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    if terrain is None:
        return np.zeros_like(x)
    return np.asarray(terrain_module.height_at(terrain, x, y), float)


def add_walking_robot(
    builder: DiagramBuilder,
    terrain: Any = None,
    params: TrotParams | None = None,
    time_step: float = 1e-3,
    start_pose: Sequence[float] = (0.0, 0.0, 0.0),
    plant_params: robot.PlantParams | None = None,
) -> WalkingRobot:
    """Adds plant + terrain + locomotion controller to ``builder`` and wires the loop.

    Args:
        terrain: ``terrain.TerrainParams`` or None for flat ground.
        params: trot controller parameters.
        time_step: plant period (s).
        start_pose: (x, y, yaw) standing start in F_W; the base is put at the nominal height
            above the terrain there.
        plant_params: the plant's settings (``Scenario.plant``; ``time_step`` is then
            ignored), e.g. its ``model_mismatch``.

    Returns:
        the :class:`WalkingRobot`; its ``velocity_command`` and ``applied_spatial_force``
        inputs are left unconnected.
    """
    plant, scene_graph, model = robot.add_plant(builder, time_step=time_step, terrain=terrain,
                                                params=plant_params)
    x, y, yaw = (float(v) for v in start_pose)
    robot.set_default_standing_pose(
        plant, model, x=x, y=y, yaw=yaw, ground_z=_ground_height(terrain, x, y)
    )
    controller = builder.AddSystem(LocomotionController(plant, model, params))
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("state"))
    builder.Connect(
        controller.GetOutputPort("joint_torques"), plant.get_actuation_input_port(model)
    )
    return WalkingRobot(
        plant=plant,
        scene_graph=scene_graph,
        model=model,
        controller=controller,
        velocity_command=controller.GetInputPort("velocity_command"),
        state=plant.get_state_output_port(),
        joint_torques=controller.GetOutputPort("joint_torques"),
        stance=controller.GetOutputPort("stance"),
        applied_spatial_force=plant.get_applied_spatial_force_input_port(),
    )


def has_fallen(x: np.ndarray, ground_z: float) -> bool:
    """True when the base is below FALL_HEIGHT above ``ground_z`` or tilted past FALL_TILT.

    ``x`` is the plant state with the floating base first (quaternion w, x, y, z, then
    position).
    """
    w, qx, qy, qz = x[0], x[1], x[2], x[3]
    # R_zz of the base orientation: cosine of the tilt of z_B from z_W.
    R_zz = 1.0 - 2.0 * (qx * qx + qy * qy) / (w * w + qx * qx + qy * qy + qz * qz)
    return bool(x[6] - ground_z < FALL_HEIGHT or R_zz < math.cos(FALL_TILT))


def add_fall_monitor(
    simulator: Simulator, walking: WalkingRobot, terrain: Any = None, period: float = 0.01
) -> None:
    """Ends the simulation (ReachedTermination) when the robot falls (ground truth check).

    Checked every ``period`` of simulated time (the monitor runs after every step; the
    check itself is skipped in between, it depends on the time only).
    """
    plant = walking.plant
    diagram = simulator.get_system()
    ticks_per_check = max(1, round(period / plant.time_step()))

    def monitor(root_context: Context) -> EventStatus:
        step = round(root_context.get_time() / plant.time_step())
        if step % ticks_per_check:
            return EventStatus.Succeeded()
        x = plant.GetPositions(plant.GetMyContextFromRoot(root_context))
        if has_fallen(x, _ground_height(terrain, x[4], x[5])):
            return EventStatus.ReachedTermination(diagram, "the robot fell")
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)


def planar_logs(t: np.ndarray, x: np.ndarray, nq: int) -> dict[str, np.ndarray]:
    """``p_B`` (x, y, yaw), ``v_B`` (heading-frame v_x, v_y, w_z) and ``z_B`` from states.

    ``x`` is nx x N (as LogVectorOutput stores it), floating base first.
    """
    q, v = x[:nq], x[nq:]
    w, qx, qy, qz = q[0], q[1], q[2], q[3]
    yaw = np.arctan2(2 * (w * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    c, s = np.cos(yaw), np.sin(yaw)
    vx_W, vy_W = v[3], v[4]
    tilt = np.arccos(np.clip(1 - 2 * (qx * qx + qy * qy), -1.0, 1.0))
    return {
        "t": t,
        "p_B": np.column_stack([q[4], q[5], yaw]),
        "v_B": np.column_stack([c * vx_W + s * vy_W, -s * vx_W + c * vy_W, v[2]]),
        "z_B": q[6].copy(),
        "tilt": tilt,
    }


def walk_summary(
    logs: dict[str, np.ndarray], command: Sequence[float], start_pose: Sequence[float]
) -> dict[str, float | bool]:
    """Metrics of a walk: mean speeds from SETTLE_TIME on, lateral drift, yaw-rate error.

    ``lateral_drift`` is the distance from the start line (through the start pose along the
    start heading) after 10 m travelled along it (or at the end if the walk is shorter);
    ``lateral_drift_max`` the largest such distance during the run.
    """
    t, p, v = logs["t"], logs["p_B"], logs["v_B"]
    settled = t >= SETTLE_TIME
    if not settled.any():
        settled = np.ones_like(t, bool)
    x0, y0, yaw0 = (float(a) for a in start_pose)
    c, s = math.cos(yaw0), math.sin(yaw0)
    along = c * (p[:, 0] - x0) + s * (p[:, 1] - y0)
    lateral = -s * (p[:, 0] - x0) + c * (p[:, 1] - y0)
    reached = np.flatnonzero(along >= 10.0)
    k = int(reached[0]) if reached.size else len(t) - 1
    mean_speed = float(np.mean(v[settled, 0]))
    mean_yaw_rate = float(np.mean(v[settled, 2]))
    return {
        "mean_speed": mean_speed,
        "mean_lateral_speed": float(np.mean(v[settled, 1])),
        "speed_error": abs(mean_speed - float(command[0])),
        "lateral_drift": float(abs(lateral[k])),
        "lateral_drift_max": float(np.max(np.abs(lateral[: k + 1]))),
        "distance": float(along[-1]),
        "mean_yaw_rate": mean_yaw_rate,
        "yaw_rate_error": abs(mean_yaw_rate - float(command[2])),
        "min_height": float(np.min(logs.get("height", logs["z_B"]))),
        "max_tilt_deg": float(np.degrees(np.max(logs["tilt"]))),
    }


def simulate_walk(
    command: Sequence[float] = (0.5, 0.0, 0.0),
    terrain: Any = None,
    duration: float = 10.0,
    start_pose: Sequence[float] = (0.0, 0.0, 0.0),
    handle_force_W: Sequence[float] | None = None,
    params: TrotParams | None = None,
    time_step: float = 1e-3,
    command_steps: Sequence[tuple[float, Sequence[float]]] = (),
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Walks with a constant velocity command and returns (logs, summary).

    Args:
        command: (v_x, v_y, w_z) in the heading frame of F_B (m/s, rad/s).
        terrain: ``terrain.TerrainParams`` or None (flat ground).
        duration: simulated time (s) unless the robot falls first.
        start_pose: (x, y, yaw) of the standing start in F_W.
        handle_force_W: constant force (N, F_W) at the handle grip from t = 0, or None.
        params: trot controller parameters.
        time_step: plant period (s).
        command_steps: (t_k, u_k) pairs, t_k increasing and > 0: the command is ``command``
            before t_1 and u_k from t_k on (a piecewise-constant command for step
            responses). The summary's means are over the whole settled run.

    Returns:
        logs at 100 Hz: ``t``, ``p_B``, ``v_B``, ``u`` (N x 3), ``z_B``, ``height`` (above
        the terrain, ground truth), ``tilt`` (N, rad) and ``fell`` (bool); summary:
        :func:`walk_summary` plus ``fell``, ``duration`` (simulated), ``rtf`` and
        ``wall_time_s`` (wall clock), ``rtf_cpu`` and ``cpu_time_s`` (this process's CPU
        time: what one core does when the machine is shared).
    """
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be > 0, got {duration}")
    command = np.asarray(command, float)
    if command.shape != (3,):
        raise ValueError(f"command must be (v_x, v_y, w_z), got {command}")
    builder = DiagramBuilder()
    walking = add_walking_robot(builder, terrain, params, time_step, start_pose)
    if command_steps:
        times = [0.0] + [float(t) for t, _ in command_steps] + [max(duration, 0.0) + 1.0]
        values = [command] + [np.asarray(u, float) for _, u in command_steps]
        if any(u.shape != (3,) for u in values) or np.any(np.diff(times) <= 0):
            raise ValueError("command_steps must be (t, (v_x, v_y, w_z)), t increasing > 0")
        values.append(values[-1])
        schedule = PiecewisePolynomial.ZeroOrderHold(times, np.column_stack(values))
        source = builder.AddNamedSystem("command", TrajectorySource(schedule))
    else:
        schedule = None
        source = builder.AddNamedSystem("command", ConstantVectorSource(command))
    builder.Connect(source.get_output_port(), walking.velocity_command)
    if handle_force_W is not None:
        force = builder.AddNamedSystem(
            "handle_force_source", ConstantVectorSource(np.asarray(handle_force_W, float))
        )
        handle = builder.AddNamedSystem("handle_force", HandleForce(walking.plant, walking.model))
        builder.Connect(force.get_output_port(), handle.GetInputPort("force"))
        builder.Connect(handle.GetOutputPort("spatial_forces"), walking.applied_spatial_force)
    state_log = LogVectorOutput(walking.state, builder, LOG_PERIOD)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    add_fall_monitor(simulator, walking, terrain)
    simulator.Initialize()
    wall_time_start, cpu_start = time.perf_counter(), time.process_time()
    status = simulator.AdvanceTo(duration)
    wall = time.perf_counter() - wall_time_start  # wall_time of the run
    cpu = time.process_time() - cpu_start
    fell = status.reason() == status.ReturnReason.kReachedTerminationCondition
    log = state_log.FindLog(simulator.get_context())
    logs: dict[str, Any] = planar_logs(
        log.sample_times(), log.data(), walking.plant.num_positions()
    )
    if schedule is None:
        logs["u"] = np.tile(command, (len(logs["t"]), 1))
    else:
        logs["u"] = np.array([schedule.value(t).ravel() for t in logs["t"]])
    # ground truth, for the logs only: height of the base above the terrain under it
    p_B = logs["p_B"]
    logs["height"] = logs["z_B"] - _ground_height_array(terrain, p_B[:, 0], p_B[:, 1])
    logs["fell"] = bool(fell)
    t_end = float(simulator.get_context().get_time())
    summary: dict[str, Any] = walk_summary(logs, command, start_pose)
    summary.update(
        fell=bool(fell),
        duration=t_end,
        wall_time_s=wall,
        rtf=t_end / wall,
        cpu_time_s=cpu,
        rtf_cpu=t_end / cpu,
    )
    return logs, summary
