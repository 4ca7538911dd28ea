r"""The paper's statistics (Sec. VI-C): Friedman tests on level means, Nemenyi post-hoc.

Only main effects can be estimated from L9, so for each metric and each factor the
values of each subject are averaged over the three tests at each level (for *Path*:
tests 1–3 for A0, 4–6 for A1, 7–9 for A2). The resulting n × 3 matrix (subjects are
blocks) goes through the Friedman test in the form of MATLAB ``friedman(X, 1)``.
With :math:`r_{ij}` the rank of level j within subject i (ties get average ranks),
:math:`\bar R_j` the mean rank of level j and :math:`\bar R = (k+1)/2`:

.. math::

    SS = n \sum_j (\bar R_j - \bar R)^2, \quad
    SS_{total} = \sum_{ij} (r_{ij} - \bar R)^2, \quad
    SS_{error} = SS_{total} - SS,

    \chi^2 = \frac{SS}{SS_{total} / (n (k-1))}, \quad
    p = P(\chi^2_{k-1} > \chi^2), \quad
    W = \frac{\chi^2}{n (k-1)}

with d.f. :math:`k-1` (levels), :math:`(n-1)(k-1)` (error) and :math:`nk-1` (total),
the numbers of the paper's Tables II–VII (2, 28, 44 for n = 15). The rows (subjects)
source is not listed because its sum of squares is zero (every subject's ranks sum to
k (k+1)/2); its n-1 d.f. make the columns add up: 2 + 28 + 14 = 44. The denominator of
:math:`\chi^2` is the tie-corrected variance of one rank, :math:`k(k+1)/12` without ties.

Post-hoc comparisons (Nemenyi, which is MATLAB's ``multcompare`` with Tukey–Kramer on
the Friedman ranks) use the studentized range with infinite d.f. on the mean ranks:

.. math::

    q_{jl} = \frac{|\bar R_j - \bar R_l|}{\sqrt{\sigma^2 / n}}, \quad
    \sigma^2 = \frac{SS_{total}}{n (k-1)}, \quad
    p_{jl} = P(Q_{k,\infty} > q_{jl})

(``scipy.stats.studentized_range``). The tie-corrected :math:`\sigma^2` is what MATLAB
uses; it is needed to reproduce the paper's Control/Path p = 0.0114 (the Likert data
have ties); without ties it equals :math:`k(k+1)/12`, the textbook Nemenyi test.

Choices where the paper is silent:

* Level averages are compared after rounding to 12 significant digits (relative to the
  subject's largest value), so averages that are equal up to floating-point rounding
  count as ties, as they would on paper.
* When all of a factor's ranks tie (:math:`SS_{total} = 0`), chi-square, p, W and the
  post-hoc p-values are undefined (0 / 0): NaN here, ``null`` in JSON.

Checked against the paper: data built to the rank structure that Tables II–VII imply
(:mod:`guide_diagram.study.paper_data`) reproduce every entry of those tables and the
post-hoc p-values of Sec. VI-C to 4 decimals, except Control B1–B2, printed 0.0335: no
rank sums consistent with Table II (SS 5.4333, SS_total 25.5) give it, and all give
0.0355 (presumably a transposition).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from guide_diagram.study.data import ALL_METRICS, StudyData, load_study_csv
from guide_diagram.study.design import FACTORS, N_LEVELS, StudyTest, l9_design, level_labels

SIGNIFICANCE = 0.05


def level_means(
    values: np.ndarray, factor: str, design: Sequence[StudyTest] | None = None
) -> np.ndarray:
    """(n_subjects, 3): each subject's mean over the tests at each level of ``factor``.

    ``values`` is (n_subjects, n_tests) with column t-1 holding test t of ``design``
    (default :func:`l9_design`).
    """
    design = l9_design() if design is None else design
    values = np.asarray(values, dtype=float)
    if values.ndim != 2 or values.shape[1] != len(design):
        raise ValueError(
            f"values must be (n_subjects, {len(design)}), got shape {values.shape}"
        )
    levels = np.array([t.level(factor) for t in design])
    return np.column_stack([values[:, levels == j].mean(axis=1) for j in range(N_LEVELS)])


def within_subject_ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 1..k within each row (average ranks for ties, up to 12 significant digits)."""
    x = np.asarray(x, dtype=float)
    scale = np.max(np.abs(x), axis=1, keepdims=True)
    scale[scale == 0.0] = 1.0
    return stats.rankdata(np.round(x / scale, 12), axis=1)


@dataclass(frozen=True)
class FriedmanTable:
    """MATLAB ``friedman`` table (reps = 1) plus Kendall's W and Nemenyi post-hoc p-values."""

    ss: float
    df: int
    ms: float
    chi2: float
    p: float
    kendall_w: float
    error_ss: float
    error_df: int
    error_ms: float
    total_ss: float
    total_df: int
    mean_ranks: np.ndarray
    posthoc: np.ndarray  # (k, k) p-values, 1 on the diagonal

    def to_dict(self, labels: Sequence[str]) -> dict:
        """The ``friedman.json`` entry of one factor, levels named by ``labels``."""
        k = len(labels)
        return {
            "ss": self.ss, "df": self.df, "ms": self.ms, "chi2": self.chi2, "p": self.p,
            "kendall_w": self.kendall_w, "error_ss": self.error_ss,
            "error_df": self.error_df, "error_ms": self.error_ms,
            "total_ss": self.total_ss, "total_df": self.total_df,
            "mean_ranks": {lab: float(r) for lab, r in zip(labels, self.mean_ranks, strict=True)},
            "posthoc": {
                f"{labels[j]}-{labels[m]}": float(self.posthoc[j, m])
                for j in range(k) for m in range(j + 1, k)
            },
        }


