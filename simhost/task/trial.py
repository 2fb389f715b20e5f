"""One trial of a body that can sense and step (pybullet or kinematic): `Trial`, stepped and judged
step by step, and `run_trial`, its driver over any link to a controller
(`protocol.robot_link`: Zenoh, another process; `simhost.transport.inproc`: this process).
`simhost run`, the benchmark, the sweep, the profiler and the investigation scripts run their
trials through `run_trial`; the Gymnasium environment (`simhost.gym.pointnav`) steps a `Trial`
itself, so both judge a trial by the same rules.

Lockstep: frame n is published, the world steps only after command n (docs/protocol.md §4 "Timing").
Real time: the world steps at `rate_hz` of wall-clock time under the body-side gate a robot's link
uses too (`protocol.realtime_gate`: freshness by capture time, the deadman stop, stale commands,
mid-period application, the end rule), so the simulator is only a different body.

The controller gets what the body measures (`Body.sense`, the senses of `simhost.senses`); the
trial judges from what the world is (`Body.truth`): success, the stop, SPL, path length and
collisions are the experimenter's score, as in the paper, not the robot's own reading.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Literal, Protocol

from protocol.capture import Capture, frame_of
from protocol.messages import CONTROL_HZ, SUCCESS_RADIUS, Ack, Command, EpisodeStart, Frame, Outcome, TrialEnd, TrialStart
from protocol.realtime_gate import Clock, EndRule, GateSettings, run_gated
from protocol.robot_link import LinkError
from simhost.senses.robot_senses import Truth
from simhost.task.metrics import SuccessRule
from simhost.task import metrics
from simhost.task.tasks import MAX_FRAMES
from simhost.world.polyline import path_length


class Body(Protocol):
    """What `run_trial` needs of a robot in a world (a body may also say its `control_hz`, the
    steps it takes a second, which the trial holds to its own rate)."""

    motor: str  # a registered motor kind (`protocol.motors`)

    def reset(self, x: float, y: float, yaw: float, episode: str = "", trial: int = 1) -> None:
        """The robot at the start of `episode`'s trial `trial` (the senses' streams are the trial's)."""

    def step(self, command: Command | None) -> None:
        """Advance one control period under `command` (None: stop, deadman)."""

    def sense(self) -> Capture:
        """What the robot measures now: the frame's content."""

    def truth(self) -> Truth:
        """The world as it is now (the true pose, the true contact of the last step): the score's."""


class _Presence(Protocol):
    present: bool


class _Named(Protocol):
    robot_id: str


class Link(Protocol):
    """What a trial needs of its link to the controller (`RobotLink`, `InprocLink`)."""

    settings: _Named
    controller: _Presence

    def control(self, request: EpisodeStart | TrialStart | TrialEnd) -> Ack: ...

    def reset_commands(self, first_seq: int = 0) -> None: ...

    def exchange(self, frame: Frame) -> Command: ...

    def publish(self, frame: Frame) -> bytes: ...

    def latest_command(self, newer_than: int) -> tuple[Command | None, float]: ...


@dataclass(frozen=True)
class TrialSpec:
    episode_id: str
    trial: int  # 1-based
    start: tuple[float, float, float]  # [m, m, rad] x, y, yaw
    goal: tuple[float, float]  # [m]
    success_radius: float = SUCCESS_RADIUS  # [m]
    max_frames: int = MAX_FRAMES
    success_rule: SuccessRule = "stop_within"
    stop_radius: float | None = None  # [m] "end_within": the trial ends inside this radius (≤ success_radius)
    geodesic_length: float | None = None  # [m] known to a simulator; None on a robot
    timing: Literal["lockstep", "realtime"] = "lockstep"
    rate_hz: float = CONTROL_HZ  # [Hz] frames a second (real time: of wall-clock time); the body's rate
    deadman_s: float = 0.2  # [s] real time
    apply_phase: float = 0.5  # [periods] real time: when in a period the newest command is applied


