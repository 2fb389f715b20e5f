"""`python -m simhost report`: `docs/results.md` from the results of `bench` and `sweep` (it
runs nothing): the tables beside the paper's, the figures (under `docs/figures/`), the machine,
the dataset and the time taken, and which of the paper's qualitative findings our numbers show."""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from protocol.host_facts import machine_info
from simhost.results_log import read_failures, read_lines, read_paths, read_sessions
from simhost.summary import (PAPER_TABLE, VARIANTS, bench_summary, episode_summaries, learning_trials, load_paper,
                             markdown_tables, sweep_markdown, sweep_summary)

ROOT = Path(__file__).resolve().parents[1]


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("report", help="docs/results.md from the bench and sweep results", description=__doc__)
    p.add_argument("--bench", type=Path, default=Path("results/bench"), help="a `bench --out` directory")
    p.add_argument("--sweep", type=Path, default=Path("results/sweep"), help="a `sweep --out` directory")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "results.md")
    p.add_argument("--figures", type=Path, default=None, help="default: figures/ next to --out")
    p.add_argument("--paper", type=Path, default=None, help="paper_results.json (default ../shared/reference/)")
    p.set_defaults(handler=run)


def shape_checks(summary: dict) -> list[str]:
    """The paper's qualitative findings (issue 4), each said true or false of our numbers."""
    out = []
    for robot, t in summary.items():
        if any(t[v]["n"] == 0 for v in VARIANTS):
            continue

        def says(claim: str, holds: bool, figures: str) -> None:
            out.append(f"- {robot}: {claim}: **{'yes' if holds else 'no'}** ({figures})")

        a1, a2 = t["A1"]["collisions"], t["A2"]["collisions"]
        says("A1 collides an order of magnitude more than A2", a1 >= 10 * max(a2, 1e-9),
             f"{a1:.1f} vs {a2:.1f} collisions per trial")
        says("the full model's first trial beats A2 in SR", t["first"]["SR"] > t["A2"]["SR"],
             f"{t['first']['SR']:.3f} vs {t['A2']['SR']:.3f}")
        says("learnt beats first in SR and SPL with fewer collisions",
             t["learnt"]["SR"] > t["first"]["SR"] and t["learnt"]["SPL"] > t["first"]["SPL"]
             and t["learnt"]["collisions"] < t["first"]["collisions"],
             f"SR {t['learnt']['SR']:.3f} vs {t['first']['SR']:.3f}, SPL {t['learnt']['SPL']:.3f} vs"
             f" {t['first']['SPL']:.3f}, collisions {t['learnt']['collisions']:.1f} vs {t['first']['collisions']:.1f}")
        says("OL is below learnt (SPL)", t["OL"]["SPL"] < t["learnt"]["SPL"],
             f"{t['OL']['SPL']:.3f} vs {t['learnt']['SPL']:.3f}")
        says("CP is above learnt (SPL)", t["CP"]["SPL"] > t["learnt"]["SPL"],
             f"{t['CP']['SPL']:.3f} vs {t['learnt']['SPL']:.3f}")
    return out


def _time_taken(sessions: list[dict]) -> str:
    if not sessions:
        return "no session recorded"
    wall = sum(s["wall_s"] for s in sessions)
    frames = sum(s["frames"] for s in sessions)
    trial_wall = sum(s.get("trial_wall_s", 0.0) for s in sessions)
    workers = sorted({s["workers"] for s in sessions})
    per_worker = f", {frames / trial_wall:.0f} frames/s per worker pair" if trial_wall > 0 else ""
    return (f"{wall / 60:.1f} min wall time over {len(sessions)} session(s) with {'/'.join(map(str, workers))}"
            f" worker pair(s); {frames} frames, {frames / wall:.0f} frames/s all workers together{per_worker}"
            if wall > 0 else "0 s")


def _failures(out: Path, finished: set[str]) -> list[str]:
    failed = {}
    for f in read_failures(out):
        failed[f["key"]] = f["reason"].splitlines()[0] if f["reason"] else ""
    return [f"- `{k}` failed: {r}" for k, r in sorted(failed.items()) if k not in finished]


def _rel(path: Path, start: Path) -> str:
    return os.path.relpath(path, start)


