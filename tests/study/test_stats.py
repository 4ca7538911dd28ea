"""Tests of the study design and statistics against the paper's Table I and Tables II–VII."""

from __future__ import annotations

import csv
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import scikit_posthocs
from scipy import stats

from guide_diagram.study import stats as study
from guide_diagram.study import report as study_report

REPO = Path(__file__).resolve().parents[1]
N_PAPER = 15

# --------------------------------------------------------------------------- design


def test_l9_design_is_table_i():
    design = study.l9_design()
    assert [t.test for t in design] == list(range(1, 10))
    assert [t.label for t in design] == [
        "A0B0C0", "A0B1C1", "A0B2C2", "A1B1C0", "A1B2C1",
        "A1B0C2", "A2B2C0", "A2B0C1", "A2B1C2",
    ]
    # Table I, test 4: curve, constant stiffness, damping eq. 3 (increasing downhill).
    t4 = design[3]
    assert (t4.path_name, t4.stiffness_policy, t4.damping_policy) == ("curve", "N", "D")
    # Test 7: uphill, stiffness eq. 2 (increasing uphill), damping eq. 3.
    t7 = design[6]
    assert (t7.path_name, t7.stiffness_policy, t7.damping_policy) == ("uphill", "U", "D")
    assert [t.path_name for t in design[:3]] == ["downhill"] * 3


def test_designs_are_orthogonal_and_full_factorial_is_complete():
    assert study.check_orthogonal(study.l9_design())
    full = study.full_factorial_design()
    assert len(full) == 27
    assert len({t.label for t in full}) == 27
    assert [t.test for t in full] == list(range(1, 28))
    assert study.check_orthogonal(full)


def test_check_orthogonal_rejects_unbalanced_designs():
    broken = study.design_matrix(study.l9_design())
    broken[0, 2] = 1  # test 1 becomes A0B0C1: the (A0, C1) pair now appears twice
    assert not study.check_orthogonal(broken)
    assert not study.check_orthogonal(study.full_factorial_design()[:9])  # only A0


def test_level_means_average_the_tests_of_each_level():
    values = np.arange(1.0, 19.0).reshape(2, 9)  # column t-1 = test t
    path = study.level_means(values, "path")
    np.testing.assert_allclose(path[0], [2.0, 5.0, 8.0])  # tests 1-3, 4-6, 7-9
    stiffness = study.level_means(values, "stiffness")
    np.testing.assert_allclose(stiffness[0], [(1 + 6 + 8) / 3, (2 + 4 + 9) / 3, (3 + 5 + 7) / 3])
    damping = study.level_means(values, "damping")
    np.testing.assert_allclose(damping[1], np.array([1 + 4 + 7, 2 + 5 + 8, 3 + 6 + 9]) / 3 + 9)


# ----------------------------------------------------------------- Friedman maths


def test_friedman_table_by_hand():
    # Ranks (1, 2, 3) and (1, 3, 2): mean ranks 1, 2.5, 2.5; SS = 2 (1 + 1/4 + 1/4) = 3;
    # SS_total = 2 + 2 = 4; chi2 = 3 / (4 / (2 * 2)) = 3; W = 3 / 4.
    table = study.friedman_table(np.array([[10.0, 20.0, 30.0], [5.0, 9.0, 7.0]]))
    assert table.ss == pytest.approx(3.0)
    assert table.total_ss == pytest.approx(4.0)
    assert table.error_ss == pytest.approx(1.0)
    assert (table.df, table.error_df, table.total_df) == (2, 2, 5)
    assert table.ms == pytest.approx(1.5)
    assert table.error_ms == pytest.approx(0.5)
    assert table.chi2 == pytest.approx(3.0)
    assert table.p == pytest.approx(math.exp(-1.5))  # chi2(2) survival = exp(-x / 2)
    assert table.kendall_w == pytest.approx(0.75)
    np.testing.assert_allclose(table.mean_ranks, [1.0, 2.5, 2.5])


