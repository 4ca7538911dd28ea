"""Synthetic study data to the rank structure that the paper's Tables II–VII imply.

The paper does not publish its raw answers, but its Friedman tables fix, per metric and
factor, the within-subject rank sums of the levels (up to their order) and SS_total of
the ranks (:data:`PAPER_RANK_SUMS`). :func:`paper_rank_structure_data` builds 15-subject
data with exactly those ranks (:func:`rank_matrix`), as Likert answers
(:func:`likert_with_rank_structure`) or positive forces
(:func:`continuous_with_rank_structure`), so the tests and users can check the analysis
of :mod:`guide_diagram.study.stats` against the paper's numbers.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence

import numpy as np

from guide_diagram.study.data import LIKERT_METRICS, METRICS, StudyData
from guide_diagram.study.design import FACTORS, N_LEVELS, l9_design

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
