"""`python -m simhost sweep`: the robustness sweep (docs/model.md §6 "Motor perturbation", §10 V12) on one
velocity-robot episode: full model vs A2, 20 trials each, over motor noise σ and bias b_ω (the
authors' grid by default, or the paper text's product), in parallel, resumable.
Writes `<out>/sweep.md`, `sweep.csv`, `sweep.json` and `figures/fig5_sweep.png`."""

from __future__ import annotations

import argparse
from pathlib import Path

from protocol.helpers.cli_errors import UsageError
from simhost.cli.evaluation_options import add_evaluation_options, pool_settings
from simhost.cli.options import (add_agent_option, add_frames_option, add_out_option, add_trials_option, body_from, senses_record,
                                 renderer_from, task_from)
from simhost.experiments.bench import session_line, unfinished
from simhost.experiments.results_log import ResultsLog, read_lines
from simhost.experiments.runner import run_pending
from simhost.experiments.sweep import (AXES_BIAS_SIGMA, BIASES, GRIDS, SIGMAS, a2_solved_in_bench, default_episode,
                                       grid_cells, sweep_jobs, write_sweep_outputs)

# --quick: the axes grid's shape on four cells, on an episode A2 reaches unperturbed within the
# frames, so that the figure shows what noise and bias do: rnd_val_05-005 (5.3 m), the episode of
# docs/results-data/sweep_a2solved (20 trials a cell: A2 succeeds at b = 0 whatever σ up to 1.0, and
# in 0 of 20 at b = -0.5; the full model in 11 of 20 there).
QUICK = {"sigmas": (0.0, 1.0), "biases": (-0.5, 0.5), "trials": 2, "frames": 400, "episode": "rnd_val_05-005"}
DATASETS = {"axes": "velocity_random", "product": "velocity"}  # each grid's standard set
OLD_GRIDS = {"published": "axes", "paper": "product"}  # --grid's old values


