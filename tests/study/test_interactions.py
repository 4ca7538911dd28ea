"""The aligned rank transform ANOVA on synthetic factorial data with known structure."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from statsmodels.stats.anova import AnovaRM

from guide_diagram.study.interactions import aligned_ranks, art_anova

EFFECTS = [("A",), ("B",), ("A", "B")]


def _data(interaction: float, main_a: float, main_b: float, n: int = 12, seed: int = 0,
          third: bool = False):
    rng = np.random.default_rng(seed)
    rows = []
    for s in range(n):
        u = rng.normal(0.0, 1.0)  # subject's own level (random intercept)
        for i, j, m in np.ndindex(2, 3, 2 if third else 1):
            a_sign = 1.0 if i == 0 else -1.0
            y = (u + main_a * a_sign + main_b * (j - 1) + interaction * a_sign * (j - 1)
                 + rng.standard_t(4) * 0.7)  # heavy-tailed noise: why ranks
            rows.append((f"S{s:02d}", f"a{i}", f"b{j}", f"c{m}", y))
    subject, a, b, c, y = (np.array(v) for v in zip(*rows, strict=True))
    return subject, {"A": a, "B": b, **({"M": c} if third else {})}, y


def _p(result):
    return {r["effect"]: r["p"] for r in result}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_crossover_interaction_without_main_effects_is_found(seed):
    subject, levels, y = _data(interaction=1.2, main_a=0.0, main_b=0.0, seed=seed)
    result = art_anova(subject, levels, y, EFFECTS)
    p = _p(result)
    assert p["A:B"] < 0.05
    assert p["A"] > 0.05 and p["B"] > 0.05
    by = {r["effect"]: r for r in result}
    assert by["A"]["df"] == [1.0, 11.0] and by["A:B"]["df"] == [2.0, 22.0]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_main_effects_without_interaction(seed):
    subject, levels, y = _data(interaction=0.0, main_a=0.8, main_b=0.8, seed=seed)
    p = _p(art_anova(subject, levels, y, EFFECTS))
    assert p["A"] < 0.05 and p["B"] < 0.05
    assert p["A:B"] > 0.05


def test_alignment_strips_other_effects():
    """Aligned for A:B, pure main effects leave no structure (ranks of residuals only)."""
    subject, levels, y = _data(interaction=0.0, main_a=5.0, main_b=5.0, n=6)
    ranks = aligned_ranks(y, levels, ("A", "B"))
    assert sorted(ranks) == list(range(1, len(y) + 1))
    a_means = [ranks[levels["A"] == lv].mean() for lv in ("a0", "a1")]
    assert abs(a_means[0] - a_means[1]) < 0.25 * len(y)  # main effect of A removed


def test_averaging_other_factors_gives_the_full_model_f():
    """Balanced design: E's F from ranks averaged over M equals the full RM model's."""
    subject, levels, y = _data(interaction=0.5, main_a=0.3, main_b=0.0, third=True, n=8)
    ours = {r["effect"]: r for r in art_anova(subject, levels, y, EFFECTS)}
    for effect in EFFECTS:
        frame = pd.DataFrame({"subject": subject, "rank": aligned_ranks(y, levels, effect),
                              **levels})
        full = AnovaRM(frame, "rank", "subject", within=["A", "B", "M"]).fit().anova_table
        row = full.loc[":".join(effect)]
        assert ours[":".join(effect)]["F"] == pytest.approx(row["F Value"], rel=1e-9)
        assert ours[":".join(effect)]["p"] == pytest.approx(row["Pr > F"], rel=1e-9)


def test_incomplete_subjects_are_left_out():
    subject, levels, y = _data(interaction=1.2, main_a=0.0, main_b=0.0)
    y = y.copy()
    y[0] = np.nan
    result = art_anova(subject, levels, y, EFFECTS)
    assert result[0]["n_subjects"] == 11
    with pytest.raises(ValueError, match="2 subjects"):
        art_anova(subject[:6], {k: v[:6] for k, v in levels.items()}, y[:6], EFFECTS)
