"""Tests of guide_diagram.sim.outputs: atomic writes (kill -9 mid-write), strict JSON, notes."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np

from guide_diagram.sim import outputs

WRITER = """
import sys, numpy as np
from guide_diagram.sim.outputs import write_npz_atomic
big = np.random.default_rng(1).standard_normal((4_000_000, 3))  # 96 MB, seconds to compress
print("writing", flush=True)
write_npz_atomic(sys.argv[1], {"x": big, "tag": np.array(2)})
print("done", flush=True)
"""


def test_kill_9_while_writing_leaves_the_old_or_the_new_complete_file(tmp_path):
    path = tmp_path / "log.npz"
    outputs.write_npz_atomic(path, {"x": np.arange(5.0), "tag": np.array(1)})
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    for delay in (0.05, 0.5, 1.0):
        proc = subprocess.Popen([sys.executable, "-c", WRITER, str(path)],
                                stdout=subprocess.PIPE, text=True, env=env)
        assert proc.stdout.readline().strip() == "writing"
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        with np.load(path) as data:  # never truncated: one of the two complete files
            tag = int(data["tag"])
            assert tag in (1, 2)
            assert data["x"].shape == ((5,) if tag == 1 else (4_000_000, 3))
    leftovers = [p.name for p in tmp_path.iterdir() if p.name != "log.npz"]
    assert all(name.startswith(".log.npz.") and name.endswith(".tmp") for name in leftovers)


def test_strict_json_and_notes_for_non_finite_numbers(tmp_path):
    summary = {"a": math.nan, "b": {"c": math.inf, "d": 1.0}, "e": [1.0, np.float64("nan")]}
    notes = outputs.non_finite_notes(summary)
    assert [n.split(" ")[0] for n in notes] == ["a", "b.c", "e[1]"]
    assert all("written as null" in n for n in notes)
    outputs.write_json_atomic(tmp_path / "s.json", {**summary, "notes": notes})
    text = (tmp_path / "s.json").read_text()
    data = json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
    assert data["a"] is None and data["b"]["c"] is None and data["e"] == [1.0, None]
    assert oct((tmp_path / "s.json").stat().st_mode & 0o777) != oct(0o600)  # umask, not 0600
