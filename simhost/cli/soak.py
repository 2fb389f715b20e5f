"""`python -m simhost soak`: the controller and the body in real time at 30 Hz, episode after
episode, for `--minutes`, with a report every minute (controller RSS and traced heap, step and
round trip p50/p99, deadline misses, jitter p99, frames replaced, memory file size) and, at the
end, whether the memory file reloads to the same checksum (`simhost.perf.soak`).
`--json PATH` writes every window and the end figures; `--plot PATH` draws RSS, p99 and misses
over time. The hour-long run of `docs/long-runs.md`:

    python -m simhost soak --minutes 60 --json docs/long-runs/soak.json --plot docs/figures/soak.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import UsageError
from simhost.cli.options import (add_agent_option, add_camera_options, add_senses_options, add_chassis_option, add_frames_option,
                                 add_motor_option, add_out_option, add_robot_id_option, add_task_option,
                                 add_trials_option, body_from, task_from)
from simhost.perf.soak import SoakSettings, format_summary, run_soak


SOAK_MOTOR = "velocity"  # the robot a soak (and each fleet pair) runs unless told


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("soak", help="real time for N minutes: memory, latency and misses per minute",
                            description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minutes", type=float, default=60.0, help="[min] episodes start until this much time has passed")
    p.add_argument("--window", type=float, default=60.0, help="[s] one report per window")
    add_motor_option(p, default=SOAK_MOTOR)
    add_task_option(p)
    add_frames_option(p, default=SoakSettings.max_frames, help=f"max frames per trial (default {SoakSettings.max_frames}:"
                                                               " 15 s at 30 Hz)")
    add_trials_option(p, SoakSettings.max_trials, help="max trials per episode")
    p.add_argument("--episode-offset", type=int, default=0, help="first episode of the validation set")
    add_agent_option(p)
    add_robot_id_option(p, "soak")
    p.add_argument("--router", default=None, help="join this Zenoh router as clients (simhost fleet)")
    p.add_argument("--no-tracemalloc", action="store_true", help="the controller does not trace its heap")
    p.add_argument("--barrier", type=Path, default=None, help="(simhost fleet) ready/go files in this folder")
    add_out_option(p, Path("results/soak"), help="controller log, memory and health files")
    p.add_argument("--json", type=Path, default=None)
    p.add_argument("--plot", type=Path, default=None, help="PNG: RSS, p99 and misses over time")
    p.add_argument("--quiet", action="store_true", help="no progress bar or per-window lines")
    add_chassis_option(p)
    add_camera_options(p)
    add_senses_options(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    try:
        settings = SoakSettings(
            seconds=args.minutes * 60.0, out=args.out, window_s=args.window, body=body_from(args, args.motor),
            task=task_from(args, args.motor), max_frames=args.frames, max_trials=args.trials,
            episode_offset=args.episode_offset, agent=args.agent, robot_id=args.robot_id, router=args.router,
            tracemalloc=not args.no_tracemalloc, barrier_dir=args.barrier,
        )
    except ValueError as exc:
        raise UsageError(f"soak: {exc}") from None
    result = run_soak(settings, progress=not args.quiet)
    if not args.quiet:
        print(format_summary(result))
    for path in (args.json, args.plot):
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
    if args.json:
        write_json(args.json, result)
        if not args.quiet:
            print(f"wrote {args.json}")
    if args.plot:
        from simhost.perf.soak_plot import plot_soak
        plot_soak(result, args.plot)
        if not args.quiet:
            print(f"wrote {args.plot}")
    return 0