def test_friedman_matches_scipy_without_and_with_ties():
    rng = np.random.default_rng(7)
    x = rng.normal(size=(12, 3)) + np.array([0.0, 0.4, 0.9])
    table = study.friedman_table(x)
    ref = stats.friedmanchisquare(*x.T)
    assert table.chi2 == pytest.approx(ref.statistic, rel=1e-12)
    assert table.p == pytest.approx(ref.pvalue, rel=1e-10)
    assert table.total_ss == pytest.approx(12 * 3 * 8 / 12)  # n k (k^2 - 1) / 12, no ties
    # scipy's tie correction 1 - sum(t^3 - t) / (n k (k^2 - 1)) is the same statistic.
    ties = rng.integers(1, 4, size=(20, 3)).astype(float)
    assert study.friedman_table(ties).chi2 == pytest.approx(
        stats.friedmanchisquare(*ties.T).statistic, rel=1e-12
    )


def test_posthoc_matches_scikit_posthocs_without_ties():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(15, 3)) + np.array([0.0, 0.8, 0.3])
    table = study.friedman_table(x)
    ref = scikit_posthocs.posthoc_nemenyi_friedman(x).to_numpy()
    np.testing.assert_allclose(table.posthoc, ref, rtol=1e-6, atol=1e-12)


def test_all_tied_factor_gives_nan_and_json_null(tmp_path):
    table = study.friedman_table(np.ones((4, 3)))
    assert table.ss == 0.0 and table.total_ss == 0.0
    assert math.isnan(table.chi2) and math.isnan(table.p)
    assert np.all(np.isnan(table.posthoc))
    study_report.write_json(table.to_dict(("A0", "A1", "A2")), tmp_path / "x.json")
    loaded = json.loads((tmp_path / "x.json").read_text())
    assert loaded["chi2"] is None and loaded["posthoc"]["A0-A1"] is None


def test_equal_level_means_up_to_rounding_are_ties():
    # 0.1 + 0.2 + 0.3 and 0.3 + 0.2 + 0.1 differ in the last bit in floating point.
    a = (0.1 + 0.2 + 0.3) / 3
    b = (0.3 + 0.2 + 0.1) / 3
    assert a != b
    np.testing.assert_allclose(study.within_subject_ranks(np.array([[a, b, 1.0]])),
                               [[1.5, 1.5, 3.0]])


# ------------------------------------------------- the paper's Tables II-VII


def _write_csv(data: study.StudyData, path: Path) -> Path:
    study.write_study_csv(data, path)
    return path


def test_interaction_stiffness_reproduces_table_vii(tmp_path):
    # Sec. VI-C: B2-B0 p 0.0170 and B2-B1 p 0.0004 correspond to mean ranks 2.2, 2.6, 1.2.
    rng = np.random.default_rng(2024)
    sums = {"path": (26.0, 39.0, 25.0), "stiffness": (33.0, 39.0, 18.0),
            "damping": (31.0, 29.0, 30.0)}
    ranks = {f: study.rank_matrix(s, 30.0, N_PAPER, rng) for f, s in sums.items()}
    values = study.continuous_with_rank_structure(ranks, rng)
    assert np.all(values > 0.0) and len(np.unique(values)) == values.size
    subjects = tuple(f"P{i}" for i in range(N_PAPER))
    path = _write_csv(study.StudyData(subjects, {"interaction": values}), tmp_path / "d.csv")
    result = study.analyze(path)
    assert set(result) == {"interaction"}
    e = result["interaction"]["stiffness"]
    assert e["mean_ranks"] == pytest.approx({"B0": 2.2, "B1": 2.6, "B2": 1.2})
    for key, paper in [("ss", 15.6), ("ms", 7.8), ("chi2", 15.6), ("p", 0.0004),
                       ("kendall_w", 0.52), ("error_ss", 14.4), ("error_ms", 0.5143),
                       ("total_ss", 30.0)]:
        assert round(e[key], 4) == pytest.approx(paper, abs=1e-9), key
    assert (e["df"], e["error_df"], e["total_df"]) == (2, 28, 44)
    assert round(e["posthoc"]["B0-B2"], 4) == pytest.approx(0.0170)
    assert round(e["posthoc"]["B1-B2"], 4) == pytest.approx(0.0004)
    path_entry = result["interaction"]["path"]
    assert round(path_entry["posthoc"]["A0-A1"], 4) == pytest.approx(0.0464)
    assert round(path_entry["posthoc"]["A1-A2"], 4) == pytest.approx(0.0285)


