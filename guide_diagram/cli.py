"""The ``guide-dog`` command line: every subcommand calls the package, nothing more."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _cmd_simulate(args: argparse.Namespace) -> int:
    from guide_diagram.sim.console import Progress, run_table
    from guide_diagram.sim.run import run
    from guide_diagram.sim.scenario import load_scenario
    from guide_diagram.sim.visualization import local_meshcat

    overrides = []
    if args.seed is not None:
        overrides.append(f"seed: {args.seed}")
    if args.locomotion is not None:
        overrides.append(f"locomotion: {args.locomotion}")
    if args.set:
        overrides.extend(args.set)
    scenario = load_scenario(args.scenario, overrides="\n".join(overrides) or None)
    out = Path(args.out or Path("out") / scenario.name)
    meshcat = None
    if args.meshcat:
        meshcat = local_meshcat()
        print(f"Meshcat: {meshcat.web_url()}")
    duration = scenario.duration if args.duration is None else args.duration
    with Progress(duration, f"simulate {scenario.name}", simulated=True) as progress:
        _, summary = run(scenario, duration=args.duration, out_dir=out, meshcat=meshcat,
                         record=args.record, progress=progress)
    if args.json:
        print(json.dumps(summary, indent=2, sort_keys=True))
        return 1 if summary.get("fell") else 0
    print(run_table(summary))
    figures = sorted(p.name for p in out.glob("*.png"))
    print(f"wrote {out}/: log.npz, summary.json, {', '.join(figures)}")
    if args.record:
        print(f"wrote {args.record}")
    return 1 if summary.get("fell") else 0


def _cmd_study_analyze(args: argparse.Namespace) -> int:
    from guide_diagram.study.report import write_analysis

    result = write_analysis(args.data, args.out, drop_incomplete=args.drop_incomplete)
    for metric, factors in result.items():
        row = ", ".join(f"{f}: p={v['p']:.4f}" for f, v in factors.items())
        print(f"{metric}: {row}")
    print(f"wrote {args.out}/friedman.json, tables.md, boxplots.png")
    return 0


def _cmd_study_run(args: argparse.Namespace) -> int:
    from guide_diagram.study.run import run_study

    result = run_study(
        args.out, design=args.design, participants=args.participants, seed=args.seed,
        workers=args.workers, dask_address=args.dask, locomotion=args.locomotion,
        duration=args.duration,
    )
    print(f"trials     {result.ran} run, {result.skipped} already done, {result.failed} failed, "
          f"{result.fell} fell (of {result.n_trials})")
    print(f"wall time  {result.wall_time_s:.0f} s")
    figure = result.trials_csv.parent / "study.png"
    print(f"wrote {result.trials_csv}" + (f", {figure}" if figure.exists() else ""))
    return 1 if result.failed else 0


def _cmd_analyze_estimator(args: argparse.Namespace) -> int:
    from guide_diagram.analysis.estimator import analyze_estimator

    result = analyze_estimator(args.out, quick=args.quick, progress=True)
    for key in ("observer_bandwidth_hz", "observer_settling_98_s", "filter_bandwidth_hz",
                "chain_bandwidth_hz", "linearized_observer_bandwidth_hz",
                "linearized_filter_bandwidth_hz", "linearized_chain_bandwidth_hz",
                "simulated_chain_bandwidth_hz", "simulated_chain_bandwidth_trot_hz"):
        if key in result:
            value = result[key]
            print(f"{key}: {value:.4f}" if value is not None else f"{key}: none")
    print(f"wrote {args.out}/estimator.json and bode.png")
    return 0


def _cmd_analyze_passivity(args: argparse.Namespace) -> int:
    from guide_diagram.analysis.passivity_report import analyze_run

    result = analyze_run(args.run_dir)
    for key in ("storage_function", "max_storage_excess_J", "max_storage_excess_from_start_J",
                "integration_error_J", "reference_supply_J", "passive", "passive_strict",
                "injected_energy_J",
                "base_port_max_storage_excess_J", "base_port_passive", "tracking_term_abs_J"):
        print(f"{key}: {result[key]}")
    print(f"wrote {args.run_dir}/passivity.json and passivity.png")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from guide_diagram.sim.bench import run_bench

    result = run_bench(duration=args.duration, repeats=args.repeats)
    text = json.dumps(result, indent=2, sort_keys=True)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text + "\n")
        print(f"wrote {args.out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="guide-dog", description="Slope-aware variable-admittance robot guide dog (Drake)."
    )
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="run a scenario (built-in name or YAML file)")
    sim.add_argument("scenario", help="built-in scenario name or path to a YAML file")
    sim.add_argument("--duration", type=float, default=None, help="simulated seconds")
    sim.add_argument("--seed", type=int, default=None)
    sim.add_argument("--locomotion", choices=("trot", "ideal"), default=None,
                     help="override the scenario's locomotion")
    sim.add_argument("--set", action="append", default=[], metavar="YAML",
                     help="YAML override of scenario fields, e.g. --set 'tank: {enabled: false}'")
    sim.add_argument("--out", default=None, help="output directory (default out/NAME)")
    sim.add_argument("--meshcat", action="store_true", help="show the run in Meshcat")
    sim.add_argument("--record", default=None, help="write a self-contained HTML animation")
    sim.add_argument("--json", action="store_true",
                     help="print summary.json instead of the table (it is written anyway)")
    sim.set_defaults(func=_cmd_simulate)

    study = sub.add_parser("study", help="the L9 human-subject study")
    study_sub = study.add_subparsers(dest="study_command", required=True)
    analyze = study_sub.add_parser("analyze", help="Friedman analysis of study data")
    analyze.add_argument("data", help="CSV: subject,test,control,...,interaction")
    analyze.add_argument("--out", required=True)
    analyze.add_argument("--drop-incomplete", action="store_true",
                         help="leave out subjects with a missing test or value (failed trials)")
    analyze.set_defaults(func=_cmd_study_analyze)
    srun = study_sub.add_parser("run", help="simulate every (participant, test) trial")
    srun.add_argument("--design", choices=("l9", "full"), default="l9")
    srun.add_argument("--participants", type=int, default=15)
    srun.add_argument("--seed", type=int, default=0)
    srun.add_argument("--workers", type=int, default=None,
                      help="local worker processes (default: one per core)")
    srun.add_argument("--dask", default=None, metavar="ADDRESS",
                      help="run the trials on this dask.distributed scheduler")
    srun.add_argument("--locomotion", choices=("trot", "ideal"), default="trot")
    srun.add_argument("--duration", type=float, default=None,
                      help="simulated seconds per trial (default: until the path is done)")
    srun.add_argument("--out", required=True, help="DIR for trials.csv and study.json")
    srun.set_defaults(func=_cmd_study_run)

    analysis = sub.add_parser("analyze", help="estimator frequency response, passivity of a run")
    analysis_sub = analysis.add_subparsers(dest="analyze_command", required=True)
    estimator = analysis_sub.add_parser(
        "estimator", help="Bode response of the observer + low-pass chain"
    )
    estimator.add_argument("--out", required=True, help="directory for estimator.json, bode.png")
    estimator.add_argument("--quick", action="store_true",
                           help="short standing sweep only (3 frequencies, 10 s window)")
    estimator.set_defaults(func=_cmd_analyze_estimator)
    passivity = analysis_sub.add_parser("passivity", help="storage/tank/port ledger of a run")
    passivity.add_argument("run_dir", help="a run directory with log.npz and summary.json")
    passivity.set_defaults(func=_cmd_analyze_passivity)
    bench = sub.add_parser("bench", help="real-time factors (full loop, physics, walking)")
    bench.add_argument("--duration", type=float, default=5.0, help="simulated s per measurement")
    bench.add_argument("--repeats", type=int, default=1, help="best of N alternating runs")
    bench.add_argument("--out", default=None, help="also write the JSON here")
    bench.set_defaults(func=_cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ValueError as e:
        print(f"guide-dog: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
