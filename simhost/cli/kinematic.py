"""`python -m simhost kinematic`: the controller process against the small kinematic body
(no physics engine), one episode in lockstep. The quickest check that a controller works."""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from protocol.transport import ZenohSettings, free_tcp_endpoint
from simhost.transport.body_link import BodyLink, LinkSettings
from simhost.task.experiment import EpisodePlan, run_episode
from simhost.world.kinematic import KinematicRobot, KinematicSettings, room_with_obstacle
from simhost.transport.launch import controller_process


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("kinematic", help="run the controller against the kinematic body", description=__doc__)
    p.add_argument("--motor", choices=("discrete", "velocity"), default="discrete")
    p.add_argument("--trials", type=int, default=5)
    p.add_argument("--frames", type=int, default=300, help="max frames per trial")
    p.add_argument("--variant", choices=("full", "A1", "A2"), default="full")
    p.add_argument("--connect", default=None,
                   help="connect to a controller already running there instead of starting one")
    p.add_argument("--out", type=Path, default=Path("results/kinematic"))
    p.add_argument("--wait", type=float, default=30.0, metavar="SECONDS",
                   help="[s] how long to wait for the controller (with --connect: one you started) before giving up")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    log = logging.getLogger("simhost.world.kinematic")
    args.out.mkdir(parents=True, exist_ok=True)
    robot = KinematicRobot(room_with_obstacle(), KinematicSettings(motor=args.motor))
    plan = EpisodePlan.for_robot(
        "kinematic-0", args.motor, {"variant": args.variant}, start=(1.0, 3.0, 0.0), goal=(5.0, 3.0),
        geodesic_length=None, max_frames=args.frames, max_trials=args.trials,
    )
    rows = []

    def show(record) -> None:
        rows.append({"trial": record.spec.trial, "outcome": record.outcome, "frames": record.frames,
                     "collisions": record.collisions, "path_length": round(record.path_length, 3)})
        log.info("trial %d: %s after %d frames, %d collisions, path %.2f m", record.spec.trial,
                 record.outcome, record.frames, record.collisions, record.path_length)

    def episode(endpoint: str) -> None:
        settings = LinkSettings(zenoh=ZenohSettings(connect=(endpoint,)), wait_controller_s=args.wait)
        with BodyLink(settings) as link:
            link.wait_for_controller()
            run_episode(link, robot, plan, on_trial=show, log=log)

    if args.connect:
        episode(args.connect)
    else:
        endpoint = free_tcp_endpoint()
        with controller_process(endpoint, log_path=args.out / "controller.log"):
            episode(endpoint)
    (args.out / "results.json").write_text(json.dumps(rows, indent=1))
    print(f"{'trial':>5} {'outcome':>8} {'frames':>6} {'collisions':>10} {'path m':>7}")
    for r in rows:
        print(f"{r['trial']:>5} {r['outcome']:>8} {r['frames']:>6} {r['collisions']:>10} {r['path_length']:>7.2f}")
    print(f"results: {args.out / 'results.json'}")
    return 0