# Tables II-VII: (metric, factor, SS, MS, chi2, p, W, error SS, error MS, total SS).
PAPER_TABLES = [
    ("control", "path", 7.2333, 3.6167, 8.5098, 0.0142, 0.2837, 18.2667, 0.6524, 25.5),
    ("control", "stiffness", 5.4333, 2.7167, 6.3922, 0.0409, 0.2131, 20.0667, 0.7167, 25.5),
    ("control", "damping", 3.2333, 1.6167, 3.5273, 0.1714, 0.1176, 24.2667, 0.8667, 27.5),
    ("fatigue", "path", 1.4333, 0.7167, 2.7742, 0.2498, 0.0925, 14.0667, 0.5024, 15.5),
    ("fatigue", "stiffness", 1.6333, 0.8167, 4.2609, 0.1188, 0.1420, 9.8667, 0.3524, 11.5),
    ("fatigue", "damping", 1.2333, 0.6167, 2.9600, 0.2276, 0.0987, 11.2667, 0.4024, 12.5),
    ("safety", "path", 5.7000, 2.8500, 6.3333, 0.0421, 0.2111, 21.3000, 0.7607, 27.0),
    ("safety", "stiffness", 4.1333, 2.0667, 5.3913, 0.0675, 0.1797, 18.8667, 0.6738, 23.0),
    ("safety", "damping", 1.7333, 0.8667, 2.3636, 0.3067, 0.0788, 20.2667, 0.7238, 22.0),
    ("aggressiveness", "path", 0.7000, 0.3500, 0.7368, 0.6918, 0.0246, 27.8000, 0.9929, 28.5),
    ("aggressiveness", "stiffness", 7.6, 3.8, 9.12, 0.0105, 0.3040, 17.4000, 0.6214, 25.0),
    ("aggressiveness", "damping", 1.2, 0.6, 1.3091, 0.5197, 0.0436, 26.3000, 0.9393, 27.5),
    ("frustration", "path", 1.3000, 0.6500, 2.0526, 0.3583, 0.0684, 17.7000, 0.6321, 19.0),
    ("frustration", "stiffness", 0.0333, 0.0167, 0.0541, 0.9733, 0.0018, 18.4667, 0.6595, 18.5),
    ("frustration", "damping", 0.0333, 0.0167, 0.0513, 0.9747, 0.0017, 19.4667, 0.6952, 19.5),
    ("interaction", "path", 8.1333, 4.0667, 8.1333, 0.0171, 0.2711, 21.8667, 0.7810, 30.0),
    ("interaction", "stiffness", 15.6, 7.8, 15.6, 0.0004, 0.5200, 14.4000, 0.5143, 30.0),
    ("interaction", "damping", 0.1333, 0.0667, 0.1333, 0.9355, 0.0044, 29.8667, 1.0667, 30.0),
]

# Sec. VI-C post-hoc p-values. Control B1-B2 is printed 0.0335 in the paper, but Table
# II (SS 5.4333, SS_total 25.5) admits only rank sums whose largest difference gives
# 0.0355 (see test_control_stiffness_posthoc_of_table_ii); we take it as a transposition.
PAPER_POSTHOC = [
    ("control", "path", "A0-A1", 0.0114),
    ("control", "stiffness", "B1-B2", 0.0355),
    ("safety", "path", "A1-A2", 0.0545),
    ("aggressiveness", "stiffness", "B1-B2", 0.0076),
    ("interaction", "path", "A0-A1", 0.0464),
    ("interaction", "path", "A1-A2", 0.0285),
    ("interaction", "stiffness", "B0-B2", 0.0170),
    ("interaction", "stiffness", "B1-B2", 0.0004),
]


@pytest.fixture(scope="module")
def paper_result(tmp_path_factory) -> dict:
    """analyze() of a CSV file built (seeded) to the rank structure of Tables II-VII."""
    path = tmp_path_factory.mktemp("paper") / "paper.csv"
    study.write_study_csv(study.paper_rank_structure_data(seed=11), path)
    return study.analyze(path)


@pytest.mark.parametrize("row", PAPER_TABLES, ids=[f"{r[0]}-{r[1]}" for r in PAPER_TABLES])
def test_tables_ii_to_vii(paper_result, row):
    metric, factor, *paper = row
    e = paper_result[metric][factor]
    keys = ("ss", "ms", "chi2", "p", "kendall_w", "error_ss", "error_ms", "total_ss")
    for key, expected in zip(keys, paper, strict=True):
        assert round(e[key], 4) == pytest.approx(expected, abs=1e-9), key
    assert (e["df"], e["error_df"], e["total_df"]) == (2, 28, 44)


