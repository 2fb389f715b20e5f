"""`python -m simhost <command>`: the simulator host's commands (see `--help`)."""

from __future__ import annotations

import argparse
import logging
import sys


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m simhost", description=__doc__)
    parser.add_argument("--log-level", default="INFO")
    commands = parser.add_subparsers(dest="command", required=True)

    from simhost import cli_episodes, cli_kinematic, cli_run
    from simhost import cli_bench, cli_report, cli_sweep

    cli_run.add_parser(commands)
    cli_episodes.add_parser(commands)
    cli_kinematic.add_parser(commands)
    cli_bench.add_parser(commands)
    cli_sweep.add_parser(commands)
    cli_report.add_parser(commands)
    from simhost import cli_bench_speed

    cli_bench_speed.add_parser(commands)
    from simhost import cli_profile, cli_record, cli_replay

    cli_profile.add_parser(commands)
    cli_record.add_parser(commands)
    cli_replay.add_parser(commands)
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), stream=sys.stderr,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    return int(args.handler(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
