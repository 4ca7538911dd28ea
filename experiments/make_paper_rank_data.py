"""Write experiments/data/paper_rank_structure.csv: 15 subjects x 9 tests to the paper's ranks.

The Interaction column (N) and the five Likert columns are built so that their level
averages have the within-subject rank structure implied by the paper's Tables II-VII
(``guide_diagram.study.paper_data.PAPER_RANK_SUMS``); ``guide-dog study analyze`` on the file
reproduces those tables to 4 decimals. Usage::

    python experiments/make_paper_rank_data.py [--seed 0] [--interaction-only] [--out FILE]
    guide-dog study analyze experiments/data/paper_rank_structure.csv --out out/paper_study
"""

from __future__ import annotations

import argparse
from pathlib import Path

from guide_diagram import study

DEFAULT_OUT = Path(__file__).resolve().parent / "data" / "paper_rank_structure.csv"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--interaction-only", action="store_true",
                        help="leave the questionnaire columns empty, as a simulated study")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    metrics = ("interaction",) if args.interaction_only else study.METRICS
    data = study.paper_rank_structure_data(seed=args.seed, metrics=metrics)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    study.write_study_csv(data, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
