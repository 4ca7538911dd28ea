"""Seeded runs give the same logs value for value: a digest of every logged array.

The digests were recorded before and after the layout move (modules into role
subpackages): identical. A change of behaviour (a new controller, another rate) changes
them on purpose; record the new value in the same commit and say why in its message.
Floats are rounded to 1e-9 before hashing, so the digest does not depend on the last
bits of a platform's libm.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from guide_diagram import load_scenario, simulate


def log_digest(logs: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for key in sorted(logs):
        v = np.asarray(logs[key])
        if v.dtype.kind in "fc":
            v = np.round(v.astype(float), 9)
        h.update(key.encode())
        h.update(np.ascontiguousarray(v).tobytes())
    return h.hexdigest()


CASES = {
    # The paper's stopping test on the ideal base (15 s).
    ("stop-force-ideal", None): "6b66a1947e3425670fd132143c34cdce2b0bdf0e0439246acd7bb604f527741a",
    # The walking robot with observer, camera and user: the first 3 s of study test 2
    # (re-recorded with the default senses, the user on the terrain and p_H = x, y, z).
    ("study-test-2", 3.0): "834a71ce68b1731773d4e886710afef97c475b469f789528f036991fe62d3280",
}


@pytest.mark.parametrize("case", sorted(CASES, key=str), ids=lambda c: c[0])
def test_seeded_run_digest(case):
    name, duration = case
    logs = simulate(load_scenario(name), duration=duration)
    assert log_digest(logs) == CASES[case]


def test_digest_sees_a_change():
    logs = {"t": np.arange(3) * 0.01, "p_B": np.zeros((3, 3))}
    before = log_digest(logs)
    logs["p_B"][1, 0] = 1e-6
    assert log_digest(logs) != before
