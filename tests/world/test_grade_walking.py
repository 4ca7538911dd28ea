"""Tobler's speeds, Minetti's cost and the downhill lean (the measured values they give)."""

import math

import pytest

from guide_diagram.world.grade_walking import (
    G,
    lean_force,
    minetti_cost,
    tobler_speed,
    tobler_speed_factor,
)


@pytest.mark.parametrize("degrees, km_h", [(0, 5.0), (5, 3.7), (10, 2.7), (-5, 5.3),
                                           (-10, 3.9)])
def test_tobler_speeds_as_published(degrees, km_h):
    assert tobler_speed(math.radians(degrees)) * 3.6 == pytest.approx(km_h, abs=0.05)


def test_tobler_factor_is_one_on_the_flat_and_peaks_slightly_downhill():
    assert tobler_speed_factor(0.0) == pytest.approx(1.0)
    peak = math.atan(-0.05)
    assert tobler_speed_factor(peak) == pytest.approx(math.exp(3.5 * 0.05))
    assert tobler_speed_factor(math.radians(8.5)) == pytest.approx(0.593, abs=1e-3)
    assert tobler_speed_factor(math.radians(-8.5)) == pytest.approx(0.841, abs=1e-3)


def test_minetti_cost_flat_uphill_downhill():
    assert minetti_cost(0.0) == pytest.approx(2.5)
    assert minetti_cost(math.atan(0.1)) == pytest.approx(
        280.5e-5 - 58.7e-4 - 76.8e-3 + 51.9e-2 + 1.96 + 2.5)
    assert minetti_cost(math.radians(8.5)) > 2 * minetti_cost(0.0)
    assert minetti_cost(math.radians(-8.5)) < minetti_cost(0.0)
    assert minetti_cost(math.radians(80)) == minetti_cost(math.atan(0.45))  # clipped


def test_lean_only_downhill_proportional_and_bounded():
    assert lean_force(75.0, 0.1, 0.2, 40.0) == 0.0
    assert lean_force(75.0, 0.0, 0.2, 40.0) == 0.0
    theta = math.radians(-5.0)
    assert lean_force(75.0, theta, 0.2, 40.0) == pytest.approx(0.2 * 75 * G * math.sin(-theta))
    assert lean_force(100.0, math.radians(-8.5), 0.35, 40.0) == 40.0
    assert lean_force(75.0, theta, 0.0, 40.0) == 0.0
