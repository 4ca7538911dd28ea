"""Numbers read from a described robot's plant; the guide dog's are the model's own."""

from __future__ import annotations

import pytest

from guide_diagram.robot import loader, model
from guide_diagram.robot.description import get_description
from guide_diagram.robot.grip import grip_offset_B
from guide_diagram.robot.locomotion.trot_params import TrotParams
from guide_diagram.robot.robot_plant import (
    grip_offset,
    mass_and_inertia_zz,
    robot_trot_params,
    swing_foot_mass,
)

robots = pytest.mark.skipif(not loader.extra_available(), reason=loader.EXTRA_HINT)


def test_guide_dog_values_are_the_models():
    assert mass_and_inertia_zz("guide_dog") == model.mass_and_inertia_zz()
    assert grip_offset("guide_dog") == grip_offset_B()
    params = TrotParams()
    assert robot_trot_params(params, get_description("guide_dog")) is params


@robots
@pytest.mark.robots
@pytest.mark.parametrize("name, mass", [("anymal_c", 52.6), ("b1", 56.2), ("go2", 16.4)])
def test_mass_and_inertia_from_the_plant(name, mass):
    m, izz = mass_and_inertia_zz(name)
    assert m == pytest.approx(mass, abs=0.1)  # the published mass plus the handle
    assert 0.1 < izz < 10.0


@robots
@pytest.mark.robots
def test_robot_trot_params_fill_defaults_and_keep_the_scenarios():
    d = get_description("anymal_c")
    p = robot_trot_params(None, d)
    assert p.base_height == d.nominal_base_height
    assert p.stance_width == pytest.approx(loader.stance_width(d))
    kept = robot_trot_params(TrotParams(base_height=0.5), d)
    assert kept.base_height == 0.5
    go2 = robot_trot_params(None, get_description("go2"))
    assert go2.gait.period == 0.4 and go2.max_step == 0.12


@robots
@pytest.mark.robots
def test_b1_trots_on_the_guide_dogs_diagonal():
    """B1's standing feet (under the thighs) make a trot diagonal of 30 deg, a quarter of
    the lateral authority; its footholds take the guide dog's diagonal (0.8 hip_x)."""
    d = get_description("b1")
    p = robot_trot_params(None, d)
    hip_x = abs(loader.hip_positions_B(d)[0, 0])
    own = model.P_B_HFE[0, 0]
    assert loader.stance_width(d) / hip_x < 0.6
    assert p.stance_width / hip_x == pytest.approx(
        (abs(model.P_B_HFE[0, 1]) + model.KNEE_OUTBOARD) / own, abs=0.01)
    assert robot_trot_params(TrotParams(stance_width=0.25), d).stance_width == 0.25


def test_guide_dog_swing_foot_mass():
    assert swing_foot_mass("guide_dog") == pytest.approx(0.496, abs=0.005)


@robots
@pytest.mark.robots
def test_anymal_swing_gains_are_the_guide_dogs_scaled_by_the_swing_foot_mass():
    """ANYmal C's heavier legs (knee drive at the knee): the guide dog's swing PD times the
    mass ratio, so the swing keeps the guide dog's natural frequency and damping ratio."""
    ratio = swing_foot_mass("anymal_c") / swing_foot_mass("guide_dog")
    assert ratio == pytest.approx(3.2, abs=0.02)
    default = TrotParams()
    p = robot_trot_params(None, get_description("anymal_c"))
    assert p.swing_kp == pytest.approx(default.swing_kp * ratio, rel=0.01)
    assert p.swing_kd == pytest.approx(default.swing_kd * ratio, rel=0.01)