def bench_section(bench: Path, figures: Path, docs: Path, paper: dict | None) -> list[str]:
    from simhost.figures import plot_episode, plot_fig3, plot_learning_trials

    lines = read_lines(bench / "trials.jsonl")
    lines = [line for line in lines if line.get("kind") == "bench"]
    if not lines:
        return ["## Benchmark", "", f"No results in `{bench}`: run `python -m simhost bench` first.", ""]
    settings = json.loads((bench / "run.json").read_text())
    summary = bench_summary(lines)
    trials = learning_trials(lines)
    episodes = episode_summaries(lines)
    finished = {line["key"] for line in lines}
    counts = ", ".join(f"{robot} {sum(e.robot == robot for e in episodes)}" for robot in summary)
    quick = settings["frames"] < 500 or settings["trials"] < 20
    md = ["## Benchmark: ablations and memory consolidation", ""]
    if settings["episodes"].startswith("standard"):
        from simhost.cli_episodes import EPISODES_PER_ROBOT

        short = {r: sum(e.robot == r for e in episodes) for r in summary}
        if any(n < EPISODES_PER_ROBOT for n in short.values()):
            md += [f"**A subset**: {', '.join(f'{n} {r}' for r, n in short.items())} of the"
                   f" {EPISODES_PER_ROBOT} episodes per robot of the standard validation sets.", ""]
    if quick:
        md += [f"**A reduced run** ({settings['trials']} trials of at most {settings['frames']} frames, not the"
               " paper's 20 × 500): the figures show the machinery works, not what the model does.", ""]
    md += [f"- Dataset: {settings['episodes']}; episodes finished: {counts}.",
           f"- Trials: A1 and A2 one each; full model up to {settings['trials']} (selective consolidation, ended"
           f" when learning finished); OL {settings['trials']} (unconditional consolidation); at most"
           f" {settings['frames']} frames a trial.",
           f"- Time taken: {_time_taken(read_sessions(bench))}.", ""]
    md += _failures(bench, finished) + [""]
    md += ["How each variant is read off the runs: A1, A2 their one trial; first = trial 1 of the full run;"
           " learnt = the full run's trial before its SPL first drops, or its last; OL = the OL run's last"
           " trial; CP = the OL run's best-SPL trial (in lockstep the OL trials are exactly the evaluations"
           " of the checkpoints the paper's CP keeps). Hard episodes: A1 fails. Figures are means over"
           " episodes; collisions are collision events per trial.", ""]
    md += [markdown_tables(summary, paper, trials), "### Against the paper's qualitative findings", ""]
    md += shape_checks(summary) + [""]
    plot_fig3(episodes, figures / "fig3_variants.png", title="SR, SPL and collisions per variant")
    plot_learning_trials(trials, figures / "figS1_learning_trials.png",
                         max_trials=max(line.get("max_trials", 20) for line in lines))
    md += [f"![Fig. 3-like: SR, SPL, collisions per variant]({_rel(figures / 'fig3_variants.png', docs)})", "",
           f"![Fig. S1-like: trials until learning ended]({_rel(figures / 'figS1_learning_trials.png', docs)})", ""]
    for robot in summary:
        mine = [e for e in episodes if e.robot == robot]
        shown = next((e for e in mine if e.hard), mine[0])
        stored = read_paths(bench, f"{robot}/{shown.episode}")
        if stored is None:
            continue
        name = f"fig4_{robot}.png"
        plot_episode(stored, figures / name, run_name="full",
                     title=f"{shown.episode} ({robot}, full model): {shown.full_trials} trials,"
                           f" learnt = trial {shown.learnt_trial}")
        md += [f"Fig. 4-like, {robot} robot: episode `{shown.episode}` (the first hard episode in dataset order,"
               f" else the first), every trial of the full run.", "",
               f"![Fig. 4-like, {robot}]({_rel(figures / name, docs)})", ""]
    return md


def sweep_section(sweep: Path, figures: Path, docs: Path) -> list[str]:
    from simhost.figures import plot_sweep

    lines = [line for line in read_lines(sweep / "trials.jsonl") if line.get("kind") == "sweep"]
    if not lines:
        return ["## Robustness sweep", "", f"No results in `{sweep}`: run `python -m simhost sweep` first.", ""]
    settings = json.loads((sweep / "run.json").read_text())
    rows = sweep_summary(lines)
    finished = {line["key"] for line in lines}
    md = ["## Robustness sweep: motor noise and bias (velocity robot)", ""]
    if settings["trials"] < 20 or settings["frames"] < 500:
        md += [f"**A reduced run** ({settings['trials']} trials of at most {settings['frames']} frames per cell).", ""]
    md += [f"- Episode `{settings['episode']}` (see `simhost/sweep.py` for why this one); full model (selective"
           f" consolidation) and A2, {settings['trials']} trials each per cell, never ended early; motor-noise"
           f" seed {settings['seed']} + trial − 1.",
           f"- Time taken: {_time_taken(read_sessions(sweep))}.", ""]
    md += _failures(sweep, finished) + [""]
    md += [sweep_markdown(rows)]
    plot_sweep(rows, figures / "fig5_sweep.png", title=f"{settings['episode']}: SR and SPL over σ_ω × b_ω")
    md += [f"![Fig. 5-like: SR and SPL over noise and bias]({_rel(figures / 'fig5_sweep.png', docs)})", ""]
    return md


def run(args: argparse.Namespace) -> int:
    started = time.monotonic()
    docs = args.out.parent
    figures = args.figures or docs / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    paper = load_paper(args.paper)
    m = machine_info()
    md = ["# Results: the paper's experiments on our scenes", "",
          f"Generated by `python -m simhost report` on {time.strftime('%Y-%m-%d %H:%M')} from `{args.bench}` and"
          f" `{args.sweep}`. Machine: {m['cpu_model']}, {m['cpu_count']} cores, {m['platform']}, Python {m['python']}.", "",
          "Our scenes are not the paper's: the numbers are not expected to match, the shape is"
          " (MODEL.md \"Reference figures\"). Paper figures: "
          + (", ".join(f"{robot} ↔ `{table}`" for robot, table in PAPER_TABLE.items()) if paper else "not found")
          + ".", ""]
    md += bench_section(args.bench, figures, docs, paper)
    md += sweep_section(args.sweep, figures, docs)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(md).rstrip() + "\n")
    print(f"wrote {args.out} and figures in {figures} ({time.monotonic() - started:.1f} s)")
    return 0
