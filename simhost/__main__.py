"""`python -m simhost <command>`: the simulator host's commands (see `--help`).

Each command is one thin module of `simhost.cli` with `add_parser(commands)`; the command's
work lives in the layer it belongs to (`world`, `task`, `transport`, `experiments`, `perf`, `viz`).
"""

from __future__ import annotations

import importlib
import logging
import sys

from protocol.helpers.cli_errors import OneLineParser, add_debug_option, run_main

# In the order `--help` lists them.
COMMANDS = ("run", "episodes", "kinematic", "bench", "sweep", "report", "speed", "scaling", "latency",
            "live_overhead", "soak", "fleet", "partitions", "record", "replay", "robot_figures", "conformance", "recheck",
            "sense_sweep", "senses_compare")


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="python -m simhost", description=__doc__)
    parser.add_argument("--log-level", default="INFO")
    add_debug_option(parser)
    commands = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f"simhost.cli.{name}").add_parser(commands)
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), stream=sys.stderr,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    return int(args.handler(args) or 0)


if __name__ == "__main__":
    sys.exit(run_main("simhost", main))
