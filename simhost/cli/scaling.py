"""`python -m simhost scaling` (the old name `bench-scaling` still runs it): frames/s of the evaluation for 1 and 2 workers, in process
and over Zenoh, on the local pool and on a local Ray, on one fixed subset of the benchmark
(`simhost.perf.scaling`); checks that every cell wrote the same trial lines. Prints a
markdown table (docs/scaling.md shows one); `--json PATH` writes the cells."""

from __future__ import annotations

import argparse
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import UsageError
from simhost.perf.scaling import SUBSET, format_scaling, run_scaling

QUICK_SUBSET = ("--limit", "1", "--trials", "1", "--frames", "60")  # one episode per robot, short


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("scaling", aliases=["bench-scaling"], help="frames/s for 1-2 workers × transports × backends",
                            description=__doc__)
    p.add_argument("--out", type=Path, default=Path("results/scaling"), help="an empty directory for the runs")
    p.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    p.add_argument("--transports", default="inproc,zenoh")
    p.add_argument("--backends", default="local,ray")
    p.add_argument("--json", type=Path, default=None)
    p.add_argument("--quick", action="store_true",
                   help=f"a smaller subset per cell (bench {' '.join(QUICK_SUBSET)}) instead of {' '.join(SUBSET)}")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    try:
        results = run_scaling(args.out, tuple(args.transports.split(",")), tuple(args.backends.split(",")),
                              tuple(int(n) for n in args.workers.split(",")),
                              subset=QUICK_SUBSET if args.quick else SUBSET)
    except ValueError as exc:
        raise UsageError(f"scaling: {exc}") from None
    print(format_scaling(results))
    if args.json:
        write_json(args.json, results)
        print(f"wrote {args.json}")
    return 0 if results["identical"] else 1
