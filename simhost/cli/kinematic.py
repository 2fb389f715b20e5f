"""`python -m simhost kinematic`: the controller process against the small kinematic body
(no physics engine), one episode in lockstep. The quickest check that a controller works."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.robot_link import RobotLink, RobotLinkSettings
from protocol.transport import ZenohSettings, free_tcp_endpoint
from simhost.cli.options import (add_camera_options, add_senses_options, add_frames_option, add_link_options, add_motor_option,
                                 add_out_option, add_task_option, add_trials_option, camera_from, senses_from, task_from)
from simhost.task.episode_runner import EpisodePlan, run_episode
from simhost.transport.launch import controller_process
from simhost.world.kinematic import KinematicRobot, KinematicSettings, room_with_obstacle

FRAMES = 300  # a trial's frames: the room is small (a quick check, not an experiment)


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("kinematic", help="run the controller against the kinematic body", description=__doc__)
    add_motor_option(p)
    add_task_option(p)
    add_trials_option(p, 5)
    add_frames_option(p, default=FRAMES, help=f"max frames per trial (default {FRAMES}: the room is small)")
    p.add_argument("--variant", choices=("full", "A1", "A2"), default="full")
    add_link_options(p)
    add_out_option(p, Path("results/kinematic"))
    add_camera_options(p, renderer=False)  # the kinematic body ray-casts its frames
    add_senses_options(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    log = logging.getLogger("simhost.world.kinematic")
    args.out.mkdir(parents=True, exist_ok=True)
    robot = KinematicRobot(room_with_obstacle(), KinematicSettings(motor=args.motor, camera=camera_from(args),
                                                                  senses=senses_from(args, args.motor)))
    plan = EpisodePlan("kinematic-0", start=(1.0, 3.0, 0.0), goal=(5.0, 3.0), motor=args.motor,
                       task=task_from(args, args.motor), agent={"variant": args.variant}, max_trials=args.trials)
    rows = []

    def show(record) -> None:
        rows.append({"trial": record.spec.trial, "outcome": record.outcome, "frames": record.frames,
                     "collisions": record.collisions, "path_length": round(record.path_length, 3)})
        log.info("trial %d: %s after %d frames, %d collisions, path %.2f m", record.spec.trial,
                 record.outcome, record.frames, record.collisions, record.path_length)

    def episode(endpoint: str) -> None:
        settings = RobotLinkSettings(robot_id=args.robot_id, zenoh=ZenohSettings(connect=(endpoint,)),
                                     wait_controller_s=args.wait)
        with RobotLink(settings) as link:
            link.wait_for_controller()
            run_episode(link, robot, plan, on_trial=show, log=log)

    if args.connect:
        episode(args.connect)
    else:
        endpoint = free_tcp_endpoint()
        with controller_process(endpoint, robot_id=args.robot_id, log_path=args.out / "controller.log"):
            episode(endpoint)
    write_json(args.out / "results.json", rows)
    print(f"{'trial':>5} {'outcome':>8} {'frames':>6} {'collisions':>10} {'path m':>7}")
    for r in rows:
        print(f"{r['trial']:>5} {r['outcome']:>8} {r['frames']:>6} {r['collisions']:>10} {r['path_length']:>7.2f}")
    print(f"results: {args.out / 'results.json'}")
    return 0
