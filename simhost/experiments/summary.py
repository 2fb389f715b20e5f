"""Summaries of trial lines (docs/model.md §8 "Task, metrics, robots", §5 "Memory across trials"): the paper's
table (SR, SPL, collisions of A1, A2, first, learnt, CP, OL), on all and on hard episodes,
the paper's figures beside ours, the trials until learning ended (Fig. S1), and the
robustness sweep's table. Pure functions of the lines of `jobs.trial_line`; no plotting.

Which trial stands for each variant of an episode (see `jobs` for the runs):

=========  ==================================================================================
A1, A2     the run's only trial
first      trial 1 of the full run
learnt     the full run's trial before SPL first drops, or its last (`episode_runner.learnt_position`)
CP         the OL run's trial with the best SPL, ties to the earlier (the checkpoints)
OL         the OL run's last trial
=========  ==================================================================================

learnt and CP are picked by outcome: learnt's SPL is at least trial 1's, and it succeeds whenever
any trial of its run succeeded; CP's SPL is at least every trial's of its run. What is not picked
by outcome is `trial_summary`: every trial of the OL run (which runs every trial of every
episode), and the first trial against A2 paired over episodes (`paired_tests`).

An episode is "hard" when its A1 trial failed. SR, SPL and collisions are means over episodes.
"""

from __future__ import annotations

import csv
import io
from collections import defaultdict
from dataclasses import asdict, dataclass
from pathlib import Path

from protocol.helpers.cli_errors import read_json_file
from simhost.experiments.paired_tests import PairedComparison, paired_comparison
from simhost.world.motors import sim_motor, sim_motor_names
from simhost.task.episode_runner import learnt_position

VARIANTS = ("A1", "A2", "first", "learnt", "CP", "OL")
PAPER_TABLE = {"Habitat": "habitat_93_episodes", "iGibson": "igibson_300_episodes"}  # by the paper's simulator
TRIAL_OUTCOME = ("success", "spl", "collisions", "frames", "path_length", "outcome")  # what makes two trials the same
DEFAULT_PAPER_RESULTS = Path(__file__).resolve().parents[1] / "data" / "paper_results.json"  # source: beside it (.md)


@dataclass(frozen=True)
class EpisodeSummary:
    """One bench episode: the trial line standing for each variant, and its learning."""

    motor: str  # the motor kind (the lines' "motor")
    episode: str
    picks: dict  # variant → trial line
    hard: bool  # A1 failed
    full_trials: int  # trials the full run took (Fig. S1)
    learning_ended: bool  # the full run ended because learning finished (not at the trial limit)
    learnt_trial: int
    cp_trial: int
    ol_run: tuple[dict, ...] = ()  # the OL run's trial lines, by trial
    # the full run's trials are the OL run's first ones (then learnt is a trial of the OL run, and
    # CP, the OL run's best, is at least learnt); true where the OL run is the only one
    full_starts_ol: bool = True


def _runs(lines: list[dict]) -> dict[str, dict[str, list[dict]]]:
    """key → run name → its trial lines sorted by trial."""
    runs: dict[str, dict[str, list[dict]]] = defaultdict(lambda: defaultdict(list))
    for line in lines:
        runs[line["key"]][line["variant"]].append(line)
    for by_run in runs.values():
        for trials in by_run.values():
            trials.sort(key=lambda line: line["trial"])
    return runs


def best_spl_index(spls: list[float]) -> int:
    """Index of the best SPL, ties to the earliest (CP)."""
    best = 0
    for i, s in enumerate(spls):
        if s > spls[best]:
            best = i
    return best


def episode_summaries(lines: list[dict]) -> list[EpisodeSummary]:
    """One `EpisodeSummary` per bench episode, in the order the lines came."""
    out = []
    for key, by_run in _runs([line for line in lines if line.get("kind", "bench") == "bench"]).items():
        missing = [r for r in ("A1", "A2", "OL") if r not in by_run]
        if missing:
            raise ValueError(f"{key}: expected runs A1, A2, OL (and full), missing {missing}")
        # no full run: the model learns unconditionally (V1), its one run is the OL run
        full, ol = by_run.get("full", by_run["OL"]), by_run["OL"]
        li = learnt_position([t["spl"] for t in full])
        ci = best_spl_index([t["spl"] for t in ol])
        picks = {"A1": by_run["A1"][0], "A2": by_run["A2"][0], "first": full[0], "learnt": full[li],
                 "CP": ol[ci], "OL": ol[-1]}
        a1 = by_run["A1"][0]
        out.append(EpisodeSummary(
            motor=a1["motor"], episode=a1["episode"], picks=picks, hard=not a1["success"],
            full_trials=len(full),
            # a run that may end early (not the OL run standing in for it under V1) ended by learning
            learning_ended="full" in by_run and bool(full[-1].get("learning_finished")) and len(full) > 1,
            learnt_trial=full[li]["trial"], cp_trial=ol[ci]["trial"], ol_run=tuple(ol),
            full_starts_ol=len(ol) >= len(full) and all(
                all(f[k] == o.get(k) for k in TRIAL_OUTCOME if k in f) for f, o in zip(full, ol)),
        ))
    return out


