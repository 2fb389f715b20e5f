"""`--senses` and `--sense` on every simhost command that runs a body (the commands with `--size`):
a bad set, file, key or value, or a setting of the other robot, is refused in one line before any
work starts; a resume into a results directory made with other senses is refused."""

from __future__ import annotations


import pytest

from protocol.helpers.cli_errors import UsageError
from simhost.__main__ import main
from tests.simhost.commands import commands_with


def test_every_command_that_runs_a_body_takes_the_senses() -> None:
    assert set(commands_with("--size")) <= set(commands_with("--senses"))
    assert {"run", "bench", "sweep", "conformance", "record", "soak", "kinematic", "fleet"} <= set(commands_with("--senses"))


WITH_OUT = set(commands_with("--out"))
BAD = [
    (["--senses", "perfect"], "--senses: expected one of"),
    (["--senses", "/nonexistent/senses.json"], "--senses /nonexistent/senses.json: cannot read it"),
    (["--sense", "odometry.gyro=1"], "unknown setting 'gyro'"),
    (["--sense", "camera.delay_frames=two"], "expected a whole number"),
    (["--sense", "nonsense"], "expected SECTION.SETTING=VALUE"),
]


@pytest.mark.parametrize("command", sorted(set(commands_with("--senses")) - {"sense-sweep"}))
@pytest.mark.parametrize("argv,message", BAD)
def test_bad_senses_are_refused_naming_what_is_wrong(command: str, argv: list[str], message: str, tmp_path) -> None:
    with pytest.raises(UsageError, match=message):
        main([command, *argv, *(["--out", str(tmp_path / "out")] if command in WITH_OUT else [])])


def test_a_setting_of_the_other_robot_is_refused() -> None:
    with pytest.raises(UsageError, match="actuation.sliding: applies to the other robot"):
        main(["run", "--motor", "velocity", "--sense", "actuation.sliding=false"])


def test_a_resume_with_other_senses_is_refused(tmp_path) -> None:
    from simhost.experiments.results_log import ResultsLog

    ResultsLog(tmp_path, {"kind": "bench", "senses": {}})
    with pytest.raises(UsageError, match=r"other settings \(senses differ\)"):
        ResultsLog(tmp_path, {"kind": "bench", "senses": {"discrete": {"camera": {"noise": 0.1}}}})