@dataclass
class TrialRecord:
    """What happened in one trial, with everything a plot or a metric needs."""

    spec: TrialSpec
    outcome: Outcome = "timeout"
    reason: str = ""
    frames: int = 0
    path: list[tuple[float, float]] = field(default_factory=list)  # [m] robot centre per frame (the truth)
    headings: list[float] = field(default_factory=list)  # [rad] the true heading per frame
    odometry: list[tuple[float, float, float]] = field(default_factory=list)  # [m, m, rad] the pose the robot reported per frame
    stamps: list[float] = field(default_factory=list)  # [s] monotonic time of each pose in `path`
    collision_points: list[tuple[float, float]] = field(default_factory=list)
    commands: list[tuple[int, str, float, float]] = field(default_factory=list)  # seq, action, linear, angular
    deadman_stops: int = 0
    deadman_at: float | None = None  # [s] monotonic time of the last deadman stop
    stale_commands: int = 0  # real time: newer than the last applied, but too old to apply (module doc)
    late_ticks: int = 0  # real time: ticks that started later than one period after the previous
    tick_jitter_ms: list[float] = field(default_factory=list)
    consolidation: dict | None = None
    agent: dict | None = None  # what the controller runs (its EpisodeStart reply: variant, profile, overrides)
    wall_s: float = 0.0
    next_seq: int = 0  # the seq the next trial's first frame takes (seqs keep increasing in an episode)
    link_error: bool = False  # the trial ended because the link to the controller failed (LinkError)

    @property
    def collisions(self) -> int:
        return len(self.collision_points)

    @property
    def path_length(self) -> float:
        return path_length(self.path) if len(self.path) > 1 else 0.0

    @property
    def spl(self) -> float | None:
        """docs/model.md: SPL = S·l / max(p, l); None when the geodesic length is unknown."""
        if self.spec.geodesic_length is None:
            return None
        return metrics.spl(self.outcome == "success", self.spec.geodesic_length, self.path_length)


def end_rule(spec: TrialSpec) -> EndRule:
    """Where the trial ends (metrics.py's table): on a stop under "stop_within", else when the centre
    is within the success radius ("centre_within") or the stop radius ("end_within")."""
    if spec.success_rule == "stop_within":
        return EndRule(on_stop=True)
    radius = spec.stop_radius if spec.success_rule == "end_within" and spec.stop_radius else spec.success_radius
    return EndRule(on_stop=False, goal=spec.goal, radius=radius)


class Trial:
    """One trial of `body`, judged step by step (dm_control's Task, Gymnasium's `step`).

    `reset()` puts the robot at the start and returns the first frame; `step(command)` drives one
    period under `command` (None: stopped, the deadman) and returns the next frame, or None once
    the trial has ended; `record` says how it went (`TrialRecord`: outcome and reason, path,
    headings, collisions, commands, SPL, all from the truth, and the odometry the robot reported),
    `sample` is what the body sensed last (the next frame's content, or the final state) and
    `truth` what the world was then. A driver paces it (`run_trial`, the Gymnasium env).

    The judge (metrics.py's table): the trial ends as a success when the centre comes within the
    end rule's radius ("centre_within", "end_within"), at a `stop` under "stop_within" (a success
    within the success radius, else `aborted`), at `max_frames` frames (a timeout; "end_within"
    scores the final position), or when `should_stop()`, asked after each command before the body
    acts on it, is true (`aborted`, "stopped by the caller"). Frames carry lockstep's stamps: seq
    `first_seq` + n, time n / `rate_hz`, the seq of the frame stepped last as `applied_seq`.
    """

    def __init__(self, body: Body, spec: TrialSpec, first_seq: int = 0,
                 should_stop: Callable[[], bool] | None = None, clock: Callable[[], float] = time.monotonic) -> None:
        body_hz = getattr(body, "control_hz", None)
        if body_hz is not None and abs(body_hz - spec.rate_hz) > 1e-9:
            raise ValueError(f"rate_hz: the trial runs at {spec.rate_hz:g} Hz, the body steps at {body_hz:g} Hz")
        self.body, self.spec, self.first_seq = body, spec, first_seq
        self.rule = end_rule(spec)
        self.record = TrialRecord(spec)
        self.done = False
        self._should_stop, self._clock = should_stop, clock
        self._sample: Capture | None = None
        self._truth: Truth | None = None

    @property
    def sample(self) -> Capture:
        if self._sample is None:
            raise RuntimeError("sample: reset() the trial first")
        return self._sample

    @property
    def truth(self) -> Truth:
        if self._truth is None:
            raise RuntimeError("truth: reset() the trial first")
        return self._truth

    def reset(self) -> Frame | None:
        self.body.reset(*self.spec.start, episode=self.spec.episode_id, trial=self.spec.trial)
        self._sense()
        return self._judge()

    def step(self, command: Command | None) -> Frame | None:
        if self.done or self._sample is None:
            raise RuntimeError(f"step: trial {self.spec.episode_id}#{self.spec.trial} has ended"
                               f" ({self.record.outcome}) or was never reset")
        record = self.record
        if command is not None and (not record.commands or record.commands[-1][0] != command.seq):
            record.commands.append((command.seq, command.action or "", command.linear, command.angular))
        if command is not None and self.rule.ends_on(command):
            return self._stop()
        if self._should_stop is not None and self._should_stop():
            return self._end("aborted", "stopped by the caller")
        self.body.step(command)
        record.frames += 1
        truth = self._sense()
        if truth.collision.hit:
            record.collision_points.append((truth.x, truth.y))
        return self._judge()

    def abort(self, reason: str, link_error: bool = False) -> None:
        """End the trial from outside: `aborted` for `reason` (`link_error`: the link to the controller failed)."""
        self._end("aborted", reason)
        self.record.link_error = link_error

    def _sense(self) -> Truth:
        sample = self._sample = self.body.sense()
        truth = self._truth = self.body.truth()
        self.record.stamps.append(self._clock())
        self.record.path.append((truth.x, truth.y))
        self.record.headings.append(truth.heading)
        self.record.odometry.append((sample.x, sample.y, sample.heading))
        return truth

    def _judge(self) -> Frame | None:
        sample, n = self.sample, self.record.frames
        if self.rule.ends_at(self.truth):
            return self._end("success", "centre within the success radius")
        if n >= self.spec.max_frames:
            return self._out_of_frames()
        return frame_of(self.first_seq + n, n * (1.0 / self.spec.rate_hz), self.first_seq + n - 1 if n else -1, sample)

    def _stop(self) -> None:
        """The controller said stop (metrics.py "stop_within"): success within the radius, else a failure."""
        distance = self._distance()
        if distance <= self.spec.success_radius:
            return self._end("success", f"stop {distance:.2f} m from the goal")
        return self._end("aborted", f"stopped {distance:.2f} m from the goal")

    def _out_of_frames(self) -> None:
        """The last frame went by: "end_within" still scores the final position (V11); else a timeout."""
        distance = self._distance()
        if self.spec.success_rule == "end_within" and distance <= self.spec.success_radius:
            return self._end("success", f"final position {distance:.2f} m from the goal")
        return self._end("timeout", f"{self.spec.max_frames} frames without success")

    def _distance(self) -> float:
        return math.hypot(self.truth.x - self.spec.goal[0], self.truth.y - self.spec.goal[1])

    def _end(self, outcome: Outcome, reason: str) -> None:
        self.record.outcome, self.record.reason, self.done = outcome, reason, True
        self.record.next_seq = self.first_seq + self.record.frames + 1


