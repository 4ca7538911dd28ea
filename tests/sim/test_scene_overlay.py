"""The scene overlay: its geometry helpers, and the Meshcat paths a short run creates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from guide_diagram.sim.diagram import build_guide_diagram
from guide_diagram.sim.scenario import load_scenario
from guide_diagram.sim.scene_overlay import (
    CK_BINS,
    FORCE_HEIGHT,
    PATCH_AHEAD,
    arrow_origin,
    ck_bin,
    force_in_world,
    grip_position,
    patch_pose,
    segment_transform,
)
from guide_diagram.sim.visualization import local_meshcat
from guide_diagram.world.terrain import TerrainParams


def test_segment_transform_points_z_at_the_end():
    X, length = segment_transform(np.zeros(3), np.array([0.0, 3.0, 4.0]))
    assert length == pytest.approx(5.0)
    np.testing.assert_allclose(X.rotation().matrix()[:, 2], [0.0, 0.6, 0.8], atol=1e-12)
    X, length = segment_transform(np.ones(3), np.ones(3))
    assert length == 0.0


def test_force_in_world_rotates_by_yaw():
    np.testing.assert_allclose(force_in_world(np.array([10.0, 0.0, 5.0]), math.pi / 2),
                               [0.0, 10.0, 0.0], atol=1e-12)


def test_force_arrows_start_above_the_base_side_by_side():
    params = TerrainParams(layout="flat")
    left = arrow_origin(params, np.array([1.0, 2.0, math.pi / 2]), 0.1)
    np.testing.assert_allclose(left[:2], [0.9, 2.0], atol=1e-12)  # left of a base facing +y
    assert left[2] > FORCE_HEIGHT


def test_ck_bins_are_ordered():
    assert ck_bin(0.5) == 0 and ck_bin(1.0) == 2 and ck_bin(2.0) == len(CK_BINS) - 1


def test_grip_and_patch_sit_on_the_terrain():
    params = TerrainParams()
    grip = grip_position(params, np.array([0.0, 0.0, 0.0]))
    assert grip[0] < 0.0 and 0.7 < grip[2] < 1.0  # behind the base, at hand height
    X = patch_pose(params, np.array([10.0, 0.0, 0.0]), 0.15)  # on the ramp
    assert X.translation()[0] == pytest.approx(10.0 + PATCH_AHEAD)
    x_axis = X.rotation().matrix()[:, 0]
    assert math.atan2(x_axis[2], x_axis[0]) == pytest.approx(0.15)  # rises uphill


def test_a_run_draws_the_named_paths():
    meshcat = local_meshcat()
    scenario = load_scenario("stop-force-ideal", overrides="human: {enabled: true}")
    built = build_guide_diagram(scenario, with_loggers=False, meshcat=meshcat)
    simulator = Simulator(built.diagram)
    simulator.AdvanceTo(0.2)
    for path in ("user/figure", "user/handle", "force/true", "force/estimate",
                 "reference/p_R", "reference/p_C", "slope", "chase", "path/ribbon"):
        assert meshcat.HasPath(f"/drake/{path}"), path
    assert built.diagram.HasSubsystemNamed("scene_overlay")
    # No meshcat: no overlay.
    assert not build_guide_diagram(scenario, with_loggers=False).diagram.HasSubsystemNamed(
        "scene_overlay")


def test_with_the_depth_camera_the_patch_shows_when_the_estimate_is_invalid():
    meshcat = local_meshcat()
    built = build_guide_diagram(load_scenario("slope-tank-ideal"), with_loggers=False,
                                meshcat=meshcat)
    overlay = built.diagram.GetSubsystemByName("scene_overlay")
    assert overlay.HasInputPort("slope_valid") and overlay.HasInputPort("human_state")
    Simulator(built.diagram).AdvanceTo(0.3)
    assert meshcat.HasPath("/drake/slope/invalid")


def test_the_chase_button_turns_the_live_follow_off():
    from guide_diagram.sim.scene_overlay import FOLLOW_BUTTON

    meshcat = local_meshcat()
    built = build_guide_diagram(load_scenario("stop-force-ideal"), with_loggers=False,
                                meshcat=meshcat)
    assert meshcat.GetButtonClicks(FOLLOW_BUTTON) == 0
    simulator = Simulator(built.diagram)
    simulator.AdvanceTo(0.1)
    # A second build on the same Meshcat replaces the button instead of failing.
    build_guide_diagram(load_scenario("stop-force-ideal"), with_loggers=False, meshcat=meshcat)
    assert meshcat.GetButtonClicks(FOLLOW_BUTTON) == 0
