"""`python -m simhost record --out run.mcap`: one episode, controller and body as two processes,
with every frame, command, control call and telemetry message recorded to MCAP
(`protocol/recording.py` describes the channels), and beside them the Foxglove channels that
Foxglove and Lichtblick decode (camera, poses, path, goal, scene, MB signals, events:
`protocol/liveview/channels.py`; needs the viz extra). Replay it with `python -m simhost replay`.

    python -m simhost record --out run.mcap --body kinematic --trials 2 --frames 100
    python -m simhost record --out run.mcap --body sim --motor velocity --index 3 --timing realtime
"""

from __future__ import annotations

import argparse
import json
import logging
from contextlib import ExitStack
from pathlib import Path

from protocol.robot_link import RobotLink, RobotLinkSettings
from protocol.transport import ZenohSettings, free_tcp_endpoint
from simhost.cli.options import (add_camera_options, add_senses_options, add_chassis_option, add_frames_option, add_link_options,
                                 add_motor_option, add_task_option, add_trials_option, body_from, camera_from,
                                 senses_from, task_from)
from simhost.world.motors import sim_motor
from simhost.task.episode_runner import EpisodePlan, run_episode
from simhost.transport.launch import controller_process
from simhost.viz.run_options import attach, require_foxglove

FRAMES = 200  # a recorded trial's frames (a recording holds every frame: keep it short)


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("record", help="run one episode and record it to MCAP", description=__doc__,
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True, help="the .mcap file to write")
    p.add_argument("--body", choices=("kinematic", "sim"), default="kinematic",
                   help="the kinematic body (no physics engine) or the pybullet simulator")
    add_motor_option(p)
    add_task_option(p)
    p.add_argument("--index", type=int, default=0, help="sim: episode index in the standard validation set")
    p.add_argument("--variant", choices=("full", "A1", "A2"), default="full")
    add_trials_option(p, 2)
    add_frames_option(p, default=FRAMES, help=f"max frames per trial (default {FRAMES}: a recording holds every frame)")
    p.add_argument("--timing", choices=("lockstep", "realtime"), default="lockstep")
    add_link_options(p)
    add_chassis_option(p)
    add_camera_options(p)
    add_senses_options(p)
    p.set_defaults(handler=run)


def _plan_and_body(args: argparse.Namespace, stack: ExitStack):
    task = task_from(args, args.motor)
    if args.body == "kinematic":
        from simhost.viz.scene_markers import scene_from_rects
        from simhost.world.kinematic import KinematicRobot, KinematicSettings, room_with_obstacle

        body = KinematicRobot(room_with_obstacle(), KinematicSettings(motor=args.motor, camera=camera_from(args),
                                                                     senses=senses_from(args, args.motor)))
        scene = scene_from_rects(room_with_obstacle())
        plan = EpisodePlan("kinematic-0", start=(1.0, 3.0, 0.0), goal=(5.0, 3.0), motor=args.motor, task=task,
                           agent={"variant": args.variant}, max_trials=args.trials, stop_when_learnt=False,
                           timing=args.timing)
        return plan, body, scene, {"episode": plan.episode_id}
    from simhost.cli.run import episode_at
    from simhost.task.datasets import standard_dataset
    from simhost.world.scene_ids import load_scene
    from simhost.world.sim_body import SimBody

    episode = episode_at(standard_dataset(sim_motor(args.motor).dataset), args.index,
                         f"record: --index: the {args.motor} validation set")
    scene = load_scene(episode.scene_id)
    body = stack.enter_context(SimBody(scene, body_from(args, args.motor)))
    plan = EpisodePlan(episode.episode_id, start=(*episode.start_xy, episode.start_yaw), goal=episode.goal_xy,
                       motor=args.motor, task=task, agent={"variant": args.variant},
                       geodesic_length=episode.geodesic_length, success_radius=episode.success_radius,
                       max_trials=args.trials, stop_when_learnt=False, timing=args.timing)
    return plan, body, scene, {"episode": episode.episode_id, "scene": episode.scene_id}


def run(args: argparse.Namespace) -> int:
    log = logging.getLogger("simhost.record")
    require_foxglove("record")
    endpoint = args.connect or free_tcp_endpoint()
    with ExitStack() as stack:
        plan, body, scene, facts = _plan_and_body(args, stack)
        if args.connect is None:
            log_path = args.out.with_suffix(".controller.log")
            args.out.parent.mkdir(parents=True, exist_ok=True)
            stack.enter_context(controller_process(endpoint, robot_id=args.robot_id, timing=args.timing,
                                                   log_path=log_path))
        metadata = {"body": args.body, "motor": args.motor, "timing": args.timing, "controller_agent": "{}",
                    "task": plan.task.name, "recorder": "python -m simhost record", **facts}
        link = stack.enter_context(RobotLink(RobotLinkSettings(robot_id=args.robot_id,
                                                               zenoh=ZenohSettings(connect=(endpoint,)),
                                                               wait_controller_s=args.wait)))
        attached = attach(stack, link, robot_id=args.robot_id, scene=scene, record=args.out, metadata=metadata,
                          video_dir=None)
        recorder = attached.recorder  # closed before the link
        link.wait_for_controller()
        records = run_episode(link, body, plan, on_trial=attached.on_trial, log=log)
    counts = {topic.rsplit("/", 1)[-1]: n for topic, n in recorder.counts.items()}
    for r in records:
        print(f"trial {r.spec.trial}: {r.outcome}, {r.frames} frames, {r.collisions} collisions")
    print(f"wrote {args.out}: {json.dumps(counts)} messages per channel")
    return 0
