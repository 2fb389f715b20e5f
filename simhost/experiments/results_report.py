"""`docs/results.md` from the results of `bench` and `sweep` (it runs nothing): the tables beside
the paper's, the figures (under `docs/figures/`), the machine, the dataset and the time taken, and
which of the paper's qualitative findings our numbers show (`python -m simhost report`)."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from protocol.helpers.measurement import machine_info
from simhost.experiments.results_log import read_failures, read_lines, read_paths, read_run, read_sessions
from simhost.experiments.summary import (PAPER_TABLE, VARIANTS, bench_summary, episode_summaries, learning_trials,
                                        load_paper, markdown_tables, p_text, sweep_markdown, sweep_summary,
                                        trial_summary)


def shape_checks(summary: dict, by_trial: dict) -> list[str]:
    """The paper's qualitative findings, each said true or false of our numbers; the two that hold
    by construction (learnt is picked by outcome, CP too) said to."""
    out = []
    for robot, t in summary.items():
        if any(t[v]["n"] == 0 for v in VARIANTS):
            continue

        def says(claim: str, holds: bool, figures: str) -> None:
            out.append(f"- {robot}: {claim}: **{'yes' if holds else 'no'}** ({figures})")

        a1, a2 = t["A1"]["collisions"], t["A2"]["collisions"]
        says("A1 collides an order of magnitude more than A2", a1 >= 10 * max(a2, 1e-9),
             f"{a1:.1f} vs {a2:.1f} collisions per trial")
        paired = by_trial[robot]["first_vs_A2"]
        says("the full model's first trial beats A2 in SR", t["first"]["SR"] > t["A2"]["SR"],
             f"{t['first']['SR']:.3f} vs {t['A2']['SR']:.3f}; paired: first only {paired['success'].b_higher},"
             f" A2 only {paired['success'].a_higher}, sign test p = {p_text(paired['success'].p)}")
        last = by_trial[robot]["trials"][-1]
        rise = by_trial[robot]["OL_vs_first"]["SPL"]
        says(f"the model learns: SR and SPL rise from trial 1 to trial {len(by_trial[robot]['trials'])} (OL)",
             last["SR"] > t["first"]["SR"] and last["SPL"] > t["first"]["SPL"],
             f"SR {t['first']['SR']:.3f} → {last['SR']:.3f}, SPL {t['first']['SPL']:.3f} → {last['SPL']:.3f};"
             f" paired SPL: higher on {rise.b_higher} episodes, lower on {rise.a_higher}, sign test p = {p_text(rise.p)}")
        out.append(f"- {robot}: learnt beats first in SR and SPL, and CP is at or above learnt (SPL): by"
                   f" construction, not a finding (SR {t['learnt']['SR']:.3f} vs {t['first']['SR']:.3f}, SPL"
                   f" {t['learnt']['SPL']:.3f} vs {t['first']['SPL']:.3f}, collisions {t['learnt']['collisions']:.1f}"
                   f" vs {t['first']['collisions']:.1f}; CP SPL {t['CP']['SPL']:.3f})")
        says("OL is below learnt (SPL; learnt is picked by outcome)", t["OL"]["SPL"] < t["learnt"]["SPL"],
             f"{t['OL']['SPL']:.3f} vs {t['learnt']['SPL']:.3f}")
    return out


def _session_totals(sessions: list[dict]) -> tuple[float, int]:
    """([s] wall time, frames) over a results directory's sessions."""
    return sum(s["wall_s"] for s in sessions), sum(s["frames"] for s in sessions)


def _time_taken(sessions: list[dict]) -> str:
    if not sessions:
        return "no session recorded"
    wall, frames = _session_totals(sessions)
    trial_wall = sum(s.get("trial_wall_s", 0.0) for s in sessions)
    workers = sorted({s["workers"] for s in sessions})
    # a session that names no transport or backend ran local worker pairs over Zenoh
    how = sorted({f"{s.get('transport', 'zenoh')} transport, {s.get('backend', 'local')} backend" for s in sessions})
    per_worker = f", {frames / trial_wall:.0f} frames/s per worker" if trial_wall > 0 else ""
    return (f"{wall / 60:.1f} min wall time over {len(sessions)} session(s) with {'/'.join(map(str, workers))}"
            f" worker(s) ({'; '.join(how)}); {frames} frames, {frames / wall:.0f} frames/s all workers"
            f" together{per_worker}" if wall > 0 else "0 s")


