"""The trial's end rules (simhost/task/metrics.py table), on bodies that move as scripted: through
`run_trial` over the in-process link, and stepped by hand (`Trial`, as the Gymnasium env steps it)."""

from __future__ import annotations

import numpy as np
import pytest

from simhost.senses.robot_senses import Truth
from protocol.capture import Capture
from protocol.messages import Collision, Command, EpisodeStart
from simhost.world.motors import sim_motor
from simhost.task.metrics import VELOCITY_STOP_RADIUS
from simhost.task.tasks import TASKS, task_named
from simhost.task.trial import Trial, TrialSpec, run_trial
from simhost.transport.inproc import InprocLink

GOAL = (0.0, 0.0)


class Scripted:
    """A velocity body whose centre follows a script of distances to the goal, one a frame."""

    motor = "velocity"

    def __init__(self, distances: list[float]) -> None:
        self.distances, self.n = distances, 0

    def reset(self, x: float, y: float, yaw: float, episode: str = "", trial: int = 1) -> None:
        self.n = 0

    def step(self, command) -> None:
        self.n = min(self.n + 1, len(self.distances) - 1)

    def sense(self) -> Capture:
        return Capture(np.zeros((1, 1, 3), np.uint8), self.distances[self.n], 0.0, 0.0, Collision(hit=False))

    def truth(self) -> Truth:
        return Truth.of(self.sense())


def trial(distances: list[float], rule: str, stop_radius: float | None, frames: int):
    spec = TrialSpec(episode_id="e", trial=1, start=(distances[0], 0.0, 0.0), goal=GOAL, success_radius=0.2,
                     max_frames=frames, success_rule=rule, stop_radius=stop_radius)  # type: ignore[arg-type]
    with InprocLink() as link:
        link.control(EpisodeStart(episode_id="e", goal=GOAL, success_radius=stop_radius or 0.2, max_frames=frames,
                                  motor="velocity", agent={"variant": "A1"}))
        return run_trial(link, Scripted(distances), spec)


def test_a_named_task_holds_the_rule_and_each_motor_has_its_own():
    rules = {name: (t.success_rule, t.stop_radius, t.success_radius, t.max_frames) for name, t in TASKS.items()}
    assert rules == {"habitat": ("stop_within", None, 0.2, 500), "igibson": ("centre_within", None, 0.2, 500),
                     "igibson_authors": ("end_within", VELOCITY_STOP_RADIUS, 0.2, 500)}
    assert VELOCITY_STOP_RADIUS == 0.084
    assert (sim_motor("discrete").task, sim_motor("velocity").task) == ("habitat", "igibson_authors")
    with pytest.raises(ValueError, match="task: expected one of"):
        task_named("legged")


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


class Track:
    """A body that moves through given points (x, y, contact), one a step, whatever the command."""

    motor = "discrete"

    def __init__(self, points: list[tuple[float, float, bool]]) -> None:
        self.points, self.n = points, 0

    def reset(self, x: float, y: float, yaw: float, episode: str = "", trial: int = 1) -> None:
        self.n = 0

    def step(self, command) -> None:
        self.n += 1

    def sense(self) -> Capture:
        x, y, hit = self.points[self.n]
        return Capture(np.zeros((1, 1, 3), np.uint8), x, y, 0.0, Collision(hit=hit, direction=1.0 if hit else 0.0))

    def truth(self) -> Truth:
        return Truth.of(self.sense())


def stepped(rule: str, points, stops=(), max_frames: int = 500) -> Trial:
    """A trial on `Track(points)` towards (5, 0), geodesic 5 m, stepped with "forward" (a "stop" at
    the steps in `stops`) until it ends or the points run out."""
    spec = TrialSpec(episode_id="e", trial=1, start=(0.0, 0.0, 0.0), goal=(5.0, 0.0), max_frames=max_frames,
                     success_rule=rule, geodesic_length=5.0)  # type: ignore[arg-type]
    trial = Trial(Track(points), spec, first_seq=10)
    frame = trial.reset()
    for n in range(len(points) - 1):
        if frame is None:
            break
        frame = trial.step(Command(seq=frame.seq, mode="discrete", action="stop" if n in stops else "forward"))
    return trial


