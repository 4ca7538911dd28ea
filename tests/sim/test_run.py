"""Tests of guide_diagram.sim.run: the duration rule, the folder checks, the run monitor."""

from __future__ import annotations

import math

import pytest

from guide_diagram.sim import run as run_module
from guide_diagram.sim.run_folder import locked
from guide_diagram.sim.scenario import MAX_DURATION, load_scenario
from guide_diagram.study.run import MAX_TRIAL_DURATION


@pytest.mark.parametrize("bad", [0, -1.0, math.nan, math.inf, MAX_DURATION + 1, "5", True])
def test_check_duration_refuses_nonsense(bad):
    with pytest.raises(ValueError, match=r"duration must be a finite number in \(0, 3600\]"):
        run_module.check_duration(bad)


def test_check_duration_accepts_and_the_study_bound_is_the_same():
    assert run_module.check_duration(2) == 2.0
    assert run_module.check_duration(MAX_DURATION) == MAX_DURATION
    assert MAX_TRIAL_DURATION == MAX_DURATION


def test_run_refuses_a_locked_or_foreign_folder_before_building(tmp_path, monkeypatch):
    def never(*args, **kwargs):
        raise AssertionError("built the diagram")

    monkeypatch.setattr(run_module, "build_guide_diagram", never)
    scenario = load_scenario("stop-force-ideal")
    with locked(tmp_path / "busy"), pytest.raises(ValueError, match="in use"):
        run_module.run(scenario, duration=1.0, out_dir=tmp_path / "busy")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "data.csv").write_text("x")
    with pytest.raises(ValueError, match="did not write"):
        run_module.run(scenario, duration=1.0, out_dir=tmp_path / "foreign")
    with pytest.raises(ValueError, match="is a folder"):
        run_module.run(scenario, duration=1.0, record=tmp_path)
    with pytest.raises(ValueError, match="--record animates at most 300 s"):
        run_module.run(scenario, duration=301.0, record=tmp_path / "r.html")


def test_a_normal_ideal_run_is_not_a_runaway():
    _, summary = run_module.run(load_scenario("stop-force-ideal"), duration=3.0)
    assert summary["runaway"] is False and summary["end_reason"] == "duration"
    assert summary["simulated_time"] == pytest.approx(3.0)
