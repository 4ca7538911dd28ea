"""Terrain geometry and ground truth: closed forms on each piece, continuity, validation."""

import math

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from guide_diagram.world.terrain import (
    TerrainParams,
    add_terrain,
    height_at,
    height_at_point,
    normal_at,
    profile,
    slope_ahead,
    slope_at,
    slope_at_point,
)

A = math.radians(8.5)
P = TerrainParams()  # start 3, ramps 25 m, transitions 2 m in 3 pieces, plateau 5 m
X_RAMP = P.slope_start_x + P.transition_length  # start of the constant-angle part
# Rise over one transition, by hand: three pieces of 2/3 m at a/4, a/2, 3a/4.
Z_TRANSITION = (2.0 / 3.0) * (math.tan(A / 4) + math.tan(A / 2) + math.tan(3 * A / 4))
Z_TOP = 2 * Z_TRANSITION + 21.0 * math.tan(A)
X_PLATEAU = P.slope_start_x + 25.0
X_DOWN = X_PLATEAU + 5.0  # start of the descent
X_END = X_DOWN + 25.0


def test_profile_shape():
    prof = profile(P)
    assert prof.x[0] == pytest.approx(3.0)
    assert prof.x[-1] == pytest.approx(X_END)
    assert np.max(np.abs(prof.angle)) == pytest.approx(A)
    # The angle changes by a quarter of 8.5 deg (2.125 deg) at every edge, ground included.
    steps = np.diff(np.concatenate(([0.0], prof.angle, [0.0])))
    assert np.max(np.abs(steps)) == pytest.approx(A / 4)
    assert prof.height == pytest.approx(Z_TOP)
    assert prof.z[-1] == 0.0


@pytest.mark.parametrize(
    "x, z",
    [
        (-10.0, 0.0),
        (3.0, 0.0),
        (3.0 + 1.0 / 3.0, (1.0 / 3.0) * math.tan(A / 4)),
        (X_RAMP + 5.0, Z_TRANSITION + 5.0 * math.tan(A)),
        (X_PLATEAU + 2.0, Z_TOP),
        (X_DOWN + 2.0 + 3.0, Z_TOP - Z_TRANSITION - 3.0 * math.tan(A)),
        (X_END - 1.0 / 3.0, (1.0 / 3.0) * math.tan(A / 4)),
        (X_END + 1.0, 0.0),
    ],
)
def test_height_closed_form(x, z):
    assert height_at(P, x, 0.0) == pytest.approx(z, abs=1e-12)
    assert height_at(P, x, 2.4) == pytest.approx(z, abs=1e-12)  # anywhere across the width
    assert height_at(P, x, 2.6) == 0.0  # beside the embankment


def test_height_continuous_and_symmetric():
    x = np.linspace(-5.0, X_END + 5.0, 200001)
    z = height_at(P, x, np.zeros_like(x))
    dx = x[1] - x[0]
    assert np.max(np.abs(np.diff(z))) <= math.tan(A) * dx * (1 + 1e-9)
    x_mid = 0.5 * (X_PLATEAU + X_DOWN)
    np.testing.assert_allclose(height_at(P, 2 * x_mid - x, 0.0 * x), z, atol=1e-9)


@pytest.mark.parametrize(
    "x, angle",
    [
        (1.0, 0.0),
        (3.1, A / 4),
        (4.9, 3 * A / 4),
        (12.0, A),
        (30.0, 0.0),
        (45.0, -A),
        (57.9, -A / 4),
    ],
)
def test_normal_and_slope_per_piece(x, angle):
    n = normal_at(P, x, 0.5)
    np.testing.assert_allclose(n, [-math.sin(angle), 0.0, math.cos(angle)], atol=1e-12)
    # phi = atan(cos(heading) tan(angle)) for a slope rising along +x_W.
    for heading in (0.0, 0.7, math.pi / 2, math.pi, -2.0):
        expected = math.atan(math.cos(heading) * math.tan(angle))
        assert slope_at(P, x, 0.5, heading) == pytest.approx(expected, abs=1e-12)