def _full_set_estimate(lines: list[dict], sessions: list[dict], per_robot: int) -> str:
    """For a subset of the standard sets: the full sets' wall time at this run's rate, from the
    subset's mean frames per episode of each robot (episodes differ: an estimate, said so)."""
    wall, frames = _session_totals(sessions)
    if wall <= 0 or frames <= 0:
        return ""
    per_episode: dict[str, list[int]] = {}
    totals: dict[tuple[str, str], int] = {}
    for line in lines:
        key = (line["motor"], line["key"])
        totals[key] = totals.get(key, 0) + line["frames"]
    for (robot, _), n in totals.items():
        per_episode.setdefault(robot, []).append(n)
    estimate = sum(per_robot * sum(v) / len(v) for v in per_episode.values())
    means = ", ".join(f"{robot} {sum(v) / len(v):.0f}" for robot, v in sorted(per_episode.items()))
    return (f"Estimated for the full sets ({per_robot} episodes per robot) at this rate: {estimate / (frames / wall) / 60:.0f} min"
            f" ({estimate / 1e6:.2f} M frames; mean frames per episode: {means}).")


def _failures(out: Path, finished: set[str]) -> list[str]:
    failed = {}
    for f in read_failures(out):
        failed[f["key"]] = f["reason"].splitlines()[0] if f["reason"] else ""
    return [f"- `{k}` failed: {r}" for k, r in sorted(failed.items()) if k not in finished]


def _rel(path: Path, start: Path) -> str:
    return os.path.relpath(path, start)


