"""`python -m simhost speed`: how fast the simulator host evaluates frames on this machine:
per motor kind, the camera and physics times, the stages of one evaluated frame in process, and
frames/s in process and over Zenoh (two processes) measured in the same run
(`simhost.perf.speed` says what each figure is). `--compare OLD.json` prints an earlier
run's figures beside these (before/after). The old name `bench-speed` still runs it."""

from __future__ import annotations

import argparse
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import add_renamed_option, read_json_file
from protocol.helpers.measurement import machine_info
from simhost.cli.options import (add_camera_options, add_senses_options, add_chassis_option, add_motor_option, add_task_option, body_from,
                                 motors_from, positive_int, task_from)
from simhost.perf.speed import ROUNDS, format_speed, run_speed
from simhost.world.scene_ids import load_scene


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("speed", aliases=["bench-speed"],
                            help="simulator, in-process and two-process throughput, by stage", description=__doc__)
    p.add_argument("--scene", default="val_00")
    add_renamed_option(p, "--samples", "--frames", type=positive_int, default=600, metavar="N",
                       help="frames timed per measurement")
    add_motor_option(p, default="all", every=True)
    add_task_option(p)
    p.add_argument("--compare", type=Path, default=None, help="an earlier `speed --json` file to compare with")
    p.add_argument("--render-frames", type=int, default=100,
                   help="camera poses per renderer and size in the renderer comparison (on the scene and on a"
                        " generated mesh of >= 100 000 triangles), each drawn once a round, the renderers"
                        f" taking turns ({ROUNDS} rounds); 0: skip it")
    p.add_argument("--json", type=Path, default=None)
    add_chassis_option(p)
    add_camera_options(p)
    add_senses_options(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    before = read_json_file(args.compare) if args.compare else None
    motors = motors_from(args)
    results = run_speed(load_scene(args.scene), {m: body_from(args, m) for m in motors},
                        {m: task_from(args, m) for m in motors}, args.samples, machine=machine_info(),
                        render_frames=args.render_frames)
    results["machine"]["load_average_after"] = machine_info()["load_average"]
    print(format_speed(results, before))
    if args.json:
        write_json(args.json, results)
        print(f"wrote {args.json}")
    return 0