def _figures(picks: list[dict]) -> dict:
    n = len(picks)
    if n == 0:
        return {"SR": None, "SPL": None, "collisions": None, "n": 0}
    return {
        "SR": round(sum(bool(p["success"]) for p in picks) / n, 4),
        "SPL": round(sum(float(p["spl"]) for p in picks) / n, 4),
        "collisions": round(sum(int(p["collisions"]) for p in picks) / n, 2),
        "n": n,
    }


def _motor_order(present: set[str]) -> list[str]:
    """The motor kinds present, in the registry's order, then any this process does not know."""
    return [m for m in sim_motor_names() if m in present] + sorted(present - set(sim_motor_names()))


def bench_summary(lines: list[dict]) -> dict:
    """`{motor: {variant: {"SR", "SPL", "collisions", "n"}, "hard": {variant: {...}}}}` (the
    shape of `reference/paper_results.json`'s tables), for the motor kinds present in `lines`, in
    the registry's order."""
    episodes = episode_summaries(lines)
    out: dict = {}
    present = {e.motor for e in episodes}
    for robot in _motor_order(present):
        mine = [e for e in episodes if e.motor == robot]
        if not mine:
            continue
        table = {v: _figures([e.picks[v] for e in mine]) for v in VARIANTS}
        table["hard"] = {v: _figures([e.picks[v] for e in mine if e.hard]) for v in VARIANTS}
        out[robot] = table
    return out


def trial_summary(episodes: list[EpisodeSummary], seed: int = 0, resamples: int = 10_000) -> dict:
    """What is not picked by outcome, per robot: A1 and A2, every trial of the OL run ("trials":
    trial t over the episodes whose OL run has t trials), the first trial against A2 paired over
    episodes (SPL and success: `paired_tests.PairedComparison`, bootstrap seeded with `seed`),
    the last trial against the first (SPL), and on how many episodes the full run's trials are
    the OL run's first ones."""
    out: dict = {}
    present = {e.motor for e in episodes}
    for robot in _motor_order(present):
        mine = [e for e in episodes if e.motor == robot]
        if not mine:
            continue
        longest = max(len(e.ol_run) for e in mine)
        first = [e.picks["first"] for e in mine]
        a2 = [e.picks["A2"] for e in mine]
        out[robot] = {
            "A1": _figures([e.picks["A1"] for e in mine]), "A2": _figures(a2),
            "trials": [_figures([e.ol_run[t] for e in mine if len(e.ol_run) > t]) for t in range(longest)],
            "first_vs_A2": {
                "SPL": paired_comparison([float(p["spl"]) for p in a2], [float(p["spl"]) for p in first],
                                         seed, resamples),
                "success": paired_comparison([float(bool(p["success"])) for p in a2],
                                             [float(bool(p["success"])) for p in first], seed, resamples)},
            "OL_vs_first": {"SPL": paired_comparison([float(p["spl"]) for p in first],
                                                     [float(e.picks["OL"]["spl"]) for e in mine], seed, resamples)},
            "full_starts_ol": sum(e.full_starts_ol for e in mine),
            "n": len(mine),
        }
    return out


def trial_summary_json(by_trial: dict) -> dict:
    """`trial_summary` with its comparisons as plain dicts (JSON-ready)."""
    return {robot: {**t, **{name: {k: asdict(c) for k, c in t[name].items()} for name in ("first_vs_A2", "OL_vs_first")}}
            for robot, t in by_trial.items()}


def _signed(v: float, digits: int) -> str:
    return f"{v:+.{digits}f}".replace("-", "−")


def p_text(p: float) -> str:
    return f"{p:.3f}" if p >= 0.001 else f"{p:.1e}"


def paired_sentence(c: PairedComparison, b: str, a: str, metric: str) -> str:
    """b against a, paired over episodes, in one sentence: `metric` "SPL" (the mean difference,
    its interval, the sign test) or "success" (the discordant episodes, the sign test)."""
    interval = (f"{c.level * 100:g} % bootstrap interval [{_signed(c.interval[0], 3)}, {_signed(c.interval[1], 3)}]")
    if metric == "success":
        return (f"Success: {b} only on {c.b_higher}, {a} only on {c.a_higher}: exact two-sided sign test"
                f" p = {p_text(c.p)} (SR difference {_signed(c.mean_difference, 3)}, {interval}).")
    resamples = f"{c.resamples:,}".replace(",", " ")
    return (f"{metric} ({b} − {a}): mean {_signed(c.mean_difference, 3)}, {interval} ({resamples} resamples"
            f" of the episodes, seed {c.seed}); {b} higher on {c.b_higher}, {a} on {c.a_higher}, equal on {c.ties}:"
            f" exact two-sided sign test p = {p_text(c.p)}.")


