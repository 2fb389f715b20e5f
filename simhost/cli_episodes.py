"""`python -m simhost episodes`: (re)generate the standard validation episode sets, bit-identically."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from simhost.episodes import build_validation_set, read_dataset, write_dataset
from simhost.scenes import validation_scene, validation_scene_seeds

DATA_DIR = Path(__file__).resolve().parent / "data"
DATASET_SEED = 2026
EPISODES_PER_ROBOT = 105  # 7 per validation scene


def dataset_path(robot: str) -> Path:
    return DATA_DIR / f"val_{robot}.json"


def standard_dataset(robot: str):
    """The standard validation episodes of `robot`, as kept in the repo."""
    path = dataset_path(robot)
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: regenerate it with `python -m simhost episodes`")
    return read_dataset(path)


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("episodes", help="regenerate the standard validation episode sets", description=__doc__)
    p.add_argument("--robot", choices=("discrete", "velocity", "both"), default="both")
    p.add_argument("--n", type=int, default=EPISODES_PER_ROBOT, help="episodes per robot")
    p.add_argument("--seed", type=int, default=DATASET_SEED)
    p.add_argument("--out", type=Path, default=DATA_DIR)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    log = logging.getLogger("simhost.episodes")
    scenes = [validation_scene(scene_id) for scene_id in validation_scene_seeds()]
    args.out.mkdir(parents=True, exist_ok=True)
    for robot in (("discrete", "velocity") if args.robot == "both" else (args.robot,)):
        log.info("sampling %d %s-robot episodes over %d scenes", args.n, robot, len(scenes))
        episodes = build_validation_set(scenes, robot, n_total=args.n, seed=args.seed)  # type: ignore[arg-type]
        path = args.out / f"val_{robot}.json"
        write_dataset(path, episodes)
        print(f"{path}: {len(episodes)} episodes over {len({e.scene_id for e in episodes})} scenes")
    return 0
