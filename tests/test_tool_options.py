"""The developer tools parse their options with the shared parser: a bad option is one line and
exit status 2 (`protocol.helpers.cli_errors`), as on the project's commands."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

from protocol.helpers.cli_errors import run_main

ROOT = Path(__file__).resolve().parents[1]
TOOLS = ("simhost.perf.controller_revisions", "simhost.transport.chaos_relay", "simhost.viz.layout",
         "simhost.viz.ws_client", "simhost.world.camera_agreement", "tests.cross_arch.arm64_env",
         "tests.cross_arch.compare", "tests.cross_arch.end_to_end", "tests.cross_arch.install", "tests.cross_arch.ops",
         "tests.cross_arch.report", "tests.cross_arch.timed_check", "tests.cross_arch.trace",
         "tests.reliability.body_process", "docs.investigation.house_a1", "docs.investigation.investigate")
# argparse's own parser, on purpose: a test's throwaway parser, and a script with no main to run
PLAIN_ARGPARSE = {"tests/simhost/world/test_frame_size.py", "docs/investigation/trial_one_probe.py"}


@pytest.mark.parametrize("module", TOOLS)
def test_a_bad_option_is_one_line_and_exit_2(capsys, module):
    main = importlib.import_module(module).main
    assert run_main(module, main, ["--no-such-option"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert err.startswith(f"{module}:"), err


def test_no_tool_builds_a_plain_argparse_parser():
    plain = sorted(str(p.relative_to(ROOT)) for p in ROOT.rglob("*.py")
                   if ".venv" not in p.parts and re.search(r"argparse\.ArgumentParser\(", p.read_text(errors="replace")))
    assert set(plain) <= PLAIN_ARGPARSE, f"use protocol.helpers.cli_errors.OneLineParser in {sorted(set(plain) - PLAIN_ARGPARSE)}"
