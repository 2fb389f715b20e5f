"""`python -m simhost conformance`: the full model against the authors' own agents on our scenes.

`--motor discrete` (the default): trial 1 of the 43 discrete episodes the authors' agents were run
on (A2, and the full model once per MB seed), and learning (≤ 10 trials) on the first 13; the
tables beside the authors' figures and the checks of `simhost.experiments.conformance`.
`--motor velocity`: the 30 random-pair episodes the authors' iGibson agents were run on, A2 and
the full model over 5 trials per MB seed, SR, collisions and path length by trial beside theirs
(`simhost.experiments.velocity_conformance`). In parallel, resumable (`<out>/trials.jsonl`).
Writes `<out>/conformance.md` and `conformance.json`. A benchmark: it prints, it does not assert.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import UsageError, add_renamed_option
from simhost.cli.evaluation_options import add_evaluation_options, pool_settings
from simhost.cli.options import (add_agent_option, add_frames_option, add_out_option, body_from, senses_record, positive_int,
                                 renderer_from, task_from)
from simhost.experiments import conformance, velocity_conformance
from simhost.experiments.bench import session_line, unfinished
from simhost.experiments.conformance_runs import ConformanceRuns, ConformanceRunsError, read_runs, tables
from simhost.experiments.results_log import ResultsLog, read_lines
from simhost.experiments.runner import run_pending


@dataclass(frozen=True)
class ConformanceSet:
    """The authors' own agents on one of our robots: their reference and how our runs are made."""

    out: Path  # the default --out
    seeds: tuple[int, ...]  # the default MB seeds
    load_reference: Callable[[], dict]
    jobs: Callable[..., list]  # jobs(reference, seeds, task, body, agent, limit)


SETS = {
    conformance.MOTOR: ConformanceSet(Path("results/conformance"), (0, 1, 2), conformance.load_reference,
                                      conformance.conformance_jobs),
    velocity_conformance.MOTOR: ConformanceSet(Path("results/conformance_velocity"), (0, 1),
                                               velocity_conformance.load_reference,
                                               velocity_conformance.velocity_conformance_jobs),
}


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("conformance", help="the full model against the authors' agents (43 discrete episodes)",
                            description=__doc__)
    add_renamed_option(p, "--motor", "--robot", choices=tuple(SETS), default=conformance.MOTOR,
                       help="discrete: the authors' 43 Habitat episodes; velocity: their 30 iGibson-agent episodes,"
                            " by trial (default discrete)")
    p.add_argument("--seeds", type=int, nargs="+", default=None,
                   help="MB seeds (default " + "; ".join(f"{m}: {' '.join(map(str, c.seeds))}" for m, c in SETS.items()) + ")")
    add_agent_option(p, owned=("variant", "seed"),
                     help='more controller settings for every run, as JSON, e.g. \'{"pn_mapping": "uint8_wrap"}\'')
    p.add_argument("--limit", type=positive_int, default=None, help="the first N episodes only (a quick look)")
    add_frames_option(p)
    add_out_option(p, None, help="default " + ", ".join(f"{c.out} ({m})" for m, c in SETS.items())
                   + ": the defaults never meet in one directory")
    p.add_argument("--from", dest="sources", type=Path, nargs="+", default=None, metavar="DIR",
                   help="run nothing: the tables of the trial lines of these `conformance --out` directories"
                        " together (e.g. two runs with other seeds), written to --out")
    add_evaluation_options(p)
    p.set_defaults(handler=run)


def _report(args: argparse.Namespace) -> int:
    try:
        runs = read_runs(args.sources)
    except ConformanceRunsError as e:
        raise UsageError(f"conformance: --from: {e}") from None
    return _write(args.out, runs)


def _write(out: Path, runs: ConformanceRuns) -> int:
    summary, text = tables(runs)
    out.mkdir(parents=True, exist_ok=True)
    (out / "conformance.md").write_text(text)
    write_json(out / "conformance.json", {"agent": runs.agent, **summary}, newline=True)
    print(text)
    return 0


def run(args: argparse.Namespace) -> int:
    chosen = SETS[args.motor]
    args.out = args.out if args.out is not None else chosen.out
    args.seeds = args.seeds if args.seeds is not None else list(chosen.seeds)
    if args.sources:
        return _report(args)
    task = task_from(args, args.motor)
    jobs = chosen.jobs(chosen.load_reference(), tuple(args.seeds), task, body_from(args, args.motor), args.agent,
                       args.limit)
    results = ResultsLog(args.out, {"kind": "conformance", "frames": task.max_frames, "seeds": list(args.seeds),
                                    "renderer": renderer_from(args), "image_size": args.size, "motor": args.motor,
                                    "task": task.name, **({"agent": args.agent} if args.agent else {}),
                                    **senses_record([jobs[0].body])})
    print(f"conformance ({args.motor}): {len(jobs)} episodes × (A2 + {len(args.seeds)} MB seeds),"
          f" {args.workers} workers → {args.out}")
    stats = run_pending(jobs, results, pool_settings(args, args.out), backend=args.backend, address=args.address)
    keys = {j.key for j in jobs}
    lines = [line for line in read_lines(results.trials_path) if line["key"] in keys]
    # the run.json's settings (robot, agent, frame size, camera) with this run's jobs' lines only
    _write(args.out, replace(read_runs([args.out]), lines=lines))
    for key, reason in unfinished(args.out, keys, results.finished).items():
        print(f"FAILED {key}: {reason}")
    print(session_line(stats, args.out))
    return 0
