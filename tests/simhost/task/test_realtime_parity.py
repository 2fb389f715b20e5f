"""One real time for the simulator and a robot: the robot link's loop
(`protocol.robot_link.run_realtime_trial`) and the simulator's real-time trial
(`simhost.task.trial.run_trial`, timing "realtime") driven by the same scripted controller, the
same body timings and the same end rule, on one fake clock, publish the same frames (seq, time,
applied seq), apply the same commands at the same frames and count the same stale commands,
deadman stops, late ticks and end.

Before the gate (`protocol.realtime_gate`) the two loops differed here: the robot applied a
command at the next tick, the simulator at mid-period, so the robot drove one period later
(frame n showed the command of frame n - 2, not n - 1) and a slow step made a different number
of late ticks; the robot ended a trial on any stop, the simulator only under "stop_within"; the
robot had no end by position; the simulator stepped the robot stopped twice when the controller
vanished."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from simhost.senses.robot_senses import Truth
from protocol.capture import Capture
from protocol.messages import Ack, Collision, Command
from protocol.realtime_gate import Clock
from protocol.robot_link import run_realtime_trial
from simhost.task.trial import TrialSpec, end_rule, run_trial

PERIOD = 1 / 30  # [s] the default rate
FIRST_SEQ = 7
STEP_S = 0.05  # [m] a velocity command moves the scripted body this far along x


@dataclass
class FakeTime:
    t: float = 100.0  # [s]

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.t += max(0.0, seconds)

    def clock(self) -> Clock:
        return Clock(now=self.now, sleep=self.sleep)


@dataclass(frozen=True)
class Script:
    """The controller: it answers frame n `latency` after it was published (None: never), with a
    discrete action ("stop" at frame `stop_at`) or a velocity command; it is gone from `vanish_s`
    after the start. The body's step (the motors' call) at the ticks in `stall` takes that long."""

    motor: str = "velocity"
    latency: dict[int, float | None] = field(default_factory=dict)  # by frame; 10 ms if not given
    stop_at: int | None = None
    vanish_s: float | None = None  # [s] after the start
    stall: dict[int, float] = field(default_factory=dict)  # [s] by tick
    rule: str = "centre_within"
    goal: tuple[float, float] = (9.0, 9.0)
    max_frames: int = 60


class _Presence:
    def __init__(self, time: FakeTime, vanish_at: float | None) -> None:
        self.time, self.vanish_at = time, vanish_at

    @property
    def present(self) -> bool:
        return self.vanish_at is None or self.time.t < self.vanish_at


@dataclass
class _Named:
    robot_id: str = "scripted"


class ScriptedController:
    """A link whose controller follows `Script` on fake time: `latest_command` gives the newest
    command that has arrived (a link keeps only the newest)."""

    def __init__(self, script: Script, time: FakeTime) -> None:
        self.script, self.time = script, time
        self.settings = _Named()
        self.controller = _Presence(time, None if script.vanish_s is None else time.t + script.vanish_s)
        self.published: list[tuple[int, float, int]] = []  # seq, t, applied_seq
        self._sent_at: list[float] = []
        self.first_seq = 0

    def control(self, request, *, check_ok: bool = True) -> Ack:
        return Ack(request="trial_start", ok=True, episode_id="e", trial=1)

    def reset_commands(self, first_seq: int = 0) -> None:
        self.first_seq = first_seq

    def publish(self, frame) -> bytes:
        self.published.append((frame.seq, frame.t, frame.applied_seq))
        self._sent_at.append(self.time.t)
        return b""

    def latest_command(self, newer_than: int) -> tuple[Command | None, float]:
        arrived = [n for n, sent in enumerate(self._sent_at)
                   if (lat := self.script.latency.get(n, 0.010)) is not None and sent + lat <= self.time.t
                   and (self.controller.vanish_at is None or sent + lat < self.controller.vanish_at)]
        if not arrived or self.first_seq + max(arrived) <= newer_than:
            return None, math.inf
        return self._command(max(arrived)), 0.0

    def _command(self, n: int) -> Command:
        seq = self.first_seq + n
        if self.script.motor == "discrete":
            action = "stop" if n == self.script.stop_at else ("left" if n % 3 == 0 else "forward")
            return Command(seq=seq, mode="discrete", action=action)  # type: ignore[arg-type]
        return Command(seq=seq, mode="velocity", linear=0.5, angular=0.1)


class ScriptedBody:
    """The robot on both sides: a velocity command moves it `STEP_S` along x; a step at a tick of
    `stall` takes that long."""

    def __init__(self, script: Script, time: FakeTime) -> None:
        self.script, self.time, self.motor = script, time, script.motor
        self.driven: list[int | None] = []
        self.x = 0.0

    # the robot's side: capture and drive
    def capture(self) -> Capture:
        return Capture(np.zeros((4, 4), np.uint8), self.x, 0.0, 0.0)

    def drive(self, command: Command | None) -> None:
        self.time.t += self.script.stall.get(len(self.driven), 0.0)
        self.driven.append(None if command is None else command.seq)
        if command is not None and command.mode == "velocity":
            self.x += STEP_S

    # the simulator's side: the trial's Body
    def reset(self, x: float, y: float, yaw: float, episode: str = "", trial: int = 1) -> None:
        self.x = x

    def step(self, command: Command | None) -> None:
        self.drive(command)

    def sense(self) -> Capture:
        return Capture(np.zeros((4, 4), np.uint8), self.x, 0.0, 0.0, Collision(hit=False))

    def truth(self) -> Truth:
        return Truth.of(self.sense())


def spec_of(script: Script) -> TrialSpec:
    return TrialSpec(episode_id="e", trial=1, start=(0.0, 0.0, 0.0), goal=script.goal, max_frames=script.max_frames,
                     timing="realtime", success_rule=script.rule)  # type: ignore[arg-type]


def run_robot(script: Script):
    time = FakeTime()
    link, body = ScriptedController(script, time), ScriptedBody(script, time)
    result = run_realtime_trial(link, body.capture, body.drive, script.max_frames, first_seq=FIRST_SEQ,  # type: ignore[arg-type]
                                rule=end_rule(spec_of(script)), clock=time.clock())
    return link, body, result


def run_simulator(script: Script):
    time = FakeTime()
    link, body = ScriptedController(script, time), ScriptedBody(script, time)
    record = run_trial(link, body, spec_of(script), first_seq=FIRST_SEQ, clock=time.clock())  # type: ignore[arg-type]
    return link, body, record


CUT = {n: None for n in range(10, 28)}  # frames the controller never answers (a partition)
HELD = {9: 17 * PERIOD + 0.005}  # the answer to frame 9 arrives after the cut, too old to act on

SCRIPTS = {  # script, (end, stale, deadman stops, late ticks) expected
    "velocity: a cut, a held-up answer, a slow step": (
        Script(latency={**CUT, **HELD}, stall={30: 0.1}), ("max_frames", 1, 1, 2)),
    "discrete: a stop ends the trial (stop_within)": (
        Script(motor="discrete", stop_at=40, latency=CUT, stall={30: 0.1}, rule="stop_within"), ("stop", 0, 0, 2)),
    "discrete: a stop under centre_within only stops": (
        Script(motor="discrete", stop_at=40, rule="centre_within"), ("max_frames", 0, 0, 0)),
    "velocity: the controller vanishes": (Script(latency=CUT, vanish_s=1.0), ("controller_vanished", 0, 2, 0)),
    "velocity: the centre comes within the radius": (Script(goal=(1.0, 0.0), latency={5: 0.05}), ("within", 0, 0, 0)),
}
TAILS = {  # what the robot's motors get after the simulator's last step: a body keeps moving until told
    "stop": "the stop",  # the robot drives the stop; the simulator's trial judges it without a step
    "max_frames": None, "within": None,  # the robot's motors are stopped; the simulator's body is still
    "controller_vanished": None,  # both stop the robot (the simulator's trial, after the link failed)
}
OUTCOMES = {"max_frames": "timeout", "stop": "aborted", "within": "success", "controller_vanished": "aborted"}


@pytest.mark.parametrize("name", SCRIPTS)
def test_robot_link_and_simulator_apply_the_same_commands_at_the_same_frames(name: str) -> None:
    script, (end, stale, deadman, late) = SCRIPTS[name]
    robot_link, robot, result = run_robot(script)
    sim_link, sim, record = run_simulator(script)

    assert robot_link.published == sim_link.published, "the same frames: seq, time, applied seq"
    assert robot_link.published, "frames went out"
    sim_driven = sim.driven[:-1] if end == "controller_vanished" else sim.driven  # the trial's own stop
    tail = TAILS[end]
    assert robot.driven == sim_driven + [FIRST_SEQ + script.stop_at if tail == "the stop" else None]  # type: ignore[operator]
    assert (result.stale_commands, result.deadman_stops, result.late_ticks) == (stale, deadman, late)
    assert (record.stale_commands, record.deadman_stops, record.late_ticks) == (stale, deadman, late)
    assert result.deadman_at == record.deadman_at and result.tick_lateness_ms == record.tick_jitter_ms
    assert result.commands_applied == len(record.commands)
    assert result.ended_by == end and record.outcome == OUTCOMES[end], (result.ended_by, record.outcome, record.reason)
    assert result.frames == len(sim_link.published) == len(robot_link.published)
    if end == "controller_vanished":
        assert record.link_error and "vanished" in record.reason and sim.driven[-1] is None
