"""The head-on tie under bumper zones (docs/model-choices.md "M1", docs/senses.md): the full model in
the ``mbcx`` profile with ``head_on_side`` "push" (the tie's own side: every centre-zone contact books
the obstacle on the right and escapes left) against "goal_side" (the tie escapes towards the goal),
on each robot, with the continuous bumper (ideal: no contact is an exact tie, so both rules must give
the same lines), each bumper layout alone, and the robot's ``typical`` senses. The first
``--per-scene`` episodes of every scene, ``--trials`` trials each; resumable (``<out>/trials.jsonl``).

    .venv/bin/python -m docs.investigation.head_on_side --motor discrete --per-scene 2 \\
        --out docs/results-data/senses/head_on_side_discrete
    .venv/bin/python -m docs.investigation.head_on_side --motor velocity --episodes simhost/data/val_velocity_house.json \\
        --per-scene 2 --out docs/results-data/senses/head_on_side_velocity_house

Writes ``<out>/head_on_side.json`` (a row per rule and senses: SR, SPL and collisions of the first,
the last and every trial, and paired per-episode differences of the first trial's SPL) and prints it.
"""

from __future__ import annotations

import dataclasses
import os
import random
import statistics
import sys
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, run_main
from simhost.experiments.bench import select_episodes
from simhost.experiments.jobs import RunSpec, job_from_episode
from simhost.experiments.results_log import ResultsLog, read_lines
from simhost.experiments.runner import run_pending
from simhost.experiments.sense_sweep import senses_key
from simhost.experiments.workers import PoolSettings
from simhost.senses.bumpers import BumperSettings
from simhost.senses.settings import SenseSettings, named_senses
from simhost.task.tasks import task_named
from simhost.world.camera import CameraSettings
from simhost.world.engine import WorldSettings
from simhost.world.motors import sim_motor, sim_motor_names
from simhost.world.sim_body import SimBodySettings

RULES = ("push", "goal_side", "alternate")
BOOTSTRAP_DRAWS = 2000


def senses_cells(motor: str) -> dict[str, SenseSettings]:
    return {"kobuki": SenseSettings(bumpers=BumperSettings(layout="kobuki")),
            "create3": SenseSettings(bumpers=BumperSettings(layout="create3")),
            "typical": named_senses("typical", motor),
            "ideal": SenseSettings()}


def paired_interval(differences: list[float], seed: int = 0) -> tuple[float, float]:
    """95 % bootstrap interval of the mean of paired differences (percentile, seeded)."""
    rng = random.Random(seed)
    means = sorted(statistics.fmean(rng.choices(differences, k=len(differences))) for _ in range(BOOTSTRAP_DRAWS))
    return means[int(0.025 * BOOTSTRAP_DRAWS)], means[int(0.975 * BOOTSTRAP_DRAWS) - 1]


def summarise(lines: list[dict], motor: str, cells: dict[str, SenseSettings]) -> list[dict]:
    rows = []
    for name, senses in cells.items():
        by_rule = {rule: [ln for ln in lines if ln["key"].startswith(f"{motor}/{rule}/{senses_key(senses.changes())}/")]
                   for rule in RULES}
        first = {rule: {ln["episode"]: ln for ln in mine if ln["trial"] == 1} for rule, mine in by_rule.items()}
        for rule, mine in by_rule.items():
            paired = sorted(set(first["push"]) & set(first[rule]))
            if not mine:
                continue
            last = max(ln["trial"] for ln in mine)
            row = {"motor": motor, "senses": name, "head_on_side": rule, "episodes": len(first[rule]), "trials": last,
                   "sr_first": statistics.fmean(ln["success"] for ln in first[rule].values()),
                   "spl_first": statistics.fmean(ln["spl"] for ln in first[rule].values()),
                   "sr_last": statistics.fmean(ln["success"] for ln in mine if ln["trial"] == last),
                   "spl_last": statistics.fmean(ln["spl"] for ln in mine if ln["trial"] == last),
                   "sr": statistics.fmean(ln["success"] for ln in mine),
                   "collisions": statistics.fmean(ln["collisions"] for ln in mine)}
            if rule != "push" and paired:
                spl = [first[rule][e]["spl"] - first["push"][e]["spl"] for e in paired]
                every = [statistics.fmean(ln["spl"] for ln in by_rule[rule] if ln["episode"] == e)
                         - statistics.fmean(ln["spl"] for ln in by_rule["push"] if ln["episode"] == e) for e in paired]
                row["paired_episodes"] = len(paired)
                row["spl_first_minus_push"] = statistics.fmean(spl)
                row["spl_first_minus_push_95"] = paired_interval(spl)
                row["spl_all_trials_minus_push"] = statistics.fmean(every)
                row["spl_all_trials_minus_push_95"] = paired_interval(every)
                row["identical_lines"] = sum(
                    1 for e in paired for t in range(1, last + 1)
                    if _outcome(by_rule[rule], e, t) == _outcome(by_rule["push"], e, t) is not None)
            rows.append(row)
    return rows


