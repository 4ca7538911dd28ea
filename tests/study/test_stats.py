"""Tests of the Friedman statistics: by hand, against scipy and scikit-posthocs, and
against the paper's Tables II–VII and the post-hoc p-values of Sec. VI-C."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import scikit_posthocs
from scipy import stats

from guide_diagram.study import data as study_data
from guide_diagram.study import paper_data
from guide_diagram.study import report as study_report
from guide_diagram.study import stats as study_stats

REPO = Path(__file__).resolve().parents[2]
N_PAPER = 15


def test_level_means_average_the_tests_of_each_level():
    values = np.arange(1.0, 19.0).reshape(2, 9)  # column t-1 = test t
    path = study_stats.level_means(values, "path")
    np.testing.assert_allclose(path[0], [2.0, 5.0, 8.0])  # tests 1-3, 4-6, 7-9
    stiffness = study_stats.level_means(values, "stiffness")
    np.testing.assert_allclose(stiffness[0], [(1 + 6 + 8) / 3, (2 + 4 + 9) / 3, (3 + 5 + 7) / 3])
    damping = study_stats.level_means(values, "damping")
    np.testing.assert_allclose(damping[1], np.array([1 + 4 + 7, 2 + 5 + 8, 3 + 6 + 9]) / 3 + 9)


# ----------------------------------------------------------------- Friedman maths


def test_friedman_table_by_hand():
    # Ranks (1, 2, 3) and (1, 3, 2): mean ranks 1, 2.5, 2.5; SS = 2 (1 + 1/4 + 1/4) = 3;
    # SS_total = 2 + 2 = 4; chi2 = 3 / (4 / (2 * 2)) = 3; W = 3 / 4.
    table = study_stats.friedman_table(np.array([[10.0, 20.0, 30.0], [5.0, 9.0, 7.0]]))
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
    table = study_stats.friedman_table(x)
    ref = stats.friedmanchisquare(*x.T)
    assert table.chi2 == pytest.approx(ref.statistic, rel=1e-12)
    assert table.p == pytest.approx(ref.pvalue, rel=1e-10)
    assert table.total_ss == pytest.approx(12 * 3 * 8 / 12)  # n k (k^2 - 1) / 12, no ties
    # scipy's tie correction 1 - sum(t^3 - t) / (n k (k^2 - 1)) is the same statistic.
    ties = rng.integers(1, 4, size=(20, 3)).astype(float)
    assert study_stats.friedman_table(ties).chi2 == pytest.approx(
        stats.friedmanchisquare(*ties.T).statistic, rel=1e-12
    )


def test_posthoc_matches_scikit_posthocs_without_ties():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(15, 3)) + np.array([0.0, 0.8, 0.3])
    table = study_stats.friedman_table(x)
    ref = scikit_posthocs.posthoc_nemenyi_friedman(x).to_numpy()
    np.testing.assert_allclose(table.posthoc, ref, rtol=1e-6, atol=1e-12)


def test_all_tied_factor_gives_nan_and_json_null(tmp_path):
    table = study_stats.friedman_table(np.ones((4, 3)))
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
    np.testing.assert_allclose(study_stats.within_subject_ranks(np.array([[a, b, 1.0]])),
                               [[1.5, 1.5, 3.0]])


# ------------------------------------------------- the paper's Tables II-VII


def _write_csv(data: study_data.StudyData, path: Path) -> Path:
    study_data.write_study_csv(data, path)
    return path


def test_interaction_stiffness_reproduces_table_vii(tmp_path):
    # Sec. VI-C: B2-B0 p 0.0170 and B2-B1 p 0.0004 correspond to mean ranks 2.2, 2.6, 1.2.
    rng = np.random.default_rng(2024)
    sums = {"path": (26.0, 39.0, 25.0), "stiffness": (33.0, 39.0, 18.0),
            "damping": (31.0, 29.0, 30.0)}
    ranks = {f: paper_data.rank_matrix(s, 30.0, N_PAPER, rng) for f, s in sums.items()}
    values = paper_data.continuous_with_rank_structure(ranks, rng)
    assert np.all(values > 0.0) and len(np.unique(values)) == values.size
    subjects = tuple(f"P{i}" for i in range(N_PAPER))
    path = _write_csv(study_data.StudyData(subjects, {"interaction": values}), tmp_path / "d.csv")
    result = study_stats.analyze(path)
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
    study_data.write_study_csv(paper_data.paper_rank_structure_data(seed=11), path)
    return study_stats.analyze(path)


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
        p = study_stats.nemenyi_posthoc(sums / N_PAPER, 25.5 / (2 * N_PAPER), N_PAPER)
        found.add(tuple(sorted(round(float(x), 4) for x in p[np.triu_indices(3, 1)])))
    assert found == {(0.0355, 0.2116, 0.7079)}


def test_shipped_example_data_reproduce_table_vii():
    result = study_stats.analyze(REPO / "experiments" / "data" / "paper_rank_structure.csv")
    for metric, factor, *paper in PAPER_TABLES:
        e = result[metric][factor]
        assert round(e["chi2"], 4) == pytest.approx(paper[2], abs=1e-9), (metric, factor)
        assert round(e["p"], 4) == pytest.approx(paper[3], abs=1e-9), (metric, factor)
