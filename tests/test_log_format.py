"""The run files' names and log keys (guide_diagram.log_format), and that a built guided
diagram logs every closed-loop key."""

from __future__ import annotations

import inspect

import pytest

from guide_diagram import log_format
from guide_diagram.log_format import CLOSED_LOOP_KEYS, LOG_FILE, LOG_PERIOD, SUMMARY_FILE
from guide_diagram.sim.diagram import build_guide_diagram
from guide_diagram.sim.scenario import load_scenario

#: Keys the runner adds after the simulation (not loggers): the sample times, the fall
#: flag and, when the diagram has no ground-truth slope logger, phi_true from the logs.
ADDED_BY_THE_RUNNER = {"t", "fell", "phi_true"}


def test_log_period_is_100_hz():
    assert LOG_PERIOD == 0.01
    assert 1.0 / LOG_PERIOD == pytest.approx(100.0)


def test_file_names():
    assert LOG_FILE == "log.npz"
    assert SUMMARY_FILE == "summary.json"
    assert LOG_FILE != SUMMARY_FILE


def test_closed_loop_keys_are_unique_identifiers_with_t_first_and_fell():
    keys = CLOSED_LOOP_KEYS
    assert isinstance(keys, tuple)
    assert len(set(keys)) == len(keys)
    assert keys[0] == "t"
    assert "fell" in keys
    for key in keys:
        assert isinstance(key, str) and key.isidentifier(), key  # np.savez keyword names
    # The poses, twists and wrenches of the docstring are all there.
    for key in ("p_B", "p_R", "p_C", "dp_R", "dp_C", "v_B", "u", "w_hat", "w_true",
                "phi_hat", "phi_true", "c_k", "c_d", "tank", "storage", "s"):
        assert key in keys, key
    # Each key is documented in the comment above the tuple.
    source = inspect.getsource(log_format)
    comment = source[source.index("#: Keys of a guided"):source.index("CLOSED_LOOP_KEYS:")]
    for key in keys:
        assert f"``{key}``" in comment, key


def test_the_ideal_diagram_logs_every_closed_loop_key():
    built = build_guide_diagram(load_scenario("stop-force-ideal"))
    missing = set(CLOSED_LOOP_KEYS) - set(built.log_keys) - ADDED_BY_THE_RUNNER
    assert not missing, missing
    # (test_run.py checks that the logs come out every LOG_PERIOD.)
