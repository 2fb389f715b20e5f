"""`python -m simhost recheck`: do the committed results still come out of the code? Reruns the
cheapest jobs of committed results directories with the commands that made them and compares the
trial lines, every field but the wall-clock ones (`simhost.experiments.recheck`)."""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import UsageError
from simhost.experiments.recheck import COMMANDS, recheck

ROOT = Path(__file__).resolve().parents[2]


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("recheck", help="rerun a sample of the committed results and compare the trial lines",
                            description=__doc__)
    p.add_argument("directories", nargs="*", metavar="DIR",
                   help=f"directories under docs/results-data (default: all {len(COMMANDS)} with a known command)")
    p.add_argument("--sample", type=int, default=1, metavar="N", help="the N cheapest jobs of each directory")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--json", type=Path, default=None, help="write the checks here")
    p.add_argument("--keep", type=Path, default=None, metavar="DIR",
                   help="keep the rerun directories here (default: a temporary directory, removed)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    unknown = [d for d in args.directories if d not in COMMANDS]
    if unknown:
        raise UsageError(f"recheck: {', '.join(unknown)}: no known command; expected some of {sorted(COMMANDS)}")
    if args.sample < 1:
        raise UsageError(f"recheck: --sample: expected ≥ 1, got {args.sample}")
    directories = args.directories or sorted(COMMANDS)
    scratch = Path(tempfile.mkdtemp(prefix="mbcx-recheck-")) if args.keep is None else args.keep
    checks = []
    try:
        for directory in directories:
            check = recheck(ROOT, directory, scratch / directory.replace("/", "__"), n=args.sample,
                            workers=args.workers)
            checks.append(check)
            status = "identical" if check.ok else "DIFFERENT"
            print(f"{directory}: {check.identical} of {check.lines} lines {status} ({', '.join(check.keys)};"
                  f" {check.wall_s:.0f} s)", flush=True)
            for line in check.differences[:10]:
                print(f"  {line}")
    finally:
        if args.keep is None:
            shutil.rmtree(scratch, ignore_errors=True)
    if args.json is not None:
        write_json(args.json, [c.to_dict() for c in checks])
    return 0 if all(c.ok for c in checks) else 1
