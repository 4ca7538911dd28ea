r"""The human-subject study: the L9 design and the paper's statistics (Sec. VI-B, VI-C).

Design (Sec. VI-B, Table I)
---------------------------
Three factors with three levels each: *Path* A (A0 downhill, A1 curve, A2 uphill),
*Stiffness* B and *Damping* C (level 0 = policy ``"D"``, increasing downhill, eq. 3;
level 1 = ``"N"``, constant; level 2 = ``"U"``, increasing uphill, eq. 2). The paper
runs the 9 tests of the Taguchi L9 array (:func:`l9_design`); the 27-run full factorial
comes from pyDOE3 (:func:`full_factorial_design`). Both are orthogonal: every pair of
columns holds every pair of levels equally often (:func:`check_orthogonal`).

Statistics (Sec. VI-C)
----------------------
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
* A questionnaire (or interaction) column that is entirely empty is skipped (a simulated
  study fills only ``interaction``); a partially empty one (empty or ``nan`` cells) is an
  error, or, with ``drop_incomplete=True``, the subjects concerned are left out.
* Likert answers may be written ``3`` or ``3.0``; anything else non-integral is an error.
  ``interaction`` (mean force norm, N) must be finite and >= 0.

Checked against the paper: data built to the rank structure that Tables II–VII imply
reproduce every entry of those tables and the post-hoc p-values of Sec. VI-C to 4
decimals, except Control B1–B2, printed 0.0335: no rank sums consistent with Table II
(SS 5.4333, SS_total 25.5) give it, and all give 0.0355 (presumably a transposition).

Synthetic data (:func:`paper_rank_structure_data`) to the rank structure that Tables
II–VII imply (:data:`PAPER_RANK_SUMS`) lets the tests and users check the analysis
against the paper's numbers.
"""

from __future__ import annotations

import csv
import functools
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats

FACTORS: tuple[str, ...] = ("path", "stiffness", "damping")
FACTOR_PREFIX: dict[str, str] = {"path": "A", "stiffness": "B", "damping": "C"}
PATH_NAMES: tuple[str, ...] = ("downhill", "curve", "uphill")
# Stiffness / damping level -> policy letter of policies.scaling_factor (eq. 2-3).
POLICY_LETTERS: tuple[str, ...] = ("D", "N", "U")
LIKERT_METRICS: tuple[str, ...] = (
    "control", "fatigue", "safety", "aggressiveness", "frustration",
)
METRICS: tuple[str, ...] = (*LIKERT_METRICS, "interaction")
CSV_COLUMNS: tuple[str, ...] = ("subject", "test", *METRICS)
N_LEVELS = 3
SIGNIFICANCE = 0.05


# --------------------------------------------------------------------------- design


@dataclass(frozen=True)
class StudyTest:
    """One test (row) of a study design: factor levels 0..2 for Path, Stiffness, Damping."""

    test: int
    path: int
    stiffness: int
    damping: int

    @property
    def label(self) -> str:
        """Levels as in Table I, e.g. ``"A1B2C0"``."""
        return f"A{self.path}B{self.stiffness}C{self.damping}"

    @property
    def path_name(self) -> str:
        """``"downhill"``, ``"curve"`` or ``"uphill"``."""
        return PATH_NAMES[self.path]

    @property
    def stiffness_policy(self) -> str:
        """Policy letter ("D", "N", "U") for the stiffness scaling factor."""
        return POLICY_LETTERS[self.stiffness]

    @property
    def damping_policy(self) -> str:
        """Policy letter ("D", "N", "U") for the damping scaling factor."""
        return POLICY_LETTERS[self.damping]

    def level(self, factor: str) -> int:
        """Level (0..2) of ``factor`` in {"path", "stiffness", "damping"}."""
        if factor not in FACTORS:
            raise ValueError(f"factor must be one of {FACTORS}, got {factor!r}")
        return int(getattr(self, factor))


_L9_LEVELS = (
    (0, 0, 0), (0, 1, 1), (0, 2, 2),
    (1, 1, 0), (1, 2, 1), (1, 0, 2),
    (2, 2, 0), (2, 0, 1), (2, 1, 2),
)


def l9_design() -> tuple[StudyTest, ...]:
    """Table I of the paper: tests 1–9 of the L9 array with their A, B, C levels."""
    return tuple(StudyTest(i + 1, *levels) for i, levels in enumerate(_L9_LEVELS))


