"""Tests of guide_diagram.sim.run_folder: output checks, the manifest, the folder lock."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from guide_diagram.sim import run_folder as rf


def test_output_dir_and_file_kinds(tmp_path):
    a_file = tmp_path / "f.txt"
    a_file.write_text("x")
    with pytest.raises(ValueError, match="exists and is not a folder"):
        rf.check_output_dir(a_file)
    with pytest.raises(ValueError, match="is a file, not a folder"):
        rf.check_output_dir(a_file / "sub")
    assert rf.check_output_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    with pytest.raises(ValueError, match="is a folder"):
        rf.check_output_file(tmp_path, "--record")
    with pytest.raises(ValueError, match="is not a folder"):
        rf.check_output_file(a_file / "x.html", "--record")
    rf.check_output_file(tmp_path / "x.html")
    assert not (tmp_path / "new").exists()  # checking creates nothing


def test_foreign_folder_refused_own_folder_cleaned(tmp_path):
    rf.check_run_folder(tmp_path / "fresh")  # does not exist yet: fine
    rf.check_run_folder(tmp_path)  # empty: fine
    (tmp_path / "thesis.tex").write_text("mine")
    with pytest.raises(ValueError, match="did not write.*thesis.tex"):
        rf.check_run_folder(tmp_path)
    run = tmp_path / "run"
    rf.start_writing(run)
    for name in ("log.npz", "summary.json", "passivity.json"):
        (run / name).write_text(name)
    assert rf.finish_writing(run) == ["log.npz", "passivity.json", "summary.json"]
    rf.check_run_folder(run)
    (run / ".log.npz.abcd1234.tmp").write_text("left by a kill -9")  # ours: temporary
    rf.check_run_folder(run)
    rf.start_writing(run)  # a rerun removes everything the earlier run left
    assert sorted(p.name for p in run.iterdir()) == [rf.MANIFEST]
    assert json.loads((run / rf.MANIFEST).read_text())["complete"] is False
    (run / "summary.json").write_text("{}")  # interrupted: files written while locked are ours
    rf.check_run_folder(run)
    rf.finish_writing(run)
    rf.add_to_manifest(run, ["passivity.png"])
    assert rf.read_manifest(run)["files"] == ["passivity.png", "summary.json"]
    (run / "notes.txt").write_text("by hand")
    with pytest.raises(ValueError, match="notes.txt"):
        rf.check_run_folder(run)


def test_lock_refuses_a_second_holder_in_this_and_another_process(tmp_path):
    with rf.locked(tmp_path, "study run"):
        with pytest.raises(ValueError, match="in use by another guide-dog"):
            with rf.locked(tmp_path):
                pass
        code = ("import sys; from guide_diagram.sim import run_folder as rf\n"
                "try:\n    rf.locked(sys.argv[1]).__enter__()\n"
                "except ValueError:\n    sys.exit(7)\n")
        other = subprocess.run([sys.executable, "-c", code, str(tmp_path)])
        assert other.returncode == 7
    with rf.locked(tmp_path):  # released
        pass
