"""`python -m simhost fleet`: N controller/body pairs in real time through one Zenoh router
(loopback, scouting off; every robot and controller a client), each under its own `mbcx/<robot>`
namespace; per robot and overall: 30 Hz held, round trip p50/p99, misses, CPU per pair, router
CPU, and that no command crossed namespaces (`simhost.perf.fleet`). `--robots` takes a
list: each size runs in turn and a last table puts them side by side. The runs of
`docs/long-runs.md` (an idle machine):

    python -m simhost fleet --robots 1,2,4,8 --seconds 60 --json docs/long-runs/fleet.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import UsageError

from simhost.cli.soak import SOAK_MOTOR
from simhost.cli.options import (add_camera_options, add_frames_option, add_senses_options, add_trials_option,
                                 renderer_from, senses_from)
from simhost.perf.fleet import FleetSettings, format_fleet, format_scaling, run_fleet


def robot_counts(text: str) -> list[int]:
    try:
        counts = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"--robots: expected numbers separated by commas, got {text!r}") from None
    if not counts or any(not 1 <= n <= 64 for n in counts):
        raise argparse.ArgumentTypeError(f"--robots: expected 1..64 each, got {text!r}")
    return counts


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("fleet", help="N robots in real time through one Zenoh router",
                            description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--robots", type=robot_counts, default=[2], help="pairs, or a list (1,2,4,8)")
    p.add_argument("--seconds", type=float, default=60.0, help="[s] measured, all pairs running")
    add_frames_option(p, default=FleetSettings.max_frames, help=f"max frames per trial (default {FleetSettings.max_frames}:"
                                                                " a pair's last episode, after the window, ends soon)")
    add_trials_option(p, FleetSettings.max_trials, help="max trials per episode")
    p.add_argument("--out", type=Path, default=Path("results/fleet"), help="the router's and every pair's files")
    p.add_argument("--json", type=Path, default=None)
    add_camera_options(p)
    add_senses_options(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    senses_from(args, SOAK_MOTOR)  # checked before any pair starts, for the robot its soak pairs run
    results = []
    for n in args.robots:
        try:
            settings = FleetSettings(robots=n, out=args.out / f"n{n}", seconds=args.seconds, size=args.size,
                                     max_frames=args.frames, max_trials=args.trials, renderer=renderer_from(args),
                                     senses=args.senses, sense=tuple(args.sense))
        except ValueError as exc:
            raise UsageError(f"fleet: {exc}") from None
        result = run_fleet(settings)
        print(format_fleet(result), flush=True)
        results.append(result)
    if len(results) > 1:
        print(format_scaling(results))
    if args.json:
        write_json(args.json, {"runs": results})
        print(f"wrote {args.json}")
    return 0
