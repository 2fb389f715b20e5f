"""Rule M1, the escape's head-on tie under bumper zones (docs/model-choices.md "M1", docs/senses.md).

A bumper zone reports its centre, so every contact on a centre zone reaches the model as the exact
head-on tie, which ``head_on_side="push"`` books on the right (an escape to the left). This runs
the full model in the ``mbcx`` profile with "push" and with each other rule given (``--rules``:
"goal_side", the escape turns to the goal's side; "alternate", the other side at each later head-on
hit of a trial) on one robot: each bumper layout alone, the robot's ``typical`` senses, and ideal
senses (where a tie is rare, so the rules should seldom differ). The first ``--per-scene`` episodes
of every scene, ``--trials`` trials each; resumable (``<out>/trials.jsonl``).

    .venv/bin/python -m docs.investigation.head_on_side --motor discrete --per-scene 2 --rules push alternate \\
        --out docs/results-data/senses/head_on_side_discrete
    .venv/bin/python -m docs.investigation.head_on_side --motor velocity --per-scene 2 --rules push alternate \\
        --episodes simhost/data/val_velocity_house.json --out docs/results-data/senses/head_on_side_velocity_house

Writes ``<out>/head_on_side.json`` and prints it: a row per rule and senses with SR and SPL of the
first and the last trial, SR over every trial and collisions a trial; for a rule other than "push",
the per-episode difference from "push" of the first trial's SPL and of the mean SPL over the
trials (the mean and its 95 % bootstrap interval, `simhost.experiments.paired_tests`), and how many
trials came out exactly as under "push".
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, run_main
from simhost.cli.options import positive_int
from simhost.experiments.bench import select_episodes
from simhost.experiments.paired_tests import paired_comparison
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
BOOTSTRAP_SEED = 0  # as docs/results.md's paired intervals


def senses_cells(motor: str) -> dict[str, SenseSettings]:
    """The senses each rule runs under: each bumper layout alone, the robot's typical set, ideal."""
    return {"kobuki": SenseSettings(bumpers=BumperSettings(layout="kobuki")),
            "create3": SenseSettings(bumpers=BumperSettings(layout="create3")),
            "typical": named_senses("typical", motor),
            "ideal": SenseSettings()}


def summarise(lines: list[dict], motor: str, cells: dict[str, SenseSettings]) -> list[dict]:
    """A row per senses and rule found in `lines` (module doc), the other rules paired with "push"
    over the episodes both ran."""
    rows = []
    for name, senses in cells.items():
        by_rule = {rule: [ln for ln in lines if ln["key"].startswith(f"{motor}/{rule}/{senses_key(senses.changes())}/")]
                   for rule in RULES}
        first = {rule: {ln["episode"]: ln for ln in mine if ln["trial"] == 1} for rule, mine in by_rule.items()}
        outcomes = {rule: {(ln["episode"], ln["trial"]): _outcome(ln) for ln in mine} for rule, mine in by_rule.items()}
        for rule, mine in by_rule.items():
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
            paired = sorted(set(first["push"]) & set(first[rule]))
            if rule != "push" and paired:
                on_first = paired_comparison([first["push"][e]["spl"] for e in paired],
                                             [first[rule][e]["spl"] for e in paired], BOOTSTRAP_SEED)
                on_every = paired_comparison([_mean_spl(by_rule["push"], e) for e in paired],
                                             [_mean_spl(mine, e) for e in paired], BOOTSTRAP_SEED)
                row["paired_episodes"] = len(paired)
                row["spl_first_minus_push"] = on_first.mean_difference
                row["spl_first_minus_push_95"] = on_first.interval
                row["spl_all_trials_minus_push"] = on_every.mean_difference
                row["spl_all_trials_minus_push_95"] = on_every.interval
                row["identical_lines"] = sum(1 for key, outcome in outcomes[rule].items()
                                             if key[0] in paired and outcome == outcomes["push"].get(key))
            rows.append(row)
    return rows


def _outcome(line: dict) -> tuple:
    """What a trial came to: outcome, frames, collisions, SPL, path length."""
    return line["outcome"], line["frames"], line["collisions"], line["spl"], line.get("path_length")


def _mean_spl(lines: list[dict], episode: str) -> float:
    """An episode's SPL over its trials."""
    return statistics.fmean(ln["spl"] for ln in lines if ln["episode"] == episode)


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m docs.investigation.head_on_side", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--motor", required=True, choices=sim_motor_names(), help="the robot")
    p.add_argument("--episodes", type=Path, default=None, help="an episode file (default: the robot's standard set)")
    p.add_argument("--per-scene", type=positive_int, default=2, metavar="N",
                   help="the first N episodes of every scene (default 2)")
    p.add_argument("--trials", type=positive_int, default=3, metavar="N", help="trials per episode (default 3)")
    p.add_argument("--size", type=positive_int, default=64, metavar="PX", help="[px] the camera's side (default 64)")
    p.add_argument("--renderer", choices=("gl", "tiny"), default="gl", help="the camera (default gl)")
    p.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1, help="jobs at once (default: cores)")
    p.add_argument("--rules", nargs="+", choices=RULES, default=list(RULES),
                   help="the rules to run, push among them (the others are paired with it); the summary reads"
                        " every rule the directory holds")
    p.add_argument("--out", type=Path, required=True, help="the results directory (resumable)")
    argv = sys.argv[1:] if argv is None else argv
    args = p.parse_args(argv)
    if "push" not in args.rules:
        p.error("--rules: push must be among them (the others are measured against it)")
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
