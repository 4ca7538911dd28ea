"""Plants of a described robot: the simulated plant with its terrain, the estimators' nominal
model, and the numbers read from it (mass, yaw inertia, grip offset, swing-foot mass).

For the project's own robot (``guide_dog``, the default) every function here is the one of
:mod:`guide_diagram.robot.model` / :mod:`guide_diagram.robot.grip`, so the default runs stay
bit for bit what they were; other robots go through :mod:`guide_diagram.robot.loader`.
"""

import dataclasses
import functools
from typing import Any

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, ModelInstanceIndex, PdControllerGains
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from guide_diagram.robot import loader
from guide_diagram.robot import model as own_model
from guide_diagram.robot.description import RobotDescription, get_description
from guide_diagram.robot.grip import grip_offset_B
from guide_diagram.robot.locomotion.trot_params import TrotParams
from guide_diagram.world import terrain as terrain_module


def add_robot_plant(
    builder: DiagramBuilder,
    description: RobotDescription | None = None,
    terrain: Any = None,
    params: own_model.PlantParams | None = None,
    finalize: bool = True,
) -> tuple[MultibodyPlant, SceneGraph, ModelInstanceIndex]:
    """:func:`guide_diagram.robot.model.add_plant` for the description's robot."""
    description = description or get_description()
    if description.uses_own_model:
        return own_model.add_plant(builder, terrain=terrain, finalize=finalize, params=params)
    params = params if params is not None else own_model.PlantParams()
    plant, scene_graph = AddMultibodyPlant(own_model.plant_config(params), builder)
    model = loader.add_robot(plant, description)
    if params.model_mismatch > 0.0:
        raise ValueError(f"plant.model_mismatch is only modelled for the guide_dog robot "
                         f"(got robot {description.name})")
    if terrain is None:
        own_model.add_flat_ground(plant)
    else:
        terrain_module.add_terrain(plant, terrain)
    if finalize:
        plant.Finalize()
    return plant, scene_graph, model


def add_standing_robot(builder: DiagramBuilder, description: RobotDescription, kp: float,
                       kd: float, time_step: float = own_model.PLANT_TIME_STEP,
                       terrain: Any = None):
    """:func:`guide_diagram.robot.model.add_standing_plant` for the description's robot."""
    plant, scene_graph, model = add_robot_plant(
        builder, description, terrain, own_model.PlantParams(time_step=time_step),
        finalize=False)
    for name in description.joint_names:
        plant.GetJointActuatorByName(name, model).set_controller_gains(
            PdControllerGains(p=kp, d=kd))
    plant.Finalize()
    n = len(description.joint_names)
    q0 = loader.standing_joint_positions(description)
    desired = builder.AddNamedSystem(
        "standing_desired_state", ConstantVectorSource(np.concatenate([q0, np.zeros(n)])))
    builder.Connect(desired.get_output_port(), plant.get_desired_state_input_port(model))
    feedforward = builder.AddNamedSystem("standing_feedforward", ConstantVectorSource(np.zeros(n)))
    builder.Connect(feedforward.get_output_port(), plant.get_actuation_input_port(model))
    return plant, scene_graph, model


def nominal_robot_plant(description: RobotDescription | None = None,
                        time_step: float = own_model.PLANT_TIME_STEP) -> MultibodyPlant:
    """The robot as its estimators know it (no terrain, no payload), finalized."""
    description = description or get_description()
    if description.uses_own_model:
        return own_model.nominal_model_plant(time_step)
    plant = MultibodyPlant(time_step)
    loader.add_robot(plant, description)
    plant.Finalize()
    return plant


@functools.cache
def _mass_and_inertia_zz(name: str) -> tuple[float, float]:
    description = get_description(name)
    if description.uses_own_model:
        return own_model.mass_and_inertia_zz()
    plant = nominal_robot_plant(description, 0.0)
    context = plant.CreateDefaultContext()
    model = plant.GetBodyByName(description.base_body).model_instance()
    mass = plant.CalcTotalMass(context, [model])
    p_WCcm = plant.CalcCenterOfMassPositionInWorld(context, [model])
    M = plant.CalcSpatialInertia(context, plant.world_frame(), plant.GetBodyIndices(model))
    inertia_zz = M.Shift(p_WCcm).CalcRotationalInertia().CopyToFullMatrix3()[2, 2]
    return float(mass), float(inertia_zz)


