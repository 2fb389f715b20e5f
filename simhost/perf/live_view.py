"""Lockstep frames/s with and without the live view, on this machine:

    python -m simhost.perf.live_view [--frames 1500] [--repeats 3] [--motor discrete] [--json out.json]

Each measurement is one trial of `--frames` lockstep frames (an unreachable goal, so every frame
is measured) between the pybullet body and the controller process; "live" adds the live view
process (`python -m liveview`, a Zenoh client of the controller) and a viewer subscribed
to all its channels (`python -m simhost.viz.ws_client`, its own process, as Foxglove would be).
The two conditions alternate (off, on, off, on, ...) so that the machine's load falls on both.
Prints the median frames/s of each, the slowdown, the per-frame p50 / p99, what the viewer
received, and the machine with its load average.
"""

from __future__ import annotations

import argparse
import json
import socket
import statistics
import subprocess
import sys
import time
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from protocol.cli_errors import add_renamed_option
from protocol.measurement import machine_info, percentiles
from protocol.transport import ZenohSettings, free_tcp_endpoint
from simhost.task.experiment import EpisodePlan, run_episode
from simhost.transport.body_link import BodyLink, LinkSettings
from simhost.transport.launch import ROOT, controller_process, module_process
from simhost.viz.run_options import wait_ready
from simhost.world.scene_ids import load_scene
from simhost.world.sim_body import SimBody, SimBodySettings


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def measure(scene, robot: str, frames: int, live: bool, logs: Path) -> dict:
    """One lockstep trial of `frames` frames; with `live`, the live view and a viewer run beside it."""
    x0, y0, x1, y1 = scene.bounds
    start, goal = ((x0 + x1) / 2, (y0 + y1) / 2, 0.0), (x1 + 100.0, y1 + 100.0)
    plan = EpisodePlan(episode_id=f"live-bench-{robot}", start=start, goal=goal, motor=robot, max_frames=frames,
                       max_trials=1, stop_when_learnt=False,
                       success_rule="stop_within" if robot == "discrete" else "centre_within")
    endpoint = free_tcp_endpoint()
    viewer = None
    with ExitStack() as stack:
        body = stack.enter_context(SimBody(scene, SimBodySettings(motor=robot)))
        stack.enter_context(controller_process(endpoint, log_path=logs / "controller.log"))
        if live:
            port = _free_port()
            log_path = logs / "live.log"
            proc = stack.enter_context(module_process("liveview", ["--connect", endpoint, "--port", str(port)],
                                                      log_path=log_path))
            wait_ready(proc, log_path)
            viewer = subprocess.Popen([sys.executable, "-m", "simhost.viz.ws_client", f"ws://127.0.0.1:{port}",
                                       "--seconds", "600"], cwd=ROOT, stdout=subprocess.PIPE, text=True)
            time.sleep(1.0)  # the viewer connects and subscribes
        link = stack.enter_context(BodyLink(LinkSettings(zenoh=ZenohSettings(connect=(endpoint,)))))
        link.wait_for_controller()
        run_episode(link, body, EpisodePlan(**{**plan.__dict__, "max_frames": 50}))  # warm-up
        cpu0 = _cpu_seconds(stack_procs := _children())
        t0 = time.perf_counter()
        record = run_episode(link, body, plan)[0]
        wall = time.perf_counter() - t0
        cpu = {name: round(v - cpu0.get(name, 0.0), 3) for name, v in _cpu_seconds(stack_procs).items()}
        received = None
        if viewer is not None:
            time.sleep(0.5)
            viewer.terminate()
            out, _ = viewer.communicate(timeout=20)
            received = json.loads(out.strip().splitlines()[-1])["counts"] if out.strip() else {}
    per_frame = np.diff(np.asarray(record.stamps)).tolist()
    return {"live": live, "frames": record.frames, "fps": record.frames / wall, "frame": percentiles(per_frame, scale=1e3, unit="_ms"),
            "viewer_received": received, "cpu_s": cpu}


def _children() -> dict:
    """This process and its children (controller, live view, viewer), by what they run."""
    try:
        import psutil
    except ImportError:  # psutil comes with the test extra; without it no CPU figures
        return {}
    me = psutil.Process()
    out = {"body (this process)": me}
    for child in me.children():
        cmd = " ".join(child.cmdline())
        name = next((n for n in ("liveview", "simhost.viz.ws_client", "controller") if n in cmd), cmd[:40])
        out[name] = child
    return out


def _cpu_seconds(procs: dict) -> dict[str, float]:
    out = {}
    for name, proc in procs.items():
        try:
            t = proc.cpu_times()
            out[name] = t.user + t.system
        except Exception:  # gone
            pass
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m simhost.perf.live_view", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scene", default="val_00")
    add_renamed_option(p, "--motor", "--robot", choices=("discrete", "velocity"), default="discrete")
    p.add_argument("--frames", type=int, default=1500)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--logs", type=Path, default=Path("results/bench_live"))
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args(argv)
    args.logs.mkdir(parents=True, exist_ok=True)
    scene = load_scene(args.scene)
    load_before = machine_info()["load_average"]
    runs = []
    for i in range(args.repeats):
        for live in (False, True):
            r = measure(scene, args.motor, args.frames, live, args.logs)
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
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"machine": machine, "load_before": load_before, "robot": args.motor,
                                         "scene": args.scene, "frames": args.frames, "runs": runs,
                                         "slowdown": slowdown}, indent=1))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