def trial_markdown(robot_trials: dict) -> str:
    """One robot's `trial_summary`: SR, SPL and collisions of A1, A2 and each trial of the OL run
    (columns), then the first trial against A2."""
    t = robot_trials
    columns = [("A1", t["A1"]), ("A2", t["A2"])]
    last = len(t["trials"])
    for i, figs in enumerate(t["trials"], start=1):
        label = f"{i}" + (" (first)" if i == 1 else "") + (" (OL)" if i == last and last > 1 else "")
        columns.append((label, figs))
    ns = {figs["n"] for _, figs in columns}
    rows = [("SR", "SR", 3), ("SPL", "SPL", 3), ("collisions", "collisions", 1)]
    parts = ["| | " + " | ".join(label for label, _ in columns) + " |",
             "|---|" + "---:|" * len(columns)]
    for name, key, digits in rows:
        parts.append(f"| {name} | " + " | ".join(_fmt(figs[key], digits) for _, figs in columns) + " |")
    if len(ns) > 1:
        parts.append("| episodes | " + " | ".join(str(figs["n"]) for _, figs in columns) + " |")
    spl, success = t["first_vs_A2"]["SPL"], t["first_vs_A2"]["success"]
    parts += ["", f"The first trial against A2, paired over the {spl.n} episodes. "
              + paired_sentence(spl, "first", "A2", "SPL") + " " + paired_sentence(success, "first", "A2", "success")]
    return "\n".join(parts)


def picked_by_outcome(robot_trials: dict) -> str:
    """The line saying how learnt and CP are chosen, and what follows from it."""
    same, n = robot_trials["full_starts_ol"], robot_trials["n"]
    return ("learnt and CP are picked by outcome, so neither measures learning: learnt is the full run's"
            " trial before its SPL first drops (or its last), so its SPL is at least the first trial's and it"
            " reaches the goal whenever any trial of its run did; CP is the OL run's best-SPL trial, so its SPL"
            " is at least every trial's of that run. "
            + (f"The full run is the OL run's first trials on all {n} episodes (its profile's rule stops it,"
               " OL goes on), so CP's SPL is at least learnt's too: \"learnt beats first\" and \"CP at or above"
               " learnt\" hold by construction."
               if same == n else
               f"The full run is the OL run's first trials on {same} of {n} episodes (there CP's SPL is at least"
               f" learnt's): \"learnt beats first\" holds by construction, \"CP at or above learnt\" on those {same}.")
            + " SR and SPL by trial are the measures of learning.")


def learning_trials(lines: list[dict]) -> dict:
    """Fig. S1: per robot, the trials the full run took, and how many ended by learning."""
    out: dict = {}
    for e in episode_summaries(lines):
        r = out.setdefault(e.motor, {"trials": [], "ended_by_learning": 0, "n": 0})
        r["trials"].append(e.full_trials)
        r["ended_by_learning"] += int(e.learning_ended)
        r["n"] += 1
    for r in out.values():
        r["mean"] = round(sum(r["trials"]) / r["n"], 2)
    return out


def load_paper(path: Path | None) -> dict | None:
    """The paper's figures, read at run time (None if the file is absent)."""
    path = Path(path) if path else DEFAULT_PAPER_RESULTS
    if not path.exists():
        return None
    return read_json_file(path)


def _fmt(v, digits: int) -> str:
    return "–" if v is None else f"{v:.{digits}f}"


def _simulator(motor: str) -> str | None:
    """The paper's simulator of a motor kind (`simhost.world.motors`), None for one this process does not know."""
    try:
        return sim_motor(motor).simulator
    except ValueError:
        return None


