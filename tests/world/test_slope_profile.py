"""The slope profile phi(s) (guide_diagram.world.slope_profile)."""

from __future__ import annotations

import pytest

from guide_diagram.world.slope_profile import SlopePoint, SlopeProfile


def test_slope_profile_interpolates_and_holds():
    knots = [SlopePoint(1.0, 0.0), SlopePoint(3.0, 0.2), SlopePoint(4.0, -0.1)]
    system = SlopeProfile(knots)
    assert system.GetInputPort("arc_length").size() == 1
    assert system.GetOutputPort("slope").size() == 1
    context = system.CreateDefaultContext()
    cases = {0.0: 0.0, 1.0: 0.0, 2.0: 0.1, 2.5: 0.15, 3.0: 0.2, 3.5: 0.05, 4.0: -0.1, 9.0: -0.1}
    for s, phi in cases.items():
        system.GetInputPort("arc_length").FixValue(context, [s])
        assert system.GetOutputPort("slope").Eval(context)[0] == pytest.approx(phi, abs=1e-15)
    with pytest.raises(ValueError, match="strictly increasing"):
        SlopeProfile([SlopePoint(1.0, 0.0), SlopePoint(1.0, 0.1)])
    with pytest.raises(ValueError, match="empty"):
        SlopeProfile([])


def test_slope_point_validation_names_the_field():
    SlopePoint(0.0, 1.5).validate()
    with pytest.raises(ValueError, match=r"slope_profile\[0\]\.s"):
        SlopePoint(-1.0, 0.0)
    with pytest.raises(ValueError, match=r"slope_profile\[0\]\.phi"):
        SlopePoint(0.0, float("nan"))
    with pytest.raises(ValueError, match=r"slope_profile\[0\]\.phi must be within"):
        SlopePoint(0.0, 1.6)
    point = SlopePoint(2.0, 0.1)
    with pytest.raises(ValueError, match=r"slope_profile\[3\]\.s"):
        point.s = -0.5
        point.validate("slope_profile[3]")
    # A single knot holds its slope everywhere.
    system = SlopeProfile([SlopePoint(5.0, 0.3)])
    assert system.slope_at(0.0) == 0.3 and system.slope_at(100.0) == 0.3
