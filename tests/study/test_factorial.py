"""study analyze for any design: the design from the factor columns or the test numbers."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from guide_diagram import cli
from guide_diagram.study.factorial import analyze_study, is_table_one, read_long

PAPER_CSV = Path(__file__).resolve().parents[2] / "experiments" / "data" / \
    "paper_rank_structure.csv"


def _write(path, rows):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def _factorial_rows(interaction=1.0, main=0.0, n=10, seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for s in range(n):
        u = rng.normal()
        for t, (stiff, damp) in enumerate([(a, b) for a in "NU" for b in "DNU"], start=1):
            sa = 1.0 if stiff == "U" else -1.0
            db = {"D": -1.0, "N": 0.0, "U": 1.0}[damp]
            y = 10 + u + main * sa + interaction * sa * db + rng.normal(0.0, 0.5)
            rows.append({"subject": f"S{s:02d}", "test": t, "stiffness": stiff, "damping": damp,
                         "path": "mixed", "interaction": y})
    return rows


def test_paper_csv_keeps_its_files_and_adds_the_art_of_the_main_effects(tmp_path):
    data = read_long(PAPER_CSV)
    assert data.source == "test numbers (Table I)" and is_table_one(data)
    result = analyze_study(PAPER_CSV, tmp_path)
    for name in ("friedman.json", "descriptive.json", "boxplots.png", "interactions.json"):
        assert (tmp_path / name).exists(), name
    assert set(result["control"]) == {"path", "stiffness", "damping"}
    rows = json.loads((tmp_path / "interactions.json").read_text())
    assert {r["effect"] for r in rows} == {"path", "stiffness", "damping"}  # L9: mains only
    assert set(rows[0]) >= {"metric", "effect", "F", "df", "p"}
    assert rows[0]["df"] == [2.0, 28.0]
    text = (tmp_path / "tables.md").read_text()
    assert "stiffness = path:damping" in text and "Aligned rank transform" in text


def test_factor_columns_give_the_design_and_the_interaction(tmp_path):
    _write(tmp_path / "d.csv", _factorial_rows(interaction=1.0, main=0.0))
    data = read_long(tmp_path / "d.csv")
    assert data.names == ["stiffness", "damping"]  # path is constant: not a factor
    result = analyze_study(tmp_path / "d.csv", tmp_path / "out")
    art = {r["effect"]: r for r in json.loads((tmp_path / "out" / "interactions.json")
                                              .read_text())}
    assert art["stiffness:damping"]["p"] < 0.05
    assert art["stiffness"]["p"] > 0.05
    assert art["stiffness:damping"]["df"] == [2.0, 18.0]
    assert set(result["interaction"]) == {"stiffness", "damping"}
    assert json.loads((tmp_path / "out" / "friedman.json").read_text()) == json.loads(
        json.dumps(result))


def test_main_effects_without_interaction_from_the_csv(tmp_path):
    _write(tmp_path / "d.csv", _factorial_rows(interaction=0.0, main=1.0, seed=1))
    analyze_study(tmp_path / "d.csv", tmp_path / "out")
    art = {r["effect"]: r for r in json.loads((tmp_path / "out" / "interactions.json")
                                              .read_text())}
    assert art["stiffness"]["p"] < 0.05 and art["stiffness:damping"]["p"] > 0.05


def test_incomplete_subjects_raise_or_are_left_out(tmp_path):
    rows = _factorial_rows()
    rows[0]["interaction"] = ""
    _write(tmp_path / "d.csv", rows)
    with pytest.raises(ValueError, match="S00"):
        analyze_study(tmp_path / "d.csv", tmp_path / "out")
    analyze_study(tmp_path / "d.csv", tmp_path / "out", drop_incomplete=True)
    assert "Left out (incomplete): interaction: S00" in (tmp_path / "out" / "tables.md").read_text()


def test_cli_study_design_and_analyze(tmp_path, capsys):
    assert cli.main(["study", "design", "--design", "l9", "--factors",
                     "path=A0,A1,A2 stiffness=D,N,U damping=D,N,U"]) == 0
    assert "stiffness confounded with path:damping" in capsys.readouterr().out
    _write(tmp_path / "d.csv", _factorial_rows())
    assert cli.main(["study", "analyze", str(tmp_path / "d.csv"), "--out",
                     str(tmp_path / "o")]) == 0
    assert "interaction: stiffness: p=" in capsys.readouterr().out
    assert cli.main(["study", "design", "--design", "frac", "--factors", "path=A0,A1,A2"]) == 2
