"""The senses block of the scenario: realistic by default, ideal on request, YAML."""

import pytest

from guide_diagram.robot.senses import SensesParams
from guide_diagram.sim.scenario import load_scenario


def test_on_by_default_and_ideal():
    senses = SensesParams()
    assert senses.depth.enabled and senses.proprioception.enabled
    ideal = SensesParams.ideal()
    assert not ideal.depth.enabled and not ideal.proprioception.enabled


def test_scenarios_load_senses_from_yaml_and_validate_with_the_field_name():
    sc = load_scenario("slope-tank-ideal")
    assert sc.senses.depth.enabled and sc.senses.depth.rms_at_2m == 0.02
    sc = load_scenario("stop-force", "senses: {proprioception: {torque_bias: 1.0}, "
                       "depth: {enabled: false}}")
    assert sc.senses.proprioception.torque_bias == 1.0 and not sc.senses.depth.enabled
    with pytest.raises(ValueError, match=r"senses\.depth\.quantization"):
        load_scenario("stop-force", "senses: {depth: {quantization: -1.0}}")
