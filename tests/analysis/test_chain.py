"""The estimator chain in closed form (guide_diagram.analysis.chain): the observer's first-order
response, the low-pass's -3 dB point and the chain's, against the paper's numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from guide_diagram.analysis import chain
from guide_diagram.estimation.low_pass import low_pass_bandwidth_hz
from guide_diagram.estimation.momentum_observer import ObserverParams

PARAMS = ObserverParams()


def test_observer_closed_forms_match_the_paper():
    bw = chain.observer_bandwidth_hz(5.0)
    assert bw == pytest.approx(5.0 / (2 * math.pi), rel=1e-12)
    assert abs(bw / 0.80 - 1) < 0.02  # the paper's "about 0.8 Hz"
    # -3 dB exactly at K_o / 2 pi, and the phase is -45 deg there.
    h = chain.observer_response(bw, 5.0)
    assert abs(h) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert np.angle(h) == pytest.approx(-math.pi / 4, rel=1e-12)
    # 98 % settling: 1 - e^{-K t} = 0.98 -> t = ln 50 / K = 0.7824 s (paper).
    t98 = chain.observer_settling_time_s(5.0)
    assert t98 == pytest.approx(0.7824, abs=5e-5)
    settled = 1 - math.exp(-5.0 * t98)
    assert settled == pytest.approx(0.98, rel=1e-12)


def test_filter_and_chain_bandwidths():
    s = chain.analytic_summary(PARAMS)
    fb = s["filter_bandwidth_hz"]
    assert abs(fb / 0.16 - 1) < 0.02  # the paper's "approximately 0.16 Hz"
    gain = abs(complex(chain.filter_response(fb, 0.99, 0.01)))
    assert gain == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert fb == pytest.approx(low_pass_bandwidth_hz(0.99, 0.01), rel=1e-6)
    # The chain rolls off a little earlier than the filter alone (the observer's 3 % there).
    cb = s["chain_bandwidth_hz"]
    assert abs(complex(chain.chain_response(cb, PARAMS))) == pytest.approx(1 / math.sqrt(2),
                                                                         rel=1e-9)
    assert 0.9 * fb < cb < fb
    # The discrete recursion of the observer: -3 dB about K_o dt / 2 above K_o / 2 pi.
    assert s["observer_discrete_bandwidth_hz"] / s["observer_bandwidth_hz"] - 1 == (
        pytest.approx(PARAMS.gain * PARAMS.period / 2, rel=0.2)
    )
    # tau of the low-pass: -T / ln(alpha) = 0.995 s.
    assert s["filter_time_constant_s"] == pytest.approx(-0.01 / math.log(0.99), rel=1e-12)


def test_minus_3db_frequency_rejects_no_crossing():
    with pytest.raises(ValueError, match="does not cross"):
        chain.minus_3db_frequency(lambda f: np.ones_like(f, dtype=complex))
    with pytest.raises(ValueError, match="f_low"):
        chain.minus_3db_frequency(lambda f: f, f_low=2.0, f_high=1.0)
    with pytest.raises(ValueError, match="gain"):
        chain.observer_bandwidth_hz(0.0)
