"""The simulated study's Friedman tests set against the paper's Tables II–VII, row by row.

Usage: ``python experiments/compare_with_paper.py ANALYSIS/friedman.json [LABEL]``
(``friedman.json`` as written by ``guide-dog study analyze``). Prints one markdown table:
for each of the paper's metrics that has a simulated counterpart, and each factor, the
paper's chi-square, p and Kendall's W next to the simulation's, the simulation's mean
ranks, and whether the two agree on significance at p < 0.05.

The paper's numbers are copied from its Tables II–VII (15 participants, L9). The
counterparts are objective proxies (``guide_diagram.evaluation.trial_metrics``), not
questionnaire answers: Control ~ ``user_path_error_mean`` (the user's distance from the
path), Fatigue ~ ``user_work`` (positive work on the user), Safety ~ ``stop_time`` (the
robot's time to stop after the user stops), Aggressiveness ~ ``force_rate_rms`` (the RMS
rate of change of the handle force), Interaction ~ ``interaction`` (the paper's own
objective measure, mean |w_hat|). Frustration has none. A rating and its proxy need not
rank the levels in the same direction (a higher Control rating is a smaller path error),
so only significance and effect size are compared, not the order of the ranks.
"""

import json
import sys

#: (chi2, p, W) of the paper's Friedman tests, per metric and factor (Tables II–VII).
PAPER_FRIEDMAN: dict[str, dict[str, tuple[float, float, float]]] = {
    "Control": {"path": (8.5098, 0.0142, 0.2837), "stiffness": (6.3922, 0.0409, 0.2131),
                "damping": (3.5273, 0.1714, 0.1176)},
    "Fatigue": {"path": (2.7742, 0.2498, 0.0925), "stiffness": (4.2609, 0.1188, 0.1420),
                "damping": (2.9600, 0.2276, 0.0987)},
    "Safety": {"path": (6.3333, 0.0421, 0.2111), "stiffness": (5.3913, 0.0675, 0.1797),
               "damping": (2.3636, 0.3067, 0.0788)},
    "Aggressiveness": {"path": (0.7368, 0.6918, 0.0246),
                       "stiffness": (9.1200, 0.0105, 0.3040),
                       "damping": (1.3091, 0.5197, 0.0436)},
    "Frustration": {"path": (2.0526, 0.3583, 0.0684), "stiffness": (0.0541, 0.9733, 0.0018),
                    "damping": (0.0513, 0.9747, 0.0017)},
    "Interaction": {"path": (8.1333, 0.0171, 0.2711), "stiffness": (15.6000, 0.0004, 0.5200),
                    "damping": (0.1333, 0.9355, 0.0044)},
}

#: The simulated counterpart of each of the paper's metrics (None: no counterpart).
COUNTERPART: dict[str, str | None] = {
    "Control": "user_path_error_mean",
    "Fatigue": "user_work",
    "Safety": "stop_time",
    "Aggressiveness": "force_rate_rms",
    "Frustration": None,
    "Interaction": "interaction",
}

ALPHA = 0.05


def comparison_rows(friedman: dict) -> list[str]:
    """Markdown rows: paper metric, proxy, factor, paper chi2/p/W, simulated chi2/p/W and
    mean ranks, agreement on significance."""
    rows = []
    for metric, factors in PAPER_FRIEDMAN.items():
        proxy = COUNTERPART[metric]
        for factor, (chi2, p, w) in factors.items():
            paper = f"{chi2:.2f}, {p:.4f}, {w:.3f}"
            if proxy is None or proxy not in friedman:
                rows.append(f"| {metric} | — | {factor} | {paper} | — | — | — |")
                continue
            sim = friedman[proxy][factor]
            ranks = " ".join(f"{k} {v:.2f}" for k, v in sim["mean_ranks"].items())
            agree = "yes" if (p < ALPHA) == (sim["p"] < ALPHA) else "no"
            rows.append(f"| {metric} | `{proxy}` | {factor} | {paper} | "
                        f"{sim['chi2']:.2f}, {sim['p']:.2g}, {sim['kendall_w']:.3f} | "
                        f"{ranks} | {agree} |")
    return rows


def main() -> None:
    if len(sys.argv) < 2:
        raise SystemExit(__doc__.splitlines()[2])
    with open(sys.argv[1]) as f:
        friedman = json.load(f)
    label = sys.argv[2] if len(sys.argv) > 2 else "simulation"
    print(f"| paper metric | proxy | factor | paper χ², p, W | {label} χ², p, W | "
          "mean ranks | same significance |")
    print("|---|---|---|---|---|---|---|")
    print("\n".join(comparison_rows(friedman)))


if __name__ == "__main__":
    main()
