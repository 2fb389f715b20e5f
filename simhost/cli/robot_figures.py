"""`python -m simhost robot-figures`: the velocity robot's measured mass, top speed, turn rate
and 0 → top-speed time per chassis, beside the paper's Table 1 (`simhost/world/drive_figures.py`
says how they are measured). Physics only and deterministic: the figures do not depend on the
machine or its load."""

from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.helpers.measurement import machine_info
from simhost.world.drive_figures import PAPER_TABLE_1, figures_table, measure_chassis
from simhost.world.freight import physical_top_speeds
from protocol.helpers.cli_errors import add_renamed_option
from simhost.world.velocity_robot import VELOCITY_CHASSIS


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("robot-figures", help="the velocity robot's measured drive figures", description=__doc__)
    add_renamed_option(p, "--chassis", "--profile", nargs="+", type=_chassis, default=list(VELOCITY_CHASSIS),
                       help=f"the velocity robot's builds to measure (default all: {', '.join(VELOCITY_CHASSIS)})")
    p.add_argument("--json", type=Path, default=None, help="also write the figures there")
    p.set_defaults(handler=run)


def _chassis(text: str) -> str:
    from simhost.cli.options import OLD_CHASSIS

    name = OLD_CHASSIS.get(text, text)
    if name not in VELOCITY_CHASSIS:
        raise argparse.ArgumentTypeError(f"expected one of {', '.join(VELOCITY_CHASSIS)}, got {text!r}")
    return name


def run(args: argparse.Namespace) -> int:
    figures = measure_chassis(tuple(args.chassis))
    print(figures_table(figures))
    v, w = physical_top_speeds()
    print(f"no-slip bound of Freight ×0.3 at the 34.8 rad/s joint limit: {v:.3f} m/s, {w:.3f} rad/s;"
          f" Table 1 = iGibson's nominal limits (34.8 rad/s × 0.0613 m, 2 × that / 0.372 m)")
    if args.json:
        out = {"figures": [asdict(f) for f in figures], "paper_table_1": PAPER_TABLE_1,
               "no_slip_bound": {"top_speed": v, "turn_rate": w}, "machine": machine_info()}
        write_json(args.json, out)
        print(f"wrote {args.json}")
    return 0
