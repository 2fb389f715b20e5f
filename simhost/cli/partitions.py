"""`python -m simhost partitions`: cut the link between body and controller (a frozen Zenoh
router) for 0.5 s, 2 s and 10 s, in real time and in lockstep, and once more for 10 s with the
controller restarted during the cut; per case: how soon the robot stopped, how soon the link and
the commands came back after the heal, stale commands applied, memory kept, and whether the
episode went on (`simhost.perf.partitions` says what each figure is). Prints a table;
`--json PATH` writes every case. The figures of `docs/reliability.md`, "Partitions":

    python -m simhost partitions --json results/partitions.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import UsageError
from simhost.cli.options import add_frames_option

from simhost.perf.partitions import CASES, PartitionSettings, format_partitions, run_partitions


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("partitions", help="network partitions between body and controller, healed",
                            description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--cases", default=None,
                   help="comma-separated indices into the case list (default all): "
                        + ", ".join(f"{k}: {c.name}" for k, c in enumerate(CASES)))
    add_frames_option(p, default=PartitionSettings.frames, help=f"frames per trial (default {PartitionSettings.frames})")
    p.add_argument("--out", type=Path, default=Path("results/partitions"), help="logs and memory files per case")
    p.add_argument("--json", type=Path, default=None)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    try:
        picked = CASES if args.cases is None else tuple(CASES[int(k)] for k in args.cases.split(","))
        settings = PartitionSettings(frames=args.frames)
    except IndexError:
        raise UsageError(f"partitions: --cases {args.cases}: expected indices 0..{len(CASES) - 1},"
                         " comma-separated") from None
    except ValueError as exc:
        raise UsageError(f"partitions: --cases/--frames: {exc}") from None
    result = run_partitions(picked, settings, args.out)
    print(format_partitions(result))
    if args.json:
        write_json(args.json, result)
        print(f"wrote {args.json}")
    return 0