def bench_section(bench: Path, figures: Path, docs: Path, paper: dict | None, prefix: str = "") -> list[str]:
    """The section of one bench directory; `prefix` names its figures apart from another's."""
    from simhost.experiments.figures import plot_episode, plot_fig3, plot_learning_trials

    lines = read_lines(bench / "trials.jsonl")
    lines = [line for line in lines if line.get("kind") == "bench"]
    if not lines:
        return ["## Benchmark", "", f"No results in `{bench}`: run `python -m simhost bench` first.", ""]
    settings = read_run(bench)
    summary = bench_summary(lines)
    trials = learning_trials(lines)
    episodes = episode_summaries(lines)
    finished = {line["key"] for line in lines}
    counts = ", ".join(f"{robot} {sum(e.motor == robot for e in episodes)}" for robot in summary)
    quick = settings["frames"] < 500 or settings["trials"] < 20
    agent = settings.get("agent") or {}
    base = _profiles_in_words(settings.get("profile", {}))
    title = base if not agent else f"{base}, with " + ", ".join(f"`{k}` = `{json.dumps(v)}`" for k, v in agent.items())
    standard = settings["episodes"].startswith("standard")
    dataset = settings["episodes"] if standard else _project_relative(settings["episodes"])
    md = [f"## Benchmark: ablations and memory consolidation, {title}"
          + ("" if standard else f", episodes `{Path(dataset).name}`"), ""]
    md += _note(settings)
    estimate = ""
    if standard:
        from simhost.task.datasets import EPISODES_PER_ROBOT

        short = {r: sum(e.motor == r for e in episodes) for r in summary}
        if any(n < EPISODES_PER_ROBOT for n in short.values()):
            md += [f"**A subset**: {', '.join(f'{n} {r}' for r, n in short.items())} of the"
                   f" {EPISODES_PER_ROBOT} episodes per robot of the standard validation sets"
                   f" (scenes: {len({line['scene'] for line in lines})}).", ""]
            if not quick:  # a reduced run's frames say nothing about 20 × 500
                estimate = _full_set_estimate(lines, read_sessions(bench), EPISODES_PER_ROBOT)
    else:
        md += _file_subset(dataset, episodes, lines)
    if quick:
        md += [f"**A reduced run** ({settings['trials']} trials of at most {settings['frames']} frames, not the"
               " paper's 20 × 500): the figures show the machinery works, not what the model does.", ""]
    md += [f"- Dataset: {dataset}; episodes finished: {counts}. Camera: {_camera(settings)}.",
           f"- Trials: A1 and A2 one each; full model up to {settings['trials']}, consolidating as its profile"
           f" says (the paper: selective, eq. 6; the published discrete code: weight snapshots, rule 10),"
           f" ended when learning finished; OL {settings['trials']} (unconditional consolidation). Where the"
           f" model itself learns unconditionally (the published velocity code, rule V1) its one run is the"
           f" OL run, and first, learnt, CP and OL are all read from it. At most {settings['frames']} frames"
           f" a trial." + (f" Velocity robot: the `{settings['velocity_chassis']}` chassis." if settings.get("velocity_chassis")
                           else ""),
           f"- Controller settings beyond the variants: {json.dumps(agent) if agent else f'none ({base})'}.",
           f"- Time taken: {_time_taken(read_sessions(bench))}." + (f" {estimate}" if estimate else ""), ""]
    md += _failures(bench, finished) + [""]
    md += ["How each variant is read off the runs: A1, A2 their one trial; first = trial 1 of the full run;"
           " learnt = the full run's trial before its SPL first drops, or its last; OL = the OL run's last"
           " trial; CP = the OL run's best-SPL trial (in lockstep the OL trials are exactly the evaluations"
           " of the checkpoints the paper's CP keeps). Hard episodes: A1 fails. Figures are means over"
           " episodes; collisions are collision events per trial.", ""]
    by_trial = trial_summary(episodes, seed=0)
    md += [markdown_tables(summary, paper, trials, by_trial), "### Against the paper's qualitative findings", ""]
    md += shape_checks(summary, by_trial) + [""]
    fig3, fig_s1 = figures / f"{prefix}fig3_variants.png", figures / f"{prefix}figS1_learning_trials.png"
    plot_fig3(episodes, fig3, title=f"SR, SPL and collisions per variant ({title.replace('`', '')})")
    plot_learning_trials(trials, fig_s1, max_trials=max(line.get("max_trials", 20) for line in lines))
    md += [f"![Fig. 3-like: SR, SPL, collisions per variant]({_rel(fig3, docs)})", "",
           f"![Fig. S1-like: trials until learning ended]({_rel(fig_s1, docs)})", ""]
    for robot in summary:
        mine = [e for e in episodes if e.motor == robot]
        shown = next((e for e in mine if e.hard), mine[0])
        stored = read_paths(bench, f"{robot}/{shown.episode}")
        if stored is None:
            continue
        name = f"{prefix}fig4_{robot}.png"
        plot_episode(stored, figures / name,
                     title=f"{shown.episode} ({robot}, full model): {shown.full_trials} trials,"
                           f" learnt = trial {shown.learnt_trial}")
        md += [f"Fig. 4-like, {robot} robot: episode `{shown.episode}` (the first hard episode in dataset order,"
               f" else the first), every trial of the full run.", "",
               f"![Fig. 4-like, {robot}]({_rel(figures / name, docs)})", ""]
    return md


def _file_subset(dataset: str, episodes: list, lines: list[dict]) -> list[str]:
    """The "A subset" line of a run over part of an episode file (e.g. `bench --per-scene 2`)."""
    from simhost.transport.launch import ROOT

    from simhost.task.episodes import read_dataset

    path = Path(dataset) if Path(dataset).is_absolute() else ROOT / dataset
    if not path.exists():
        return []
    total = len(read_dataset(path))
    if len(episodes) >= total:
        return []
    return [f"**A subset**: {len(episodes)} of the {total} episodes of `{Path(dataset).name}`"
            f" (scenes: {len({line['scene'] for line in lines})}).", ""]


