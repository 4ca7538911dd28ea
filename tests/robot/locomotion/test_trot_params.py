"""Tests of guide_diagram.robot.locomotion.trot_params."""


import pytest

from guide_diagram.robot.locomotion.trot_controller import (
    TrotParams,
)


def test_trot_params_validate():
    with pytest.raises(ValueError, match="pitch_follow"):
        TrotParams(pitch_follow=2.0).validate()
    with pytest.raises(ValueError, match="kv_xy"):
        TrotParams(kv_xy=-1.0).validate()
    with pytest.raises(ValueError, match="accel_max"):
        TrotParams(accel_max=-1.0).validate()
    with pytest.raises(ValueError, match="raibert_kv"):
        TrotParams(raibert_kv=-0.1).validate()
