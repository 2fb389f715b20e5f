"""`python -m simhost senses-compare --ideal DIR --typical DIR`: two `bench --out` directories of
the same robots with other senses (docs/senses.md), side by side on the episodes both finished:
the paper's table and SR by trial under each, and the rank (Spearman) and linear (Pearson)
correlations of the variants' SR and SPL and of the full model's per-episode SPL
(`simhost.experiments.sense_comparison`). It runs nothing. Writes `<out>/comparison.json` and
`comparison.md`."""

from __future__ import annotations

import argparse
from pathlib import Path

from protocol.helpers.atomic_files import write_json, write_text
from protocol.helpers.cli_errors import UsageError
from simhost.experiments.results_log import read_lines, read_run
from simhost.experiments.sense_comparison import compare, comparison_markdown


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("senses-compare", help="two benchmarks with other senses, side by side", description=__doc__)
    p.add_argument("--ideal", type=Path, required=True, help="a `bench --out` directory (e.g. --senses ideal)")
    p.add_argument("--typical", type=Path, required=True, help="a `bench --out` directory (e.g. --senses typical)")
    p.add_argument("--out", type=Path, default=Path("results/senses_compare"), help="where comparison.json and .md go")
    p.set_defaults(handler=run)


def _lines(directory: Path, option: str) -> tuple[list[dict], dict]:
    trials = directory / "trials.jsonl"
    if not trials.is_file():
        raise UsageError(f"senses-compare: {option} {directory}: no trials.jsonl (not a `bench --out` directory)")
    try:
        return read_lines(trials), read_run(directory)
    except (ValueError, OSError) as exc:
        raise UsageError(f"senses-compare: {option} {directory}: {exc}") from None


def run(args: argparse.Namespace) -> int:
    (ideal, ideal_run), (typical, typical_run) = _lines(args.ideal, "--ideal"), _lines(args.typical, "--typical")
    for name, run_json in (("--ideal", ideal_run), ("--typical", typical_run)):
        if run_json.get("kind") != "bench":
            raise UsageError(f"senses-compare: {name}: expected a bench directory, got kind {run_json.get('kind')!r}")
    same = {k: (ideal_run.get(k), typical_run.get(k)) for k in ("image_size", "renderer", "frames", "trials", "task")}
    a, b = same["task"]
    if isinstance(a, dict) and isinstance(b, dict):  # per motor: the motors both ran
        same["task"] = ({m: t for m, t in a.items() if m in b}, {m: t for m, t in b.items() if m in a})
    differ = [k for k, (a, b) in same.items() if a != b]
    if differ:
        raise UsageError(f"senses-compare: the two runs differ in more than their senses ({', '.join(differ)})")
    try:
        result = compare(ideal, typical)
    except ValueError as exc:
        raise UsageError(f"senses-compare: {exc}") from None
    result = {"ideal": str(args.ideal), "typical": str(args.typical), "ideal_senses": ideal_run.get("senses", {}),
              "typical_senses": typical_run.get("senses", {}), **{k: v for k, v in same.items()}, "robots": result}
    write_json(args.out / "comparison.json", result, newline=True)
    text = comparison_markdown(result["robots"])
    write_text(args.out / "comparison.md", text)
    print(text)
    print(f"wrote {args.out}/comparison.json and comparison.md")
    return 0