@pytest.mark.parametrize("metric, factor, pair, paper", PAPER_POSTHOC)
def test_posthoc_of_sec_vi_c(paper_result, metric, factor, pair, paper):
    assert round(paper_result[metric][factor]["posthoc"][pair], 4) == pytest.approx(paper)


def test_control_stiffness_posthoc_of_table_ii():
    # Every integer-or-half rank-sum vector (sums 90) with SS = 5.4333 and SS_total 25.5:
    # the set of post-hoc p-values is the same for all, and holds 0.0355, not 0.0335.
    found = set()
    for a2, b2 in itertools.product(range(30, 151), repeat=2):  # doubled rank sums
        sums = np.array([a2, b2, 180 - a2 - b2]) / 2.0
        if sums[2] < 15 or sums[2] > 45:
            continue
        if round(N_PAPER * np.sum((sums / N_PAPER - 2.0) ** 2), 4) != 5.4333:
            continue
        p = study.nemenyi_posthoc(sums / N_PAPER, 25.5 / (2 * N_PAPER), N_PAPER)
        found.add(tuple(sorted(round(float(x), 4) for x in p[np.triu_indices(3, 1)])))
    assert found == {(0.0355, 0.2116, 0.7079)}


def test_ties_in_continuous_data_reproduce_control_path():
    rng = np.random.default_rng(5)
    ranks = {f: study.rank_matrix(*study.PAPER_RANK_SUMS["control"][f], N_PAPER, rng)
             for f in study.FACTORS}
    values = study.continuous_with_rank_structure(ranks, rng)
    table = study.friedman_table(study.level_means(values, "path"))
    assert round(table.total_ss, 4) == 25.5
    assert round(table.chi2, 4) == 8.5098


def test_shipped_example_data_reproduce_table_vii():
    result = study.analyze(REPO / "experiments" / "data" / "paper_rank_structure.csv")
    for metric, factor, *paper in PAPER_TABLES:
        e = result[metric][factor]
        assert round(e["chi2"], 4) == pytest.approx(paper[2], abs=1e-9), (metric, factor)
        assert round(e["p"], 4) == pytest.approx(paper[3], abs=1e-9), (metric, factor)


def test_rank_matrix_rejects_infeasible_target():
    with pytest.raises(ValueError, match="no rank matrix"):
        study.rank_matrix((30.0, 30.0, 30.0), 1.0, N_PAPER, np.random.default_rng(0))
    with pytest.raises(ValueError, match="rank_sums"):
        study.rank_matrix((30.0, 30.0, 31.0), 30.0, N_PAPER, np.random.default_rng(0))


# ------------------------------------------------------------------ validation


def _rows(n_subjects: int = 3) -> list[dict[str, str]]:
    rng = np.random.default_rng(0)
    return [
        {"subject": f"s{s}", "test": str(t),
         **{m: str(int(rng.integers(1, 6))) for m in study.LIKERT_METRICS},
         "interaction": f"{rng.uniform(5, 30):.3f}"}
        for s in range(1, n_subjects + 1) for t in range(1, 10)
    ]


def _write(tmp_path: Path, rows: list[dict[str, str]], columns=study.CSV_COLUMNS) -> Path:
    path = tmp_path / "study.csv"
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        for r in rows:
            writer.writerow([r.get(c, "") for c in columns])
    return path


def _line(rows: list[dict[str, str]], subject: str, test: int) -> int:
    """1-based file line of a row (the header is line 1)."""
    return 2 + next(i for i, r in enumerate(rows) if r["subject"] == subject
                    and r["test"] == str(test))


def test_valid_file_loads_with_extra_columns(tmp_path):
    rows = _rows()
    for r in rows:
        r["fell"] = "False"
    path = _write(tmp_path, rows, (*study.CSV_COLUMNS, "fell"))
    data = study.load_study_csv(path)
    assert data.subjects == ("s1", "s2", "s3")
    assert set(data.values) == set(study.METRICS)
    assert data.values["interaction"][1, 4] == pytest.approx(float(rows[9 + 4]["interaction"]))


