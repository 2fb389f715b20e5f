"""The body's side of real time (docs/protocol.md §4), once for every body: a robot's link
(`protocol.robot_link.run_realtime_trial`) and the simulator's trial (`simhost.task.trial`).

Each tick n (at t0 + n·period) the body captures and publishes frame n; at `apply_phase` of the
period it takes the newest command whose seq is newer than the last one looked at, as a motor
driver acts on a command when it arrives (an answer within that part of the period acts at once):
- a command is fresh while the period it would drive ends within `deadman_s` of the capture of
  the frame it answers; a newer one that is not (held up by the network, e.g. delivered after a
  partition heals) is stale: counted, never applied;
- with no fresh command the motors stop (deadman); when the controller is gone as well, the trial
  ends at once;
- a discrete action is applied once, a velocity command drives until a newer one or the deadman;
- the trial ends by its end rule (`EndRule`): an applied `stop`, or the centre within a radius of
  the goal, or after `max_frames` frames;
- a tick whose image the camera lost (`Capture.dropped`) publishes no frame; a collision felt at
  that tick goes out with the next frame published, so no bumper event is lost.

`RealtimeGate` decides (pure: every time is given to it); `run_gated` is the loop that sleeps,
captures, publishes and drives, with its clock injected (`Clock`) so a test can run it on fake time.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Protocol

from protocol.capture import Capture, frame_of
from protocol.messages import CONTROL_HZ, Collision, Command, Frame
from protocol.motors import DISCRETE_MODE


@dataclass(frozen=True)
class GateSettings:
    rate_hz: float = CONTROL_HZ  # [Hz] frames captured and published per second
    deadman_s: float = 0.2  # [s] a command drives only while its frame is at most this old
    apply_phase: float = 0.5  # [periods] when in a period the newest command is applied, [0, 1)

    def __post_init__(self) -> None:
        if not 0 < self.rate_hz <= 1000:
            raise ValueError(f"rate_hz: expected 0 < rate_hz <= 1000, got {self.rate_hz}")
        if not self.deadman_s > 0:
            raise ValueError(f"deadman_s: expected > 0 s, got {self.deadman_s}")
        if not 0 <= self.apply_phase < 1:
            raise ValueError(f"apply_phase: expected 0 <= apply_phase < 1 (a part of a period), got {self.apply_phase}")

    @property
    def period(self) -> float:
        return 1.0 / self.rate_hz  # [s]


@dataclass(frozen=True)
class EndRule:
    """Where a trial ends on the body's side (simhost/task/metrics.py's table of success rules). The
    default, a `stop` ends it, is the discrete robot's ("stop_within"); a goal and radius end it when
    the centre comes within them ("centre_within", "end_within"). Whether the end is a success is
    the judge's (`simhost.task.trial.Trial`, or a robot's adapter)."""

    on_stop: bool = True  # an applied `stop` ends the trial; else a stop only stops the motors
    goal: tuple[float, float] | None = None  # [m] world frame; None: no end by position
    radius: float = 0.0  # [m] the trial ends when the centre is within it of `goal`

    def ends_on(self, command: Command) -> bool:
        return self.on_stop and command.action == "stop"

    def ends_at(self, capture: Capture) -> bool:
        return self.goal is not None and math.hypot(capture.x - self.goal[0], capture.y - self.goal[1]) <= self.radius


@dataclass(frozen=True)
class Decision:
    """What drives the coming period, and what happened at this application."""

    drive: Command | None  # None: the motors stop
    applied: Command | None = None  # the command applied now for the first time
    stale: bool = False  # a newer command came, too old to act on
    deadman: bool = False  # the motors were stopped now for want of a fresh command
    vanished: bool = False  # no fresh command and the controller is gone: the trial ends


@dataclass
class RealtimeResult:
    frames: int = 0  # frames published
    dropped_frames: int = 0  # ticks whose image the camera lost: no frame published
    applied: int = -1  # seq of the last command applied
    commands_applied: int = 0
    deadman_stops: int = 0  # times the motors were stopped for want of a fresh command
    deadman_at: float | None = None  # [s] clock time of the last deadman stop
    stale_commands: int = 0  # newer than the last applied, but answering a frame too old to act on
    late_ticks: int = 0  # ticks that started more than one period late
    tick_lateness_ms: list[float] = field(default_factory=list)
    ended_by: str = "max_frames"  # "max_frames" | "stop" | "within" | "controller_vanished" | "should_stop"


class RealtimeGate:
    """The decisions of one real-time trial (module doc) from the times it is given: tick n is due
    at `tick(n)`, its command is applied at `apply_at(n)`; `started(n, now)` when tick n begins,
    `frame(n, now, capture)` the frame to publish, `take(now, newest, present)` what drives."""

    def __init__(self, settings: GateSettings, first_seq: int, t0: float) -> None:
        self.settings, self.first_seq, self.t0 = settings, first_seq, t0
        self.result = RealtimeResult()
        self.seen = -1  # seq of the newest command looked at (applied, or stale)
        self._current: Command | None = None
        self._current_at = -math.inf  # [s] capture time (tick) of the frame `_current` answers
        self._unsent: Collision | None = None  # felt at a tick whose frame was not published

    def tick(self, n: int) -> float:
        return self.t0 + n * self.settings.period

    def apply_at(self, n: int) -> float:
        return self.tick(n) + self.settings.apply_phase * self.settings.period

    def started(self, n: int, now: float) -> None:
        lateness = now - self.tick(n)
        self.result.tick_lateness_ms.append(lateness * 1e3)
        if lateness > self.settings.period:
            self.result.late_ticks += 1

    def frame(self, n: int, now: float, capture: Capture) -> Frame | None:
        """Frame n to publish, or None when the camera lost its image (module doc)."""
        if capture.dropped:
            self.result.dropped_frames += 1
            if capture.collision.hit:
                self._unsent = capture.collision
            return None
        if self._unsent is not None:
            if not capture.collision.hit:
                capture = dataclasses.replace(capture, collision=self._unsent)
            self._unsent = None
        self.result.frames += 1
        return frame_of(self.first_seq + n, now - self.t0, self.result.applied, capture)

    def take(self, now: float, newest: Command | None, controller_present: bool) -> Decision:
        """`newest`: the newest command with seq > `seen`, or None."""
        s, r = self.settings, self.result
        applied, stale, deadman, vanished = None, False, False, False
        if newest is not None:
            self.seen = newest.seq
            captured = min(now, self.tick(newest.seq - self.first_seq))  # never in the future
            if now + s.period - captured > s.deadman_s:
                stale = True  # answers a view too old to act on
                r.stale_commands += 1
            else:
                applied, self._current, self._current_at, r.applied = newest, newest, captured, newest.seq
                r.commands_applied += 1
        if now + s.period - self._current_at > s.deadman_s:
            if self._current is not None:
                deadman = True
                r.deadman_stops += 1
                r.deadman_at = now
            self._current = None
            vanished = not controller_present
        drive = self._current
        if drive is not None and drive.mode == DISCRETE_MODE:
            self._current = None  # a discrete action is applied once
        return Decision(drive, applied, stale, deadman, vanished)

    def end(self, ended_by: str) -> RealtimeResult:
        self.result.ended_by = ended_by
        return self.result


@dataclass(frozen=True)
class Clock:
    """Where the loop reads the time and waits: the system's monotonic clock, or a test's fake."""

    now: Callable[[], float] = time.monotonic  # [s]
    sleep: Callable[[float], None] = time.sleep


class _Presence(Protocol):
    present: bool


class GateLink(Protocol):
    """What the loop needs of the link to the controller (`RobotLink`, the simulator's links)."""

    controller: _Presence

    def reset_commands(self, first_seq: int = 0) -> None: ...

    def publish(self, frame: Frame) -> bytes: ...

    def latest_command(self, newer_than: int) -> tuple[Command | None, float]: ...


def run_gated(
    link: GateLink,
    capture: Callable[[], Capture],
    drive: Callable[[Command | None], object],
    max_frames: int,
    *,
    settings: GateSettings = GateSettings(),
    rule: EndRule = EndRule(),
    halt: Callable[[], object] = lambda: None,
    first_seq: int = 0,
    should_stop: Callable[[], bool] | None = None,
    clock: Clock = Clock(),
) -> RealtimeResult:
    """One trial in real time (module doc). `capture()` reads the sensors; `drive(c)` drives one
    period under `c` (None: motors stopped; an applied `stop` that ends the trial is driven too, so
    its body judges it); `halt()` stops the motors when the trial ends otherwise (the controller
    vanished, the frames ran out, `should_stop()` became true). Frame seq starts at `first_seq`."""
    link.reset_commands(first_seq)
    gate = RealtimeGate(settings, first_seq, clock.now())
    for n in range(max_frames):
        _wait_until(gate.tick(n), clock)
        now = clock.now()
        gate.started(n, now)
        if should_stop is not None and should_stop():
            halt()
            return gate.end("should_stop")
        sample = capture()
        if rule.ends_at(sample):
            halt()
            return gate.end("within")
        frame = gate.frame(n, now, sample)
        if frame is not None:
            link.publish(frame)
        _wait_until(gate.apply_at(n), clock)
        newest, _ = link.latest_command(newer_than=gate.seen)  # the link keeps only the newest
        decision = gate.take(clock.now(), newest, link.controller.present)
        if decision.vanished:
            halt()
            return gate.end("controller_vanished")
        drive(decision.drive)
        if decision.applied is not None and rule.ends_on(decision.applied):
            return gate.end("stop")
    halt()
    return gate.end("max_frames")


def _wait_until(t: float, clock: Clock) -> None:
    now = clock.now()
    if now < t:
        clock.sleep(t - now)
