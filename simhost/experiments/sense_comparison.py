"""Two benchmarks of one robot with other senses (docs/senses.md), side by side: the paper's table
(A1, A2, first, learnt, CP, OL) and SR by trial of each, on the episodes both have, and how well the
one ranks what the other ranks: the rank correlation (Spearman) and the linear one (Pearson) of the
variants' SR and SPL, and of the full model's per-episode SPL (its first trial, and its mean over
the OL run's trials).

This compares two simulations, not a simulation with a robot: Kadian et al.'s SRCC compares a
simulator with real robot runs. Pure: lines in, figures out.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from simhost.experiments.summary import VARIANTS, EpisodeSummary, _figures, _motor_order, episode_summaries


def average_ranks(values: list[float]) -> np.ndarray:
    """Ranks from 1, ties given their mean rank."""
    a = np.asarray(values, dtype=float)
    order = np.argsort(a, kind="stable")
    ranks = np.empty(len(a))
    i = 0
    while i < len(a):
        j = i
        while j + 1 < len(a) and a[order[j + 1]] == a[order[i]]:
            j += 1
        ranks[order[i:j + 1]] = (i + j) / 2 + 1
        i = j + 1
    return ranks


def pearson(x: list[float], y: list[float]) -> float | None:
    """The sample correlation; None with fewer than 3 pairs or a constant side (undefined)."""
    if len(x) != len(y):
        raise ValueError(f"pearson: {len(x)} against {len(y)} values")
    if len(x) < 3:
        return None
    a, b = np.asarray(x, float) - np.mean(x), np.asarray(y, float) - np.mean(y)
    denominator = math.sqrt(float(a @ a) * float(b @ b))
    return None if denominator == 0 else round(float(a @ b) / denominator, 4)


def spearman(x: list[float], y: list[float]) -> float | None:
    """Spearman's rank correlation: Pearson's of the average ranks."""
    if len(x) != len(y):
        raise ValueError(f"spearman: {len(x)} against {len(y)} values")
    return pearson(list(average_ranks(x)), list(average_ranks(y))) if len(x) >= 3 else None


def _correlations(x: list[float], y: list[float]) -> dict:
    return {"n": len(x), "spearman": spearman(x, y), "pearson": pearson(x, y)}


def _sr_by_trial(episodes: list[EpisodeSummary]) -> list[float | None]:
    longest = max((len(e.ol_run) for e in episodes), default=0)
    out = []
    for k in range(longest):
        reached = [e.ol_run[k] for e in episodes if len(e.ol_run) > k]
        out.append(round(sum(bool(t["success"]) for t in reached) / len(reached), 4) if reached else None)
    return out


def compare(ideal_lines: list[dict], typical_lines: list[dict]) -> dict:
    """Per motor: the episodes both benchmarks finished, each variant's SR, SPL and collisions
    under both, SR by trial of the OL run, and the correlations (module doc)."""
    ideal = {(e.motor, e.episode): e for e in episode_summaries(ideal_lines)}
    typical = {(e.motor, e.episode): e for e in episode_summaries(typical_lines)}
    common = [k for k in ideal if k in typical]
    by_motor: dict[str, list[tuple[EpisodeSummary, EpisodeSummary]]] = defaultdict(list)
    for key in common:
        by_motor[key[0]].append((ideal[key], typical[key]))
    out: dict = {}
    for motor in _motor_order(set(by_motor)):
        pairs = by_motor[motor]
        table = {v: {"ideal": _figures([i.picks[v] for i, _ in pairs]), "typical": _figures([t.picks[v] for _, t in pairs])}
                 for v in VARIANTS}
        sr = ([table[v]["ideal"]["SR"] for v in VARIANTS], [table[v]["typical"]["SR"] for v in VARIANTS])
        spl = ([table[v]["ideal"]["SPL"] for v in VARIANTS], [table[v]["typical"]["SPL"] for v in VARIANTS])
        first = ([float(i.picks["first"]["spl"]) for i, _ in pairs], [float(t.picks["first"]["spl"]) for _, t in pairs])
        mean_ol = ([float(np.mean([x["spl"] for x in i.ol_run])) for i, _ in pairs],
                   [float(np.mean([x["spl"] for x in t.ol_run])) for _, t in pairs])
        out[motor] = {
            "episodes": len(pairs), "table": table,
            "sr_by_trial": {"ideal": _sr_by_trial([i for i, _ in pairs]), "typical": _sr_by_trial([t for _, t in pairs])},
            "correlations": {"variants_sr": _correlations(*sr), "variants_spl": _correlations(*spl),
                             "episode_spl_first": _correlations(*first), "episode_spl_ol_mean": _correlations(*mean_ol)},
        }
    return out


def comparison_markdown(result: dict) -> str:
    """The tables of `compare`, one per robot, ideal beside typical, then the correlations."""
    parts = []
    for motor, r in result.items():
        lines = [f"**{motor}** ({r['episodes']} episodes both ran)", "",
                 "| variant | SR ideal | SR typical | SPL ideal | SPL typical | collisions ideal | collisions typical |",
                 "|---|---|---|---|---|---|---|"]
        for v in VARIANTS:
            i, t = r["table"][v]["ideal"], r["table"][v]["typical"]
            lines.append(f"| {v} | {_f(i['SR'])} | {_f(t['SR'])} | {_f(i['SPL'])} | {_f(t['SPL'])} |"
                         f" {_f(i['collisions'], 2)} | {_f(t['collisions'], 2)} |")
        lines += ["", "SR by trial (OL run), ideal / typical: " + ", ".join(
            f"{k + 1}: {_f(a, 2)} / {_f(b, 2)}" for k, (a, b) in enumerate(zip(r["sr_by_trial"]["ideal"],
                                                                           r["sr_by_trial"]["typical"]))), ""]
        lines += ["| ideal against typical | n | Spearman | Pearson |", "|---|---|---|---|"]
        names = {"variants_sr": "the variants' SR", "variants_spl": "the variants' SPL",
                 "episode_spl_first": "per-episode SPL, first trial", "episode_spl_ol_mean": "per-episode SPL, mean of the OL run"}
        for key, name in names.items():
            c = r["correlations"][key]
            lines.append(f"| {name} | {c['n']} | {_f(c['spearman'])} | {_f(c['pearson'])} |")
        parts.append("\n".join(lines))
    return "\n\n".join(parts) + "\n"


def _f(value: float | None, digits: int = 3) -> str:
    return "–" if value is None else f"{value:.{digits}f}"
