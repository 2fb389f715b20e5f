"""`python -m simhost latency`: latency and throughput of the real two processes (pybullet body +
controller process over Zenoh on loopback), in lockstep and in real time at 30 Hz, with where the
round trip goes (`simhost.perf.latency` says what each figure is). `--load N` runs N
CPU-burning processes meanwhile. Prints a table; `--json PATH` writes
`{"machine": ..., "lockstep": {...}, "realtime": {...}}`. The old name `profile` still runs it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import UsageError
from simhost.cli.options import (add_camera_options, add_senses_options, add_chassis_option, add_motor_option, add_task_option, body_from,
                                 task_from)
from simhost.perf.latency import MAX_SECONDS, format_table, run_latency


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("latency", aliases=["profile"],
                            help="latency/throughput of body + controller, lockstep and real time",
                            description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=10.0, help=f"[s] measured per mode (<= {MAX_SECONDS:.0f})")
    p.add_argument("--load", type=int, default=0, help="extra CPU-burning processes while measuring")
    add_motor_option(p, default="velocity")
    add_task_option(p)
    p.add_argument("--scene", default="val_00")
    p.add_argument("--modes", default="lockstep,realtime", help="comma-separated: lockstep, realtime")
    p.add_argument("--json", type=Path, default=None)
    add_chassis_option(p)
    add_camera_options(p)
    add_senses_options(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    modes = tuple(m.strip() for m in args.modes.split(",") if m.strip())
    try:
        results = run_latency(body_from(args, args.motor), task_from(args, args.motor), args.scene, args.seconds,
                              args.load, modes)
    except ValueError as exc:
        raise UsageError(f"latency: {exc}") from None
    print(format_table(results))
    if args.json:
        write_json(args.json, results)
        print(f"wrote {args.json}")
    return 0
