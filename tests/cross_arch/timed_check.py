"""How long the cross-architecture check takes, fresh and warm, measured by running it.

    python -m tests.cross_arch.timed_check --state fresh [--results DIR]   # removes the cache first
    python -m tests.cross_arch.timed_check --state warm  [--results DIR]   # needs the built cache

Runs ``make test-arm64`` (qemu-user-static and debootstrap installed when missing, the aarch64
environment built when missing, then ``pytest tests/cross_arch``) and times it from the outside.
``fresh`` removes the cache folder (``$MBCX_CACHE``, default ``~/.cache/mbcx``) first, so the
aarch64 environment is built again, as on a new CI machine that has the project's venv; ``warm``
refuses to run when that environment is not there. The tests write their tables into DIR
(``MBCX_CROSS_ARCH_RESULTS``; default docs/results-data/cross_arch), and this writes
DIR/timings.json: per state, the wall time, the exit code, pytest's last line, what was there at
the start (cache, tools), the environment's own build time, the comparison's phases, the commit,
and the machine (CPU, load) at the start and at the end. Exit code: make's.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, run_main
from protocol.helpers.measurement import machine_info
from tests.cross_arch.arm64_env import TOOLS, cache_dir, key, pins
from tests.cross_arch.compare import REPO, head_commit

DEFAULT_RESULTS = REPO / "docs" / "results-data" / "cross_arch"


def tools_present() -> bool:
    return all(shutil.which(t) or shutil.which(t, path="/usr/sbin:/sbin:/usr/bin") for t in TOOLS)


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m tests.cross_arch.timed_check", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--state", choices=("fresh", "warm"), required=True)
    p.add_argument("--results", type=Path, default=DEFAULT_RESULTS)
    args = p.parse_args(argv)
    home = cache_dir() / f"arm64-{key(pins())}"
    if args.state == "warm" and not (home / "ready.json").exists():
        print(f"timed_check: --state warm: no built environment at {home} (run --state fresh first)", file=sys.stderr)
        return 2
    if args.state == "fresh":
        shutil.rmtree(cache_dir(), ignore_errors=True)
    args.results.mkdir(parents=True, exist_ok=True)
    entry: dict = {"command": "make test-arm64", "commit": head_commit(), "date": time.strftime("%Y-%m-%d %H:%M:%S %z"),
                   "cache_at_start": (home / "ready.json").exists(), "tools_at_start": tools_present(),
                   "machine_at_start": machine_info()}
    started = time.monotonic()
    done = subprocess.run(["make", "test-arm64"], cwd=REPO, capture_output=True, text=True,
                          env={**os.environ, "MBCX_CROSS_ARCH_RESULTS": str(args.results.resolve())})
    entry["wall_s"] = round(time.monotonic() - started, 1)
    entry["machine_at_end"] = machine_info()
    entry["exit"] = done.returncode
    lines = done.stdout.strip().splitlines()
    entry["pytest"] = lines[-1] if lines else ""
    ready = home / "ready.json"
    entry["environment"] = json.loads(ready.read_text()) if ready.exists() else None
    compared = args.results / "compare.json"
    if compared.exists():
        entry["comparison_timings_s"] = json.loads(compared.read_text()).get("timings")
    timings_path = args.results / "timings.json"
    timings = json.loads(timings_path.read_text()) if timings_path.exists() else {}
    timings[args.state] = entry
    write_json(timings_path, timings, newline=True)
    print(f"{args.state}: make test-arm64 {entry['wall_s']:.0f} s, exit {done.returncode}: {entry['pytest']}")
    if done.returncode != 0:
        print(done.stdout[-4000:], done.stderr[-2000:], sep="\n", file=sys.stderr)
    return done.returncode


if __name__ == "__main__":
    sys.exit(run_main("tests.cross_arch.timed_check", main))