def full_factorial_design() -> tuple[StudyTest, ...]:
    """All 27 combinations (pyDOE3 ``fullfact``), Path slowest, Damping fastest."""
    import pyDOE3

    runs = pyDOE3.fullfact([N_LEVELS] * 3).astype(int)  # first column varies fastest
    return tuple(
        StudyTest(i + 1, path=int(r[2]), stiffness=int(r[1]), damping=int(r[0]))
        for i, r in enumerate(runs)
    )


def design_matrix(design: Sequence[StudyTest]) -> np.ndarray:
    """Levels as an (n_tests, 3) int array, columns Path, Stiffness, Damping."""
    return np.array([[t.path, t.stiffness, t.damping] for t in design], dtype=int)


def check_orthogonal(
    design: Sequence[StudyTest] | np.ndarray, n_levels: Sequence[int] | None = None
) -> bool:
    """True when every pair of columns holds every pair of their levels equally often.

    Levels are coded 0..L-1; ``n_levels`` gives L per column (default 3 for a sequence
    of :class:`StudyTest`, else the largest code + 1), so a level that never occurs
    makes the design unbalanced.
    """
    is_tests = len(design) > 0 and isinstance(design[0], StudyTest)
    matrix = design_matrix(design) if is_tests else np.asarray(design, dtype=int)
    if matrix.ndim != 2 or matrix.shape[0] == 0 or np.any(matrix < 0):
        raise ValueError(f"design must be a non-empty 2-D array of levels >= 0, got {matrix}")
    if n_levels is None:
        n_levels = [N_LEVELS] * 3 if is_tests else list(matrix.max(axis=0) + 1)
    if len(n_levels) != matrix.shape[1] or np.any(matrix >= np.asarray(n_levels)):
        raise ValueError(f"n_levels must give, per column, more levels than used: {n_levels}")
    for i, j in itertools.combinations(range(matrix.shape[1]), 2):
        counts = np.zeros((n_levels[i], n_levels[j]), dtype=int)
        np.add.at(counts, (matrix[:, i], matrix[:, j]), 1)
        if np.any(counts != counts.flat[0]):
            return False
    return True


def level_labels(factor: str) -> tuple[str, ...]:
    """``("A0", "A1", "A2")`` for Path and so on."""
    return tuple(f"{FACTOR_PREFIX[factor]}{j}" for j in range(N_LEVELS))


# ------------------------------------------------------------------------ data I/O


@dataclass(frozen=True)
class StudyData:
    """Validated study data: ``values[metric]`` is (n_subjects, 9), column t-1 = test t.

    Metrics whose column was entirely empty are absent from ``values``; ``dropped``
    lists the incomplete subjects left out (``load_study_csv(drop_incomplete=True)``).
    """

    subjects: tuple[str, ...]
    values: dict[str, np.ndarray]
    source: str = "<memory>"
    dropped: dict[str, str] = field(default_factory=dict)  # subject -> why it was left out


def _cell_error(path: str, line: int, column: str, message: str) -> ValueError:
    return ValueError(f"{path}: line {line}, column '{column}': {message}")


def _parse_int(text: str) -> int | None:
    """Integer value of ``"3"`` or ``"3.0"``; None when the text is not an integer."""
    try:
        value = float(text)
    except ValueError:
        return None
    if not math.isfinite(value) or value != int(value):
        return None
    return int(value)


def _parse_metric(path: str, line: int, metric: str, text: str) -> float:
    if metric in LIKERT_METRICS:
        value = _parse_int(text)
        if value is None or not 1 <= value <= 5:
            raise _cell_error(
                path, line, metric, f"Likert answer must be an integer 1-5, got {text!r}"
            )
        return float(value)
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value < 0.0:
        raise _cell_error(
            path, line, metric, f"interaction must be a finite number >= 0 (N), got {text!r}"
        )
    return value


