"""`python -m simhost bench-speed`: how fast the simulator host evaluates frames on this machine:
per robot, the camera and physics times, the stages of one evaluated frame in process, and
frames/s in process and over Zenoh (two processes) measured in the same run
(`simhost.perf.speed` says what each figure is). `--compare OLD.json` prints an earlier
run's figures beside these (before/after)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from protocol.cli_errors import add_renamed_option
from protocol.measurement import machine_info
from simhost.cli.renderer_option import add_renderer_option, renderer_from
from simhost.cli.size_option import add_size_option
from simhost.perf.speed import ROUNDS, format_speed, run_speed
from simhost.world.scene_ids import load_scene


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("bench-speed", help="simulator, in-process and two-process throughput, by stage",
                            description=__doc__)
    p.add_argument("--scene", default="val_00")
    p.add_argument("--frames", type=int, default=600, help="frames per measurement")
    add_size_option(p)
    add_renamed_option(p, "--motor", "--robot", choices=("discrete", "velocity", "both"), default="both")
    p.add_argument("--compare", type=Path, default=None, help="an earlier `bench-speed --json` file to compare with")
    p.add_argument("--render-frames", type=int, default=100,
                   help="camera poses per renderer and size in the renderer comparison (on the scene and on a"
                        " generated mesh of >= 100 000 triangles), each drawn once a round, the renderers"
                        f" taking turns ({ROUNDS} rounds); 0: skip it")
    p.add_argument("--json", type=Path, default=None)
    add_renderer_option(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    before = json.loads(args.compare.read_text()) if args.compare else None
    robots = ("discrete", "velocity") if args.motor == "both" else (args.motor,)
    results = run_speed(load_scene(args.scene), args.frames, args.size, robots, machine=machine_info(),
                        renderer=renderer_from(args), render_frames=args.render_frames)
    results["machine"]["load_average_after"] = machine_info()["load_average"]
    print(format_speed(results, before))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(results, indent=1))
        print(f"wrote {args.json}")
    return 0
