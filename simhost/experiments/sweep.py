"""The robustness sweep (docs/model.md §6 "Motor perturbation", §10 V10 and V12): one velocity-robot episode, the full
model and A2, 20 trials each (never ended early: the motor noise makes trials differ), over
σ_ω × b_ω. One job per grid cell; trial k of both variants gets motor-noise seed `seed + k − 1`
(a paired comparison).

The paper's episode (start (−6, 2), goal (−1, 0) in its iGibson scene, 5.39 m apart) is not in
our scenes. `default_episode` picks, from our velocity validation set, the episode whose
straight-line distance is nearest 5.39 m among those whose geodesic is ≥ 1.1 × the straight
line (Habitat's threshold of a non-trivial episode: something is in the way, so learning has
something to do). The rule uses geometry only, never results.

The paper's episode also had a property that rule cannot see: A2 reached the goal there with no
perturbation (A2 "could not reach the goal completely when b_ω ≤ −0.3" implies it could at
b_ω = 0), so the sweep measures how perturbation breaks a working baseline and whether learning
makes up for it. `--a2-solved-from BENCH` adds that condition, read from the A2 trials of a
benchmark run (never from the full model, nor from any sweep): the same rule among the episodes
A2 solved there. On the random-pair set (V12) A2 solves only nearly straight episodes, so when
none of them meets the geodesic condition, the distance rule alone chooses among them.
"""

from __future__ import annotations

import math
from pathlib import Path

from dataclasses import replace

from protocol.helpers.atomic_files import write_json, write_text
from simhost.experiments.jobs import NOISE_FIELDS, EpisodeJob, job_from_episode, sweep_runs
from simhost.experiments.results_log import read_lines, read_run
from simhost.experiments.summary import sweep_csv, sweep_markdown, sweep_summary
from simhost.task.tasks import Task
from simhost.world.sim_body import SimBodySettings

SIGMAS = (0.0, 0.05, 0.1, 0.5, 1.0)  # σ_ω of n_ω ~ Lognormal(0, σ_ω²)
BIASES = (-0.5, -0.3, -0.1, 0.0, 0.1, 0.3, 0.5)  # b_ω
# The grids (`grid_cells`): "product", the paper text's σ_ω × b_ω product on the angular channel;
# "axes", the authors' iGibson sweeps (docs/model.md §10 V12): σ ∈ AXES_SIGMAS at b = 0 and b ∈
# AXES_BIASES at σ = 0.05, the noise on both channels (V10), SPL with the straight-line distance.
# Biases are in our sign (positive = counter-clockwise); the paper's label is −b (V10).
GRIDS = ("axes", "product")
AXES_SIGMAS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0)
AXES_BIASES = (-0.5, -0.3, -0.1, 0.1, 0.3, 0.5)
AXES_BIAS_SIGMA = 0.05


def grid_cells(grid: str, sigmas=None, biases=None) -> list[tuple[float, float]]:
    """(σ, b) cells of a grid; `sigmas`/`biases` replace the grid's own values."""
    if grid == "product":
        return [(s, b) for s in (sigmas or SIGMAS) for b in (biases or BIASES)]
    if grid == "axes":
        return [(s, 0.0) for s in (sigmas or AXES_SIGMAS)] + \
            [(AXES_BIAS_SIGMA, b) for b in (biases or AXES_BIASES)]
    raise ValueError(f"grid: expected one of {GRIDS}, got {grid!r}")
PAPER_DISTANCE = math.hypot(-1 - -6, 0 - 2)  # [m] the paper's start → goal, straight line
MIN_RATIO = 1.1  # geodesic / Euclidean