def mass_and_inertia_zz(robot: str = "guide_dog") -> tuple[float, float]:
    """(total mass kg, yaw inertia about the CoM kg m^2) of a built-in robot at its standing
    pose: M = diag(m, m, I_zz) of the admittance (paper Sec. V)."""
    return _mass_and_inertia_zz(robot)


@functools.cache
def swing_foot_mass(robot: str = "guide_dog") -> float:
    """Operational-space mass of a swing foot [kg] of a built-in robot at its standing pose:
    the mean diagonal entry, over the three axes and the four legs, of
    Lambda = (J M_ll^-1 J^T)^-1, J the foot sphere's bottom point Jacobian w.r.t. the leg's
    joint speeds and M_ll their block of the mass matrix (the base held). It is the mass
    the Cartesian swing PD (``TrotParams.swing_kp``, ``swing_kd``) accelerates: gains
    scaled by the ratio of two robots' values give both the same swing natural frequency
    and damping ratio. Guide dog 0.50 kg, ANYmal C 1.59 kg (its knee drive sits at the
    knee), B1 0.85 kg, Go2 0.23 kg."""
    description = get_description(robot)
    plant = nominal_robot_plant(description, 0.0)
    context = plant.CreateDefaultContext()
    M = plant.CalcMassMatrix(context)
    world = plant.world_frame()
    diagonals = []
    for leg in description.legs:
        v = [plant.GetJointByName(name).velocity_start() for name in leg.joints]
        J = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, plant.GetFrameByName(leg.foot_frame),
            [0.0, 0.0, -description.foot_radius], world, world)[:, v]
        Lambda = np.linalg.inv(J @ np.linalg.solve(M[np.ix_(v, v)], J.T))
        diagonals.append(np.diag(Lambda))
    return float(np.mean(diagonals))


@functools.cache
def grip_offset(robot: str = "guide_dog") -> tuple[float, float, float]:
    """Position of the handle's grip frame in F_B [m] of a built-in robot."""
    description = get_description(robot)
    if description.uses_own_model:
        return grip_offset_B()
    plant = nominal_robot_plant(description, 0.0)
    context = plant.CreateDefaultContext()
    X_BG = plant.CalcRelativeTransform(
        context, plant.GetBodyByName(description.base_body).body_frame(),
        plant.GetFrameByName(description.handle.grip_frame))
    p = X_BG.translation()
    return float(p[0]), float(p[1]), float(p[2])


def robot_trot_params(params: TrotParams | None,
                      description: RobotDescription | None = None) -> TrotParams:
    """The trot parameters for the description's robot.

    The guide dog's are ``params`` themselves. For another robot, a field of ``params``
    still at the project's default takes the robot's value: ``base_height`` (its
    ``nominal_base_height``), ``stance_width`` (its standing feet), the gait period, then
    the description's ``trot`` entries; a value the scenario changed is kept.
    """
    params = params if params is not None else TrotParams()
    description = description or get_description()
    if description.uses_own_model:
        return params
    default = TrotParams()
    robot = {"base_height": description.nominal_base_height,
             "stance_width": loader.stance_width(description), **description.trot}
    fields = {f.name for f in dataclasses.fields(TrotParams)}
    unknown = sorted(set(robot) - fields)
    if unknown:
        raise ValueError(f"robot {description.name}: trot has unknown fields {unknown}")
    changes = {k: v for k, v in robot.items() if getattr(params, k) == getattr(default, k)}
    gait = params.gait
    if gait.period == default.gait.period:
        gait = dataclasses.replace(gait, period=description.gait_period)
    return dataclasses.replace(params, gait=gait, **changes)