def test_a_trial_steps_with_lockstep_frames_and_judges_each_step():
    trial = stepped("centre_within", [(0.0, 0.0, False), (1.0, 0.0, False), (2.0, 0.0, True), (3.0, 0.0, True),
                                      (4.0, 0.0, False), (4.85, 0.0, False), (5.0, 0.0, False)])
    r = trial.record
    assert trial.done and (r.outcome, r.frames, r.collisions) == ("success", 5, 2)  # every frame in contact counts
    assert r.path_length == pytest.approx(4.85) and r.spl == 1.0  # entered the success disk before travelling l
    assert [c[0] for c in r.commands] == [10, 11, 12, 13, 14] and r.next_seq == 16
    with pytest.raises(RuntimeError, match="has ended"):
        trial.step(Command(seq=15, mode="discrete", action="forward"))
    first = Trial(Track([(0.0, 0.0, False), (1.0, 0.0, False)]), trial.spec, first_seq=10)
    frame = first.reset()
    assert frame is not None and (frame.seq, frame.t, frame.applied_seq) == (10, 0.0, -1)
    frame = first.step(Command(seq=10, mode="discrete", action="forward"))
    assert frame is not None and (frame.seq, frame.t, frame.applied_seq, frame.x) == (11, 1 / 30, 10, 1.0)


def test_stop_within_needs_a_stop_inside():
    points = [(0.0, 0.0, False), *[(x, 0.0, False) for x in (1.0, 2.0, 3.0, 4.0, 5.0)], (5.0, 1.25, False),
              (5.0, 0.15, False), (5.0, 0.0, False)]
    trial = stepped("stop_within", points, stops={7})  # at the goal (step 5) but no stop yet: it goes on
    r = trial.record
    assert (r.outcome, r.frames, r.reason) == ("success", 7, "stop 0.15 m from the goal")
    assert r.commands[-1][1] == "stop" and len(r.commands) == 8, "the stop is recorded; no step follows it"
    assert r.path_length == pytest.approx(6.25 + 1.1) and r.spl == pytest.approx(5.0 / 7.35)


def test_a_stop_outside_fails_and_says_why_and_centre_within_ignores_it():
    points = [(0.0, 0.0, False), (1.0, 0.0, False), (2.0, 0.0, False), (3.0, 0.0, False)]
    r = stepped("stop_within", points, stops={1}).record
    assert (r.outcome, r.reason, r.spl, r.frames) == ("aborted", "stopped 4.00 m from the goal", 0.0, 1)
    r = stepped("centre_within", points, stops={1}).record
    assert r.frames == 3 and r.outcome == "timeout", "under centre_within a stop is only a step"


def test_timeout_abort_and_a_start_inside_the_radius():
    r = stepped("centre_within", [(0.1 * k, 0.0, False) for k in range(5)], max_frames=3).record
    assert (r.outcome, r.frames, r.reason) == ("timeout", 3, "3 frames without success")
    trial = Trial(Track([(0.0, 0.0, False)] * 3), TrialSpec(episode_id="e", trial=1, start=(0.0, 0.0, 0.0),
                                                              goal=(5.0, 0.0), success_rule="centre_within"))
    trial.reset()
    trial.abort("controller vanished", link_error=True)
    assert trial.done and (trial.record.outcome, trial.record.reason, trial.record.link_error) == \
        ("aborted", "controller vanished", True)
    inside = Trial(Track([(4.9, 0.0, False)]), TrialSpec(episode_id="e", trial=1, start=(4.9, 0.0, 0.0),
                                                       goal=(5.0, 0.0), success_rule="centre_within"))
    assert inside.reset() is None and inside.record.outcome == "success" and inside.record.frames == 0
