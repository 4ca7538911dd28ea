r"""Analytic frequency responses of the wrench-estimation chain (pure functions).

The momentum observer :math:`H_o(s) = K_o / (s + K_o)`, the discrete low-pass
:math:`H_f(z) = (1-\alpha) z / (z - \alpha)` and their product; derivations and the
measured figures are in :mod:`guide_diagram.analysis.estimator`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.optimize import brentq

from guide_diagram.estimation.momentum_observer import ObserverParams

#: Values the paper states (Sec. V) [Hz, s, Hz].
PAPER_OBSERVER_BANDWIDTH_HZ = 0.8
PAPER_OBSERVER_SETTLING_98_S = 0.7824
PAPER_FILTER_BANDWIDTH_HZ = 0.16
#: Gain of a -3 dB point.
HALF_POWER_GAIN = 1.0 / math.sqrt(2.0)

# ---------------------------------------------------------------------------------------
# Analytic responses (pure functions).
# ---------------------------------------------------------------------------------------


def observer_response(f_hz: np.ndarray | float, gain: float) -> np.ndarray:
    """H_o(j 2 pi f) = K_o / (j 2 pi f + K_o) of the continuous observer (per axis)."""
    _check_positive(gain, "gain")
    s = 2j * np.pi * np.asarray(f_hz, dtype=float)
    return gain / (s + gain)


def observer_bandwidth_hz(gain: float) -> float:
    """-3 dB frequency K_o / (2 pi) of the continuous observer [Hz]."""
    _check_positive(gain, "gain")
    return gain / (2.0 * math.pi)


def observer_settling_time_s(gain: float, fraction: float = 0.98) -> float:
    """Time for a step response 1 - e^{-K_o t} to reach ``fraction``: -ln(1 - fraction)/K_o [s]."""
    _check_positive(gain, "gain")
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"fraction must be in (0, 1) (got {fraction})")
    return -math.log(1.0 - fraction) / gain


def filter_response(f_hz: np.ndarray | float, alpha: float, period: float) -> np.ndarray:
    """H_f(e^{j 2 pi f T}) = (1 - alpha) z / (z - alpha) of y_k = alpha y_k-1 + (1-alpha) x_k."""
    if not 0.0 <= alpha < 1.0:
        raise ValueError(f"alpha must be in [0, 1) (got {alpha})")
    _check_positive(period, "period")
    z = np.exp(2j * np.pi * np.asarray(f_hz, dtype=float) * period)
    return (1.0 - alpha) * z / (z - alpha)


def filter_bandwidth_hz(alpha: float, period: float) -> float:
    r"""-3 dB frequency of y_k = alpha y_k-1 + (1-alpha) x_k at period T [Hz].

    :math:`|H_f|^2 = 1/2` gives :math:`\cos \omega T = 1 - (1-\alpha)^2 / (2\alpha)`, i.e.
    :math:`f = \arcsin\big((1-\alpha) / (2\sqrt\alpha)\big) / (\pi T)`, the same value as
    ``observer.low_pass_bandwidth_hz`` in a form that keeps full precision for alpha near 1
    (arccos near 1 loses half the digits).
    """
    if not 3.0 - 2.0 * math.sqrt(2.0) < alpha < 1.0:
        raise ValueError(f"alpha must be in (3 - 2 sqrt(2), 1) (got {alpha})")
    _check_positive(period, "period")
    return math.asin((1.0 - alpha) / (2.0 * math.sqrt(alpha))) / (math.pi * period)


def chain_response(f_hz: np.ndarray | float, params: ObserverParams) -> np.ndarray:
    """H_o H_f: observer with gain ``params.gain`` followed by the low-pass."""
    return observer_response(f_hz, params.gain) * filter_response(
        f_hz, params.filter_alpha, params.filter_period
    )


def minus_3db_frequency(
    response: Callable[[np.ndarray], np.ndarray],
    f_low: float = 1e-6,
    f_high: float = 50.0,
    reference_gain: float | None = None,
) -> float:
    """Frequency [Hz] where |response(f)| falls to reference_gain / sqrt(2).

    ``reference_gain`` defaults to |response(f_low)| (the DC gain for a low-pass). Brent's
    method on log f between ``f_low`` and ``f_high``; raises ValueError if the gain does not
    cross the level in between.
    """
    if not 0.0 < f_low < f_high:
        raise ValueError(f"need 0 < f_low < f_high (got {f_low}, {f_high})")
    ref = float(np.abs(response(np.array([f_low]))[0])) if reference_gain is None else float(
        reference_gain
    )
    level = ref * HALF_POWER_GAIN

    def excess(log_f: float) -> float:
        return float(np.abs(response(np.array([math.exp(log_f)]))[0])) - level

    lo, hi = math.log(f_low), math.log(f_high)
    if excess(lo) * excess(hi) > 0:
        raise ValueError(f"gain does not cross -3 dB between {f_low} and {f_high} Hz")
    return math.exp(brentq(excess, lo, hi, xtol=1e-12, rtol=1e-12))


def analytic_summary(params: ObserverParams | None = None) -> dict[str, float]:
    """The closed-form numbers of the module docstring for ``params`` (default the paper's)."""
    params = ObserverParams() if params is None else params
    params.validate()
    a = 1.0 - params.gain * params.period  # pole of the 1 kHz recursion
    return {
        "observer_bandwidth_hz": observer_bandwidth_hz(params.gain),
        "observer_settling_98_s": observer_settling_time_s(params.gain, 0.98),
        "observer_discrete_bandwidth_hz": filter_bandwidth_hz(a, params.period),
        "filter_bandwidth_hz": filter_bandwidth_hz(params.filter_alpha, params.filter_period),
        "filter_time_constant_s": -params.filter_period / math.log(params.filter_alpha),
        "chain_bandwidth_hz": minus_3db_frequency(lambda f: chain_response(f, params)),
    }


def _check_positive(value: float, name: str) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0 (got {value})")