def test_slope_convention_uphill_positive():
    assert slope_at(P, 12.0, 0.0, 0.0) == pytest.approx(A)  # facing up
    assert slope_at(P, 12.0, 0.0, math.pi) == pytest.approx(-A)  # facing down
    assert slope_at(P, 12.0, 0.0, math.pi / 2) == pytest.approx(0.0, abs=1e-15)  # across
    assert slope_at(P, 45.0, 0.0, math.pi) == pytest.approx(A)  # descent walked backwards


def test_vectorised_and_slope_ahead():
    x = np.array([[1.0, 12.0], [30.0, 45.0]])
    y = np.zeros_like(x)
    heading = np.full_like(x, 0.3)
    assert height_at(P, x, y).shape == (2, 2)
    assert normal_at(P, x, y).shape == (2, 2, 3)
    np.testing.assert_allclose(np.linalg.norm(normal_at(P, x, y), axis=-1), 1.0)
    ahead = slope_ahead(P, x, y, heading, distance=1.5)
    expected = slope_at(P, x + 1.5 * math.cos(0.3), y + 1.5 * math.sin(0.3), heading)
    np.testing.assert_allclose(ahead, expected)
    # Standing on flat ground 1 m before the ramp, the camera already sees it.
    assert slope_ahead(P, 2.0, 0.0, 0.0, distance=1.35) == pytest.approx(A / 4)
    assert slope_ahead(P, 2.0, 0.0, 0.0, distance=0.5) == 0.0


def test_offset_slope_position():
    params = TerrainParams(slope_start_x=-4.0, slope_center_y=10.0, slope_width=3.0)
    assert height_at(params, -4.0 + 12.0, 10.0) > 1.0
    assert height_at(params, -4.0 + 12.0, 0.0) == 0.0
    assert slope_at(params, 8.0, 11.4, 0.0) == pytest.approx(A)


def test_flat_layout_reads_zero_everywhere():
    flat = TerrainParams(layout="flat")
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-50, 100, 1000), rng.uniform(-10, 10, 1000)
    heading = rng.uniform(-math.pi, math.pi, 1000)
    assert np.all(height_at(flat, x, y) == 0.0)
    np.testing.assert_array_equal(normal_at(flat, x, y), np.tile([0.0, 0.0, 1.0], (1000, 1)))
    assert np.all(slope_at(flat, x, y, heading) == 0.0)
    assert np.all(slope_ahead(flat, x, y, heading) == 0.0)


@pytest.mark.parametrize(
    "field, value, rule",
    [
        ("layout", "hills", r"terrain\.layout must be one of"),
        ("slope_length", 0.0, r"terrain\.slope_length must be a finite number > 0"),
        ("slope_width", -1.0, r"terrain\.slope_width must be a finite number > 0"),
        ("friction", 0.0, r"terrain\.friction must be a finite number > 0"),
        ("max_angle_deg", 0.0, r"terrain\.max_angle_deg must be in \(0, 30\]"),
        ("max_angle_deg", 45.0, r"terrain\.max_angle_deg must be in \(0, 30\]"),
        ("transition_length", -0.1, r"terrain\.transition_length must be a finite number >= 0"),
        ("transition_length", 12.5, r"terrain\.transition_length must be < terrain\.slope_len"),
        ("plateau_length", -1.0, r"terrain\.plateau_length must be a finite number >= 0"),
        ("transition_steps", 0, r"terrain\.transition_steps must be >= 1"),
        ("transition_steps", 2.5, r"terrain\.transition_steps must be an integer"),
        ("slope_start_x", float("nan"), r"terrain\.slope_start_x must be a finite number"),
    ],
)
def test_validation_errors(field, value, rule):
    with pytest.raises(ValueError, match=rule):
        TerrainParams(**{field: value})
    params = TerrainParams()  # mutated after construction: validate() catches it
    setattr(params, field, value)
    with pytest.raises(ValueError, match=rule):
        params.validate()
    with pytest.raises(ValueError, match=rule):
        height_at(params, 0.0, 0.0)


def _terrain_query(params):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.001)
    ids = add_terrain(plant, params)
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    sg_context = scene_graph.GetMyContextFromRoot(context)
    return ids, scene_graph, scene_graph.get_query_output_port().Eval(sg_context)


