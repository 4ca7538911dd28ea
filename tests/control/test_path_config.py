"""The path's scenario parameters (guide_diagram.control.path_config): validation naming the
field, the geometry rules checked with the config, and the Path it builds."""

from __future__ import annotations

import math
import re

import pytest

from guide_diagram.control import path as path_module
from guide_diagram.control.path_config import MAX_SPEED, Arc, Line, PathConfig
from guide_diagram.sim.scenario import Scenario


def raises_naming(field: str, call) -> None:
    with pytest.raises(ValueError, match=re.escape(field)):
        call()


def test_path_rules():
    for speed in (0.0, -0.5, math.nan):
        raises_naming("path.speed", lambda v=speed: PathConfig(speed=v))
    raises_naming("path.segments", lambda: PathConfig(segments=[]))
    raises_naming("path.segments[0]", lambda: PathConfig(segments=[Line([0.0], [1.0, 0.0])]))
    raises_naming(
        "path.segments[1]",
        lambda: PathConfig(segments=[Line([0, 0], [1, 0]), Arc(center=[1.0, 1.0, 0.0])]),
    )


@pytest.mark.parametrize(
    "segments, rule",
    [
        ([Line([0.0, 0.0], [5.0, 0.0]), Line([6.0, 0.0], [8.0, 0.0])], "gap"),
        ([Line([1.0, 1.0], [1.0, 1.0])], "length"),
        ([Arc([0.0, 0.0], -1.0, 0.0, 1.0)], "radius"),
    ],
)
def test_path_geometry_is_validated_with_the_config(segments, rule):
    with pytest.raises(ValueError, match=rf"^path: .*{rule}"):
        PathConfig(segments=segments)
    with pytest.raises(ValueError, match="path: "):
        Scenario(path=PathConfig(segments=segments))


def test_speed_above_the_brisk_walk_limit_is_refused():
    PathConfig(speed=MAX_SPEED).validate()
    raises_naming("path.speed", lambda: PathConfig(speed=MAX_SPEED + 0.01))
    raises_naming("path.segments[0].radius",
                  lambda: PathConfig(segments=[Arc([0.0, 0.0], math.inf, 0.0, 1.0)]))


def test_build_turns_the_yaml_forms_into_the_path_geometry():
    default = PathConfig().build()
    assert isinstance(default, path_module.Path)
    assert default.speed == 0.5
    assert default.length == pytest.approx(20.0)
    config = PathConfig(speed=0.8, segments=[
        Line([0.0, 0.0], [4.0, 0.0]),
        Arc([4.0, 2.0], 2.0, -math.pi / 2, 0.0),  # CCW quarter circle, ends at (6, 2)
    ])
    path = config.build()
    assert path.speed == 0.8
    assert [type(s) for s in path.segments] == [path_module.Line, path_module.Arc]
    assert path.length == pytest.approx(4.0 + math.pi)
    # The end of the quarter circle: (6, 2), heading +y.
    end = path.pose_at(path.length)
    assert end[0] == pytest.approx(6.0, abs=1e-12)
    assert end[1] == pytest.approx(2.0, abs=1e-12)
    assert end[2] == pytest.approx(math.pi / 2, abs=1e-12)