def _outcome(lines: list[dict], episode: str, trial: int) -> tuple | None:
    for ln in lines:
        if ln["episode"] == episode and ln["trial"] == trial:
            return ln["outcome"], ln["frames"], ln["collisions"], ln["spl"], ln.get("path_length")
    return None


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m docs.investigation.head_on_side", description=__doc__)
    p.add_argument("--motor", required=True, choices=sim_motor_names())
    p.add_argument("--episodes", type=Path, default=None, help="an episode file; default the standard set")
    p.add_argument("--per-scene", type=int, default=2)
    p.add_argument("--trials", type=int, default=3)
    p.add_argument("--rules", nargs="+", choices=RULES, default=list(RULES),
                   help="the rules to run (push first: the others are paired with it); the summary reads every"
                        " rule the directory holds")
    p.add_argument("--size", type=int, default=64)
    p.add_argument("--renderer", choices=("gl", "tiny"), default="gl")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", type=Path, required=True)
    argv = sys.argv[1:] if argv is None else argv
    args = p.parse_args(argv)
    episodes = select_episodes((args.motor,), args.episodes, None, per_scene=args.per_scene)
    task = task_named(sim_motor(args.motor).task)
    cells = senses_cells(args.motor)
    body = SimBodySettings(motor=args.motor, camera=CameraSettings(args.size, args.size),
                           world=WorldSettings(renderer=args.renderer))
    runs = {rule: RunSpec("full", {"variant": "full", "profile": "mbcx", "head_on_side": rule},
                          max_trials=args.trials, stop_when_learnt=False) for rule in RULES}
    jobs = [job_from_episode(e, "head_on_side", (runs[rule],), task, dataclasses.replace(body, senses=senses),
                             key=f"{args.motor}/{rule}/{senses_key(senses.changes())}/{e.episode_id}", keep_paths=False)
            for senses in cells.values() for e in episodes for rule in args.rules]  # pairs side by side: a partial run is paired
    results = ResultsLog(args.out, {"kind": "head_on_side", "motor": args.motor, "per_scene": args.per_scene,
                                    "episodes": str(args.episodes) if args.episodes else "standard validation set",
                                    "trials": args.trials, "renderer": args.renderer, "image_size": args.size})
    print(f"head_on_side: {len(jobs)} jobs ({len(results.finished & {j.key for j in jobs})} done) → {args.out}")
    run_pending(jobs, results, PoolSettings(workers=args.workers, log_dir=args.out / "logs"))
    episode_ids = {e.episode_id for e in episodes}
    lines = [ln for ln in read_lines(results.trials_path) if ln["episode"] in episode_ids]
    rows = summarise(lines, args.motor, cells)
    write_json(args.out / "head_on_side.json",
               {"command": "python -m docs.investigation.head_on_side " + " ".join(argv), "rows": rows}, newline=True)
    for r in rows:
        extra = (f"; first-trial SPL − push {r['spl_first_minus_push']:+.3f} [{r['spl_first_minus_push_95'][0]:+.3f},"
                 f" {r['spl_first_minus_push_95'][1]:+.3f}], all trials {r['spl_all_trials_minus_push']:+.3f}"
                 f" [{r['spl_all_trials_minus_push_95'][0]:+.3f}, {r['spl_all_trials_minus_push_95'][1]:+.3f}],"
                 f" identical trials {r['identical_lines']}" if "paired_episodes" in r else "")
        print(f"{r['senses']:8} {r['head_on_side']:9} n={r['episodes']}: SR first {r['sr_first']:.3f} last"
              f" {r['sr_last']:.3f}, SPL first {r['spl_first']:.3f} last {r['spl_last']:.3f},"
              f" collisions {r['collisions']:.1f}{extra}")
    print(f"wrote {args.out / 'head_on_side.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_main("head_on_side", main))
