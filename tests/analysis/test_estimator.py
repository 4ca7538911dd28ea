"""Frequency response of the estimator chain (guide_diagram.analysis.estimator, issue 7)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from pydrake.systems.primitives import Linearize, LinearSystem

from guide_diagram.analysis import estimator as est
from guide_diagram.cli import main
from guide_diagram.estimation.low_pass import low_pass_bandwidth_hz
from guide_diagram.estimation.momentum_observer import ObserverParams, observer_linear_model

PARAMS = ObserverParams()


# ---------------------------------------------------------------------------- analytic


def test_observer_closed_forms_match_the_paper():
    bw = est.observer_bandwidth_hz(5.0)
    assert bw == pytest.approx(5.0 / (2 * math.pi), rel=1e-12)
    assert abs(bw / 0.80 - 1) < 0.02  # the paper's "about 0.8 Hz"
    # -3 dB exactly at K_o / 2 pi, and the phase is -45 deg there.
    h = est.observer_response(bw, 5.0)
    assert abs(h) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert np.angle(h) == pytest.approx(-math.pi / 4, rel=1e-12)
    # 98 % settling: 1 - e^{-K t} = 0.98 -> t = ln 50 / K = 0.7824 s (paper).
    t98 = est.observer_settling_time_s(5.0)
    assert t98 == pytest.approx(0.7824, abs=5e-5)
    settled = 1 - math.exp(-5.0 * t98)
    assert settled == pytest.approx(0.98, rel=1e-12)


def test_filter_and_chain_bandwidths():
    s = est.analytic_summary(PARAMS)
    fb = s["filter_bandwidth_hz"]
    assert abs(fb / 0.16 - 1) < 0.02  # the paper's "approximately 0.16 Hz"
    gain = abs(complex(est.filter_response(fb, 0.99, 0.01)))
    assert gain == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert fb == pytest.approx(low_pass_bandwidth_hz(0.99, 0.01), rel=1e-6)
    # The chain rolls off a little earlier than the filter alone (the observer's 3 % there).
    cb = s["chain_bandwidth_hz"]
    assert abs(complex(est.chain_response(cb, PARAMS))) == pytest.approx(1 / math.sqrt(2),
                                                                         rel=1e-9)
    assert 0.9 * fb < cb < fb
    # The 1 kHz recursion of the observer: -3 dB a quarter percent above K_o / 2 pi.
    assert s["observer_discrete_bandwidth_hz"] / s["observer_bandwidth_hz"] - 1 == (
        pytest.approx(0.0025, abs=5e-4)
    )
    # tau of the low-pass: -T / ln(alpha) = 0.995 s.
    assert s["filter_time_constant_s"] == pytest.approx(-0.01 / math.log(0.99), rel=1e-12)


def test_minus_3db_frequency_rejects_no_crossing():
    with pytest.raises(ValueError, match="does not cross"):
        est.minus_3db_frequency(lambda f: np.ones_like(f, dtype=complex))
    with pytest.raises(ValueError, match="f_low"):
        est.minus_3db_frequency(lambda f: f, f_low=2.0, f_high=1.0)
    with pytest.raises(ValueError, match="gain"):
        est.observer_bandwidth_hz(0.0)


# ---------------------------------------------------------------------------- linearised


def test_finite_difference_linearisation_reproduces_a_drake_linear_system():
    rng = np.random.default_rng(3)
    A = 0.5 * rng.standard_normal((4, 4))
    B, C, D = rng.standard_normal((4, 2)), rng.standard_normal((3, 4)), rng.standard_normal((3, 2))
    system = LinearSystem(A, B, C, D, 0.1)
    context = system.CreateDefaultContext()
    system.get_input_port().FixValue(context, np.array([0.3, -0.2]))
    context.SetDiscreteState(rng.standard_normal(4))
    lin = est.linearize_discrete_update(system, context, system.get_input_port(),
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
        est.linearize_discrete_update(system, context, system.get_input_port(),
                                      system.get_output_port())
    continuous = LinearSystem(np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1)))
    ctx = continuous.CreateDefaultContext()
    continuous.get_input_port().FixValue(ctx, [0.0])
    with pytest.raises(ValueError, match="unique periodic discrete update"):
        est.linearize_discrete_update(continuous, ctx, continuous.get_input_port(),
                                      continuous.get_output_port())


def test_linearised_low_pass_is_the_paper_filter():
    lp = est.linearized_low_pass(PARAMS)
    np.testing.assert_allclose(lp.A(), [[0.99]], atol=1e-9)
    np.testing.assert_allclose(lp.B(), [[0.01]], atol=1e-9)
    np.testing.assert_allclose(lp.C(), [[1.0]], atol=1e-9)
    np.testing.assert_allclose(lp.D(), [[0.0]], atol=1e-9)
    assert lp.time_period() == pytest.approx(0.01)
    # The state output lags the paper's y_k = a y_k-1 + (1-a) x_k by one sample: same gain.
    f = np.array([0.01, 0.16, 1.0, 10.0])
    h = est.discrete_frequency_response(lp, f)
    np.testing.assert_allclose(np.abs(h), np.abs(est.filter_response(f, 0.99, 0.01)), rtol=1e-7)


def test_linearised_observer_on_a_free_body_is_the_first_order_recursion():
    obs = est.linearized_observer(PARAMS)
    assert obs.time_period() == pytest.approx(0.001)
    f = np.array([0.05, 0.3, 0.8, 3.0, 20.0])
    h = est.discrete_frequency_response(obs, f)
    # The observer's own discrete model (x+ = (1 - K dt) x + K dt w): same gain, and the
    # free-body plant adds exactly one tick of delay (the observer reads x_k at tick k).
    model = observer_linear_model(5.0, 0.001)
    ref = est.discrete_frequency_response(model, f)
    np.testing.assert_allclose(np.abs(h), np.abs(ref), rtol=1e-6)
    z = np.exp(2j * np.pi * f * 0.001)
    np.testing.assert_allclose(h, ref / z, rtol=1e-6, atol=1e-9)


def test_linearised_bandwidths_agree_with_the_analytic_ones():
    lin = est.linearized_summary(PARAMS)
    ana = est.analytic_summary(PARAMS)
    assert lin["linearized_observer_dc_gain"] == pytest.approx(1.0, abs=1e-6)
    for key in ("observer", "filter", "chain"):
        ratio = lin[f"linearized_{key}_bandwidth_hz"] / ana[f"{key}_bandwidth_hz"]
        assert abs(ratio - 1) < 0.02, (key, ratio)
    assert lin["linearized_observer_settling_98_s"] == pytest.approx(0.7824, rel=0.02)


# ---------------------------------------------------------------------------- sweep pieces


def test_fit_sines_recovers_amplitudes_offset_and_trend():
    t = np.arange(0, 20, 0.01)
    f = np.array([0.1, 0.25, 0.4])
    C = np.array([2.0 - 1.0j, 0.5 + 0.3j, -1.2j])
    y = 3.0 + 0.1 * t + sum(
        np.real(c * np.exp(2j * np.pi * fi * t)) for c, fi in zip(C, f, strict=True)
    )
    fitted, residual = est.fit_sines(t, y, f)
    np.testing.assert_allclose(fitted, C, atol=1e-9)
    assert residual < 1e-9


def test_interpolate_bandwidth():
    f = np.array([0.05, 0.1, 0.2, 0.3])
    h = est.chain_response(f, PARAMS)
    truth = est.analytic_summary(PARAMS)["chain_bandwidth_hz"]

    def model(x):
        return est.chain_response(x, PARAMS)

    # With the model as the interpolation basis, model-shaped data give the exact crossing.
    assert est.interpolate_bandwidth(f, h, model) == pytest.approx(truth, rel=1e-9)
    # Plain log-log interpolation on the sparse grid: close, not exact.
    loglog = est.interpolate_bandwidth(f, h)
    assert loglog != pytest.approx(truth, rel=1e-4)
    assert abs(loglog / truth - 1) < 0.1
    assert est.interpolate_bandwidth(f[:2], h[:2]) is None  # not bracketed


def test_multisine_force_and_config_validation():
    f, a, phi = [0.1, 0.3], [2.0, 1.0], [0.0, 0.5]
    source = est.MultisineForce(f, a, phi, direction=(0.0, 2.0, 0.0), t_on=1.0)
    np.testing.assert_array_equal(source.value(0.5), np.zeros(3))
    t = 3.7
    expected = 2.0 * math.sin(2 * math.pi * 0.1 * 2.7) + math.sin(2 * math.pi * 0.3 * 2.7 + 0.5)
    np.testing.assert_allclose(source.value(t), [0.0, expected, 0.0], atol=1e-12)
    context = source.CreateDefaultContext()
    context.SetTime(t)
    np.testing.assert_allclose(source.get_output_port().Eval(context), [0.0, expected, 0.0])
    with pytest.raises(ValueError, match="direction"):
        est.MultisineForce(f, a, phi, direction=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="equal length"):
        est.MultisineForce(f, a[:1], phi)
    with pytest.raises(ValueError, match="mode"):
        est.SweepConfig(mode="gallop").validate()
    with pytest.raises(ValueError, match="harmonics"):
        est.SweepConfig(harmonics=[1, 1]).validate()
    config = est.quick_sweep()
    np.testing.assert_allclose(config.frequencies, [0.1, 0.2, 0.3])
    assert config.duration == pytest.approx(13.5)


# ---------------------------------------------------------------------------- simulated


@pytest.fixture(scope="module")
def quick_stand_sweep():
    return est.sweep_summary(est.quick_sweep("stand"), PARAMS)


def test_quick_standing_sweep_sanity(quick_stand_sweep):
    s = quick_stand_sweep
    gains = np.asarray(s["chain_gain"])
    assert np.all(np.isfinite(gains)) and np.all(np.isfinite(s["chain_phase_deg"]))
    assert np.all(np.diff(gains) < 0), gains  # a low-pass: the gain falls with frequency
    assert np.all(np.diff(s["chain_phase_deg"]) < 0)
    assert s["min_base_height_m"] > 0.45  # the robot stood through the sweep
    # Standing, the observer is nearly exact: the chain follows the analytic gain closely.
    np.testing.assert_allclose(gains, s["analytic_chain_gain"], rtol=0.05)
    assert np.all(np.asarray(s["observer_gain"]) > 0.9)
    ana = est.analytic_summary(PARAMS)["chain_bandwidth_hz"]
    assert abs(s["chain_bandwidth_hz"] / ana - 1) < 0.2


def test_analyze_estimator_writes_json_and_bode(tmp_path, monkeypatch, quick_stand_sweep):
    # Reuse the module's sweep instead of simulating again.
    monkeypatch.setattr(est, "sweep_summary", lambda config, params: quick_stand_sweep)
    assert main(["analyze", "estimator", "--out", str(tmp_path), "--quick"]) == 0
    data = json.loads((tmp_path / "estimator.json").read_text())
    for key in ("observer_bandwidth_hz", "observer_settling_98_s", "filter_bandwidth_hz",
                "chain_bandwidth_hz", "simulated_chain_bandwidth_hz",
                "linearized_observer_bandwidth_hz", "linearized_filter_bandwidth_hz",
                "linearized_chain_bandwidth_hz", "sweeps"):
        assert key in data, key
    assert data["simulated_chain_bandwidth_hz"] == quick_stand_sweep["chain_bandwidth_hz"]
    assert (tmp_path / "bode.png").stat().st_size > 10_000


@pytest.mark.slow
def test_full_sweep_standing_and_trotting():
    """The full sweep (minutes): standing within 20 % of the analytic chain bandwidth."""
    ana = est.analytic_summary(PARAMS)["chain_bandwidth_hz"]
    stand = est.sweep_summary(est.full_sweep("stand"), PARAMS)
    assert abs(stand["chain_bandwidth_hz"] / ana - 1) < 0.2
    assert stand["observer_bandwidth_hz"] == pytest.approx(
        est.observer_bandwidth_hz(PARAMS.gain), rel=0.2
    )
    trot = est.sweep_summary(est.full_sweep("trot"), PARAMS)
    assert trot["chain_bandwidth_hz"] is not None
    assert np.all(np.isfinite(trot["chain_gain"]))
