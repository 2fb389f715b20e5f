"""`python -m simhost run` (`make run`): the controller and the simulator as two processes over
Zenoh on loopback; one episode of up to 20 trials in lockstep; a table, JSON and a picture."""

from __future__ import annotations

import argparse
import logging
import platform
import time
from contextlib import ExitStack
from pathlib import Path

from tqdm import tqdm

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import UsageError
from protocol.robot_link import RobotLink, RobotLinkSettings
from protocol.transport import ZenohSettings, free_tcp_endpoint
from simhost.cli.options import (add_agent_option, add_camera_options, add_senses_options, add_chassis_option, add_frames_option,
                                 add_link_options, add_motor_option, add_out_option, add_task_option,
                                 add_trials_option, body_from, renderer_from, task_from)
from simhost.cli.ray_progress import RayProgress
from simhost.world.motors import sim_motor
from simhost.task.datasets import standard_dataset
from simhost.task.episode_runner import EpisodePlan, run_episode
from simhost.transport.launch import controller_process
from simhost.experiments.trial_report import format_table, plot_trials, trial_rows
from simhost.task.episode_sampling import episode_by_hand, sample_episodes
from simhost.world.scene_ids import load_scene
from simhost.world.sim_body import SimBody
from simhost.viz.run_options import add_options as add_viz_options, attach as attach_viz, hold_live, start_live

DEFAULT_INDEX = 0  # the first episode of the motor's standard set


def episode_at(episodes: list, index: int, what: str):
    """`episodes[index]`, or a UsageError naming the range (`what` names the option and the set)."""
    if not 0 <= index < len(episodes):
        raise UsageError(f"{what} has episodes 0..{len(episodes) - 1}, not {index}")
    return episodes[index]


def _floats(n: int):
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {n} numbers separated by commas, got {text!r}") from None
        if len(values) != n:
            raise argparse.ArgumentTypeError(f"expected {n} numbers separated by commas, got {text!r}")
        return values
    return parse


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("run", help="one episode, controller and body as two processes", description=__doc__)
    add_motor_option(p)
    p.add_argument("--episode", default=None, help="episode_id from the standard validation set")
    p.add_argument("--index", type=int, default=None, help="or its index in the set")
    p.add_argument("--scene-file", type=Path, default=None,
                   help="a scene of your own (JSON: walls, boxes, cylinders, textures, or a mesh_path);"
                        " one episode is sampled in it with --seed")
    p.add_argument("--scene", default=None, metavar="SCENE",
                   help="any scene: a validation id (val_03), a designed one, gen_<kind>_<seed> (e.g."
                        " gen_rooms_7), or a scene file (.json, .urdf, .obj); one episode is sampled in it"
                        " with --seed, or given with --start/--goal")
    p.add_argument("--start", type=_floats(3), default=None, metavar="X,Y,YAW",
                   help="[m, m, rad] start by hand (with --goal; needs --scene or --scene-file); a negative x"
                        " needs the = form: --start=-2.5,0,0")
    p.add_argument("--goal", type=_floats(2), default=None, metavar="X,Y", help="[m] goal by hand")
    p.add_argument("--seed", type=int, default=0, help="episode sampling seed for --scene / --scene-file")
    p.add_argument("--variant", choices=("full", "A1", "A2"), default="full")
    add_agent_option(p, owned=("variant",))
    add_trials_option(p, 20)
    add_frames_option(p)
    add_task_option(p)
    p.add_argument("--timing", choices=("lockstep", "realtime"), default="lockstep")
    add_link_options(p)
    add_out_option(p, Path("results/run"))
    add_viz_options(p)  # --record, --video, --live, --live-port (simhost/viz/run_options.py)
    add_chassis_option(p)
    add_camera_options(p)
    add_senses_options(p)
    p.set_defaults(handler=run)


def plan_for(episode, motor: str, args: argparse.Namespace) -> EpisodePlan:
    return EpisodePlan(
        episode.episode_id, start=(*episode.start_xy, episode.start_yaw), goal=episode.goal_xy, motor=motor,
        task=task_from(args, motor), agent={**args.agent, "variant": args.variant},
        geodesic_length=episode.geodesic_length, success_radius=episode.success_radius,
        max_trials=args.trials if args.variant == "full" else 1, timing=args.timing,
    )


