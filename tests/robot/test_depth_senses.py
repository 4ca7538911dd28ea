"""The D435-class depth senses: noise statistics, quantisation, grazing and edge pixels."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from guide_diagram.robot.camera import CameraParams, add_depth_camera, look_rotation
from guide_diagram.robot.depth_senses import (
    DepthSensesParams,
    sense_depth,
    valid_mask,
)
from guide_diagram.world.terrain import TerrainParams, add_terrain

INFO = CameraParams().camera_info()


def _plane_depth(distance: float, tilt: float = 0.0) -> np.ndarray:
    """Exact depth of a plane ``distance`` ahead, its normal tilted ``tilt`` about x_C."""
    h, w = INFO.height(), INFO.width()
    u = (np.arange(w) - INFO.center_x()) / INFO.focal_x()
    v = (np.arange(h) - INFO.center_y()) / INFO.focal_y()
    _, V = np.meshgrid(u, v)
    # plane n . p = distance, n = (0, sin tilt, cos tilt); p = z (u, v, 1)
    return distance / (math.sin(tilt) * V + math.cos(tilt))


def test_defaults_are_the_datasheet_values_and_validate():
    p = DepthSensesParams()
    assert p.enabled and p.rms_at_2m == 0.02 and p.quantization == 0.001
    assert p.max_incidence == pytest.approx(math.radians(75.0))
    assert p.sigma(2.0) == pytest.approx(0.04) and p.sigma(1.0) == pytest.approx(0.01)
    with pytest.raises(ValueError, match=r"senses\.depth\.rms_at_2m"):
        DepthSensesParams(rms_at_2m=-0.1)
    with pytest.raises(ValueError, match=r"x\.max_incidence"):
        _invalid_incidence()


def _invalid_incidence():
    p = DepthSensesParams()
    p.max_incidence = 2.0
    p.validate("x")


def test_noise_std_grows_with_the_square_of_depth_and_is_quantised():
    params = DepthSensesParams(max_incidence=math.pi / 2, edge_jump=0.0)
    z = np.full((120, 160), 2.0, np.float32)
    out = sense_depth(z, INFO, params, np.random.default_rng(1))
    assert np.std(out) == pytest.approx(0.04, rel=0.05)
    assert np.mean(out) == pytest.approx(2.0, abs=2e-3)
    np.testing.assert_allclose(out * 1000.0, np.round(out * 1000.0), atol=2e-3)
    exact = sense_depth(z, INFO, DepthSensesParams(rms_at_2m=0.0, quantization=0.0),
                        np.random.default_rng(1))
    np.testing.assert_array_equal(exact, z)


def test_grazing_pixels_are_missing():
    """Pixels seen at more than 75 deg incidence go; a frontal plane keeps them all."""
    assert valid_mask(_plane_depth(1.0), INFO, DepthSensesParams()).all()
    tilt = math.radians(70.0)
    z = _plane_depth(1.0, tilt)
    z = np.where(z > 0, z, np.inf)  # rows that do not see the plane
    ok = valid_mask(z, INFO, DepthSensesParams(edge_jump=0.0))
    v = (np.arange(INFO.height()) - INFO.center_y()) / INFO.focal_y()
    u = (np.arange(INFO.width()) - INFO.center_x()) / INFO.focal_x()
    U, V = np.meshgrid(u, v)
    cos_inc = (math.sin(tilt) * V + math.cos(tilt)) / np.sqrt(U**2 + V**2 + 1)
    incidence = np.degrees(np.arccos(np.clip(cos_inc, -1, 1)))
    inner = np.zeros_like(ok)
    inner[2:-2, 2:-2] = True
    assert not ok[inner & (incidence > 75.5)].any()
    assert ok[inner & (incidence < 74.5) & np.isfinite(z)].all()
    assert (incidence > 75.5).any() and (incidence < 74.5).any()


def test_depth_edges_and_neighbours_of_missing_depth_are_missing():
    z = np.full((120, 160), 2.0)
    z[:, 80:] = 3.0  # a step: columns 79 and 80 sit on the edge
    z[0:10, 0:10] = np.inf  # no depth (beyond far)
    ok = valid_mask(z, INFO, DepthSensesParams(max_incidence=math.pi / 2))
    assert not ok[:, 79].any() and not ok[:, 80].any()
    assert ok[20:, 78].all() and ok[20:, 81].all()
    assert not ok[0:10, 0:11].any() and not ok[10, 0:10].any()
    assert ok[11:, 0:10].all()


def test_camera_with_senses_is_reproducible_per_frame():
    """The noise is a function of (noise_seed, frame time): new per frame, repeatable."""
    X_WC = RigidTransform(look_rotation(0.0, math.pi / 2), [0.0, 0.0, 2.0])
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    add_terrain(plant, TerrainParams(layout="flat"))
    plant.Finalize()
    cam = add_depth_camera(builder, scene_graph, scene_graph.world_frame_id(), X_WC,
                           CameraParams(noise_seed=3), senses=DepthSensesParams())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    to_cloud_context = cam.to_point_cloud.GetMyContextFromRoot(context)

    def depths():
        return cam.point_cloud.Eval(to_cloud_context).xyzs()[2].astype(float)

    z0 = depths()
    finite = np.isfinite(z0)
    assert finite.mean() > 0.95  # looking straight down: nearly all pixels valid
    assert np.std(z0[finite]) == pytest.approx(0.04, rel=0.1)  # 2 % at 2 m
    context.SetTime(0.1)
    assert not np.array_equal(depths(), z0, equal_nan=True)
    context.SetTime(0.0)
    np.testing.assert_array_equal(depths(), z0)
