"""`python -m simhost sense-sweep`: what each sense does to the model (docs/senses.md).

On a subset of each robot's validation set, or of `--episodes` (`--per-scene`, default 1: one
episode of every scene),
the full model for `--trials` trials (default 3) with each sense's error from none to beyond the
robot's `typical` value, the other senses ideal (`simhost.experiments.sense_sweep.axis_cells`), and
the one-in / one-out cells at the typical values (`table_cells`); `--cells table`: ideal and the
one-in / one-out cells only. Resumable like `bench` (results appended per finished job to
`<out>/trials.jsonl`). Writes `<out>/sense_sweep.json`, `sense_sweep.csv`, `one_in_out.md` and (with
the axes) `figures/sense_sweep_<motor>.png`.
"""

from __future__ import annotations

import argparse
import csv
import io
import dataclasses
from pathlib import Path

from protocol.helpers.atomic_files import write_json, write_text
from protocol.helpers.cli_errors import UsageError
from simhost.cli.evaluation_options import add_evaluation_options, pool_settings
from simhost.cli.options import (add_agent_option, add_frames_option, add_motor_option, add_out_option,
                                 add_trials_option, body_from, motors_from, positive_int, renderer_from, task_from)
from simhost.experiments.bench import select_episodes, session_line, unfinished
from simhost.experiments.figures import plot_sense_sweep
from simhost.experiments.jobs import RUN_OWNED_SETTINGS, RunSpec, job_from_episode
from simhost.experiments.results_log import ResultsLog, read_lines
from simhost.experiments.runner import run_pending
from simhost.experiments.sense_sweep import CELL_SETS, distinct_senses, senses_key, summarise, sweep_cells

TRIALS = 3


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("sense-sweep", help="the full model against each sense's error, one at a time",
                            description=__doc__)
    add_motor_option(p, default="all", every=True)
    p.add_argument("--episodes", type=Path, default=None,
                   help="an episode file (`simhost.task.episodes` format; e.g. simhost/data/val_velocity_house.json);"
                        " default: the standard validation sets")
    p.add_argument("--per-scene", type=positive_int, default=1, metavar="N",
                   help="the first N episodes of every scene (default 1)")
    p.add_argument("--limit", type=positive_int, default=None, metavar="N",
                   help="of those, the first N per robot (a quick look)")
    p.add_argument("--cells", choices=CELL_SETS, default="all",
                   help="all: each sense's axis and the one-in / one-out table (default); table: ideal and the"
                        " table only")
    add_frames_option(p)
    add_trials_option(p, TRIALS, help=f"trials of the full model per episode (default {TRIALS})")
    add_agent_option(p, owned=RUN_OWNED_SETTINGS)
    add_out_option(p, Path("results/sense_sweep"))
    add_evaluation_options(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    if args.senses != "ideal" or args.sense:
        raise UsageError("sense-sweep: --senses/--sense: the sweep sets the senses itself")
    episodes = select_episodes(motors_from(args), args.episodes, args.limit, args.per_scene)
    if not episodes:
        raise UsageError("sense-sweep: no episodes selected")
    motors = sorted({e.motor for e in episodes})
    cells = {m: sweep_cells(m, args.cells) for m in motors}
    run_spec = RunSpec("full", {**args.agent, "variant": "full"}, max_trials=args.trials, stop_when_learnt=False)
    jobs = []
    for motor in motors:
        body, task = body_from(args, motor), task_from(args, motor, args.frames)
        for senses in distinct_senses(cells[motor]):
            for e in (e for e in episodes if e.motor == motor):
                jobs.append(job_from_episode(e, "sense_sweep", (run_spec,), task, dataclasses.replace(body, senses=senses),
                                             key=f"{motor}/{senses_key(senses.changes())}/{e.episode_id}", keep_paths=False))
    source = str(args.episodes.resolve()) if args.episodes else "standard validation sets (simhost/data/val_*.json)"
    results = ResultsLog(args.out, {"kind": "sense_sweep", "episodes": source, "per_scene": args.per_scene,
                                    **({"limit": args.limit} if args.limit else {}),
                                    **({"cells": args.cells} if args.cells != "all" else {}),
                                    "trials": args.trials, "renderer": renderer_from(args), "image_size": args.size,
                                    **({"task": args.task} if args.task else {}),
                                    **({"frames": args.frames} if args.frames else {}),
                                    **({"agent": args.agent} if args.agent else {})})
    print(f"sense-sweep: {len(jobs)} jobs ({len(results.finished & {j.key for j in jobs})} already done):"
          f" {', '.join(f'{m} {len(distinct_senses(cells[m]))} settings' for m in motors)} ×"
          f" {len(episodes) // len(motors)} episodes × {args.trials} trials → {args.out}")
    stats = run_pending(jobs, results, pool_settings(args, args.out), backend=args.backend, address=args.address)
    keys = {j.key for j in jobs}
    lines = [line for line in read_lines(results.trials_path) if line["key"] in keys]
    rows = [row for m in motors for row in summarise(lines, cells[m], m)]
    write_outputs(args.out, rows, motors, figures=args.cells == "all")
    failed = unfinished(args.out, keys, results.finished)
    for key, reason in failed.items():
        print(f"FAILED {key}: {reason}")
    print(session_line(stats, args.out))
    print(f"wrote {args.out}/sense_sweep.json, sense_sweep.csv, one_in_out.md{', figures/' if args.cells == 'all' else ''}")
    return 1 if failed else 0


def write_outputs(out: Path, rows: list[dict], motors: list[str], figures: bool = True) -> None:
    write_json(out / "sense_sweep.json", rows, newline=True)
    columns = ["motor", "axis", "value", "episodes", "trials", "sr_first", "spl_first", "sr_last", "spl_last", "sr",
               "spl", "collisions"]
    table = io.StringIO(newline="")
    writer = csv.DictWriter(table, columns, extrasaction="ignore")
    writer.writeheader()
    writer.writerows(rows)
    write_text(out / "sense_sweep.csv", table.getvalue())
    write_text(out / "one_in_out.md", one_in_out_table(rows))
    for motor in motors if figures else ():
        plot_sense_sweep([r for r in rows if r["motor"] == motor], out / "figures" / f"sense_sweep_{motor}.png",
                         title=f"{motor} robot: the full model against each sense's error (the others ideal)")


def one_in_out_table(rows: list[dict]) -> str:
    """Markdown: per robot, ideal, typical, each sense alone and all but it (SR and SPL of trial 1
    and the last trial, collisions a trial)."""
    head = ("| robot | senses | episodes | SR trial 1 | SPL trial 1 | SR last | SPL last | collisions / trial |\n"
            "|---|---|---|---|---|---|---|---|\n")
    body = []
    for r in rows:
        if r["axis"] not in ("ideal", "typical", "alone", "all but"):
            continue
        name = {"ideal": "ideal", "typical": "typical (all)"}.get(r["axis"], f"{r['axis']} {r['value']}")
        body.append(f"| {r['motor']} | {name} | {r['episodes']} | {_f(r['sr_first'])} | {_f(r['spl_first'])} |"
                    f" {_f(r['sr_last'])} | {_f(r['spl_last'])} | {_f(r['collisions'], 2)} |")
    return head + "\n".join(body) + "\n"


def _f(value: float | None, digits: int = 3) -> str:
    return "–" if value is None else f"{value:.{digits}f}"