def run(args: argparse.Namespace) -> int:
    log = logging.getLogger("simhost.run")
    if args.hold is not None and not args.live:
        raise UsageError("run: --hold: only with --live (it keeps the live view serving after the run)")
    if args.scene is not None and args.scene_file is not None:
        raise UsageError("run: --scene and --scene-file: give one")
    if (args.start is None) != (args.goal is None):
        raise UsageError("run: --start and --goal go together")
    spec = str(args.scene_file) if args.scene_file is not None else args.scene
    if args.start is not None and spec is None:
        raise UsageError("run: --start/--goal: say in which scene with --scene or --scene-file")
    record = sim_motor(args.motor)
    if spec is not None:
        try:
            scene = load_scene(spec, Path.cwd())
            progress = RayProgress()
            try:
                grid = record.grid(scene, progress=progress)
            finally:
                progress.close()
            if args.start is not None:
                episodes = [episode_by_hand(scene, grid, args.start, args.goal, args.motor)]
            else:
                episodes = sample_episodes(scene, grid, 1, args.seed, args.motor)
        except ValueError as exc:  # EpisodeSamplingError names the rule and how to relax it
            raise UsageError(f"run: {exc}" if spec in str(exc) else f"run: {spec}: {exc}") from None
        args.index = 0
    elif record.dataset is None:
        raise UsageError(f"run: the {args.motor} robot has no standard episode set: give --scene")
    else:
        episodes = standard_dataset(record.dataset)
    if args.episode is not None:
        chosen = [e for e in episodes if e.episode_id == args.episode]
        if not chosen:
            raise UsageError(f"run: no episode {args.episode!r} in the {args.motor} validation set")
        episode = chosen[0]
    else:
        episode = episode_at(episodes, args.index if args.index is not None else DEFAULT_INDEX,
                             f"run: --index: the {args.motor} validation set")
    scene = scene if spec is not None else load_scene(episode.scene_id)
    plan = plan_for(episode, args.motor, args)
    body_settings = body_from(args, args.motor)
    args.out.mkdir(parents=True, exist_ok=True)
    endpoint = free_tcp_endpoint()
    renderer = renderer_from(args)
    print(f"episode {episode.episode_id} in scene {scene.scene_id}: {args.motor} robot, variant {args.variant},"
          f" geodesic {episode.geodesic_length:.2f} m, task {plan.task.name}; {args.size} px {renderer} camera;"
          f" controller on {args.connect or endpoint}")
    started = time.monotonic()

    def on_trial(record) -> None:
        bar.update(1)
        bar.set_postfix_str(f"trial {record.spec.trial}: {record.outcome}, {record.collisions} collisions")

    with SimBody(scene, body_settings) as body, ExitStack() as stack:
        if args.connect is None:
            stack.enter_context(controller_process(endpoint, robot_id=args.robot_id, timing=args.timing,
                                                   log_path=args.out / "controller.log"))
        if args.live:
            url = start_live(stack, endpoint=args.connect or endpoint, robot_id=args.robot_id, port=args.live_port,
                             scene=scene, goal=plan.goal, success_radius=plan.radius, out=args.out)
            print(f"live view on {url} (open it in Foxglove or Lichtblick)")
        settings = RobotLinkSettings(robot_id=args.robot_id, zenoh=ZenohSettings(connect=(args.connect or endpoint,)),
                                     wait_controller_s=args.wait)
        with RobotLink(settings) as link, ExitStack() as viz:
            attached = attach_viz(viz, link, robot_id=args.robot_id, scene=scene, record=args.record,
                                  metadata={"body": "sim", "motor": args.motor, "timing": args.timing,
                                            "controller_agent": "{}", "recorder": "python -m simhost run",
                                            "episode": episode.episode_id, "scene": scene.scene_id},
                                  video_dir=args.out / "video" if args.video else None,
                                  robot_height=record.shape.height)
            link.wait_for_controller()
            bar = tqdm(total=plan.max_trials, unit="trial", desc="trials")  # after the waits, which may fail
            records = run_episode(link, body, plan, on_trial=lambda r: (on_trial(r), attached.on_trial(r)), log=log)
            bar.close()
            wall = time.monotonic() - started
            _write_results(args, episode, scene, plan, records, wall, renderer, record.shape.height)
            for line in attached.describe():
                print(line)
            if args.live:  # the viewer keeps the scene, the goal and the controller's session
                hold_live(url, args.hold)
    return 0


def _write_results(args: argparse.Namespace, episode, scene, plan: EpisodePlan, records: list, wall: float,
                   renderer: str, robot_height: float) -> None:
    """The table, results.json and trials.png of the episode (before a live view is held)."""
    rows = trial_rows(records)
    frames = sum(r["frames"] for r in rows)
    print(format_table(rows))
    summary = {
        "episode": {"episode_id": episode.episode_id, "scene_id": episode.scene_id, "motor": args.motor,
                    "variant": args.variant, "agent": plan.agent,
                    "controller_runs": records[0].agent if records else None,  # variant, profile, overrides
                    "start": plan.start, "goal": plan.goal,
                    "geodesic_length": episode.geodesic_length},
        "task": plan.task.describe(),
        "body": body_from(args, args.motor).to_dict(),
        "trials": rows,
        "wall_s": round(wall, 2),
        "frames": frames,
        "frames_per_s": round(frames / wall, 1) if wall > 0 else None,
        "renderer": renderer,
        "image_size": args.size,
        "machine": {"platform": platform.platform(), "python": platform.python_version()},
    }
    write_json(args.out / "results.json", summary)
    plot_trials(scene, records, args.out / "trials.png",
                title=f"{episode.episode_id} ({args.motor}, {args.variant}): {len(records)} trials",
                robot_height=robot_height)
    print(f"{frames} frames in {wall:.1f} s ({frames / wall:.0f} frames/s)")
    print(f"wrote {args.out / 'results.json'} and {args.out / 'trials.png'}")