def nemenyi_posthoc(mean_ranks: np.ndarray, rank_variance: float, n: int) -> np.ndarray:
    """(k, k) p-values of the studentized range (infinite d.f.) on mean-rank differences.

    ``rank_variance`` is the (tie-corrected) variance of one rank, SS_total / (n (k-1)).
    """
    mean_ranks = np.asarray(mean_ranks, dtype=float)
    k = mean_ranks.size
    if rank_variance <= 0.0:
        return np.full((k, k), np.nan)
    q = np.abs(mean_ranks[:, None] - mean_ranks[None, :]) / math.sqrt(rank_variance / n)
    return stats.studentized_range.sf(q, k, np.inf)


def friedman_table(x: np.ndarray) -> FriedmanTable:
    """Friedman test of an (n_subjects, k_levels) matrix, subjects as blocks (see module)."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[0] < 2 or x.shape[1] < 2 or not np.all(np.isfinite(x)):
        raise ValueError(f"x must be a finite (n >= 2, k >= 2) matrix, got shape {x.shape}")
    n, k = x.shape
    ranks = within_subject_ranks(x)
    mean_ranks = ranks.mean(axis=0)
    grand = (k + 1) / 2.0
    ss = float(n * np.sum((mean_ranks - grand) ** 2))
    total_ss = float(np.sum((ranks - grand) ** 2))
    error_ss = total_ss - ss
    df, error_df = k - 1, (n - 1) * (k - 1)
    rank_variance = total_ss / (n * (k - 1))
    chi2 = ss / rank_variance if rank_variance > 0.0 else math.nan
    return FriedmanTable(
        ss=ss, df=df, ms=ss / df, chi2=chi2,
        p=float(stats.chi2.sf(chi2, df)) if math.isfinite(chi2) else math.nan,
        kendall_w=chi2 / (n * (k - 1)),
        error_ss=error_ss, error_df=error_df, error_ms=error_ss / error_df,
        total_ss=total_ss, total_df=n * k - 1,
        mean_ranks=mean_ranks, posthoc=nemenyi_posthoc(mean_ranks, rank_variance, n),
    )


def analyze_data(data: StudyData) -> dict:
    """``{metric: {factor: friedman entry}}`` for the metrics present in ``data``."""
    return {
        metric: {
            f: friedman_table(level_means(data.values[metric], f)).to_dict(level_labels(f))
            for f in FACTORS
        }
        for metric in ALL_METRICS if metric in data.values
    }


def analyze(csv_path: str | Path, drop_incomplete: bool = False) -> dict:
    """The content of ``friedman.json`` for the study CSV at ``csv_path``.

    That is :func:`analyze_data`: per metric with data and per factor, the
    :meth:`FriedmanTable.to_dict` entry. ``drop_incomplete`` as in
    :func:`~guide_diagram.study.data.load_study_csv`.
    """
    return analyze_data(load_study_csv(csv_path, drop_incomplete))


def summary_stats(x: np.ndarray) -> dict:
    """n, mean, std (ddof 1), median, quartiles, IQR, min, max of a 1-D sample."""
    x = np.asarray(x, dtype=float)
    q1, median, q3 = np.percentile(x, [25, 50, 75])
    return {
        "n": int(x.size), "mean": float(x.mean()),
        "std": float(x.std(ddof=1)) if x.size > 1 else math.nan,
        "median": float(median), "q1": float(q1), "q3": float(q3), "iqr": float(q3 - q1),
        "min": float(x.min()), "max": float(x.max()),
    }


def shapiro_wilk(x: np.ndarray) -> dict:
    """Shapiro–Wilk W and p (NaN when n < 3 or the sample is constant)."""
    x = np.asarray(x, dtype=float)
    if x.size < 3 or np.ptp(x) == 0.0:
        return {"w": math.nan, "p": math.nan}
    result = stats.shapiro(x)
    return {"w": float(result.statistic), "p": float(result.pvalue)}


def describe_data(data: StudyData) -> dict:
    """``descriptive.json``: per metric, statistics and Shapiro–Wilk per test and per level.

    Per level, the sample is the subjects' level averages (what the Friedman test uses).
    """
    out = {}
    for metric, values in data.values.items():
        per_test = {str(t): summary_stats(values[:, t - 1]) for t in range(1, 10)}
        normal_test = {str(t): shapiro_wilk(values[:, t - 1]) for t in range(1, 10)}
        per_level, normal_level = {}, {}
        for f in FACTORS:
            means = level_means(values, f)
            for j, lab in enumerate(level_labels(f)):
                per_level[lab] = summary_stats(means[:, j])
                normal_level[lab] = shapiro_wilk(means[:, j])
        out[metric] = {
            "n_subjects": int(values.shape[0]),
            "dropped_subjects": dict(data.dropped),
            "per_test": per_test, "per_level": per_level,
            "shapiro": {"per_test": normal_test, "per_level": normal_level},
        }
    return out