def test_missing_column(tmp_path):
    path = _write(tmp_path, _rows(), [c for c in study.CSV_COLUMNS if c != "safety"])
    with pytest.raises(ValueError, match=r"study\.csv: line 1: missing column.*'safety'"):
        study.load_study_csv(path)


def test_duplicate_pair(tmp_path):
    rows = _rows()
    rows[5]["test"] = "5"  # s1 now has test 5 twice (lines 6 and 7), and lacks test 6
    path = _write(tmp_path, rows)
    with pytest.raises(ValueError, match=r"line 7, column 'test': duplicate \(subject 's1', "
                                         r"test 5\), first given on line 6"):
        study.load_study_csv(path)


def test_missing_pair(tmp_path):
    rows = [r for r in _rows() if not (r["subject"] == "s2" and r["test"] in ("4", "9"))]
    with pytest.raises(ValueError, match=r"column 'test': subject 's2' .* missing test\(s\) "
                                         r"\[4, 9\]"):
        study.load_study_csv(_write(tmp_path, rows))


@pytest.mark.parametrize("bad", ["0", "10", "x", "2.5", ""])
def test_unknown_test(tmp_path, bad):
    rows = _rows()
    rows[12]["test"] = bad
    with pytest.raises(ValueError, match=rf"line 14, column 'test': unknown test '{bad}'"):
        study.load_study_csv(_write(tmp_path, rows))


@pytest.mark.parametrize("bad", ["0", "6", "2.5", "abc", "-1"])
def test_bad_likert(tmp_path, bad):
    rows = _rows()
    rows[20]["aggressiveness"] = bad
    line = _line(rows, "s3", 3)
    with pytest.raises(ValueError, match=rf"line {line}, column 'aggressiveness': Likert "
                                         rf"answer must be an integer 1-5, got '{bad}'"):
        study.load_study_csv(_write(tmp_path, rows))


def test_likert_written_as_float_is_accepted(tmp_path):
    rows = _rows()
    rows[0]["control"] = "4.0"
    assert study.load_study_csv(_write(tmp_path, rows)).values["control"][0, 0] == 4.0


@pytest.mark.parametrize("bad", ["abc", "inf", "-0.5", "1e400"])
def test_bad_interaction(tmp_path, bad):
    rows = _rows()
    rows[3]["interaction"] = bad
    with pytest.raises(ValueError, match=rf"line 5, column 'interaction': .*got '{bad}'"):
        study.load_study_csv(_write(tmp_path, rows))


def test_nan_interaction_is_a_missing_value(tmp_path):
    rows = _rows()
    rows[3]["interaction"] = "NaN"
    with pytest.raises(ValueError, match=r"column 'interaction': empty on line\(s\) \[5\]"):
        study.load_study_csv(_write(tmp_path, rows))


def test_drop_incomplete_leaves_out_subjects(tmp_path):
    rows = _rows(4)
    rows[3]["interaction"] = "nan"  # s1, line 5
    rows = [r for r in rows if not (r["subject"] == "s3" and r["test"] == "2")]
    path = _write(tmp_path, rows)
    data = study.load_study_csv(path, drop_incomplete=True)
    assert data.subjects == ("s2", "s4")
    assert data.dropped == {"s1": "empty 'interaction' on line 5",
                            "s3": "missing test(s) [2]"}
    assert data.values["interaction"].shape == (2, 9)
    out = tmp_path / "out"
    study.write_analysis(path, out, drop_incomplete=True)
    assert "s3: missing test(s) [2]" in (out / "tables.md").read_text()
    descriptive = json.loads((out / "descriptive.json").read_text())
    assert descriptive["control"]["dropped_subjects"]["s1"] == "empty 'interaction' on line 5"
    rows = [r for r in rows if r["subject"] not in ("s2", "s4")]
    with pytest.raises(ValueError, match=r"0 subject\(s\) found after dropping 2 incomplete"):
        study.load_study_csv(_write(tmp_path, rows), drop_incomplete=True)


def test_byte_order_mark_is_accepted(tmp_path):
    path = _write(tmp_path, _rows())
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    assert study.load_study_csv(path).subjects == ("s1", "s2", "s3")


def test_fewer_than_two_subjects(tmp_path):
    with pytest.raises(ValueError, match=r"column 'subject': 1 subject\(s\).* at least 2"):
        study.load_study_csv(_write(tmp_path, _rows(1)))


