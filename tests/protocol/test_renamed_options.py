"""One name per concept on the command line (issue 20): `--motor` is the motor kind (discrete or
velocity) and `--robot-id` the namespace mbcx/<robot-id>; the old `--robot` still works for both,
saying on stderr what to write instead."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from protocol.cli_errors import OneLineParser, add_renamed_option

ROOT = Path(__file__).resolve().parents[2]


def test_the_old_spelling_stores_the_same_and_says_what_to_write(capsys) -> None:
    p = OneLineParser(prog="tool")
    add_renamed_option(p, "--motor", "--robot", choices=("discrete", "velocity"), default="discrete")
    assert p.parse_args(["--motor", "velocity"]).motor == "velocity"
    assert capsys.readouterr().err == ""
    assert p.parse_args(["--robot", "velocity"]).motor == "velocity"
    assert "tool: --robot is deprecated: write --motor" in capsys.readouterr().err
    assert "--robot: the deprecated spelling" in p.format_help()


def test_every_command_names_the_motor_and_the_robot_id_apart() -> None:
    """The commands' help: the motor kind is --motor, the namespace --robot-id (source, not run)."""
    motor = ["simhost/cli/run.py", "simhost/cli/bench.py", "simhost/cli/conformance.py", "simhost/cli/episodes.py",
             "simhost/cli/soak.py", "simhost/cli/profile.py", "simhost/cli/bench_speed.py", "simhost/cli/record.py",
             "simhost/perf/live_view.py"]
    robot_id = ["controller/__main__.py", "liveview/server.py", "protocol/conformance.py", "protocol/replay.py",
                "deploy/robot_adapter.py", "deploy/ros2/adapter.py", "simhost/viz/layout.py"]
    for path in motor:
        assert 'add_renamed_option(p, "--motor", "--robot"' in (ROOT / path).read_text(), path
    for path in robot_id:
        assert '"--robot-id", "--robot"' in (ROOT / path).read_text(), path
    old = 'add_argument("--robot"' + ","  # (split so that this file does not match itself)
    for package in ("controller", "protocol", "simhost", "liveview", "deploy"):
        for path in (ROOT / package).rglob("*.py"):
            assert old not in path.read_text(), f"{path}: --robot is --motor or --robot-id"


def test_the_controller_takes_the_new_spelling() -> None:
    done = subprocess.run([sys.executable, "-m", "controller", "--help"], cwd=ROOT, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0 and "--robot-id ROBOT_ID, --robot ROBOT_ID" in done.stdout, done.stdout[-800:]
