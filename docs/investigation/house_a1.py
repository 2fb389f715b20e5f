"""A1 alone (the goal follower, no escape) on a house set: how the `house` scene kind was calibrated
(docs/house-set.md). Only A1 runs here; no variant of the MB model is looked at.

    nice -n 10 .venv/bin/python docs/investigation/house_a1.py --out results/house_a1/default
    nice -n 10 .venv/bin/python docs/investigation/house_a1.py --set house_opening_width=[2.0,3.0] \\
        --out results/house_a1/wide
    nice -n 10 .venv/bin/python docs/investigation/house_a1.py --standard --out results/house_a1/standard

With `--set NAME=JSON` (fields of `simhost.world.scene_settings.SceneSettings`), the 15 house scenes (the
seeds of `house_scene_seeds`) are generated with those settings and saved as scene files in
`<out>/scenes/`, and 105 velocity episodes are drawn on them as the standard set is (the authors'
iGibson rule, `RandomPairSettings`, `DATASET_SEED`, 7 a scene) into `<out>/episodes.json`. With no
`--set` they are the standard house scenes and episodes. `--standard` runs the committed set
(`simhost/data/val_velocity_house.json`) instead. Then A1, trial 1, on the velocity robot (published
profile), 500 frames, through the benchmark's own job runner (`simhost.experiments`); resumable.
Prints A1's SR, SPL and collisions, the share of episodes whose straight line is free of fixed
solids, and SR by start-goal distance.
"""

from __future__ import annotations

import argparse
import sys
import dataclasses
import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, run_main
from simhost.experiments.jobs import RunSpec, job_from_episode
from simhost.experiments.results_log import ResultsLog, read_lines
from simhost.experiments.runner import run_pending
from simhost.experiments.workers import PoolSettings
from simhost.task.datasets import DATASET_SEED, dataset_path, read_episode_file
from simhost.task.episode_sampling import RandomPairSettings, build_validation_set
from simhost.task.episodes import write_dataset
from simhost.world.motors import sim_motor
from simhost.task.tasks import task_named
from simhost.world.camera import CameraSettings
from simhost.world.engine import WorldSettings
from simhost.world.sim_body import SimBodySettings
from simhost.world.geodesic import segments_free
from simhost.world.scene_ids import load_scene
from simhost.world.scene_generator import generate_scene
from simhost.world.scene_json import save_scene_json
from simhost.world.scene_sets import house_scene_seeds
from simhost.world.scene_settings import SceneSettings

FRAMES = 500
REACH = 10.5  # [m] about as far as the velocity robot drives in FRAMES frames (0.64 m/s at 30 Hz, less the turn)


def _override(text: str) -> tuple[str, object]:
    name, _, value = text.partition("=")
    fields = {f.name for f in dataclasses.fields(SceneSettings)}
    if name not in fields:
        raise argparse.ArgumentTypeError(f"--set: unknown SceneSettings field {name!r}")
    try:
        parsed = json.loads(value)
    except json.JSONDecodeError:
        raise argparse.ArgumentTypeError(f"--set {name}: expected a JSON value, got {value!r}") from None
    return name, tuple(parsed) if isinstance(parsed, list) else parsed


def house_episodes(out: Path, overrides: dict, extra: int = 0) -> Path:
    """The 15 house scenes under `overrides` (and `extra` more, seeds 3001..., for a steadier screen),
    saved in `out/scenes`, and their episodes, 7 a scene."""
    settings = dataclasses.replace(SceneSettings(), **overrides)
    split = {**house_scene_seeds(), **{f"screen_{k:02d}": (3001 + k, "house") for k in range(extra)}}
    scenes = [generate_scene(seed, kind, settings, scene_id=sid) for sid, (seed, kind) in split.items()]
    episodes = build_validation_set(scenes, "velocity", 7 * len(scenes), DATASET_SEED, settings=RandomPairSettings(),
                                    grid_fn=sim_motor("velocity").grid)
    (out / "scenes").mkdir(parents=True, exist_ok=True)
    for scene in scenes:
        save_scene_json(scene, out / "scenes" / f"{scene.scene_id}.json")
    path = out / "episodes.json"
    write_dataset(path, [dataclasses.replace(e, scene_id=f"scenes/{e.scene_id}.json") for e in episodes])
    return path


def straight_line_free(episodes: list) -> list[bool]:
    """Whether each episode's straight line misses every fixed solid (movable ones may be pushed)."""
    free, grids = [], {}
    for e in episodes:
        if e.scene_id not in grids:
            scene = load_scene(e.scene_id)
            grids[e.scene_id] = sim_motor("velocity").grid(dataclasses.replace(scene, obstacles=tuple(
                o for o in scene.obstacles if not o.movable)))
        free.append(bool(segments_free(grids[e.scene_id], np.array([e.start_xy]), np.array([e.goal_xy]))[0]))
    return free


