"""The trial's end rules (simhost/task/metrics.py table), on a body that moves as it is told to."""

from __future__ import annotations

import numpy as np
import pytest

from protocol.capture import Capture
from protocol.messages import Collision, EpisodeStart
from simhost.task.metrics import VELOCITY_STOP_RADIUS, success_rule_for
from simhost.task.trial import TrialSpec, run_trial
from simhost.transport.inproc import InprocLink

GOAL = (0.0, 0.0)


class Scripted:
    """A velocity body whose centre follows a script of distances to the goal, one a frame."""

    motor = "velocity"

    def __init__(self, distances: list[float]) -> None:
        self.distances, self.n = distances, 0

    def reset(self, x: float, y: float, yaw: float) -> None:
        self.n = 0

    def step(self, command) -> None:
        self.n = min(self.n + 1, len(self.distances) - 1)

    def sense(self) -> Capture:
        return Capture(np.zeros((1, 1, 3), np.uint8), self.distances[self.n], 0.0, 0.0, Collision(hit=False))


def trial(distances: list[float], rule: str, stop_radius: float | None, frames: int):
    spec = TrialSpec(episode_id="e", trial=1, start=(distances[0], 0.0, 0.0), goal=GOAL, success_radius=0.2,
                     max_frames=frames, success_rule=rule, stop_radius=stop_radius)  # type: ignore[arg-type]
    with InprocLink() as link:
        link.control(EpisodeStart(episode_id="e", goal=GOAL, success_radius=stop_radius or 0.2, max_frames=frames,
                                  motor="velocity", agent={"variant": "A1"}))
        return run_trial(link, Scripted(distances), spec)


def test_the_rule_follows_robot_and_profile():
    assert success_rule_for("discrete") == ("stop_within", None)
    assert success_rule_for("velocity") == ("end_within", VELOCITY_STOP_RADIUS) == ("end_within", 0.084)
    assert success_rule_for("velocity", "paper") == ("centre_within", None)
    with pytest.raises(ValueError, match="robot"):
        success_rule_for("legged")


def test_end_within_stops_inside_the_robot_radius_v11():
    record = trial([0.5, 0.3, 0.15, 0.1, 0.07, 0.05], "end_within", 0.084, 20)
    assert record.outcome == "success" and record.frames == 4  # 0.15 and 0.1 do not end it; 0.07 does


def test_end_within_scores_the_final_position_at_the_last_frame():
    near = trial([0.5, 0.3, 0.15], "end_within", 0.084, 6)
    assert near.outcome == "success" and "final position 0.15 m" in near.reason and near.frames == 6
    far = trial([0.5, 0.3], "end_within", 0.084, 6)
    assert far.outcome == "timeout"


def test_centre_within_ends_at_the_success_radius():
    record = trial([0.5, 0.3, 0.15, 0.1], "centre_within", None, 20)
    assert record.outcome == "success" and record.frames == 2
