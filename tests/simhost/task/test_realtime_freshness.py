"""The real-time rule of both body loops (`simhost.task.trial` and the robots' `protocol.robot_link`),
on a scripted link with no network: a command drives the robot only while the frame it answers
is at most `deadman_s` old at the end of the period it drives; one held up longer (a partition)
is stale, counted, never applied; with no fresh command the robot is stopped."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from protocol.messages import Ack, Collision, Command
from simhost.senses.robot_senses import Truth
from protocol.capture import Capture
from protocol.robot_link import run_realtime_trial
from simhost.task.trial import TrialSpec, run_trial

CUT = range(10, 26)  # frames published while the scripted link is silent
HELD = 9  # the command answering frame 9 is held up and delivered when the link comes back


@dataclass
class _Named:
    robot_id: str = "scripted"


@dataclass
class _Present:
    present: bool = True


@dataclass
class ScriptedLink:
    """Answers frame n with command n one frame later, except: nothing while frames in `CUT` go out,
    then the held-up answer to frame `HELD`, then answers again."""

    settings: _Named = field(default_factory=_Named)
    controller: _Present = field(default_factory=_Present)
    published: list[int] = field(default_factory=list)
    first_seq: int = 0

    def control(self, request, *, check_ok: bool = True) -> Ack:
        return Ack(request="trial_start", ok=True, episode_id="e", trial=1)

    def reset_commands(self, first_seq: int = 0) -> None:
        self.first_seq = first_seq

    def publish(self, frame):
        self.published.append(frame.seq)
        return b""

    def latest_command(self, newer_than: int) -> tuple[Command | None, float]:
        n = len(self.published) - 1  # the frame just published (this trial's count)
        if n < 1 or n in CUT:
            return None, math.inf
        seq = self.first_seq + (HELD if n == CUT.stop else n - 1)
        if seq <= newer_than:
            return None, math.inf
        return Command(seq=seq, mode="velocity", linear=0.5, angular=0.0), 0.001


class LoggedBody:
    motor = "velocity"

    def __init__(self) -> None:
        self.driven: list[int | None] = []

    def reset(self, x: float, y: float, yaw: float, episode: str = "", trial: int = 1) -> None:
        pass

    def step(self, command: Command | None) -> None:
        self.driven.append(None if command is None else command.seq)

    def sense(self) -> Capture:
        return Capture(np.zeros((8, 8, 3), np.uint8), 0.0, 0.0, 0.0, Collision(hit=False))

    def truth(self) -> Truth:
        return Truth.of(self.sense())


def test_the_simulators_loop_never_applies_a_held_up_command_and_stops_meanwhile() -> None:
    link, body = ScriptedLink(), LoggedBody()
    spec = TrialSpec(episode_id="e", trial=1, start=(0.0, 0.0, 0.0), goal=(9.0, 9.0), max_frames=40,
                     timing="realtime", success_rule="centre_within")
    record = run_trial(link, body, spec, first_seq=100)
    assert record.stale_commands == 1
    assert 100 + HELD not in body.driven and 100 + HELD not in [c[0] for c in record.commands]
    # Deadman: stopped within 200 ms (6 periods) of frame 8's command, the last fresh one.
    stopped = [i for i, seq in enumerate(body.driven) if seq is None and 9 <= i <= CUT.stop]
    assert stopped and stopped[0] <= 8 + 6, body.driven
    assert all(body.driven[i] is None for i in range(stopped[0], CUT.stop)), body.driven
    assert body.driven[-1] is not None and body.driven[-1] > 100 + CUT.stop, "fresh commands drive again"
    assert record.deadman_stops == 1


def test_the_robots_loop_follows_the_same_rule() -> None:
    link = ScriptedLink()
    driven: list[int | None] = []
    started = time.monotonic()
    result = run_realtime_trial(link, lambda: Capture(np.zeros((8, 8), np.uint8), 0.0, 0.0, 0.0),  # type: ignore[arg-type]
                                lambda c: driven.append(None if c is None else c.seq), max_frames=40, first_seq=7)
    assert time.monotonic() - started < 3.0
    assert result.stale_commands == 1
    assert 7 + HELD not in driven, "the held-up command was not applied"
    stopped = [i for i, seq in enumerate(driven) if seq is None and 9 <= i <= CUT.stop]
    assert stopped and stopped[0] <= 9 + 6, driven
    assert all(driven[i] is None for i in range(stopped[0], CUT.stop)), driven
    assert result.deadman_stops == 1 and driven[-2] is not None