def _project_relative(path: str, root: Path | None = None) -> str:
    """`path` relative to the project when it lies inside it, or inside another checkout of it
    (bench records absolute paths): the longest tail of `path` that is a file under `root`."""
    from simhost.transport.launch import ROOT

    root = root or ROOT
    try:
        return str(Path(path).resolve().relative_to(root))
    except ValueError:
        pass
    parts = Path(path).parts
    for i in range(1, len(parts) - 1):  # a tail of at least a folder and the file
        if root.joinpath(*parts[i:]).is_file():
            return str(Path(*parts[i:]))
    return path


def _profiles_in_words(by_robot: dict[str, dict]) -> str:
    """A run's profiles (run.json "profile": robot → the controller's recorded settings), with any
    rule set apart from the profile: "published profile", or one phrase per robot when they differ."""
    if not by_robot:
        return "paper profile"  # results made before profiles existed ran the paper's text

    def words(d: dict) -> str:
        rules = {k: v for k, v in d.items() if k not in ("profile", "variant")}
        extra = ", ".join(f"`{k}` = `{json.dumps(v)}`" for k, v in rules.items())
        return f"{d.get('profile', 'published')} profile" + (f" with {extra}" if extra else "")

    phrases = {robot: words(d) for robot, d in by_robot.items()}
    if len(set(phrases.values())) == 1:
        return next(iter(phrases.values()))
    return "; ".join(f"{robot}: {phrase}" for robot, phrase in phrases.items())


def _camera(settings: dict) -> str:
    """The renderer and frame size a run's frames came from (a run.json that names no renderer:
    TinyRenderer; its size: as `migration.py` reads it)."""
    renderer = {"gl": "the GL camera (`gl`)", "tiny": "pybullet's TinyRenderer (`tiny`)"}.get(
        settings.get("renderer", "tiny"), f"`{settings.get('renderer')}`")
    size = int(settings["image_size"])  # a run.json read with read_run has it (migration.py)
    return f"{renderer}, {size} × {size} px frames"


def _note(settings: dict) -> list[str]:
    """The run.json's `note` (how a result directory relates to the code of now), as a quote."""
    return [f"> {settings['note']}", ""] if settings.get("note") else []


def sweep_section(sweep: Path, figures: Path, docs: Path, prefix: str = "") -> list[str]:
    from simhost.experiments.figures import plot_sweep

    lines = [line for line in read_lines(sweep / "trials.jsonl") if line.get("kind") == "sweep"]
    if not lines:
        return ["## Robustness sweep", "", f"No results in `{sweep}`: run `python -m simhost sweep` first.", ""]
    settings = read_run(sweep)
    rows = sweep_summary(lines)
    finished = {line["key"] for line in lines}
    md = [f"## Robustness sweep: motor noise and bias (velocity robot), episode `{settings['episode']}`", ""]
    md += _note(settings)
    if settings["trials"] < 20 or settings["frames"] < 500:
        md += [f"**A reduced run** ({settings['trials']} trials of at most {settings['frames']} frames per cell).", ""]
    rule = settings.get("episode_rule", "geometry")
    why = "given on the command line" if rule == "given" else f"chosen by {rule} (`simhost/experiments/sweep.py` says why)"
    grid = settings.get("grid", "paper")
    how = ("the authors' grid (V12): noise σ on both motor channels, bias on the angular one; SPL with the"
           " straight-line distance" if grid == "published" else
           "the paper text's σ_ω × b_ω product on the angular channel")
    md += [f"- Episode `{settings['episode']}` ({settings.get('dataset', 'velocity')} set), {why}; full model"
           f" (consolidating as its profile says) and A2, {settings['trials']} trials each per cell, never"
           f" ended early; motor-noise seed {settings['seed']} + trial − 1. Camera: {_camera(settings)}.",
           f"- Cells: {how}. Biases b_ω in our sign (positive turns counter-clockwise); the paper's labels"
           f" are −b_ω (docs/model.md V10).",
           f"- Time taken: {_time_taken(read_sessions(sweep))}.", ""]
    md += _failures(sweep, finished) + [""]
    md += [sweep_markdown(rows)]
    fig5 = figures / f"{prefix}fig5_sweep.png"
    plot_sweep(rows, fig5, title=f"{settings['episode']}: SR and SPL over σ_ω × b_ω")
    md += [f"![Fig. 5-like: SR and SPL over noise and bias]({_rel(fig5, docs)})", ""]
    return md


