"""Depth camera + slope estimator on rendered scenes (RenderEngineVtk, headless)."""

import math

import numpy as np
import pytest
from pydrake.geometry import Box
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from guide_diagram.estimation.slope_estimator import SlopeEstimator, estimate_slope
from guide_diagram.robot.camera import CameraParams, add_depth_camera, look_rotation
from guide_diagram.robot.depth_senses import DepthSensesParams
from guide_diagram.world.terrain import TerrainParams, add_terrain, height_at, slope_ahead

A = math.radians(8.5)
PITCH = math.radians(30.0)
PLAYGROUND = TerrainParams()


def _scene(terrain=None, tilted_box=None, poses=()):
    """Plant with the terrain (or a tilted box) and world-fixed cameras at ``poses``."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    if terrain is not None:
        add_terrain(plant, terrain)
    if tilted_box is not None:
        X_WBox = RigidTransform(RotationMatrix.MakeYRotation(-tilted_box), [2.0, 0.0, -0.5])
        box = Box(8.0, 6.0, 1.0)
        world = plant.world_body()
        plant.RegisterCollisionGeometry(world, X_WBox, box, "box", CoulombFriction(0.8, 0.8))
        plant.RegisterVisualGeometry(world, X_WBox, box, "box_visual", [0.5, 0.5, 0.5, 1.0])
    plant.Finalize()
    cameras = [
        add_depth_camera(builder, scene_graph, scene_graph.world_frame_id(), X, name=f"cam{i}")
        for i, X in enumerate(poses)
    ]
    diagram = builder.Build()
    return diagram, diagram.CreateDefaultContext(), cameras


def _cloud_and_pose(context, ports):
    cloud = ports.point_cloud.Eval(ports.to_point_cloud.GetMyContextFromRoot(context))
    X_WC = ports.camera_pose.Eval(ports.sensor.GetMyContextFromRoot(context))
    return cloud.xyzs().T.astype(float), X_WC


def _robot_camera_pose(terrain, x, y, yaw, height=0.5):
    """A camera 0.48 m ahead of (x, y) along yaw, ``height`` above the terrain, 30 deg down."""
    p = [x + 0.48 * math.cos(yaw), y + 0.48 * math.sin(yaw), 0.0]
    p[2] = height_at(terrain, p[0], p[1]) + height
    return RigidTransform(look_rotation(yaw, PITCH), p)


def test_params_validation():
    with pytest.raises(ValueError, match=r"camera\.width must be >= 1"):
        CameraParams(width=0)
    with pytest.raises(ValueError, match=r"camera\.width must be an integer"):
        CameraParams(width=2.5)
    with pytest.raises(ValueError, match=r"camera\.fov_y must be in \(0, pi\)"):
        CameraParams(fov_y=4.0)
    with pytest.raises(ValueError, match=r"camera\.far must be > camera\.near"):
        CameraParams(near=1.0, far=0.5)
    with pytest.raises(ValueError, match=r"camera\.period must be in \[0\.001, 1\] s"):
        CameraParams(period=0.0)
    with pytest.raises(ValueError, match=r"camera\.period must be in \[0\.001, 1\] s"):
        CameraParams(period=100.0)  # no estimate at all in a run


def test_look_rotation_is_drake_camera_convention():
    R = look_rotation(0.0, PITCH).matrix()
    np.testing.assert_allclose(R[:, 2], [math.cos(PITCH), 0.0, -math.sin(PITCH)], atol=1e-15)
    np.testing.assert_allclose(R[:, 0], [0.0, -1.0, 0.0], atol=1e-15)  # image right
    assert R[2, 1] < 0.0  # image down points down
    np.testing.assert_allclose(np.linalg.det(R), 1.0)


@pytest.mark.parametrize(
    "pitch_deg, p_WC",
    [(90.0, (1.0, -2.0, 0.8)), (60.0, (1.0, -2.0, 0.8)), (30.0, (120.0, 80.0, 0.8))],
)
def test_point_cloud_lies_on_rendered_plane(pitch_deg, p_WC):
    """Deprojected points of flat ground land on z_W = 0: checks intrinsics, frames, pose port.

    This also pins the half-pixel principal-point correction for RenderEngineVtk
    (without it the ground comes out tilted by about 0.0035 rad at 30 deg pitch), and
    that the ground is drawn far from the origin (VTK draws a HalfSpace within 50 m).
    """
    X_WC = RigidTransform(look_rotation(0.3, math.radians(pitch_deg)), p_WC)
    diagram, context, (cam,) = _scene(TerrainParams(layout="flat"), poses=[X_WC])
    P_C, X_WC_port = _cloud_and_pose(context, cam)
    np.testing.assert_allclose(X_WC_port.GetAsMatrix4(), X_WC.GetAsMatrix4(), atol=1e-12)
    assert P_C.shape == (160 * 120, 3)
    finite = np.isfinite(P_C).all(axis=1)
    assert finite.sum() > 0.5 * len(P_C)
    p_W = X_WC.multiply(P_C[finite].T).T
    assert np.max(np.abs(p_W[:, 2])) < 2e-4
    # Depth is measured along the optical axis: every point lies in front of the camera.
    assert np.all(P_C[finite, 2] > 0.0)


@pytest.mark.parametrize("angle", [0.12, -0.12, A])
def test_tilted_box_reads_true_angle(angle):
    X_WC = RigidTransform(look_rotation(0.0, PITCH), [0.0, 0.0, 0.6])
    diagram, context, (cam,) = _scene(tilted_box=angle, poses=[X_WC])
    P_C, X_WC = _cloud_and_pose(context, cam)
    phi, ok = estimate_slope(P_C, X_WC, 0.0)
    assert ok and phi == pytest.approx(angle, abs=0.01)


# (x, y, yaw) of the base; flat ones must read exactly 0.
PLAYGROUND_POSES = [
    (-5.0, 0.0, 0.0),  # flat, facing the slope from afar
    (1.0, 0.5, 0.0),  # in front of the foot of the slope, facing up
    (12.0, 0.0, 0.0),  # on the ramp facing up
    (15.0, -1.0, math.pi),  # on the ramp facing down
    (12.0, -1.0, math.pi / 2),  # on the ramp facing across
    (18.0, 1.0, 0.6),  # on the ramp, heading 0.6 rad off the fall line
    (30.0, 0.0, 0.0),  # on the plateau
    (40.0, 0.0, 0.0),  # on the descent facing down
    (45.0, 0.0, math.pi),  # on the descent facing up
    (66.0, 0.0, math.pi / 2),  # flat beyond the slope
]


def test_playground_reads_true_slope():
    poses = [_robot_camera_pose(PLAYGROUND, *pose) for pose in PLAYGROUND_POSES]
    diagram, context, cams = _scene(PLAYGROUND, poses=poses)
    for (x, y, yaw), cam in zip(PLAYGROUND_POSES, cams, strict=True):
        P_C, X_WC = _cloud_and_pose(context, cam)
        phi, ok = estimate_slope(P_C, X_WC, yaw)
        phi_true = slope_ahead(PLAYGROUND, x, y, yaw)
        assert ok
        assert phi == pytest.approx(phi_true, abs=0.01), (x, y, yaw)
        if phi_true == 0.0:
            assert phi == 0.0, (x, y, yaw)


def test_estimator_in_the_loop_renders_at_its_own_tick():
    """The estimator reads the sensor in its event: valid at t = 0, 3 updates in 0.25 s."""
    x, y, yaw = 12.0, 0.0, 0.0
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    add_terrain(plant, PLAYGROUND)
    plant.Finalize()
    params = CameraParams()
    cam = add_depth_camera(
        builder,
        scene_graph,
        scene_graph.world_frame_id(),
        _robot_camera_pose(PLAYGROUND, x, y, yaw),
    )
    estimator = builder.AddNamedSystem("slope", SlopeEstimator(period=params.period))
    builder.Connect(cam.point_cloud, estimator.GetInputPort("point_cloud"))
    builder.Connect(cam.camera_pose, estimator.GetInputPort("camera_pose"))
    builder.ExportInput(estimator.GetInputPort("robot_pose"), "robot_pose")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.GetInputPort("robot_pose").FixValue(context, [x, y, yaw])
    est_context = estimator.GetMyContextFromRoot(context)
    simulator.AdvanceTo(0.0)
    assert estimator.GetOutputPort("valid").Eval(est_context)[0] == 1.0
    assert estimator.GetOutputPort("slope").Eval(est_context)[0] == pytest.approx(A, abs=0.01)
    simulator.AdvanceTo(0.25)
    assert estimator.GetOutputPort("slope").Eval(est_context)[0] == pytest.approx(A, abs=0.01)


# (x, y, yaw) of the standing robot: in front of, on and beyond the 8.5 deg slope.
STANDING_POSES = [
    (-5.0, 0.0, 0.0),  # flat
    (1.0, 0.5, 0.0),  # in front of the slope, facing up
    (12.0, 0.0, 0.0),  # on the slope facing up
    (15.0, -1.0, math.pi),  # on the slope facing down
    (12.0, -1.0, math.pi / 2),  # on the slope facing across
    (40.0, 0.0, 0.0),  # on the descent facing down
    (61.0, 0.0, math.pi),  # in front of the descent's foot, facing up it (ground-level view)
]


def test_standing_robot_reads_true_slope():
    """The guide dog's own front camera, the robot posed standing parallel to the ground."""
    from guide_diagram.robot import model as robot
    from guide_diagram.sim.diagram import add_slope_estimator
    from guide_diagram.world.terrain import normal_at

    builder = DiagramBuilder()
    plant, scene_graph, model = robot.add_plant(builder, 1e-3, PLAYGROUND)
    robot.hide_robot_from_perception(plant, scene_graph, model)
    frame = plant.GetFrameByName(robot.CAMERA_FRAME, model)
    estimator, _ = add_slope_estimator(builder, plant, scene_graph, frame)
    builder.ExportInput(estimator.GetInputPort("robot_pose"), "robot_pose")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    est_context = estimator.GetMyContextFromRoot(context)
    base = plant.GetBodyByName(robot.BASE_BODY, model)
    for x, y, yaw in STANDING_POSES:
        # Base parallel to the ground, heading yaw, nominal height along the normal.
        n_W = normal_at(PLAYGROUND, x, y)
        h_W = np.array([math.cos(yaw), math.sin(yaw), 0.0])
        x_B = h_W - h_W.dot(n_W) * n_W
        x_B /= np.linalg.norm(x_B)
        R_WB = RotationMatrix(np.column_stack([x_B, np.cross(n_W, x_B), n_W]))
        p_WB = np.array([x, y, height_at(PLAYGROUND, x, y)]) + robot.NOMINAL_BASE_HEIGHT * n_W
        plant.SetFreeBodyPose(plant_context, base, RigidTransform(R_WB, p_WB))
        diagram.GetInputPort("robot_pose").FixValue(context, [x, y, yaw])
        update = estimator.EvalUniquePeriodicDiscreteUpdate(est_context)
        phi_hat, valid = update.get_vector(0)[0], update.get_vector(1)[0]
        phi_true = slope_ahead(PLAYGROUND, x, y, yaw)
        assert valid == 1.0
        assert abs(phi_hat - phi_true) < 0.01, (x, y, yaw, phi_hat, phi_true)
        if phi_true == 0.0:
            assert phi_hat == 0.0, (x, y, yaw)


