"""`controller.timing` (`controller.bench` before its rename) of two revisions of the controller, taking turns in one run.

    python -m simhost.perf.controller_revisions --before REV [--after REV] [--rounds 4] [--json PATH]

Each revision's ``controller`` and ``protocol`` packages are exported from git into a temporary
folder (``--after`` defaults to the working tree itself); then, round by round, each runs
``python -m controller.timing`` as its own process for both motors at 64 and 256 px, the two
revisions alternating (before, after; then after, before), so that the shared machine's drift moves
both sides of a ratio. Also per round, each revision's vision alone, for the three PN mappings
(``published``, ``squared``, ``signed``) on the benchmark's frames (``vision_us``: per call, median
over the calls of the round).

Printed and written: per case, each revision's median over the rounds of the step p50 and p99
[µs] and of the vision stage p50, the after/before ratio, and every round's figures; the machine
(CPU, load) is in the JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, run_main
from protocol.helpers.measurement import machine_info

REPO = Path(__file__).resolve().parents[2]
CASES = [("velocity", 64), ("discrete", 64), ("velocity", 256), ("discrete", 256)]
MAPPINGS = [("published", "discrete"), ("squared", "discrete"), ("signed", "velocity")]
# the vision alone, per mapping and size: median µs per call over `calls` calls of bench frames
VISION_TIMER = """
import json, sys, time
import cv2, numpy as np
cv2.setNumThreads(1)
try:
    from controller.timing import make_frames
except ImportError:  # a revision before the module's rename
    from controller.bench import make_frames
from controller.settings import AgentSettings
from controller.vision import Vision
out = {}
for size in (64, 256):
    frames = make_frames(25, 0, size, size)
    for mapping, motor in %r:
        vision = Vision(AgentSettings.from_mapping({"pn_mapping": mapping}), motor)
        for f in frames:
            vision(f)
        times = []
        for i in range(%d):
            f = frames[i %% len(frames)]
            t0 = time.perf_counter_ns(); vision(f); times.append(time.perf_counter_ns() - t0)
        out[f"{mapping}/{size}"] = float(np.median(times)) / 1e3
print(json.dumps(out))
"""


def export(rev: str, into: Path) -> Path:
    """REV's controller and protocol packages under ``into``."""
    archive = subprocess.run(["git", "archive", "--format=tar", rev, "controller", "protocol"],
                             cwd=REPO, check=True, capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    return into


def bench(tree: Path, motor: str, size: int, steps: int, out: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    module = "controller.timing" if (tree / "controller" / "timing.py").exists() else "controller.bench"  # renamed
    subprocess.run([sys.executable, "-m", module, "--json", str(out), "--motor", motor,
                    "--size", str(size), "--steps", str(steps), "--growth-steps", "500"],
                   cwd=tree, env=env, check=True, capture_output=True, text=True)
    r = json.loads(out.read_text())
    return {"p50_us": r["fast"]["p50_us"], "p99_us": r["fast"]["p99_us"],
            "vision_p50_us": r["stages_p50_us"]["vision"]}


def vision_alone(tree: Path, calls: int) -> dict[str, float]:
    env = {**os.environ, "PYTHONPATH": str(tree), "OPENBLAS_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", VISION_TIMER % (MAPPINGS, calls)], cwd=tree, env=env,
                          check=True, capture_output=True, text=True)
    return json.loads(done.stdout)


def median_of(rounds: list[dict], key: str) -> float:
    return round(statistics.median(r[key] for r in rounds), 1)


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m simhost.perf.controller_revisions", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--before", required=True, help="git revision")
    p.add_argument("--after", default=None, help="git revision (default: the working tree)")
    p.add_argument("--rounds", type=int, default=4)
    p.add_argument("--steps", type=int, default=2000, help="timed steps of each controller.timing run")
    p.add_argument("--vision-calls", type=int, default=400)
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="mbcx-revisions-") as tmp:
        trees = {"before": export(args.before, Path(tmp) / "before"),
                 "after": export(args.after, Path(tmp) / "after") if args.after else REPO}
        machine_start = machine_info()
        rounds: dict[str, dict[str, list[dict]]] = {f"{m}/{s}": {"before": [], "after": []} for m, s in CASES}
        vision_rounds: dict[str, list[dict]] = {"before": [], "after": []}
        for i in range(args.rounds):
            order = ("before", "after") if i % 2 == 0 else ("after", "before")
            for motor, size in CASES:
                for side in order:
                    figures = bench(trees[side], motor, size, args.steps, Path(tmp) / "bench.json")
                    rounds[f"{motor}/{size}"][side].append(figures)
                    print(f"round {i + 1} {motor:8} {size:>3} px {side:6}: step p50 {figures['p50_us']:7.1f} µs,"
                          f" p99 {figures['p99_us']:7.1f} µs, vision p50 {figures['vision_p50_us']:6.1f} µs",
                          file=sys.stderr, flush=True)
            for side in order:
                vision_rounds[side].append(vision_alone(trees[side], args.vision_calls))
    result: dict = {"before": args.before, "after": args.after or "working tree", "rounds": args.rounds,
                    "steps": args.steps, "machine_at_start": machine_start, "machine_at_end": machine_info(),
                    "cases": {}, "vision_us": {}}
    print(f"{'case':14} {'step p50 before → after':>26} {'ratio':>6} {'p99 before → after':>22} {'ratio':>6}"
          f" {'vision p50 before → after':>28}")
    for case, sides in rounds.items():
        row = {side: {k: median_of(v, k) for k in ("p50_us", "p99_us", "vision_p50_us")} for side, v in sides.items()}
        row["ratio_p50"] = round(row["after"]["p50_us"] / row["before"]["p50_us"], 3)
        row["ratio_p99"] = round(row["after"]["p99_us"] / row["before"]["p99_us"], 3)
        row["rounds"] = sides
        result["cases"][case] = row
        b, a = row["before"], row["after"]
        print(f"{case:14} {b['p50_us']:10.1f} → {a['p50_us']:8.1f} µs {row['ratio_p50']:6.3f} "
              f"{b['p99_us']:8.1f} → {a['p99_us']:8.1f} µs {row['ratio_p99']:6.3f} "
              f"{b['vision_p50_us']:10.1f} → {a['vision_p50_us']:8.1f} µs")
    for key in vision_rounds["before"][0]:
        b = statistics.median(r[key] for r in vision_rounds["before"])
        a = statistics.median(r[key] for r in vision_rounds["after"])
        result["vision_us"][key] = {"before": round(b, 1), "after": round(a, 1), "ratio": round(a / b, 3),
                                    "rounds": {s: [r[key] for r in v] for s, v in vision_rounds.items()}}
        print(f"vision alone {key:16} {b:8.1f} → {a:8.1f} µs  ratio {a / b:.3f}")
    if args.json:
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(run_main("simhost.perf.controller_revisions", main))
