"""`python -m simhost live-overhead`: lockstep frames/s with and without the live view on this machine
(`simhost.perf.live_view` says how each run is measured). The two conditions alternate (off, on,
off, on, ...) so that the machine's load falls on both; prints the median frames/s of each, the
slowdown, the per-frame p50 / p99, what the viewer received, and the machine with its load average."""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.measurement import machine_info
from simhost.cli.options import (add_camera_options, add_senses_options, add_chassis_option, add_frames_option, add_motor_option,
                                 add_task_option, body_from, positive_int, task_from)
from simhost.perf.live_view import measure
from simhost.world.scene_ids import load_scene


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("live-overhead", help="lockstep frames/s with and without the live view",
                            description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scene", default="val_00")
    add_motor_option(p)
    add_task_option(p)
    add_frames_option(p, default=1500, help="lockstep frames a run (default 1500)")
    p.add_argument("--repeats", type=positive_int, default=3)
    p.add_argument("--logs", type=Path, default=Path("results/live_view"))
    p.add_argument("--json", type=Path, default=None)
    add_chassis_option(p)
    add_camera_options(p)
    add_senses_options(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    settings, task = body_from(args, args.motor), task_from(args, args.motor)
    args.logs.mkdir(parents=True, exist_ok=True)
    scene = load_scene(args.scene)
    load_before = machine_info()["load_average"]
    runs = []
    for i in range(args.repeats):
        for live in (False, True):
            r = measure(scene, settings, task, args.frames, live, args.logs)
            runs.append(r)
            print(f"run {i + 1} {'live' if live else 'off '}: {r['fps']:.1f} frames/s, frame p50 "
                  f"{r['frame']['p50_ms']:.2f} ms p99 {r['frame']['p99_ms']:.2f} ms"
                  + (f", viewer got {r['viewer_received']}" if live else "") + f"; CPU s {r['cpu_s']}", flush=True)
    machine = machine_info()
    off = [r["fps"] for r in runs if not r["live"]]
    on = [r["fps"] for r in runs if r["live"]]
    slowdown = 1.0 - statistics.median(on) / statistics.median(off)
    p99_off = statistics.median(r["frame"]["p99_ms"] for r in runs if not r["live"])
    p99_on = statistics.median(r["frame"]["p99_ms"] for r in runs if r["live"])
    print(f"machine: {machine['cpu_model']} ({machine['cpu_count']} cpus), load average before {load_before},"
          f" after {machine['load_average']}")
    print(f"{args.motor} robot, scene {args.scene}, {args.frames} lockstep frames x {args.repeats} each")
    print(f"without --live: median {statistics.median(off):.1f} frames/s (runs {', '.join(f'{v:.1f}' for v in off)}),"
          f" frame p99 {p99_off:.2f} ms")
    print(f"with    --live: median {statistics.median(on):.1f} frames/s (runs {', '.join(f'{v:.1f}' for v in on)}),"
          f" frame p99 {p99_on:.2f} ms")
    print(f"slowdown: {100 * slowdown:.1f} % (target <= 10 %)")
    if args.json:
        write_json(args.json, {"machine": machine, "load_before": load_before, "motor": args.motor,
                               "scene": args.scene, "frames": args.frames, "runs": runs, "slowdown": slowdown})
        print(f"wrote {args.json}")
    return 0