def test_partially_empty_metric_names_rows(tmp_path):
    rows = _rows()
    rows[2]["fatigue"] = ""
    rows[10]["fatigue"] = ""
    with pytest.raises(ValueError, match=r"column 'fatigue': empty on line\(s\) \[4, 12\]"):
        study.load_study_csv(_write(tmp_path, rows))


def test_empty_questionnaire_columns_are_skipped(tmp_path):
    rows = _rows()
    for r in rows:
        for m in study.LIKERT_METRICS:
            r[m] = ""
    result = study.analyze(_write(tmp_path, rows))
    assert set(result) == {"interaction"}
    assert set(result["interaction"]) == set(study.FACTORS)


def test_all_metrics_empty_and_empty_file(tmp_path):
    rows = _rows()
    for r in rows:
        for m in study.METRICS:
            r[m] = ""
    with pytest.raises(ValueError, match="every metric column"):
        study.load_study_csv(_write(tmp_path, rows))
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    with pytest.raises(ValueError, match=r"empty\.csv: empty file"):
        study.load_study_csv(empty)


def test_wrong_field_count(tmp_path):
    path = _write(tmp_path, _rows())
    lines = path.read_text().splitlines()
    lines[3] += ",extra"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"line 4: 9 fields, the header has 8"):
        study.load_study_csv(path)


# ---------------------------------------------------------------------- report


def test_write_analysis_files(tmp_path):
    csv_path = tmp_path / "paper.csv"
    study.write_study_csv(study.paper_rank_structure_data(seed=2, metrics=["interaction",
                                                                            "control"]),
                          csv_path)
    out = tmp_path / "out"
    result = study.write_analysis(csv_path, out)
    loaded = json.loads((out / "friedman.json").read_text())
    assert set(loaded) == {"control", "interaction"}
    assert loaded["interaction"]["stiffness"]["chi2"] == pytest.approx(
        result["interaction"]["stiffness"]["chi2"])
    tables = (out / "tables.md").read_text()
    assert "| Stiffness * | 15.6000 | 2 | 7.8000 | 15.6000 | 0.0004 | 0.5200 |" in tables
    assert "| Error | 14.4000 | 28 | 0.5143 | | | |" in tables
    assert "| Total | 30.0000 | 44 | | | | |" in tables
    assert "| Stiffness | B0 2.2000, B1 2.6000, B2 1.2000 | B1-B2 | 0.0004 * |" in tables
    assert (out / "boxplots.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    descriptive = json.loads((out / "descriptive.json").read_text())
    data = study.load_study_csv(csv_path)
    d = descriptive["interaction"]
    assert d["per_test"]["4"]["mean"] == pytest.approx(data.values["interaction"][:, 3].mean())
    assert d["per_test"]["4"]["median"] == pytest.approx(
        np.median(data.values["interaction"][:, 3]))
    a1 = study.level_means(data.values["interaction"], "path")[:, 1]
    assert d["per_level"]["A1"]["std"] == pytest.approx(a1.std(ddof=1))
    q1, q3 = np.percentile(a1, [25, 75])
    assert d["per_level"]["A1"]["iqr"] == pytest.approx(q3 - q1)
    assert d["shapiro"]["per_level"]["A1"]["p"] == pytest.approx(stats.shapiro(a1).pvalue)


def test_nothing_significant_still_writes_a_figure(tmp_path):
    rng = np.random.default_rng(0)
    ranks = {f: study.rank_matrix((12.0, 12.0, 12.0), 12.0, 6, rng) for f in study.FACTORS}
    data = study.StudyData(tuple(f"s{i}" for i in range(6)),
                           {"interaction": study.continuous_with_rank_structure(ranks, rng)})
    result = study.analyze_data(data)
    assert result["interaction"]["path"]["chi2"] == pytest.approx(0.0, abs=1e-12)
    assert study_report.significant_pairs(result) == []
    study_report.plot_boxplots(data, result, tmp_path / "b.png")
    assert (tmp_path / "b.png").read_bytes()[:4] == b"\x89PNG"


def test_stars_follow_fig_5_legend():
    assert study_report.stars(0.0004) == "***"
    assert study_report.stars(0.0005) == "*"
    assert study_report.stars(0.0499) == "*"
    assert study_report.stars(0.05) == ""
    assert study_report.stars(float("nan")) == ""
