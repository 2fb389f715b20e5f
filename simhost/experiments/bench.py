"""The benchmark's episodes and outputs (`python -m simhost bench`): which episodes a run takes
(--limit, --per-scene, the robots interleaved), the summary files and figures of its lines, and
what its results directory says of failures and time."""

from __future__ import annotations

import itertools
from collections import Counter
from pathlib import Path

from protocol.helpers.atomic_files import write_json, write_text
from protocol.helpers.cli_errors import UsageError
from simhost.experiments.results_log import read_failures, read_paths, read_sessions
from simhost.experiments.runner import RunStats
from simhost.experiments.summary import (bench_summary, csv_table, episode_summaries, learning_trials, load_paper,
                                        markdown_tables, trial_summary, trial_summary_json)
from simhost.task.datasets import read_episode_file


def first_per_scene(episodes: list, n: int) -> list:
    """The first `n` episodes of each scene, in dataset order."""
    if n < 1:
        raise ValueError(f"per_scene: expected ≥ 1, got {n}")
    taken: Counter[str] = Counter()
    chosen = []
    for e in episodes:
        if taken[e.scene_id] < n:
            taken[e.scene_id] += 1
            chosen.append(e)
    return chosen


def select_episodes(robots: tuple[str, ...], episodes_file: Path | None, limit: int | None,
                    per_scene: int | None = None) -> list:
    """The episodes of the motor kinds `robots`: from `episodes_file`, or each kind's standard set."""
    if episodes_file is not None:
        try:
            every = read_episode_file(episodes_file)  # scene files relative to the dataset
        except ValueError as exc:  # malformed: one line naming the file (a missing one: OSError, named too)
            raise UsageError(f"--episodes: {exc}") from None
        chosen = [[e for e in every if e.motor == r] for r in robots]
    else:
        from simhost.world.motors import sim_motor
        from simhost.task.datasets import standard_dataset

        chosen = [standard_dataset(sim_motor(r).dataset) if sim_motor(r).dataset else [] for r in robots]
    if per_scene is not None:
        chosen = [first_per_scene(group, per_scene) for group in chosen]
    if limit is not None:
        chosen = [group[:limit] for group in chosen]
    # Robots alternate, so a run stopped early (it resumes) has results for both.
    return [e for row in itertools.zip_longest(*chosen) for e in row if e is not None]


def write_bench_outputs(out: Path, lines: list[dict], paper_path: Path | None, json_path: Path | None) -> dict:
    """Summary files and figures of the bench lines in `out`; returns the summary."""
    from simhost.experiments.figures import plot_episode, plot_fig3, plot_learning_trials

    paper = load_paper(paper_path)
    summary = bench_summary(lines)
    trials = learning_trials(lines)
    write_json(out / "summary.json", summary)
    if json_path is not None:
        write_json(json_path, summary)
    episodes = episode_summaries(lines)
    by_trial = trial_summary(episodes, seed=0)
    write_text(out / "summary.md", markdown_tables(summary, paper, trials, by_trial))
    write_text(out / "summary.csv", csv_table(summary, paper))
    write_json(out / "by_trial.json", trial_summary_json(by_trial))
    write_json(out / "learning_trials.json", trials)
    figures = out / "figures"
    plot_fig3(episodes, figures / "fig3_variants.png", title="SR, SPL and collisions per variant")
    plot_learning_trials(trials, figures / "figS1_learning_trials.png",
                         max_trials=max((line.get("max_trials", 20) for line in lines), default=20))
    for robot in sorted({e.motor for e in episodes}):
        mine = [e for e in episodes if e.motor == robot]
        if not mine:
            continue
        # The first hard episode (A1 fails) in dataset order shows learning best; else the first.
        shown = next((e for e in mine if e.hard), mine[0])
        stored = read_paths(out, f"{robot}/{shown.episode}")
        if stored is not None:
            plot_episode(stored, figures / f"fig4_{robot}.png",
                         title=f"{shown.episode} ({robot}, full model): {shown.full_trials} trials,"
                               f" learnt = trial {shown.learnt_trial}")
    return summary


def unfinished(out: Path, keys: set[str], finished: set[str]) -> dict[str, str]:
    """Jobs of `keys` that failed and never finished in `out`: key -> the first line of the last reason."""
    failed = {f["key"]: f["reason"] for f in read_failures(out) if f["key"] in keys}
    return {k: (failed[k].splitlines() or [""])[0] for k in sorted(failed) if k not in finished}


def session_line(stats: RunStats, out: Path, unit: str = "episodes") -> str:
    """This session's frames and rates, and the wall time of all sessions in `out`."""
    total_wall = sum(s["wall_s"] for s in read_sessions(out))
    fps = f"{stats.frames_per_s:.0f}" if stats.frames_per_s else "–"
    fpw = f"{stats.frames_per_s_per_worker:.0f}" if stats.frames_per_s_per_worker else "–"
    return (f"this session: {stats.done} {unit}, {stats.frames} frames in {stats.wall_s:.1f} s ({fps} frames/s"
            f" all workers, {fpw} frames/s per worker), {stats.restarts} worker restarts;"
            f" all sessions {total_wall:.1f} s")