def _read_rows(path: str) -> tuple[dict[str, int], list[tuple[int, list[str]]]]:
    """Header column index and (line number, stripped fields) of the non-blank rows."""
    with open(path, newline="", encoding="utf-8-sig") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            raise ValueError(f"{path}: empty file, expected a header {','.join(CSV_COLUMNS)}")
        names = [h.strip() for h in header]
        duplicated = sorted({n for n in names if names.count(n) > 1 and n})
        if duplicated:
            raise ValueError(f"{path}: line 1: duplicate column(s) {duplicated}")
        missing = [c for c in CSV_COLUMNS if c not in names]
        if missing:
            raise ValueError(
                f"{path}: line 1: missing column(s) {missing}; required {list(CSV_COLUMNS)}"
            )
        rows = []
        for fields in reader:
            if not any(x.strip() for x in fields):
                continue
            if len(fields) != len(names):
                raise ValueError(
                    f"{path}: line {reader.line_num}: {len(fields)} fields, "
                    f"the header has {len(names)}"
                )
            rows.append((reader.line_num, [x.strip() for x in fields]))
    return {n: i for i, n in enumerate(names)}, rows


def _index_rows(
    path: str, col: dict[str, int], rows: list[tuple[int, list[str]]]
) -> dict[tuple[str, int], tuple[int, list[str]]]:
    """(subject, test) -> (line, fields), checking subject, test and duplicates."""
    cells: dict[tuple[str, int], tuple[int, list[str]]] = {}
    for line, fields in rows:
        subject, test_text = fields[col["subject"]], fields[col["test"]]
        if not subject:
            raise _cell_error(path, line, "subject", "empty subject id")
        test = _parse_int(test_text)
        if test is None or not 1 <= test <= 9:
            raise _cell_error(
                path, line, "test", f"unknown test {test_text!r}, tests are 1-9 (Table I)"
            )
        if (subject, test) in cells:
            first = cells[(subject, test)][0]
            raise _cell_error(
                path, line, "test",
                f"duplicate (subject {subject!r}, test {test}), first given on line {first}",
            )
        cells[(subject, test)] = (line, fields)
    return cells


def _is_missing(text: str) -> bool:
    """An empty cell, or ``nan`` / ``NA`` (what a crashed simulated trial may leave)."""
    return text == "" or text.lower() in ("nan", "na")


def _lines_of(subject: str, cells: Mapping[tuple[str, int], tuple[int, list[str]]]) -> list:
    return sorted(line for (s, _), (line, _) in cells.items() if s == subject)


def _incomplete_subjects(
    path: str, subjects: list[str], cells: Mapping[tuple[str, int], tuple[int, list[str]]],
    columns: Mapping[str, int], drop: bool,
) -> dict[str, str]:
    """Subjects missing a test or a value of a metric that has data: subject -> reason.

    Raises (unless ``drop``) on the first such subject or partially empty column.
    """
    reasons: dict[str, str] = {}
    for s in subjects:
        missing = [t for t in range(1, 10) if (s, t) not in cells]
        if missing and not drop:
            raise ValueError(
                f"{path}: column 'test': subject {s!r} (lines {_lines_of(s, cells)}) is "
                f"missing test(s) {missing}; every subject needs tests 1-9"
            )
        if missing:
            reasons[s] = f"missing test(s) {missing}"
    for metric in METRICS:
        empty = sorted(
            (line, s) for (s, _), (line, f) in cells.items() if _is_missing(f[columns[metric]])
        )
        if not empty or len(empty) == len(cells):
            continue
        if not drop:
            raise ValueError(
                f"{path}: column '{metric}': empty on line(s) {[x for x, _ in empty]}; a "
                "metric column must be either complete or entirely empty"
            )
        for line, s in empty:
            reasons.setdefault(s, f"empty '{metric}' on line {line}")
    return reasons


def _metric_matrix(
    path: str, metric: str, column: int, subjects: Sequence[str],
    cells: Mapping[tuple[str, int], tuple[int, list[str]]],
) -> np.ndarray | None:
    """(n_subjects, 9) values of one metric, None when its column is entirely empty."""
    if all(_is_missing(f[column]) for _, f in cells.values()):
        return None
    out = np.empty((len(subjects), 9))
    for i, s in enumerate(subjects):
        for t in range(1, 10):
            line, fields = cells[(s, t)]
            out[i, t - 1] = _parse_metric(path, line, metric, fields[column])
    return out


