"""The robot description layer: built-in descriptions, the guide dog's agreement with its
model's constants, and one-line errors naming the file, the field and the rule."""

from __future__ import annotations

import pytest

from guide_diagram.robot import model
from guide_diagram.robot.description import (
    LEG_ORDER,
    builtin_robots,
    get_description,
    load_description,
)


def test_builtin_robots():
    assert {"guide_dog", "anymal_c", "b1", "go2"} <= set(builtin_robots())
    for name in builtin_robots():
        d = load_description(name)
        assert d.name == name
        assert tuple(leg.name for leg in d.legs) == LEG_ORDER
        assert len(d.joint_names) == 12


def test_guide_dog_description_mirrors_the_model_constants():
    d = get_description("guide_dog")
    assert d.uses_own_model
    assert d.joint_names == model.JOINT_NAMES
    assert d.foot_frames == model.FOOT_FRAMES
    assert d.foot_radius == model.FOOT_RADIUS
    assert d.nominal_base_height == model.NOMINAL_BASE_HEIGHT
    assert d.base_body == model.BASE_BODY
    assert (d.handle.body, d.handle.grip_frame) == (model.HANDLE_BODY, model.HANDLE_GRIP_FRAME)
    assert d.camera.frame == model.CAMERA_FRAME


def _variant(tmp_path, old: str, new: str):
    from guide_diagram.robot.description import DESCRIPTION_DIR

    text = (DESCRIPTION_DIR / "guide_dog.yaml").read_text()
    assert old in text
    path = tmp_path / "robot.yaml"
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize("old, new, field", [
    ("foot_radius: 0.03", "foot_radius: -0.03", "robot.foot_radius"),
    ("foot_radius: 0.03", "foot_radius: abc", "foot_radius"),
    ("name: LF,", "name: XX,", "robot.legs"),
    ("joints: [LF_HAA, LF_HFE, LF_KFE]", "joints: [LF_HAA, LF_HFE]", "robot.legs[0].joints"),
    ("fall_height: 0.25", "fall_height: 0.9", "robot.fall_height"),
    ("gait_period: 0.5", "gait_period: 0.5\nwheels: 4", "wheels"),
    ("gait_period: 0.5", "gait_period: 0.5\ntick: 0.5", "robot.tick"),
    ("gait_period: 0.5", "gait_period: 0.5\ncontact_height_max: -0.01",
     "robot.contact_height_max"),
])
def test_a_bad_field_is_one_line_naming_the_file_and_the_field(tmp_path, old, new, field):
    path = _variant(tmp_path, old, new)
    with pytest.raises(ValueError) as info:
        load_description(path)
    message = str(info.value)
    assert "\n" not in message
    assert str(path) in message
    assert field in message


def test_unknown_robot_names_the_choices():
    with pytest.raises(ValueError, match="robot must be one of"):
        load_description("spot")


def test_missing_file_is_one_line(tmp_path):
    with pytest.raises(ValueError, match="cannot be read"):
        load_description(tmp_path / "absent.yaml")


def test_only_anymal_gates_the_observers_swing_legs_by_height():
    assert get_description("guide_dog").contact_height_max == 0.0
    assert get_description("b1").contact_height_max == 0.0
    assert get_description("anymal_c").contact_height_max == 0.01