def test_add_terrain_surface_has_no_gaps_or_steps():
    """The union of registered shapes is the profile: 3 cm above it is free, 1 cm below is solid.

    Dense samples across every edge (concave and convex), so a gap or a lip a 3 cm foot
    sphere could catch on would show up as a wrong distance.
    """
    ids, scene_graph, query = _terrain_query(P)
    assert len(ids) == 1 + profile(P).angle.size
    inspector = scene_graph.model_inspector()
    for geometry_id in ids:
        props = inspector.GetProximityProperties(geometry_id)
        assert props.GetProperty("material", "coulomb_friction").static_friction() == 0.8
        assert inspector.GetPerceptionProperties(geometry_id) is None  # visual is separate
    n_perception = inspector.NumGeometriesWithRole(Role.kPerception)
    assert n_perception == len(ids)
    xs = np.concatenate([np.linspace(e - 0.2, e + 0.2, 41) for e in profile(P).x])
    xs = np.concatenate([xs, np.linspace(0.0, X_END + 2.0, 300)])
    for x in xs:
        for y in (0.0, 2.0):
            z = height_at(P, x, y)
            above = min(d.distance for d in query.ComputeSignedDistanceToPoint([x, y, z + 0.03]))
            assert 0.03 * math.cos(A) - 1e-9 <= above <= 0.03 + 1e-9, (x, y, above)
            below = min(d.distance for d in query.ComputeSignedDistanceToPoint([x, y, z - 0.01]))
            assert below < 0.0, (x, y, below)


def test_add_terrain_flat_is_one_half_space():
    ids, scene_graph, query = _terrain_query(TerrainParams(layout="flat"))
    assert len(ids) == 1
    d = query.ComputeSignedDistanceToPoint([12.0, 0.0, 0.25])
    assert min(r.distance for r in d) == pytest.approx(0.25)


def test_loads_from_yaml():
    from pydrake.common.yaml import yaml_load_typed

    params = yaml_load_typed(
        schema=TerrainParams, data="layout: flat\nmax_angle_deg: 5.0\ntransition_steps: 4\n"
    )
    assert params == TerrainParams(layout="flat", max_angle_deg=5.0, transition_steps=4)
    params.validate()


def test_slope_sections():
    from guide_diagram.world.terrain import slope_sections

    sections = slope_sections(P)
    assert sections["ramp_up"] == pytest.approx((3.0, 28.0))
    assert sections["plateau"] == pytest.approx((28.0, 33.0))
    assert sections["ramp_down"] == pytest.approx((33.0, 58.0))
    for name, angle in [("ramp_up_constant", A), ("ramp_down_constant", -A)]:
        lo, hi = sections[name]
        x = np.linspace(lo + 1e-9, hi - 1e-9, 50)
        np.testing.assert_allclose(slope_at(P, x, 0.0 * x, 0.0), angle)
        assert slope_at(P, lo - 0.01, 0.0, 0.0) != pytest.approx(angle)
    assert slope_sections(TerrainParams(layout="flat")) == {}


def test_scalar_queries_match_the_vectorised_ones():
    """height_at_point / slope_at_point (the user's 200 Hz path) agree with height_at and
    slope_at everywhere: on the ramps, the plateau, the edges between pieces, off the strip."""
    params = TerrainParams(layout="playground")
    prof = profile(params)
    rng = np.random.default_rng(3)
    xs = np.concatenate([rng.uniform(-5.0, 70.0, 400), prof.x, prof.x + 1e-9])
    ys = np.concatenate([rng.uniform(-4.0, 4.0, 400), np.zeros(2 * prof.x.size)])
    headings = rng.uniform(-np.pi, np.pi, xs.size)
    for x, y, h in zip(xs, ys, headings, strict=True):
        assert height_at_point(params, x, y) == pytest.approx(
            height_at(params, x, y), abs=1e-12)
        assert slope_at_point(params, x, y, h) == pytest.approx(
            slope_at(params, x, y, h), abs=1e-12)
    flat = TerrainParams(layout="flat")
    assert height_at_point(flat, 3.0, 0.0) == 0.0
    assert slope_at_point(flat, 3.0, 0.0, 0.2) == 0.0