def run_trial(link: Link, body: Body, spec: TrialSpec, first_seq: int = 0,
              should_stop: Callable[[], bool] | None = None, clock: Clock = Clock()) -> TrialRecord:
    """Run one trial and tell the controller its end; returns the record (never raises LinkError:
    a controller that fails mid-trial makes the trial `aborted` with the reason). Lockstep: frame n
    out, command n back, one step; real time: the gate paces it (module doc). `should_stop`: see
    `Trial` (lockstep only)."""
    if should_stop is not None and spec.timing != "lockstep":
        raise ValueError("should_stop: lockstep trials only")
    started = clock.now()
    trial = Trial(body, spec, first_seq, should_stop, clock.now)
    link.reset_commands(first_seq)
    link.control(TrialStart(episode_id=spec.episode_id, trial=spec.trial))
    frame = trial.reset()
    try:
        if spec.timing == "lockstep":
            while frame is not None:
                frame = trial.step(link.exchange(frame))
        else:
            _realtime(link, trial, first_seq, clock)
    except LinkError as exc:
        trial.abort(str(exc), link_error=True)
        body.step(None)  # the robot stops
    record = trial.record
    record.wall_s = clock.now() - started
    if link.controller.present:
        ack = link.control(
            TrialEnd(
                episode_id=spec.episode_id, trial=spec.trial, outcome=record.outcome,
                frames=record.frames, path_length=record.path_length, collisions=record.collisions,
                spl=record.spl, reason=record.reason[:1024],
            )
        )
        if ack.consolidation is not None:
            c = ack.consolidation
            record.consolidation = {
                "consolidated": c.consolidated, "ltm_changed": c.ltm_changed,
                "learning_finished": c.learning_finished, "views_learned_left": c.views_learned_left,
                "views_learned_right": c.views_learned_right, "memory_checksum": c.memory_checksum,
            }
    return record


def _realtime(link: Link, trial: Trial, first_seq: int, clock: Clock) -> None:
    """The gate captures what the trial sensed last, publishes it and steps the trial under the
    command it chose; the trial judges each step from the truth, and the gate ends the loop when
    the trial has ended (a robot's gate judges by its own measurement instead: there it is all
    there is) or on a stop the rule ends at."""
    spec, record = trial.spec, trial.record
    rule = EndRule(on_stop=trial.rule.on_stop)
    result = run_gated(link, lambda: trial.sample, trial.step, spec.max_frames, rule=rule, first_seq=first_seq,
                       should_stop=lambda: trial.done,
                       clock=clock, settings=GateSettings(rate_hz=spec.rate_hz, deadman_s=spec.deadman_s,
                                                          apply_phase=spec.apply_phase))
    record.deadman_stops, record.deadman_at = result.deadman_stops, result.deadman_at
    record.stale_commands, record.late_ticks = result.stale_commands, result.late_ticks
    record.tick_jitter_ms = result.tick_lateness_ms
    if result.ended_by == "controller_vanished":
        raise LinkError(f"robot {link.settings.robot_id}: the controller vanished at frame {first_seq + result.frames - 1};"
                        " robot stopped")