def draw_houses(scene_ids: list[str], work: Path, path: Path) -> None:
    """The scenes top-down as `trial_report.plot_trials` draws them (movable objects brown), side by side."""
    import cv2

    from simhost.experiments.trial_report import plot_trials

    panels = []
    for sid in scene_ids:
        scene = load_scene(sid)
        x0, y0, x1, y1 = scene.bounds
        one = work / f"{sid}.png"
        plot_trials(scene, [], one, title=f"{sid}: {x1 - x0:.1f} m × {y1 - y0:.1f} m, "
                    f"{sum(o.movable for o in scene.obstacles)} movable", robot_height=sim_motor("velocity").shape.height)
        panels.append(cv2.imread(str(one)))
    rows = [cv2.hconcat(panels[i:i + 2]) for i in range(0, len(panels), 2)]
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), cv2.vconcat(rows))


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--set", type=_override, action="append", default=[], metavar="NAME=JSON")
    p.add_argument("--standard", action="store_true", help="the committed set, simhost/data/val_velocity_house.json")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--figure", type=Path, default=None, metavar="PNG",
                   help="only draw house_00..house_03 top-down (the benchmark's scene drawing) into one PNG")
    p.add_argument("--extra-scenes", type=int, default=0, help="with --geometry-only: this many more house scenes")
    p.add_argument("--geometry-only", action="store_true",
                   help="no A1 runs: only the episodes' distances and straight lines (a quick screen)")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    overrides = dict(args.set)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.figure is not None:
        draw_houses(list(house_scene_seeds())[:4], args.out, args.figure)
        return 0
    if args.standard:
        if overrides:
            raise SystemExit("--standard: the committed set has the default settings; leave --set out")
        path = dataset_path("velocity_house")
    else:
        path = house_episodes(args.out, overrides, args.extra_scenes if args.geometry_only else 0)
    episodes = read_episode_file(path)
    if args.geometry_only:
        free = straight_line_free(episodes)
        short = [e.euclidean_distance <= REACH for e in episodes]
        both = sum(f and r for f, r in zip(free, short)) / len(episodes)
        print(f"overrides {overrides or '(defaults)'}, {len(episodes)} episodes: straight line free {sum(free) / len(free):.3f}, start-goal"
              f" ≤ {REACH} m {sum(short) / len(short):.3f}, both {both:.3f}")
        return 0
    runs = (RunSpec("A1", {"variant": "A1"}, 1, False),)
    task, body = replace(task_named("igibson_authors"), max_frames=FRAMES), SimBodySettings(
        motor="velocity", camera=CameraSettings(64, 64, enabled=False), world=WorldSettings(renderer="tiny"))
    jobs = [job_from_episode(e, "bench", runs, task, body, keep_paths=False) for e in episodes]
    results = ResultsLog(args.out / "a1", {"kind": "house_a1", "frames": FRAMES, "episodes": str(path.resolve()),
                                           "overrides": {k: list(v) if isinstance(v, tuple) else v
                                                         for k, v in overrides.items()}})
    run_pending(jobs, results, PoolSettings(workers=args.workers, log_dir=args.out / "logs"), desc="A1")
    by_key = {line["key"]: line for line in read_lines(results.trials_path)}
    lines = [by_key[j.key] for j in jobs if j.key in by_key]
    n = len(lines)
    sr = sum(line["success"] for line in lines) / n
    spl = sum(line["spl"] for line in lines) / n
    coll = sum(line["collisions"] for line in lines) / n
    free = straight_line_free(episodes)
    outcomes: dict[str, int] = {}
    for line in lines:
        outcomes[line["outcome"]] = outcomes.get(line["outcome"], 0) + 1
    print(f"overrides {overrides or '(defaults)'}; {path}")
    print(f"A1 velocity, published profile, {FRAMES} frames, {n} episodes: SR {sr:.3f}  SPL {spl:.3f}"
          f"  collisions {coll:.1f}  outcomes {outcomes}")
    print(f"straight line free of fixed solids: {sum(free) / len(free):.3f}")
    euclid = {f"{e.motor}/{e.episode_id}": e.euclidean_distance for e in episodes}
    for lo, hi in ((0, 5), (5, 8), (8, 10), (10, math.inf)):
        group = [line for line in lines if lo <= euclid[line["key"]] < hi]
        if group:
            print(f"  start-goal {lo}-{hi} m: {len(group)} episodes, A1 SR {sum(x['success'] for x in group) / len(group):.3f}")
    summary = {"overrides": {k: list(v) if isinstance(v, tuple) else v for k, v in overrides.items()},
               "episodes": str(path), "n": n, "SR": round(sr, 4), "SPL": round(spl, 4), "collisions": round(coll, 2),
               "outcomes": outcomes, "straight_free": round(sum(free) / len(free), 4)}
    write_json(args.out / "a1_summary.json", summary)
    return 0


if __name__ == "__main__":
    sys.exit(run_main("docs/investigation/house_a1.py", main))
