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
import json
from dataclasses import replace
from pathlib import Path

from protocol.cli_errors import add_renamed_option
from simhost.cli.evaluation_options import add_evaluation_options, pool_settings
from simhost.cli.renderer_option import renderer_from
from simhost.cli.run import agent_settings_arg
from simhost.experiments.bench import session_line, unfinished
from simhost.experiments.conformance import conformance_jobs, load_reference
from simhost.experiments.conformance_runs import ConformanceRuns, ConformanceRunsError, read_runs, tables
from simhost.experiments.results_log import ResultsLog, read_lines
from simhost.experiments.runner import run_pending
from simhost.experiments import velocity_conformance


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("conformance", help="the full model against the authors' agents (43 discrete episodes)",
                            description=__doc__)
    add_renamed_option(p, "--motor", "--robot", choices=("discrete", "velocity"), default="discrete",
                   help="discrete: the authors' 43 Habitat episodes; velocity: their 30 iGibson-agent episodes,"
                        " by trial (default discrete)")
    p.add_argument("--seeds", type=int, nargs="+", default=None,
                   help="MB seeds (default 0 1 2 on the discrete robot, 0 1 on the velocity robot)")
    p.add_argument("--agent", type=agent_settings_arg, default={},
                   help='more controller settings for every run, as JSON, e.g. \'{"pn_mapping": "published"}\'')
    p.add_argument("--limit", type=int, default=None, help="the first N episodes only (a quick look)")
    p.add_argument("--frames", type=int, default=500, help="max frames per trial")
    p.add_argument("--out", type=Path, default=None,
                   help="default results/conformance (discrete), results/conformance_velocity (velocity): the"
                        " two defaults never meet in one directory")
    p.add_argument("--from", dest="sources", type=Path, nargs="+", default=None, metavar="DIR",
                   help="run nothing: the tables of the trial lines of these `conformance --out` directories"
                        " together (e.g. two runs with other seeds), written to --out")
    add_evaluation_options(p)
    p.set_defaults(handler=run)


def _report(args: argparse.Namespace) -> int:
    try:
        runs = read_runs(args.sources)
    except ConformanceRunsError as e:
        raise SystemExit(f"conformance: --from: {e}") from None
    return _write(args.out, runs)


def _write(out: Path, runs: ConformanceRuns) -> int:
    summary, text = tables(runs)
    out.mkdir(parents=True, exist_ok=True)
    (out / "conformance.md").write_text(text)
    (out / "conformance.json").write_text(json.dumps({"agent": runs.agent, **summary}, indent=1) + "\n")
    print(text)
    return 0


def run(args: argparse.Namespace) -> int:
    if args.out is None:
        args.out = Path("results/conformance" if args.motor == "discrete" else "results/conformance_velocity")
    if args.seeds is None:
        args.seeds = [0, 1] if args.motor == "velocity" else [0, 1, 2]
    if args.sources:
        return _report(args)
    reference = velocity_conformance.load_reference() if args.motor == "velocity" else load_reference()
    if "variant" in args.agent or "seed" in args.agent:
        raise SystemExit("conformance: --agent: variant and seed are set by each run (A2, s<N>); leave them out")
    if args.motor == "velocity":
        jobs = velocity_conformance.velocity_conformance_jobs(reference, tuple(args.seeds), args.frames, args.agent,
                                                              args.limit)
    else:
        jobs = conformance_jobs(reference, tuple(args.seeds), args.frames, args.agent, args.limit)
    results = ResultsLog(args.out, {"kind": "conformance", "frames": args.frames, "seeds": list(args.seeds),
                                    "renderer": renderer_from(args), "image_size": args.size,
                                    **({"robot": "velocity"} if args.motor == "velocity" else {}),
                                    **({"agent": args.agent} if args.agent else {})})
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