def conformance_section(groups: list[list[Path]]) -> list[str]:
    """The full model against the authors' agents (`simhost conformance`): one table set for each
    group of result directories (a group: runs of the same robot and settings, e.g. two seed sets)."""
    from simhost.experiments.conformance_runs import read_runs, tables

    md = ["## The full model against the authors' own agents", "",
          "`python -m simhost conformance` (docs/model.md §10): on the discrete robot, trial 1 of the 43 episodes the"
          " authors' released agents were run on, unmodified, on our robot, and learning on 13 of them; our A2 takes"
          " their A2's action on every frame of all 43 (`tests/simhost/experiments/test_authors_conformance.py`). On the velocity"
          " robot (`--motor velocity`), their iGibson full model's 5 trials on 30 random-pair episodes, by trial.", ""]
    for dirs in groups:
        runs = read_runs(dirs)
        text = "\n".join("#" + line if line.startswith("#") else line  # one level below this section
                          for line in tables(runs)[1].splitlines()) + "\n"
        md += [text, *(f"> {note}\n" for note in runs.notes), f"From {', '.join(f'`{d}`' for d in dirs)}.", ""]
    return md


def write_report(benches: list[Path], sweeps: list[Path], out: Path, figures: Path | None = None,
                 paper_path: Path | None = None, findings: Path | None = None,
                 conformance: list[list[Path]] | None = None) -> Path:
    """Write the results page `out` (figures in `figures`, default `figures/` beside it); returns
    the figures directory. ValueError for directories whose figures would collide, or a missing
    findings file."""
    docs = out.parent
    figures = figures or docs / "figures"
    for kind, dirs in (("--bench", benches), ("--sweep", sweeps)):
        names = [d.name for d in dirs]
        if len(set(names)) < len(names):  # their figures are named after the directory
            raise ValueError(f"{kind} directories need different names, got {', '.join(map(str, dirs))}")
    if findings is not None and not findings.exists():
        raise ValueError(f"--findings {findings}: no such file")
    try:
        found = findings.read_text(encoding="utf-8").strip() if findings is not None else ""
    except UnicodeDecodeError as exc:
        raise ValueError(f"--findings {findings}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    figures.mkdir(parents=True, exist_ok=True)
    paper = load_paper(paper_path)
    m = machine_info()
    md = ["# Results: the paper's experiments on our scenes", "",
          f"Generated by `python -m simhost report` on {time.strftime('%Y-%m-%d %H:%M')} from"
          f" {', '.join(f'`{d}`' for d in benches + sweeps)}. Machine: {m['cpu_model']}, {m['cpu_count']} cores, {m['platform']}, Python {m['python']}.", "",
          "Our scenes are not the paper's: the numbers are not expected to match, the shape is"
          " (docs/model.md §8). Paper figures: "
          + (", ".join(f"{robot} ↔ `{table}`" for robot, table in PAPER_TABLE.items()) if paper else "not found")
          + ".", ""]
    for i, bench in enumerate(benches):
        md += bench_section(bench, figures, docs, paper, prefix="" if i == 0 else f"{bench.name}_")
    for i, sweep in enumerate(sweeps):
        md += sweep_section(sweep, figures, docs, prefix="" if i == 0 else f"{sweep.name}_")
    if conformance:
        md += conformance_section(conformance)
    if findings is not None:
        md += ["## What we found", "", found, ""]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(md).rstrip() + "\n")
    return figures
