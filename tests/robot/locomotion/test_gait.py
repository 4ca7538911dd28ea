"""Tests of guide_diagram.robot.locomotion.gait."""


import numpy as np
import pytest

from guide_diagram.robot.locomotion.gait import (
    GaitParams,
    TrotGaitScheduler,
    gait_phase,
    leg_phases,
    sample_time,
)


def test_trot_pairs_alternate():
    params = GaitParams(period=0.5, duty=0.5, dt=0.0)
    stance, progress = leg_phases(0.0, params)
    np.testing.assert_array_equal(stance, [True, False, False, True])  # LF, RH
    np.testing.assert_allclose(progress, [0.0, 0.0, 0.0, 0.0])
    stance, progress = leg_phases(0.3, params)
    np.testing.assert_array_equal(stance, [True, False, False, True])
    np.testing.assert_allclose(progress, [0.6, 0.6, 0.6, 0.6])
    stance, progress = leg_phases(0.75, params)
    np.testing.assert_array_equal(stance, [False, True, True, False])
    np.testing.assert_allclose(progress, [0.5, 0.5, 0.5, 0.5])


def test_duty_factor_is_the_stance_fraction():
    params = GaitParams(period=0.6, duty=0.6, dt=0.0)
    phases = np.linspace(0.0, 1.0, 6000, endpoint=False)
    flags = np.array([leg_phases(p, params)[0] for p in phases])
    np.testing.assert_allclose(flags.mean(axis=0), 0.6, atol=1e-3)
    # diagonal legs move together, the two pairs half a cycle apart
    np.testing.assert_array_equal(flags[:, 0], flags[:, 3])
    np.testing.assert_array_equal(flags[:, 1], flags[:, 2])
    assert not np.any(~flags[:, 0] & ~flags[:, 1])  # with duty > 0.5 never all in the air


def test_phase_is_sampled_at_the_controller_tick():
    params = GaitParams(period=0.5, dt=0.002)
    assert sample_time(0.0039, 0.002) == pytest.approx(0.002)
    assert sample_time(0.004, 0.002) == pytest.approx(0.004)
    assert gait_phase(0.1239, params) == pytest.approx(0.122 / 0.5)
    assert gait_phase(0.5 + 0.0011, params) == pytest.approx(0.0, abs=1e-9)
    assert gait_phase(0.5 + 0.0021, params) == pytest.approx(0.004, abs=1e-9)


def test_gait_params_validate():
    with pytest.raises(ValueError, match="duty"):
        GaitParams(duty=1.0).validate()
    with pytest.raises(ValueError, match="period"):
        GaitParams(period=0.0).validate()


def test_scheduler_ports():
    gait = TrotGaitScheduler(GaitParams(period=0.5, duty=0.5, dt=0.002))
    assert gait.num_input_ports() == 0
    context = gait.CreateDefaultContext()
    context.SetTime(0.3)
    np.testing.assert_array_equal(gait.GetOutputPort("stance").Eval(context), [0, 1, 1, 0])
    assert gait.GetOutputPort("phase").Eval(context)[0] == pytest.approx(0.6)