def load_study_csv(path: str | Path, drop_incomplete: bool = False) -> StudyData:
    """Read and validate a study CSV (DESIGN.md "Study data"); extra columns are ignored.

    Args:
        path: the CSV file.
        drop_incomplete: leave out (listed in ``StudyData.dropped``) the subjects with a
            missing test or a missing value (empty, ``nan``) of a metric that has data,
            instead of raising; for simulated studies with failed trials.

    Raises:
        ValueError: naming the file, the line (1-based, the header is line 1) and the
            column, for missing columns, unknown tests, duplicate or missing
            (subject, test) pairs, Likert answers that are not integers 1–5, a
            non-numeric or negative interaction, a partially empty metric column,
            fewer than 2 (complete) subjects, or no metric with data.
    """
    path = str(path)
    col, rows = _read_rows(path)
    cells = _index_rows(path, col, rows)
    subjects = list(dict.fromkeys(s for s, _ in cells))
    dropped = _incomplete_subjects(path, subjects, cells, col, drop_incomplete)
    kept = [s for s in subjects if s not in dropped]
    if len(kept) < 2:
        raise ValueError(
            f"{path}: column 'subject': {len(kept)} subject(s) found"
            + (f" after dropping {len(dropped)} incomplete" if dropped else "")
            + ", the Friedman test needs at least 2"
        )
    kept_cells = {key: v for key, v in cells.items() if key[0] in kept}
    values = {}
    for metric in METRICS:
        matrix = _metric_matrix(path, metric, col[metric], kept, kept_cells)
        if matrix is not None:
            values[metric] = matrix
    if not values:
        raise ValueError(f"{path}: every metric column {list(METRICS)} is empty")
    return StudyData(tuple(kept), values, path, dropped)


def write_study_csv(data: StudyData, path: str | Path) -> None:
    """Write ``data`` in the study CSV format; absent metrics become empty columns."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for i, s in enumerate(data.subjects):
            for t in range(1, 10):
                row: list[str | int] = [s, t]
                for m in METRICS:
                    if m not in data.values:
                        row.append("")
                    elif m in LIKERT_METRICS:
                        row.append(int(data.values[m][i, t - 1]))
                    else:
                        row.append(f"{data.values[m][i, t - 1]:.6f}")
                writer.writerow(row)


# ---------------------------------------------------------------------- statistics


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
        for metric in METRICS if metric in data.values
    }


def analyze(csv_path: str | Path, drop_incomplete: bool = False) -> dict:
    """The content of ``friedman.json`` (DESIGN.md) for the study CSV at ``csv_path``.

    ``drop_incomplete`` as in :func:`load_study_csv`.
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


def write_analysis(
    csv_path: str | Path, out_dir: str | Path, drop_incomplete: bool = False
) -> dict:
    """Write friedman.json, descriptive.json, tables.md, boxplots.png; return the analysis.

    See :func:`guide_diagram.study.report.write_analysis` (imported lazily, so
    :func:`analyze` does not load matplotlib).
    """
    from guide_diagram.study import report as study_report

    return study_report.write_analysis(csv_path, out_dir, drop_incomplete)


# ---------------------------------------------- synthetic data to a rank structure

# Rank sums per level (n = 15 subjects) and SS_total of the ranks implied by the
# paper's Tables II-VII: SS = (1/n) sum_j (S_j - n (k+1)/2)^2 fixes the rank sums up
# to their order, which comes from the post-hoc results of Sec. VI-C where the paper
# gives them (e.g. Interaction: A1 highest, B2 lowest) and is otherwise arbitrary.
PAPER_N_SUBJECTS = 15
PAPER_RANK_SUMS: dict[str, dict[str, tuple[tuple[float, float, float], float]]] = {
    "control": {
        "path": ((36.5, 22.0, 31.5), 25.5),
        "stiffness": ((31.5, 23.0, 35.5), 25.5),
        "damping": ((24.5, 31.5, 34.0), 27.5),
    },
    "fatigue": {
        "path": ((30.5, 33.0, 26.5), 15.5),
        "stiffness": ((30.0, 33.5, 26.5), 11.5),
        "damping": ((31.5, 32.0, 26.5), 12.5),
    },
    "safety": {
        "path": ((33.0, 22.5, 34.5), 27.0),
        "stiffness": ((31.0, 24.0, 35.0), 23.0),
        "damping": ((31.0, 33.0, 26.0), 22.0),
    },
    "aggressiveness": {
        "path": ((27.5, 30.5, 32.0), 28.5),
        "stiffness": ((29.0, 38.0, 23.0), 25.0),
        "damping": ((27.0, 30.0, 33.0), 27.5),
    },
    "frustration": {
        "path": ((31.0, 32.5, 26.5), 19.0),
        "stiffness": ((30.0, 30.5, 29.5), 18.5),
        "damping": ((30.0, 29.5, 30.5), 19.5),
    },
    "interaction": {
        "path": ((26.0, 39.0, 25.0), 30.0),
        "stiffness": ((33.0, 39.0, 18.0), 30.0),
        "damping": ((31.0, 29.0, 30.0), 30.0),
    },
}