def default_episode(episodes: list, a2_solved: set[str] | None = None, motor: str = "velocity") -> tuple[object, str]:
    """The episode of `motor` among `episodes` the module docstring describes, and the rule that
    chose it; with `a2_solved` (episode ids), only among those, dropping the geodesic condition
    when none of them meets it (the rule then says so)."""
    velocity = [e for e in episodes if e.motor == motor and (a2_solved is None or e.episode_id in a2_solved)]
    candidates = [e for e in velocity if e.geodesic_length >= MIN_RATIO * e.euclidean_distance]
    rule = "geometry" if a2_solved is None else "geometry among the episodes A2 solved in the benchmark"
    if not candidates and a2_solved is not None and velocity:
        candidates = velocity
        rule = (f"the straight-line distance alone among the {len(a2_solved)} episodes A2 solved in the benchmark"
                f" (none has geodesic ≥ {MIN_RATIO} × straight line)")
    if not candidates:
        solved = "" if a2_solved is None else f" among the {len(a2_solved)} episodes A2 solved"
        raise ValueError(f"episodes: no {motor}-robot episode with geodesic ≥ {MIN_RATIO} × straight line{solved}")
    return min(candidates, key=lambda e: (abs(e.euclidean_distance - PAPER_DISTANCE), e.episode_id)), rule


def a2_solved_episodes(bench_lines: list[dict], motor: str) -> set[str]:
    """Episode ids of `motor` whose A2 trial succeeded in a benchmark's trial lines."""
    return {line["episode"] for line in bench_lines
            if line.get("kind") == "bench" and line["motor"] == motor and line["variant"] == "A2" and line["success"]}


def sweep_jobs(episode, cells: list[tuple[float, float]], task: Task, body: SimBodySettings, trials: int = 20,
               grid: str = "product", agent: dict | None = None) -> list[EpisodeJob]:
    """One job a (σ, b) cell on `body` (its seed is trial 1's). Grid "axes" perturbs both channels
    by σ (V10) and scores SPL with the straight-line distance (V12); "product" perturbs the angular
    channel only. The robot must have motor noise (`jobs.NOISE_FIELDS`: the velocity robot)."""
    robot = body.robot_settings()
    if not all(hasattr(robot, name) for name in NOISE_FIELDS):
        raise ValueError(f"episode: the sweep perturbs a robot's motor noise ({', '.join(NOISE_FIELDS)}); the"
                         f" {body.motor} robot has none")
    axes = grid == "axes"
    return [
        job_from_episode(episode, "sweep", sweep_runs(trials, agent), task,
                         replace(body, robot=replace(robot, sigma_omega=float(s), bias_omega=float(b),
                                                     sigma_v=float(s) if axes else 0.0)),
                         key=f"sweep/{episode.episode_id}/sigma={s:g}/bias={b:+g}",
                         **({"geodesic_length": episode.euclidean_distance} if axes else {}))
        for s, b in cells
    ]


def a2_solved_in_bench(bench: Path, frames: int, motor: str) -> set[str]:
    """Episodes of `motor` A2 solved in the `bench --out` directory `bench`; ValueError for a bench
    whose A2 is not the sweep's (another --agent, other frames) or that has no A2 trials of `motor`."""
    run_file = bench / "run.json"
    if not run_file.exists():
        raise ValueError(f"--a2-solved-from {bench}: no run.json (not a `bench --out` directory)")
    settings = read_run(bench)
    if settings.get("kind") != "bench" or settings.get("agent") or settings.get("frames") != frames:
        raise ValueError(f"--a2-solved-from {bench}: its A2 differs from the sweep's (kind"
                         f" {settings.get('kind')!r}, agent {settings.get('agent') or {}}, frames {settings.get('frames')};"
                         f" need a bench with no --agent and {frames} frames)")
    lines = read_lines(bench / "trials.jsonl")
    if not any(line["motor"] == motor and line["variant"] == "A2" for line in lines):
        raise ValueError(f"--a2-solved-from {bench / 'trials.jsonl'}: no A2 trials of the {motor} robot")
    return a2_solved_episodes(lines, motor)


def write_sweep_outputs(out: Path, lines: list[dict], title: str) -> list[dict]:
    """sweep.md, sweep.csv, sweep.json and the Fig. 5-like picture of the sweep lines in `out`."""
    from simhost.experiments.figures import plot_sweep

    rows = sweep_summary(lines)
    write_json(out / "sweep.json", rows)
    write_text(out / "sweep.md", sweep_markdown(rows))
    write_text(out / "sweep.csv", sweep_csv(rows))
    plot_sweep(rows, out / "figures" / "fig5_sweep.png", title=title)
    return rows
