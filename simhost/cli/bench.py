"""`python -m simhost bench`: the paper's ablation and consolidation experiment on our scenes.

Per episode (the standard validation sets by default): A1 and A2 one trial each; the full model
up to 20 trials consolidating as its profile says (published: weight snapshots on the discrete
robot, rule 10; no consolidation on the velocity robot, V1, whose one run is then the OL run;
paper: selective, eq. 6), ending when learning finished; OL (unconditional consolidation) 20
trials; CP read off the OL run (`simhost.experiments.jobs` says why). Each motor kind's trials are scored by
its task (`--task`, else the kind's own: simhost/task/tasks.py). N workers in
parallel (in process by default, or worker pairs over Zenoh; on this machine or a Ray cluster);
results appended per finished episode to `<out>/trials.jsonl`, so a rerun resumes.
Writes `<out>/summary.md`, `summary.csv`, `summary.json` (and `--json PATH`), `by_trial.json`
(what is not picked by outcome: every trial, the first trial against A2), `figures/*.png`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from controller.settings import AgentSettings
from protocol.helpers.cli_errors import UsageError
from simhost.cli.evaluation_options import add_evaluation_options, pool_settings
from simhost.cli.options import (add_agent_option, add_frames_option, add_motor_option, add_out_option,
                                 add_trials_option, body_from, motors_from, senses_record, positive_int, renderer_from, task_from)
from simhost.experiments.bench import select_episodes, session_line, unfinished, write_bench_outputs
from simhost.experiments.jobs import RUN_OWNED_SETTINGS, bench_runs, job_from_episode
from simhost.experiments.summary import load_paper
from simhost.experiments.results_log import ResultsLog, read_lines
from simhost.experiments.runner import run_pending

QUICK = {"limit": 2, "frames": 200, "trials": 5}  # --quick: episodes per robot, frames per trial, trials
TRIALS = 20  # the paper's most trials of an episode


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("bench", help="A1, A2, full, OL and CP on a dataset, in parallel, resumable",
                            description=__doc__)
    add_motor_option(p, default="all", every=True)
    p.add_argument("--episodes", type=Path, default=None,
                   help="an episode file (`simhost.task.episodes` format); default: the standard validation sets")
    p.add_argument("--limit", type=positive_int, default=None, help="the first N episodes per robot")
    p.add_argument("--per-scene", type=positive_int, default=None, metavar="N",
                   help="the first N episodes of every scene (a subset that still covers every scene)")
    add_frames_option(p)
    add_trials_option(p, None, help=f"max trials of the full and OL runs (default {TRIALS})")
    add_agent_option(p, owned=RUN_OWNED_SETTINGS,
                     help="more controller settings for every run, as a JSON object, e.g."
                          ' \'{"discrete_action_filter": "break_turn_loops", "phi_lowpass": 0.95}\''
                          " (the variants' own settings win)")
    add_out_option(p, Path("results/bench"))
    p.add_argument("--quick", action="store_true",
                   help=f"a small subset: {QUICK['limit']} episodes per robot, {QUICK['trials']} trials,"
                        f" {QUICK['frames']} frames")
    p.add_argument("--json", type=Path, default=None, help="also write the summary JSON here")
    p.add_argument("--paper", type=Path, default=None,
                   help="the paper's figures (default simhost/data/paper_results.json)")
    add_evaluation_options(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    limit, frames, trials = args.limit, args.frames, args.trials
    if args.quick:
        limit = QUICK["limit"] if limit is None and args.per_scene is None else limit
        frames = QUICK["frames"] if frames is None else frames
        trials = QUICK["trials"] if trials is None else trials
    trials = trials or TRIALS
    load_paper(args.paper)  # a bad --paper file is told now, not after the run
    episodes = select_episodes(motors_from(args), args.episodes, limit, args.per_scene)
    if not episodes:
        raise UsageError("bench: no episodes selected")
    motors = sorted({e.motor for e in episodes})
    tasks = {m: task_from(args, m, frames) for m in motors}
    bodies = {m: body_from(args, m) for m in motors}
    jobs = [job_from_episode(e, "bench", bench_runs(trials, args.agent, e.motor), tasks[e.motor], bodies[e.motor])
            for e in episodes]
    source = str(args.episodes.resolve()) if args.episodes else "standard validation sets (simhost/data/val_*.json)"
    try:  # the profile and the rules overridden, per robot (and --agent checked before any work)
        profile = {m: AgentSettings.from_mapping({**args.agent, "variant": "full"}, m).describe(m) for m in motors}
    except ValueError as exc:
        raise UsageError(f"bench: --agent: {exc}") from None
    frame_limits = {t.max_frames for t in tasks.values()}
    results = ResultsLog(args.out, {"kind": "bench", "frames": frame_limits.pop() if len(frame_limits) == 1 else
                                    {m: t.max_frames for m, t in tasks.items()}, "trials": trials, "episodes": source,
                                    "renderer": renderer_from(args), "image_size": args.size,
                                    "profile": profile, **({"agent": args.agent} if args.agent else {}),
                                    "task": {m: t.name for m, t in tasks.items()},
                                    **({"chassis": args.chassis} if args.chassis else {}),
                                    **senses_record(list(bodies.values()))})
    print(f"bench: {len(jobs)} episodes ({len(results.finished & {j.key for j in jobs})} already done),"
          f" {trials} trials × {', '.join(f'{t.max_frames} frames ({m}: {t.name})' for m, t in tasks.items())},"
          f" {args.workers} workers, {args.transport} transport, {args.backend} backend,"
          f" {renderer_from(args)} camera → {args.out}")
    stats = run_pending(jobs, results, pool_settings(args, args.out), backend=args.backend, address=args.address)
    keys = {j.key for j in jobs}
    lines = [line for line in read_lines(results.trials_path) if line["key"] in keys]
    if lines:
        write_bench_outputs(args.out, lines, args.paper, args.json)
        print((args.out / "summary.md").read_text())
    failed = unfinished(args.out, keys, results.finished)
    for key, reason in failed.items():
        print(f"FAILED {key}: {reason}")
    print(session_line(stats, args.out))
    print(f"wrote {args.out}/summary.md, summary.csv, summary.json, by_trial.json, figures/" + (f", {args.json}" if args.json else ""))
    return 1 if failed else 0