def markdown_tables(summary: dict, paper: dict | None, trials: dict | None = None,
                    by_trial: dict | None = None) -> str:
    """Markdown: per robot, what is not picked by outcome first (`by_trial`, from `trial_summary`,
    when given), then every variant on all episodes (the paper's figures beside) and hard ones."""
    parts = []
    for robot, table in summary.items():
        simulator = _simulator(robot)
        paper_table = (paper or {}).get("tables", {}).get(PAPER_TABLE.get(simulator, ""), {})
        n_all, n_hard = table["A1"]["n"], table["hard"]["A1"]["n"]
        parts.append(f"### {robot} robot: {n_all} episodes, {n_hard} hard (A1 fails)\n")
        if by_trial and robot in by_trial:
            t = by_trial[robot]
            parts += [f"**Not picked by outcome**: A1, A2 and every trial of the OL run (trial 1 is the full"
                      f" model's first trial, the last is OL); means over episodes.\n", trial_markdown(t), "",
                      f"**Every variant, beside the paper's.** {picked_by_outcome(t)}\n"]
        parts.append(f"| variant | SR | SPL | collisions | paper SR | paper SPL | paper collisions |"
                     f" hard SR | hard SPL | hard collisions |")
        parts.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for v in VARIANTS:
            a, h, p = table[v], table["hard"][v], paper_table.get(v, {})
            parts.append(f"| {v} | {_fmt(a['SR'], 3)} | {_fmt(a['SPL'], 3)} | {_fmt(a['collisions'], 1)} |"
                         f" {_fmt(p.get('SR'), 3)} | {_fmt(p.get('SPL'), 3)} | {_fmt(p.get('collisions'), 1)} |"
                         f" {_fmt(h['SR'], 3)} | {_fmt(h['SPL'], 3)} | {_fmt(h['collisions'], 1)} |")
        if paper_table:
            parts.append(f"\nPaper: `{PAPER_TABLE[simulator]}` of `paper_results.json` (the paper's"
                         f" {simulator} experiment, its scenes, not ours).")
        if trials and robot in trials:
            t = trials[robot]
            paper_mean = (paper or {}).get("paper_text", {}).get("trials_to_end_learning_mean", {}).get(
                (simulator or "").lower())
            parts.append(f"\nTrials the full model took (learning ended or the trial limit): mean {t['mean']:.2f}"
                         f" over {t['n']} episodes, {t['ended_by_learning']} ended because learning finished"
                         + (f" (paper: mean {paper_mean})." if paper_mean is not None else ".")
                         + (" The model learns unconditionally here (rule V1): its runs never end early."
                            if t["ended_by_learning"] == 0 and t["mean"] == max(t["trials"], default=0) else ""))
        parts.append("")
    return "\n".join(parts)


def csv_table(summary: dict, paper: dict | None) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["motor", "episodes", "variant", "n", "SR", "SPL", "collisions",
                "paper_SR", "paper_SPL", "paper_collisions"])
    for robot, table in summary.items():
        paper_table = (paper or {}).get("tables", {}).get(PAPER_TABLE.get(_simulator(robot), ""), {})
        for subset, t in (("all", table), ("hard", table["hard"])):
            for v in VARIANTS:
                p = paper_table.get(v, {}) if subset == "all" else {}
                w.writerow([robot, subset, v, t[v]["n"], t[v]["SR"], t[v]["SPL"], t[v]["collisions"],
                            p.get("SR", ""), p.get("SPL", ""), p.get("collisions", "")])
    return buf.getvalue()


# ---- robustness sweep -----------------------------------------------------------------------


def sweep_summary(lines: list[dict]) -> list[dict]:
    """One row per (σ_ω, b_ω, variant): SR, SPL, collisions over the cell's trials."""
    cells: dict[tuple, list[dict]] = defaultdict(list)
    for line in lines:
        if line.get("kind") == "sweep":
            cells[(float(line["sigma_omega"]), float(line["bias_omega"]), line["variant"])].append(line)
    rows = []
    for (sigma, bias, variant), trials in sorted(cells.items()):
        rows.append({"sigma_omega": sigma, "bias_omega": bias, "variant": variant, **_figures(trials)})
    return rows


def sweep_markdown(rows: list[dict]) -> str:
    """Two tables (SR and SPL), σ_ω down, b_ω across, "full / A2" in each cell."""
    sigmas = sorted({r["sigma_omega"] for r in rows})
    biases = sorted({r["bias_omega"] for r in rows})
    at = {(r["sigma_omega"], r["bias_omega"], r["variant"]): r for r in rows}
    parts = []
    for metric, digits in (("SR", 2), ("SPL", 2), ("collisions", 1)):
        parts.append(f"**{metric}**, full model / A2 (rows σ_ω, columns b_ω)\n")
        parts.append("| σ_ω \\ b_ω | " + " | ".join(f"{b:+.1f}" for b in biases) + " |")
        parts.append("|---|" + "---:|" * len(biases))
        for s in sigmas:
            cells = []
            for b in biases:
                f, a = at.get((s, b, "full")), at.get((s, b, "A2"))
                cells.append(f"{_fmt(f and f[metric], digits)} / {_fmt(a and a[metric], digits)}")
            parts.append(f"| {s:g} | " + " | ".join(cells) + " |")
        parts.append("")
    return "\n".join(parts)


def sweep_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=["sigma_omega", "bias_omega", "variant", "n", "SR", "SPL", "collisions"],
                       lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    return buf.getvalue()
