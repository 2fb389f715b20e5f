"""`--size` is checked by every simhost command that takes it (one option, `simhost.cli.options`): a
side outside 8..1024 px or not a whole number is refused by the parser, naming the option, before any
work starts."""

from __future__ import annotations

import re

import pytest

from protocol.helpers.cli_errors import UsageError
from tests.simhost.commands import commands_with


def _commands_with_size() -> list[str]:
    return commands_with("--size")


def test_the_frame_size_commands_are_found() -> None:
    assert {"run", "bench", "soak", "latency", "fleet", "speed"} <= set(_commands_with_size())


@pytest.mark.parametrize("command", _commands_with_size())
@pytest.mark.parametrize("size", ["3", "2048", "64.5", "big"])
def test_a_bad_size_is_refused_naming_the_option(command: str, size: str) -> None:
    from simhost.__main__ import main

    with pytest.raises(UsageError, match=rf"argument --size: expected a whole number of pixels, 8 to 1024, got '?{re.escape(size)}'?"):
        main([command, "--size", size])  # run_main makes it one line and exit status 2
