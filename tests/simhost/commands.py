"""The simhost commands, as the tests look them up: which take a given option."""

from __future__ import annotations

import argparse
import importlib

from protocol.helpers.cli_errors import OneLineParser
from simhost.__main__ import COMMANDS


def commands_with(option: str) -> list[str]:
    """The names of the simhost commands whose parser has `option` (e.g. "--size")."""
    found = []
    for name in COMMANDS:
        parser = OneLineParser(prog="simhost")
        importlib.import_module(f"simhost.cli.{name}").add_parser(parser.add_subparsers(dest="command"))
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        command = next(iter(sub.choices))
        if any(option in a.option_strings for a in sub.choices[command]._actions):
            found.append(command)
    return found
