"""The ``guide-dog`` command line: every subcommand calls the package, nothing more."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _cmd_simulate(args: argparse.Namespace) -> int:
    from guide_diagram.sim.run import run
    from guide_diagram.sim.scenario import load_scenario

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
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
        print(f"Meshcat: {meshcat.web_url()}")
    _, summary = run(scenario, duration=args.duration, out_dir=out, meshcat=meshcat,
                     record=args.record)
    print(json.dumps(summary, indent=2, sort_keys=True))
    print(f"wrote {out}/log.npz, {out}/summary.json and figures")
    if args.record:
        print(f"wrote {args.record}")
    return 1 if summary.get("fell") else 0


def _cmd_study_analyze(args: argparse.Namespace) -> int:
    from guide_diagram.study.factorial import analyze_study

    result = analyze_study(args.data, args.out, drop_incomplete=args.drop_incomplete)
    for metric, factors in result.items():
        row = ", ".join(f"{f}: p={v['p']:.4f}" for f, v in factors.items())
        print(f"{metric}: {row}")
    print(f"wrote {args.out}/friedman.json, interactions.json, tables.md (and, for Table I's "
          "L9, descriptive.json, boxplots.png)")
    return 0


def _design_text(args: argparse.Namespace):
    from guide_diagram.study.factors import describe_design, factor_design, parse_factors

    if not args.factors:
        return None, None
    factors = parse_factors(args.factors)
    return factors, describe_design(factor_design(args.design, factors))


def _cmd_study_design(args: argparse.Namespace) -> int:
    _, text = _design_text(args)
    print(text)
    return 0


def _cmd_study_run(args: argparse.Namespace) -> int:
    from guide_diagram.study.run import run_study

    factors, text = _design_text(args)
    if text:
        print(text, flush=True)
    result = run_study(
        args.out, design=args.design, participants=args.participants, seed=args.seed,
        workers=args.workers, dask_address=args.dask, locomotion=args.locomotion,
        duration=args.duration, factors=factors,
    )
    print(f"{result.ran} trial(s) run, {result.skipped} already done, {result.failed} "
          f"failed, {result.fell} fell, in {result.wall_time_s:.0f} s; wrote {result.trials_csv}")
    return 1 if result.failed else 0


def _number_list(text: str, kind: type) -> list:
    try:
        return [kind(v) for v in text.split(",") if v.strip()]
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"a comma-separated list of {kind.__name__}s") from e


def _cmd_study_power(args: argparse.Namespace) -> int:
    from guide_diagram.study.power import power_markdown, write_power

    rows = write_power(args.out, args.participants, args.effect_w, reps=args.reps,
                       alpha=args.alpha, seed=args.seed)
    print(power_markdown(rows, args.alpha), end="")
    print(f"wrote {args.out}/power.json, power.md, power.png")
    return 0


def _cmd_analyze_estimator(args: argparse.Namespace) -> int:
    from guide_diagram.analysis.estimator import analyze_estimator

    result = analyze_estimator(args.out, quick=args.quick)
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
                "injected_energy_J", "injected_energy_yaw_J", "tank_paid_yaw_J",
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
    srun.add_argument("--design", choices=("l9", "full", "frac", "taguchi"), default="l9",
                      help="Table I's L9 or 27-run full design; with --factors also frac "
                      "(2-level half fraction) and taguchi (smallest fitting array)")
    srun.add_argument("--factors", default=None, metavar="SPEC",
                      help="factors and levels, e.g. 'path=A2,mixed stiffness=N,U "
                      "k_nominal=20,80' (also damping, yaw_stiffness, yaw_damping, alpha1, "
                      "alpha_c)")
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
    sdesign = study_sub.add_parser("design", help="print a factor design and its aliases")
    sdesign.add_argument("--design", choices=("l9", "full", "frac", "taguchi"), default="full")
    sdesign.add_argument("--factors", required=True, metavar="SPEC")
    sdesign.set_defaults(func=_cmd_study_design)
    spower = study_sub.add_parser("power", help="Monte Carlo power of the Friedman test (k=3)")
    spower.add_argument("--participants", type=lambda t: _number_list(t, int),
                        default=[5, 10, 15, 20, 30, 40], help="e.g. 5,10,15,20,30,40")
    spower.add_argument("--effect-w", type=lambda t: _number_list(t, float),
                        default=[0.1, 0.3, 0.5], help="population Kendall's W, e.g. 0.1,0.3,0.5")
    spower.add_argument("--reps", type=int, default=4000, help="Monte Carlo samples per cell")
    spower.add_argument("--alpha", type=float, default=0.05)
    spower.add_argument("--seed", type=int, default=0)
    spower.add_argument("--out", required=True, help="DIR for power.json, power.md, power.png")
    spower.set_defaults(func=_cmd_study_power)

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
