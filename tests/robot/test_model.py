"""The guide-dog model: names, mass properties, frames and standing under a C++ PD."""

import math

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from guide_diagram.robot import model as robot


@pytest.fixture(scope="module")
def plant_and_context():
    plant = MultibodyPlant(1e-3)
    model = robot.add_guide_dog(plant)
    plant.Finalize()
    return plant, model, plant.CreateDefaultContext()


def test_names_and_sizes(plant_and_context):
    plant, model, _ = plant_and_context
    assert plant.GetModelInstanceName(model) == "guide_dog"
    assert plant.num_positions(model) == 19 and plant.num_velocities(model) == 18
    # <limit><effort> creates exactly one actuator per joint, in the order of JOINT_NAMES.
    names = [plant.get_joint_actuator(i).name() for i in plant.GetJointActuatorIndices(model)]
    assert names == list(robot.JOINT_NAMES)
    for name in robot.JOINT_NAMES:
        joint = plant.GetJointByName(name, model)
        assert joint.velocity_upper_limits()[0] == pytest.approx(7.5)
        assert plant.GetJointActuatorByName(name, model).effort_limit() == pytest.approx(80.0)
    for leg in robot.LEGS:
        for link in ("HIP", "THIGH", "SHANK"):
            plant.GetBodyByName(f"{leg}_{link}", model)
    assert plant.GetBodyByName("base", model).is_floating_base_body()


def test_mass_and_inertia_match_anymal():
    mass, inertia_zz = robot.mass_and_inertia_zz()
    assert mass == pytest.approx(52.1, abs=0.05)
    assert inertia_zz == pytest.approx(6.26, abs=0.1)


def test_frames(plant_and_context):
    plant, model, context = plant_and_context
    X_WB = plant.GetFrameByName("base", model).CalcPoseInWorld(context)
    # Default pose: standing, feet on z = 0 straight below the HFE axes.
    for leg, p_B_HFE in zip(robot.LEGS, robot.P_B_HFE, strict=True):
        p_WF = plant.GetFrameByName(f"{leg}_FOOT", model).CalcPoseInWorld(context).translation()
        assert p_WF[2] == pytest.approx(robot.FOOT_RADIUS, abs=1e-9)
        assert p_WF[0] == pytest.approx(p_B_HFE[0], abs=1e-9)
        assert abs(p_WF[1]) == pytest.approx(abs(p_B_HFE[1]) + robot.KNEE_OUTBOARD, abs=1e-9)
    X_BG = X_WB.inverse() @ plant.GetFrameByName("handle_grip", model).CalcPoseInWorld(context)
    X_BH = X_WB.inverse() @ plant.GetBodyByName("handle", model).body_frame().CalcPoseInWorld(
        context
    )
    p_HG = X_BG.translation() - X_BH.translation()
    assert np.linalg.norm(p_HG) == pytest.approx(0.40)
    assert p_HG[0] < 0 and p_HG[2] > 0  # rises backwards
    X_BC = X_WB.inverse() @ plant.GetFrameByName("front_camera", model).CalcPoseInWorld(context)
    np.testing.assert_allclose(X_BC.translation(), [0.484, 0.018, -0.042], atol=1e-9)
    R_BC = X_BC.rotation().matrix()
    s, c = math.sin(math.radians(30)), math.cos(math.radians(30))
    np.testing.assert_allclose(R_BC[:, 2], [c, 0, -s], atol=1e-9)  # optical axis
    np.testing.assert_allclose(R_BC[:, 0], [0, -1, 0], atol=1e-9)  # image +x is right
    assert R_BC[2, 1] < 0  # image +y points down


def test_sagittal_ik_round_trip():
    for depth in (0.45, 0.52, 0.6):
        hfe, kfe = robot._sagittal_ik(depth, front=True)
        L1, L2 = robot.THIGH_LENGTH, robot.SHANK_LENGTH
        x = -L1 * math.sin(hfe) - L2 * math.sin(hfe + kfe)
        z = -L1 * math.cos(hfe) - L2 * math.cos(hfe + kfe)
        assert (x, z) == pytest.approx((0.0, -depth), abs=1e-12)
    with pytest.raises(ValueError, match="depth"):
        robot._sagittal_ik(0.7, front=True)


def test_add_plant_uses_sap_point_contact():
    builder = DiagramBuilder()
    plant, _, _ = robot.add_plant(builder)
    assert plant.time_step() == pytest.approx(robot.PLANT_TIME_STEP) == pytest.approx(5e-3)
    assert plant.get_discrete_contact_approximation().name == "kSap"
    assert plant.get_contact_model().name == "kPoint"
    with pytest.raises(ValueError, match="time_step"):
        robot.add_plant(DiagramBuilder(), time_step=0.0)


def test_stands_under_cpp_pd():
    builder = DiagramBuilder()
    plant, _, model = robot.add_plant(builder, finalize=False)
    for name in robot.JOINT_NAMES:
        plant.GetJointActuatorByName(name, model).set_controller_gains(
            PdControllerGains(p=300.0, d=8.0)
        )
    plant.Finalize()
    x_d = np.concatenate([robot.NOMINAL_JOINT_POSITIONS, np.zeros(12)])
    source = builder.AddSystem(ConstantVectorSource(x_d))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(model))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant.get_actuation_input_port().FixValue(plant.GetMyContextFromRoot(context), np.zeros(12))
    simulator.AdvanceTo(1.0)
    q = plant.GetPositions(plant.GetMyContextFromRoot(context), model)
    # Sags by the gravity load over the PD stiffness, but stays up and level.
    assert 0.50 < q[6] < robot.NOMINAL_BASE_HEIGHT
    assert abs(q[1]) < 1e-3 and abs(q[2]) < 1e-3


def test_feet_are_spheres_with_friction_0_8():
    from pydrake.geometry import Role, SceneGraph, Sphere

    plant = MultibodyPlant(1e-3)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    model = robot.add_guide_dog(plant)
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    for leg in robot.LEGS:
        frame_id = plant.GetBodyFrameIdOrThrow(plant.GetBodyByName(f"{leg}_SHANK", model).index())
        (geometry_id,) = inspector.GetGeometries(frame_id, Role.kProximity)
        shape = inspector.GetShape(geometry_id)
        assert isinstance(shape, Sphere) and shape.radius() == pytest.approx(robot.FOOT_RADIUS)
        friction = inspector.GetProximityProperties(geometry_id).GetProperty(
            "material", "coulomb_friction"
        )
        assert friction.static_friction() == pytest.approx(0.8)
        assert friction.dynamic_friction() == pytest.approx(0.8)


def test_model_mismatch_adds_an_unmodelled_payload():
    from pydrake.systems.framework import DiagramBuilder

    from guide_diagram.robot.model import (
        PlantParams,
        add_plant,
        mass_and_inertia_zz,
        nominal_model_plant,
    )

    mass, _ = mass_and_inertia_zz()
    plant, _, model = add_plant(DiagramBuilder(), params=PlantParams(model_mismatch=0.05))
    ctx = plant.CreateDefaultContext()
    assert plant.CalcTotalMass(ctx, [model]) == pytest.approx(1.05 * mass)
    nominal = nominal_model_plant()
    assert nominal.CalcTotalMass(nominal.CreateDefaultContext()) == pytest.approx(mass)
    assert nominal.num_multibody_states() == plant.num_multibody_states()
    with pytest.raises(ValueError, match=r"plant\.model_mismatch"):
        PlantParams(model_mismatch=-0.1)