# Possible rank rows of 3 levels, doubled to integers: no ties, a pair tied, all tied.
_RANK_ROWS_X2 = np.array(
    sorted(set(
        [(2, 4, 6), (4, 2, 6), (2, 6, 4), (6, 2, 4), (4, 6, 2), (6, 4, 2)]
        + [(3, 3, 6), (3, 6, 3), (6, 3, 3), (2, 5, 5), (5, 2, 5), (5, 5, 2), (4, 4, 4)]
    )),
    dtype=int,
)


def rank_matrix(
    rank_sums: Sequence[float], total_ss: float, n_subjects: int, rng: np.random.Generator
) -> np.ndarray:
    """An (n_subjects, 3) matrix of within-subject ranks with these column sums and SS_total.

    Exact: a dynamic programme lists the (sum_0, sum_1, SS) totals that k rows of the
    13 possible rank rows (no tie, one tied pair, all tied) can reach; the rows are
    then drawn backwards from the target, at random among those that keep it reachable.

    Raises:
        ValueError: if the target is infeasible.
    """
    target = np.rint(2.0 * np.asarray(rank_sums, dtype=float)).astype(int)  # doubled ranks
    target_ss = int(round(4.0 * total_ss))  # sum of (2 r - 4)^2
    if target.shape != (N_LEVELS,) or target.sum() != 12 * n_subjects:
        raise ValueError(f"rank_sums must be 3 sums adding to {6 * n_subjects}, got {rank_sums}")
    base = 8 * n_subjects + 1  # every doubled partial sum and SS is below this
    steps = (_RANK_ROWS_X2[:, 0] * base + _RANK_ROWS_X2[:, 1]) * base + np.sum(
        (_RANK_ROWS_X2 - 4) ** 2, axis=1
    )
    goal = np.array([target[0], target[1], target_ss])
    reach = [np.array([0])]  # codes (sum_0 * base + sum_1) * base + SS after k rows
    for k in range(1, n_subjects + 1):
        codes = np.unique(reach[-1][:, None] + steps[None, :])
        left = goal[:, None] - np.stack([codes // base**2, codes // base % base, codes % base])
        rest = n_subjects - k  # the remaining rows add 2..6 to each sum and 0..8 to SS
        keep = np.all((left[:2] >= 2 * rest) & (left[:2] <= 6 * rest), axis=0)
        reach.append(codes[keep & (left[2] >= 0) & (left[2] <= 8 * rest)])
    state = (int(target[0]) * base + int(target[1])) * base + target_ss
    if state not in set(reach[-1].tolist()):
        raise ValueError(
            f"no rank matrix with rank sums {list(rank_sums)} and total SS {total_ss} "
            f"for {n_subjects} subjects"
        )
    rows = []
    for layer in range(n_subjects - 1, -1, -1):
        options = np.flatnonzero(np.isin(state - steps, reach[layer]))
        i = int(rng.choice(options))
        rows.append(i)
        state -= int(steps[i])
    return _RANK_ROWS_X2[rng.permutation(rows)] / 2.0


def _pattern_codes(level_sums: np.ndarray) -> np.ndarray:
    """Integer code of the (doubled) rank pattern of each column of a (3, m) array."""
    x = [np.asarray(row) for row in level_sums]
    code = np.zeros(x[0].shape, dtype=np.int64)
    for j in range(N_LEVELS):
        others = [x[m] for m in range(N_LEVELS) if m != j]
        ranks_x2 = 2 + sum(2 * (x[j] > o).astype(np.int64) + (x[j] == o) for o in others)
        code = code * 7 + ranks_x2
    return code


@functools.lru_cache(maxsize=1)
def _likert_table() -> tuple[np.ndarray, np.ndarray]:
    """All 5^9 answer vectors (9, 5^9) over the L9 tests and codes of their patterns."""
    answers = np.indices((5,) * 9, dtype=np.int8).reshape(9, -1) + np.int8(1)
    codes = np.zeros(answers.shape[1], dtype=np.int64)
    for f in FACTORS:
        levels = np.array([t.level(f) for t in l9_design()])
        sums = [answers[levels == j].sum(axis=0, dtype=np.int16) for j in range(N_LEVELS)]
        codes = codes * 343 + _pattern_codes(np.stack(sums))
    return answers, codes


def likert_with_rank_structure(
    ranks: Mapping[str, np.ndarray], rng: np.random.Generator
) -> np.ndarray:
    """(n, 9) Likert answers 1–5 whose level averages rank as ``ranks[factor]`` (n, 3).

    Each subject's answers are drawn at random among all answer vectors whose Path,
    Stiffness and Damping level averages have that subject's three rank patterns.
    """
    answers, codes = _likert_table()
    n = ranks[FACTORS[0]].shape[0]
    out = np.empty((n, 9))
    for i in range(n):
        code = 0
        for f in FACTORS:
            code = code * 343 + int(_pattern_codes(np.asarray(ranks[f])[i][:, None])[0])
        candidates = np.flatnonzero(codes == code)
        if candidates.size == 0:
            raise ValueError(f"no Likert answers realise the rank patterns of subject {i}")
        out[i] = answers[:, rng.choice(candidates)]
    return out


def continuous_with_rank_structure(
    ranks: Mapping[str, np.ndarray], rng: np.random.Generator,
    base: tuple[float, float] = (20.0, 35.0), effect: tuple[float, float] = (1.0, 4.0),
    noise: float = 1.0,
) -> np.ndarray:
    """(n, 9) positive values whose level averages rank as ``ranks[factor]`` (n, 3).

    An additive main-effects model, value = base + sum_f s_f (r_f - 2) + e, with a
    per-subject base and effect sizes s_f drawn uniformly from ``base`` and ``effect``,
    and noise e of standard deviation ``noise`` projected onto the part of the L9
    space that no level average sees (orthogonal to all main effects), so the level
    averages, and their ties, are exactly those of the model.
    """
    design = l9_design()
    main_effects = np.column_stack(
        [np.ones(9)]
        + [[t.level(f) == j for t in design] for f in FACTORS for j in range(N_LEVELS)]
    ).astype(float)
    q, _ = np.linalg.qr(main_effects)
    q = q[:, : np.linalg.matrix_rank(main_effects)]
    n = ranks[FACTORS[0]].shape[0]
    out = rng.uniform(*base, size=(n, 1)) * np.ones((1, 9))
    for f in FACTORS:
        r = np.asarray(ranks[f], dtype=float)
        levels = [t.level(f) for t in design]
        out += rng.uniform(*effect, size=(n, 1)) * (r[:, levels] - 2.0)
    e = rng.normal(0.0, noise, size=(n, 9))
    out += e - (e @ q) @ q.T
    if np.any(out < 0.0):
        raise ValueError("base is too small for the effects and noise: negative values")
    return out


def paper_rank_structure_data(seed: int = 0, metrics: Sequence[str] = METRICS) -> StudyData:
    """Synthetic 15-subject data whose Friedman tables are the paper's Tables II–VII.

    Rank matrices to :data:`PAPER_RANK_SUMS`, Likert answers for the questionnaire
    metrics, positive forces (N) for ``interaction``; metrics not listed are absent.
    """
    n_subjects = PAPER_N_SUBJECTS
    rng = np.random.default_rng(seed)
    values = {}
    for metric in metrics:
        if metric not in METRICS:
            raise ValueError(f"metrics must be in {METRICS}, got {metric!r}")
        ranks = {
            f: rank_matrix(*PAPER_RANK_SUMS[metric][f], n_subjects, rng) for f in FACTORS
        }
        if metric in LIKERT_METRICS:
            values[metric] = likert_with_rank_structure(ranks, rng)
        else:
            values[metric] = continuous_with_rank_structure(ranks, rng)
    subjects = tuple(f"S{i + 1:02d}" for i in range(n_subjects))
    return StudyData(subjects, values, f"paper_rank_structure(seed={seed})")
