"""The run's figures (top view with terrain and lateral deviation, trial summary) and the
signed lateral deviation they plot, from synthetic logs."""

from __future__ import annotations

import numpy as np

from guide_diagram.evaluation.metrics import lateral_deviation
from guide_diagram.evaluation.plots import plot_run, plot_top_view
from tests.evaluation.test_trial_figure import _logs, _Run


def test_lateral_deviation_is_signed():
    run = _Run("stop-force-ideal")
    s, d = lateral_deviation(run.path, np.array([[1.0, 0.03], [2.0, -0.01]]))
    np.testing.assert_allclose(s, [1.0, 2.0])
    np.testing.assert_allclose(d, [0.03, -0.01])


def test_plot_run_writes_the_trial_figure_with_a_user(tmp_path):
    run = _Run("study-test-4")
    written = plot_run(run, _logs(run), tmp_path)
    assert {p.name for p in written} == {"top_view.png", "slope_tank.png", "trial.png"}
    assert all(p.stat().st_size > 20_000 for p in written)



def test_top_view_of_a_long_straight_run(tmp_path):
    run = _Run("slope-tank-ideal")
    plot_top_view(run, _logs(run), tmp_path / "top.png")
    assert (tmp_path / "top.png").stat().st_size > 20_000
