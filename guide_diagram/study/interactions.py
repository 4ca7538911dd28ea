r"""Main effects and two-way interactions: the aligned rank transform ANOVA (Wobbrock et al.).

The paper's Friedman tests on level means see main effects only, and with L9 nothing else
is estimable; a factorial study can test interactions (the Discussion's "stiffness--damping
interaction"). Non-parametric like the paper's analysis, the aligned rank transform (ART;
Wobbrock, Findlater, Gergle, Higgins, CHI 2011) does it in five steps, for each effect E
separately, here written out (no ARTool):

1. residuals: :math:`r = y - \bar y_{cell}`, the cell being the combination of every
   factor's level (the full factorial model's cell means; a run of a fractional design);
2. the estimated effect of E by inclusion-exclusion of marginal means,
   :math:`\hat\mu_E = \sum_{T \subseteq E} (-1)^{|E| - |T|} \bar y_T` (for a main effect A:
   :math:`\bar y_{A_i} - \bar y`; for A:B: :math:`\bar y_{A_iB_j} - \bar y_{A_i} - \bar y_{B_j}
   + \bar y`);
3. aligned response :math:`r + \hat\mu_E`;
4. average ranks of the aligned responses over all observations;
5. an ANOVA on the ranks, of which only E's F test is read.

Step 5 is a repeated-measures ANOVA on the aligned ranks,
``statsmodels.stats.anova.AnovaRM`` with the subject as the unit and E's factors within,
the ranks averaged over the other factors' levels (``aggregate_func="mean"``). The choice:
every participant does every trial of the design, so the data are fully within-subject
and balanced, and the classical univariate RM-ANOVA then gives E's exact F test against
its own E x subject error stratum (F, df = (num, den), p) with no approximation of the
denominator degrees of freedom; in a balanced design that F is the same whether the other
factors are in the model or averaged out (the strata are orthogonal), which is why the
ranks may be averaged over them. A linear mixed model with a random intercept
(``mixedlm``) would pool one error term for all effects and give Wald tests whose df
must be approximated; with this design it buys nothing. AnovaRM needs every subject in
every cell of E: subjects with a missing value are left out (and named). Sphericity is
not corrected (3-level factors: report Greenhouse-Geisser when it matters; not done here).

Effects are named ``path``, ``stiffness``, ``path:damping`` (factor order of the design).
Which effects are tested is the caller's choice (:func:`guide_diagram.study.factors.
testable_effects`: a fractional design cannot separate confounded effects).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy import stats


def _group_mean(y: np.ndarray, keys: list[np.ndarray]) -> np.ndarray:
    """Each observation's mean of y over the observations with the same ``keys``."""
    if not keys:
        return np.full_like(y, y.mean())
    _, inverse = np.unique(np.column_stack(keys), axis=0, return_inverse=True)
    inverse = inverse.ravel()
    sums = np.bincount(inverse, weights=y)
    counts = np.bincount(inverse)
    return (sums / counts)[inverse]


def aligned_ranks(
    y: Sequence[float], levels: Mapping[str, Sequence], effect: Sequence[str]
) -> np.ndarray:
    """Steps 1-4 of the ART (module docstring) for ``effect``: the aligned ranks."""
    y = np.asarray(y, dtype=float)
    codes = {f: np.unique(np.asarray(v).astype(str), return_inverse=True)[1].ravel()
             for f, v in levels.items()}
    residual = y - _group_mean(y, list(codes.values()))
    estimate = np.zeros_like(y)
    for size in range(len(effect) + 1):
        for subset in itertools.combinations(effect, size):
            sign = (-1.0) ** (len(effect) - size)
            estimate += sign * _group_mean(y, [codes[f] for f in subset])
    return stats.rankdata(residual + estimate)


def art_anova(
    subject: Sequence[str],
    levels: Mapping[str, Sequence],
    y: Sequence[float],
    effects: Sequence[Sequence[str]],
) -> list[dict]:
    """The ART F test of each effect: ``[{effect, F, df: [num, den], p, n_subjects}]``.

    ``levels`` maps each factor to the level of every observation; ``subject`` names the
    observation's participant. Observations with a non-finite ``y`` take their subject out.
    """
    import pandas as pd
    from statsmodels.stats.anova import AnovaRM

    y = np.asarray(y, dtype=float)
    subject = np.asarray(subject).astype(str)
    bad = set(subject[~np.isfinite(y)])
    keep = ~np.isin(subject, list(bad))
    if len(set(subject[keep])) < 2:
        raise ValueError("art_anova needs at least 2 subjects with complete data")
    levels = {f: np.asarray(v).astype(str)[keep] for f, v in levels.items()}
    y, subject = y[keep], subject[keep]
    out = []
    for effect in effects:
        effect = list(effect)
        inner = [f"factor{i}" for i in range(len(effect))]  # patsy refuses names like "C"
        frame = pd.DataFrame({"subject": subject, "rank": aligned_ranks(y, levels, effect),
                              **{g: levels[f] for g, f in zip(inner, effect, strict=True)}})
        table = AnovaRM(frame, "rank", "subject", within=inner,
                        aggregate_func="mean").fit().anova_table
        row = table.loc[":".join(inner)]
        F = float(row["F Value"])
        out.append({"effect": ":".join(effect), "F": F if math.isfinite(F) else math.nan,
                    "df": [float(row["Num DF"]), float(row["Den DF"])],
                    "p": float(row["Pr > F"]), "n_subjects": int(len(set(subject)))})
    return out
