"""Tests of the discrete low-pass y_k = alpha y_k-1 + (1 - alpha) x_k (paper Sec. V)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial
from scipy.optimize import brentq
from scipy.signal import freqz

from guide_diagram.estimation.low_pass import DiscreteLowPass, low_pass_bandwidth_hz, low_pass_step

ALPHA = 0.99
DT = 0.01


def freqz_bandwidth_hz(alpha: float, period: float) -> float:
    """-3 dB frequency of H(z) = (1 - a) / (1 - a z^-1) found on scipy.signal.freqz."""
    fs = 1.0 / period

    def gain_minus_half_power(f: float) -> float:
        _, h = freqz([1.0 - alpha], [1.0, -alpha], worN=[f], fs=fs)
        return abs(h[0]) ** 2 - 0.5

    return brentq(gain_minus_half_power, 1e-9, 0.5 * fs - 1e-9, xtol=1e-14, rtol=1e-13)


# --------------------------------------------------------------------------- structure


@pytest.mark.parametrize("size", [1, 3, 6])
def test_ports_state_and_no_feedthrough(size):
    system = DiscreteLowPass(ALPHA, DT, size)
    assert system.num_input_ports() == 1 and system.num_output_ports() == 1
    assert system.GetInputPort("raw").size() == size
    assert system.GetOutputPort("filtered").size() == size
    context = system.CreateDefaultContext()
    assert context.num_discrete_state_groups() == 1
    assert context.get_discrete_state(0).size() == size
    assert context.num_continuous_states() == 0 and context.num_abstract_states() == 0
    assert not system.HasDirectFeedthrough(0, 0)
    np.testing.assert_array_equal(system.GetOutputPort("filtered").Eval(context), 0.0)
    timing = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert timing.period_sec() == pytest.approx(DT) and timing.offset_sec() == 0.0


def test_defaults_are_the_papers():
    system = DiscreteLowPass()
    assert system.GetInputPort("raw").size() == 3
    assert system.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == pytest.approx(0.01)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"alpha": 1.0}, "alpha"),
        ({"alpha": 1.2}, "alpha"),
        ({"alpha": -0.1}, "alpha"),
        ({"alpha": math.nan}, "alpha"),
        ({"period": 0.0}, "period"),
        ({"period": -0.01}, "period"),
        ({"size": 0}, "size"),
    ],
)
def test_invalid_arguments(kwargs, field):
    with pytest.raises(ValueError, match=field):
        DiscreteLowPass(**kwargs)


# --------------------------------------------------------------------------- the maths


def test_step_by_hand():
    y = low_pass_step(np.zeros(3), np.array([1.0, -2.0, 0.5]), ALPHA)
    np.testing.assert_allclose(y, [0.01, -0.02, 0.005], atol=1e-16)
    y = low_pass_step(y, np.array([1.0, -2.0, 0.5]), ALPHA)
    np.testing.assert_allclose(y, [0.0199, -0.0398, 0.00995], atol=1e-16)


@pytest.mark.parametrize("alpha", [0.0, 0.5, 0.9, 0.99, 0.999])
def test_pure_step_response(alpha):
    y = np.zeros(1)
    for k in range(1, 401):
        y = low_pass_step(y, np.ones(1), alpha)
        assert y[0] == pytest.approx(1.0 - alpha**k, rel=1e-12, abs=1e-15)


def test_system_step_response_timing():
    """Step of 1 from t = 0: the update at t = 0 reads x(0), so y(k dt) = 1 - alpha^k."""
    builder = DiagramBuilder()
    lp = builder.AddSystem(DiscreteLowPass(ALPHA, DT, 2))
    src = builder.AddSystem(ConstantVectorSource([1.0, -3.0]))
    builder.Connect(src.get_output_port(), lp.GetInputPort("raw"))
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    ctx = lp.GetMyContextFromRoot(simulator.get_context())
    np.testing.assert_array_equal(lp.GetOutputPort("filtered").Eval(ctx), 0.0)  # y_0
    for k in [1, 2, 10, 69, 100, 460]:
        simulator.AdvanceTo(k * DT)
        y = lp.GetOutputPort("filtered").Eval(ctx)
        np.testing.assert_allclose(y, np.array([1.0, -3.0]) * (1.0 - ALPHA**k), rtol=1e-12,
                                   atol=1e-15)
    # 100 samples (1 s) reach 1 - 0.99^100 = 63.4 %: a time constant of about DT / (1 - alpha).
    reached = 1.0 - ALPHA**100
    assert reached == pytest.approx(1.0 - math.exp(-1.0), abs=0.003)


def test_system_reads_the_input_at_the_update_instant():
    """Ramp x(t) = t: y(k dt) follows the recursion on x_j = j dt, j = 0 .. k-1."""
    ramp = PiecewisePolynomial.FirstOrderHold([0.0, 10.0], np.array([[0.0, 10.0]]))
    builder = DiagramBuilder()
    lp = builder.AddSystem(DiscreteLowPass(0.9, DT, 1))
    src = builder.AddSystem(TrajectorySource(ramp))
    builder.Connect(src.get_output_port(), lp.GetInputPort("raw"))
    simulator = Simulator(builder.Build())
    simulator.Initialize()
    ctx = lp.GetMyContextFromRoot(simulator.get_context())
    y = np.zeros(1)
    for k in range(1, 61):
        y = low_pass_step(y, np.array([(k - 1) * DT]), 0.9)
        simulator.AdvanceTo(k * DT)
        assert lp.GetOutputPort("filtered").Eval(ctx)[0] == pytest.approx(y[0], rel=1e-9,
                                                                            abs=1e-15)


def test_bandwidth_of_the_papers_filter():
    """alpha 0.99 at 100 Hz: -3 dB at about 0.16 Hz (paper Sec. V), as freqz finds it."""
    f = low_pass_bandwidth_hz(ALPHA, DT)
    assert f == pytest.approx(0.16, abs=0.005)
    assert f == pytest.approx(freqz_bandwidth_hz(ALPHA, DT), rel=1e-9)
    # Continuous-time approximation: (1 - alpha) / (2 pi dt).
    assert f == pytest.approx((1 - ALPHA) / (2 * math.pi * DT), rel=0.01)


@pytest.mark.parametrize("alpha, period", [(0.9, 0.01), (0.95, 0.001), (0.5, 0.1), (0.2, 0.01),
                                           (0.999, 0.01)])
def test_bandwidth_grid_against_freqz(alpha, period):
    assert low_pass_bandwidth_hz(alpha, period) == pytest.approx(
        freqz_bandwidth_hz(alpha, period), rel=1e-9)


def test_bandwidth_invalid_arguments():
    # No -3 dB point below Nyquist when alpha <= 3 - 2 sqrt(2) (|H| at Nyquist >= 1/sqrt(2)).
    for alpha in (0.0, 0.1, -0.5, 1.0, 1.5):
        with pytest.raises(ValueError, match="alpha"):
            low_pass_bandwidth_hz(alpha, DT)
    for period in (0.0, -0.01):
        with pytest.raises(ValueError, match="period"):
            low_pass_bandwidth_hz(ALPHA, period)
