"""The ground-truth slope of the logs (guide_diagram.world.ground_truth.true_slope_log)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guide_diagram.world import terrain
from guide_diagram.world.ground_truth import true_slope_log
from guide_diagram.world.terrain import DEFAULT_LOOK_AHEAD, TerrainParams

FLAT = TerrainParams(layout="flat")
PLAYGROUND = TerrainParams(layout="playground")
A = math.radians(PLAYGROUND.max_angle_deg)


def test_flat_terrain_gives_zeros_for_every_pose():
    rng = np.random.default_rng(5)
    p_B = np.column_stack([rng.uniform(-50, 50, 40), rng.uniform(-50, 50, 40),
                           rng.uniform(-math.pi, math.pi, 40)])
    phi = true_slope_log(FLAT, p_B)
    assert phi.shape == (40,) and phi.dtype == float
    np.testing.assert_array_equal(phi, 0.0)


def test_on_the_playground_ramps_it_is_the_slope_angle_seen_along_the_heading():
    lo, hi = terrain.slope_sections(PLAYGROUND)["ramp_up_constant"]
    up = 0.5 * (lo + hi)
    lo, hi = terrain.slope_sections(PLAYGROUND)["ramp_down_constant"]
    down = 0.5 * (lo + hi)
    p_B = np.array([
        [up, 0.0, 0.0],  # facing uphill
        [up, 0.5, math.pi],  # facing downhill on the same ramp
        [up, -0.5, math.pi / 2],  # facing across: level along the heading
        [down, 0.0, 0.0],  # walking down the far ramp
        [down, 0.0, math.pi],  # walking up it from the other side
        [0.0, 0.0, 0.0],  # flat ground before the slope
        [up, 10.0, 0.0],  # beside the embankment: flat ground
    ])
    phi = true_slope_log(PLAYGROUND, p_B)
    np.testing.assert_allclose(phi, [A, -A, 0.0, -A, A, 0.0, 0.0], atol=1e-12)


def test_it_looks_ahead_of_the_base_like_the_camera():
    """The slope DEFAULT_LOOK_AHEAD m ahead along the heading, not under the base: a base on
    flat ground just before the ramp already sees the ramp."""
    lo, _ = terrain.slope_sections(PLAYGROUND)["ramp_up_constant"]
    target = lo + 0.5  # on the constant part
    p_B = np.array([[target - DEFAULT_LOOK_AHEAD, 0.0, 0.0]])
    # The base itself is on the gentler transition at the foot of the ramp.
    assert terrain.slope_at(PLAYGROUND, p_B[0, 0], 0.0, 0.0) < A - 0.01
    assert true_slope_log(PLAYGROUND, p_B)[0] == pytest.approx(A, abs=1e-12)
    # Turned by 60 deg the look-ahead point moves and the slope along the heading is
    # atan(tan(A) cos 60 deg) on the constant part.
    yaw = math.radians(60.0)
    base = np.array([target - DEFAULT_LOOK_AHEAD * math.cos(yaw),
                     -DEFAULT_LOOK_AHEAD * math.sin(yaw), yaw])
    assert true_slope_log(PLAYGROUND, base)[0] == pytest.approx(
        math.atan(math.tan(A) * math.cos(yaw)), abs=1e-12)


def test_a_single_pose_gives_one_row():
    phi = true_slope_log(FLAT, [1.0, 2.0, 0.3])
    assert phi.shape == (1,)
    assert phi[0] == 0.0
