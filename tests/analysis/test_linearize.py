"""Linearised Drake blocks (guide_diagram.analysis.linearize): central differences of a
discrete update against Drake's Linearize, the low-pass and the observer on a free body as
linear systems, and their bandwidths against the closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.primitives import Linearize, LinearSystem

from guide_diagram.analysis import chain, linearize
from guide_diagram.estimation.momentum_observer import ObserverParams, observer_linear_model

PARAMS = ObserverParams()


def test_finite_difference_linearisation_reproduces_a_drake_linear_system():
    rng = np.random.default_rng(3)
    A = 0.5 * rng.standard_normal((4, 4))
    B, C, D = rng.standard_normal((4, 2)), rng.standard_normal((3, 4)), rng.standard_normal((3, 2))
    system = LinearSystem(A, B, C, D, 0.1)
    context = system.CreateDefaultContext()
    system.get_input_port().FixValue(context, np.array([0.3, -0.2]))
    context.SetDiscreteState(rng.standard_normal(4))
    lin = linearize.linearize_discrete_update(system, context, system.get_input_port(),
                                        system.get_output_port())
    ref = Linearize(system, context, equilibrium_check_tolerance=1e9)
    for ours, theirs in ((lin.A(), ref.A()), (lin.B(), ref.B()), (lin.C(), ref.C()),
                         (lin.D(), ref.D())):
        np.testing.assert_allclose(ours, theirs, atol=1e-8)
    assert lin.time_period() == 0.1


def test_linearisation_errors():
    system = LinearSystem(np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1)), 0.1)
    context = system.CreateDefaultContext()
    with pytest.raises(ValueError, match="must be fixed"):
        linearize.linearize_discrete_update(system, context, system.get_input_port(),
                                      system.get_output_port())
    continuous = LinearSystem(np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1)))
    ctx = continuous.CreateDefaultContext()
    continuous.get_input_port().FixValue(ctx, [0.0])
    with pytest.raises(ValueError, match="unique periodic discrete update"):
        linearize.linearize_discrete_update(continuous, ctx, continuous.get_input_port(),
                                      continuous.get_output_port())


def test_linearised_low_pass_is_the_paper_filter():
    lp = linearize.linearized_low_pass(PARAMS)
    np.testing.assert_allclose(lp.A(), [[0.99]], atol=1e-9)
    np.testing.assert_allclose(lp.B(), [[0.01]], atol=1e-9)
    np.testing.assert_allclose(lp.C(), [[1.0]], atol=1e-9)
    np.testing.assert_allclose(lp.D(), [[0.0]], atol=1e-9)
    assert lp.time_period() == pytest.approx(0.01)
    # The state output lags the paper's y_k = a y_k-1 + (1-a) x_k by one sample: same gain.
    f = np.array([0.01, 0.16, 1.0, 10.0])
    h = linearize.discrete_frequency_response(lp, f)
    np.testing.assert_allclose(np.abs(h), np.abs(chain.filter_response(f, 0.99, 0.01)), rtol=1e-7)


def test_linearised_observer_on_a_free_body_is_the_first_order_recursion():
    obs = linearize.linearized_observer(PARAMS)
    assert obs.time_period() == pytest.approx(PARAMS.period)
    f = np.array([0.05, 0.3, 0.8, 3.0, 20.0])
    h = linearize.discrete_frequency_response(obs, f)
    # The observer's own discrete model (x+ = (1 - K dt) x + K dt w): same gain, and the
    # free-body plant adds exactly one tick of delay (the observer reads x_k at tick k).
    model = observer_linear_model(5.0, PARAMS.period)
    ref = linearize.discrete_frequency_response(model, f)
    np.testing.assert_allclose(np.abs(h), np.abs(ref), rtol=1e-6)
    z = np.exp(2j * np.pi * f * PARAMS.period)
    np.testing.assert_allclose(h, ref / z, rtol=1e-6, atol=1e-9)


def test_linearised_bandwidths_agree_with_the_analytic_ones():
    lin = linearize.linearized_summary(PARAMS)
    ana = chain.analytic_summary(PARAMS)
    assert lin["linearized_observer_dc_gain"] == pytest.approx(1.0, abs=1e-6)
    for key in ("observer", "filter", "chain"):
        ratio = lin[f"linearized_{key}_bandwidth_hz"] / ana[f"{key}_bandwidth_hz"]
        assert abs(ratio - 1) < 0.02, (key, ratio)
    assert lin["linearized_observer_settling_98_s"] == pytest.approx(0.7824, rel=0.02)