def _floats(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def _grid(text: str) -> str:
    grid = OLD_GRIDS.get(text, text)
    if grid not in GRIDS:
        raise argparse.ArgumentTypeError(f"expected one of {', '.join(GRIDS)}, got {text!r}")
    return grid


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("sweep", help="motor noise × bias robustness sweep, full model vs A2", description=__doc__)
    p.add_argument("--episode", default=None,
                   help="episode_id in the velocity validation set (default: see simhost/experiments/sweep.py)")
    p.add_argument("--a2-solved-from", type=Path, default=None, metavar="BENCH",  # exclusive with --episode
                   help="choose the episode by the same rule among those A2 solved in this `bench --out`"
                        " directory (simhost/experiments/sweep.py says why)")
    p.add_argument("--dataset", default=None, metavar="SET",
                   help="the standard set the episode comes from, of a robot with motor noise (e.g. velocity_random,"
                        " velocity, velocity_house; default: the grid's, velocity_random for axes, velocity for product)")
    p.add_argument("--grid", type=_grid, default="axes",
                   help="axes (default): the authors' sweeps (V12), σ at b = 0 and b at σ = 0.05, noise on"
                        " both channels, SPL by straight line, on the random-pair velocity set; product: the paper"
                        " text's σ_ω × b_ω product on the angular channel, on the Habitat-rule velocity set (the old"
                        " values published and paper still read)")
    p.add_argument("--sigmas", type=_floats, default=None,
                   help=f"σ values (default: the grid's; product {','.join(map(str, SIGMAS))})")
    p.add_argument("--biases", type=_floats, default=None,
                   help=f"b_ω values, our sign: + = counter-clockwise, the paper's label is −b (default: the grid's;"
                        f" product {','.join(map(str, BIASES))})")
    add_agent_option(p, help="more controller settings for both runs, JSON")
    add_trials_option(p, None, help="trials per variant and cell (default 20)")
    add_frames_option(p)
    p.add_argument("--seed", type=int, default=0, help="motor-noise seed of trial 1")
    add_out_option(p, Path("results/sweep"))
    p.add_argument("--quick", action="store_true",
                   help=f"four cells of the axes grid: σ ∈ {{0, 1}} at b = 0 and b_ω ∈ {{−0.5, +0.5}} at"
                        f" σ = {AXES_BIAS_SIGMA}, {QUICK['trials']} trials of {QUICK['frames']} frames, on"
                        f" {QUICK['episode']} (5.3 m; A2 reaches it unperturbed); with --grid product the σ × b"
                        " product of those values on that grid's episode")
    add_evaluation_options(p)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from simhost.task.datasets import STANDARD_SETS, standard_dataset

    q = QUICK if args.quick else {"sigmas": None, "biases": None, "trials": 20, "frames": None, "episode": None}
    cells = grid_cells(args.grid, args.sigmas or q["sigmas"], args.biases or q["biases"])
    trials, frames = args.trials or q["trials"], args.frames or q["frames"]
    dataset = args.dataset or DATASETS[args.grid]
    if dataset not in STANDARD_SETS:
        raise UsageError(f"sweep: --dataset {dataset!r}: expected one of {sorted(STANDARD_SETS)}")
    motor = STANDARD_SETS[dataset][0]
    episodes = standard_dataset(dataset)
    if args.quick and args.episode is None and args.a2_solved_from is None and args.grid == "axes" \
            and args.dataset is None:  # the quick episode is of the default set
        args.episode = q["episode"]
    if args.episode is not None and args.a2_solved_from is not None:
        raise UsageError("sweep: give --episode or --a2-solved-from, not both")
    task = task_from(args, motor, frames)
    if args.episode is None:
        solved = None
        if args.a2_solved_from is not None:
            try:
                solved = a2_solved_in_bench(args.a2_solved_from, task.max_frames, motor)
            except ValueError as exc:
                raise UsageError(f"sweep: {exc}") from None
        try:
            episode, rule = default_episode(episodes, solved, motor)
        except ValueError as exc:
            raise UsageError(f"sweep: {exc}") from None
    else:
        chosen = [e for e in episodes if e.episode_id == args.episode]
        if not chosen:
            raise UsageError(f"sweep: no episode {args.episode!r} in the {dataset} validation set")
        episode, rule = chosen[0], "given"
    try:
        jobs = sweep_jobs(episode, cells, task, body_from(args, motor, seed=args.seed), trials=trials,
                          grid=args.grid, agent=args.agent)
    except ValueError as exc:
        raise UsageError(f"sweep: --dataset {dataset}: {exc}") from None
    results = ResultsLog(args.out, {"kind": "sweep", "episode": episode.episode_id, "trials": trials,
                                    "frames": task.max_frames, "seed": args.seed, "grid": args.grid,
                                    "dataset": dataset, "renderer": renderer_from(args), "image_size": args.size,
                                    "task": task.name, **({"chassis": args.chassis} if args.chassis else {}),
                                    **({"agent": args.agent} if args.agent else {}),
                                    **({"episode_rule": rule} if rule != "geometry" else {}),
                                    **({"a2_solved_from": str(args.a2_solved_from)} if args.a2_solved_from else {}),
                                    **senses_record([jobs[0].body])})
    print(f"sweep: episode {episode.episode_id} (scene {episode.scene_id}, {episode.euclidean_distance:.2f} m"
          f" straight, {episode.geodesic_length:.2f} m geodesic), {len(cells)} cells ({args.grid} grid),"
          f" full and A2, {trials} trials × {task.max_frames} frames ({task.name}), {args.workers} workers,"
          f" {args.transport} transport, {args.backend} backend → {args.out}")
    stats = run_pending(jobs, results, pool_settings(args, args.out), desc="cells", unit="cell",
                        backend=args.backend, address=args.address)
    keys = {j.key for j in jobs}
    lines = [line for line in read_lines(results.trials_path) if line["key"] in keys]
    if lines:
        write_sweep_outputs(args.out, lines, title=f"{episode.episode_id}: {trials} trials per cell")
        print((args.out / "sweep.md").read_text())
    failed = unfinished(args.out, keys, results.finished)
    for key, reason in failed.items():
        print(f"FAILED {key}: {reason}")
    print(session_line(stats, args.out, unit="cells"))
    return 1 if failed else 0
