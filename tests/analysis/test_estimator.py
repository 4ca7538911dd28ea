"""Frequency response of the estimator chain (guide_diagram.analysis.estimator, issue 7): the
simulated sweeps and the report (the closed forms are in test_chain.py, the linearised blocks
in test_linearize.py, the sweep pieces in test_sweep.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from guide_diagram.analysis import estimator as est
from guide_diagram.cli import main
from guide_diagram.estimation.momentum_observer import ObserverParams

PARAMS = ObserverParams()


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
