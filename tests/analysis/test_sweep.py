"""Pieces of the simulated frequency sweep (guide_diagram.analysis.sweep): the sine fit, the
bandwidth interpolation, the multisine force and the sweep configuration."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guide_diagram.analysis import chain, sweep
from guide_diagram.estimation.momentum_observer import ObserverParams

PARAMS = ObserverParams()


def test_fit_sines_recovers_amplitudes_offset_and_trend():
    t = np.arange(0, 20, 0.01)
    f = np.array([0.1, 0.25, 0.4])
    C = np.array([2.0 - 1.0j, 0.5 + 0.3j, -1.2j])
    y = 3.0 + 0.1 * t + sum(
        np.real(c * np.exp(2j * np.pi * fi * t)) for c, fi in zip(C, f, strict=True)
    )
    fitted, residual = sweep.fit_sines(t, y, f)
    np.testing.assert_allclose(fitted, C, atol=1e-9)
    assert residual < 1e-9


def test_interpolate_bandwidth():
    f = np.array([0.05, 0.1, 0.2, 0.3])
    h = chain.chain_response(f, PARAMS)
    truth = chain.analytic_summary(PARAMS)["chain_bandwidth_hz"]

    def model(x):
        return chain.chain_response(x, PARAMS)

    # With the model as the interpolation basis, model-shaped data give the exact crossing.
    assert sweep.interpolate_bandwidth(f, h, model) == pytest.approx(truth, rel=1e-9)
    # Plain log-log interpolation on the sparse grid: close, not exact.
    loglog = sweep.interpolate_bandwidth(f, h)
    assert loglog != pytest.approx(truth, rel=1e-4)
    assert abs(loglog / truth - 1) < 0.1
    assert sweep.interpolate_bandwidth(f[:2], h[:2]) is None  # not bracketed


def test_multisine_force_and_config_validation():
    f, a, phi = [0.1, 0.3], [2.0, 1.0], [0.0, 0.5]
    source = sweep.MultisineForce(f, a, phi, direction=(0.0, 2.0, 0.0), t_on=1.0)
    np.testing.assert_array_equal(source.value(0.5), np.zeros(3))
    t = 3.7
    expected = 2.0 * math.sin(2 * math.pi * 0.1 * 2.7) + math.sin(2 * math.pi * 0.3 * 2.7 + 0.5)
    np.testing.assert_allclose(source.value(t), [0.0, expected, 0.0], atol=1e-12)
    context = source.CreateDefaultContext()
    context.SetTime(t)
    np.testing.assert_allclose(source.get_output_port().Eval(context), [0.0, expected, 0.0])
    with pytest.raises(ValueError, match="direction"):
        sweep.MultisineForce(f, a, phi, direction=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="equal length"):
        sweep.MultisineForce(f, a[:1], phi)
    with pytest.raises(ValueError, match="mode"):
        sweep.SweepConfig(mode="gallop").validate()
    with pytest.raises(ValueError, match="harmonics"):
        sweep.SweepConfig(harmonics=[1, 1]).validate()
    config = sweep.quick_sweep()
    np.testing.assert_allclose(config.frequencies, [0.1, 0.2, 0.3])
    assert config.duration == pytest.approx(13.5)
