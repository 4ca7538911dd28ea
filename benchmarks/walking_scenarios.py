"""Runs the issue-3 walking scenarios and prints their summaries as JSON.

Usage: ``.venv/bin/python benchmarks/walking_scenarios.py [--duration S] [--period S]
[--out OUT.json] [NAME ...]``

Scenarios (0.5 m/s forward): ``walk-flat``, ``walk-uphill`` (start on the flat before the
8.5 deg slope of the playground), ``walk-downhill`` (start on the plateau before the down
slope), ``walk-turn`` (yaw rate 0.25 rad/s: a 2 m radius), ``walk-turn-slope`` (the same
circle on the 8.5 deg ramp, across and along the slope), ``pull-behind`` and
``pull-side`` (a constant 50 N horizontal force at the handle grip, from behind / from the
left, on flat ground).
"""

import argparse
import json

from guide_diagram.robot.locomotion.trot_controller import TrotParams
from guide_diagram.sim.walk import simulate_walk
from guide_diagram.world.terrain import TerrainParams

SPEED = 0.5
SCENARIOS = {
    "walk-flat": {},
    "walk-uphill": {"terrain": "playground", "start_pose": (0.0, 0.0, 0.0)},
    "walk-downhill": {"terrain": "playground", "start_pose": (29.0, 0.0, 0.0)},
    "walk-turn": {"command": (SPEED, 0.0, SPEED / 2.0)},
    "walk-turn-slope": {
        "command": (SPEED, 0.0, SPEED / 2.0),
        "terrain": "playground",
        "start_pose": (8.0, -2.0, 0.0),  # a 2 m circle on the 8.5 deg ramp
    },
    "pull-behind": {"handle_force_W": (-50.0, 0.0, 0.0)},
    "pull-side": {"handle_force_W": (0.0, 50.0, 0.0)},
}


def run(name: str, duration: float, period: float | None = None) -> dict:
    kwargs = dict(SCENARIOS[name])
    kwargs["params"] = TrotParams() if period is None else TrotParams(period=period)
    kwargs.setdefault("command", (SPEED, 0.0, 0.0))
    if kwargs.get("terrain") == "playground":
        kwargs["terrain"] = TerrainParams(layout="playground")
    _, summary = simulate_walk(duration=duration, **kwargs)
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help=f"scenarios (default all): {list(SCENARIOS)}")
    parser.add_argument("--duration", type=float, default=60.0)
    parser.add_argument("--period", type=float, default=0.002, help="controller tick (s)")
    parser.add_argument("--out", help="JSON file for the summaries")
    args = parser.parse_args()
    unknown = [n for n in args.names if n not in SCENARIOS]
    if unknown:
        parser.error(f"unknown scenarios {unknown}; choose from {list(SCENARIOS)}")
    results = {}
    for name in args.names or list(SCENARIOS):
        results[name] = run(name, args.duration, args.period)
        print(name, json.dumps(results[name]), flush=True)
    if args.out:
        with open(args.out, "w") as f:
            json.dump(results, f, indent=2)


if __name__ == "__main__":
    main()