def test_camera_params_load_from_yaml():
    from pydrake.common.yaml import yaml_load_typed

    params = yaml_load_typed(schema=CameraParams, data="width: 320\nheight: 240\n")
    assert (params.width, params.height, params.period) == (320, 240, 0.1)
    assert params.camera_info().focal_y() == pytest.approx(120.0 / math.tan(0.5 * params.fov_y))


@pytest.mark.slow
@pytest.mark.parametrize("start_x, expected_sign", [(0.0, 1.0), (29.0, -1.0)])
def test_walking_up_and_down_tracks_true_slope(start_x, expected_sign):
    """walk-uphill / walk-downhill at 0.5 m/s with the trot controller and the camera.

    Median |phi_hat - phi_true| under 0.015 rad on the slope, away from 1 s around
    transitions (issue 4); the base pose fed to the estimator is the plant's (ideal
    state estimate).
    """
    walking = pytest.importorskip("guide_diagram.robot.walking")
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

    from guide_diagram.evaluation.metrics import slope_error_summary
    from guide_diagram.robot import model as robot
    from guide_diagram.robot.camera import add_depth_camera_on_frame
    from guide_diagram.sim.run_monitor import RunMonitor

    builder = DiagramBuilder()
    w = walking.add_walking_robot(builder, PLAYGROUND, None, 1e-3, (start_x, 0.0, 0.0))
    robot.hide_robot_from_perception(w.plant, w.scene_graph, w.model)
    command = builder.AddSystem(ConstantVectorSource([0.5, 0.0, 0.0]))
    builder.Connect(command.get_output_port(), w.velocity_command)
    frame = w.plant.GetFrameByName(robot.CAMERA_FRAME, w.model)
    cam = add_depth_camera_on_frame(builder, w.plant, w.scene_graph, frame)
    estimator = builder.AddSystem(SlopeEstimator())
    builder.Connect(cam.point_cloud, estimator.GetInputPort("point_cloud"))
    builder.Connect(cam.camera_pose, estimator.GetInputPort("camera_pose"))
    pose = builder.AddSystem(_BasePose(w.plant))
    builder.Connect(w.state, pose.get_input_port())
    builder.Connect(pose.get_output_port(), estimator.GetInputPort("robot_pose"))
    slope_log = LogVectorOutput(estimator.GetOutputPort("slope"), builder, 0.1)
    pose_log = LogVectorOutput(pose.get_output_port(), builder, 0.1)
    monitor = builder.AddSystem(RunMonitor(None, 0.0, PLAYGROUND, w.state.size()))
    builder.Connect(w.state, monitor.GetInputPort("plant_state"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(16.0)
    assert simulator.get_context().get_time() == pytest.approx(16.0)  # no fall
    context = simulator.get_context()
    t = slope_log.FindLog(context).sample_times()[1:]  # t = 0: the initial state
    phi_hat = slope_log.FindLog(context).data()[0, 1:]
    p = pose_log.FindLog(context).data()[:, 1:]
    phi_true = slope_ahead(PLAYGROUND, p[0], p[1], p[2])
    summary = slope_error_summary(t, phi_hat, phi_true)
    assert summary["count"] >= 30
    assert summary["median"] < 0.015
    assert np.all(expected_sign * phi_hat >= 0.0)


class _BasePose(LeafSystem):
    """(x, y, yaw) of the base from the plant state (the ideal state estimate)."""

    def __init__(self, plant):
        super().__init__()
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self.DeclareVectorOutputPort("robot_pose", 3, self._calc)

    def _calc(self, context, output):
        q = self._state_port.Eval(context)
        w, qx, qy, qz = q[:4]
        yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        output.SetFromVector([q[4], q[5], yaw])


def test_noisy_camera_still_reads_the_slope():
    """With the D435 senses (2 % at 2 m, 1 mm, grazing and edge pixels dropped) the 8.5 deg
    ramp and flat still read."""
    params = CameraParams(noise_seed=5)
    poses = [(-5.0, 0.0, 0.0), (12.0, 0.0, 0.0), (15.0, -1.0, math.pi), (12.0, -1.0, math.pi / 2)]
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    add_terrain(plant, PLAYGROUND)
    plant.Finalize()
    cams = [
        add_depth_camera(
            builder,
            scene_graph,
            scene_graph.world_frame_id(),
            _robot_camera_pose(PLAYGROUND, *pose),
            params,
            name=f"cam{i}",
            senses=DepthSensesParams(),
        )
        for i, pose in enumerate(poses)
    ]
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    for (x, y, yaw), cam in zip(poses, cams, strict=True):
        P_C, X_WC = _cloud_and_pose(context, cam)
        phi, ok = estimate_slope(P_C, X_WC, yaw)
        assert ok and abs(phi - slope_ahead(PLAYGROUND, x, y, yaw)) < 0.01, (x, y, yaw, phi)
