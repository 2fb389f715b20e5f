"""One trial over the protocol, for any body that can sense and step (pybullet or kinematic), over
any link to a controller: `simhost.transport.body_link` (Zenoh, another process) or
`simhost.transport.inproc` (this process). This is the one trial loop: `simhost run`, the
benchmark, the sweep, the profiler and the investigation scripts all run their trials here.

Lockstep: frame n is published, the world steps only after command n (docs/protocol.md §4 "Timing").
Real time: the world steps at `rate_hz` of wall-clock time under the body-side gate a robot's link
uses too (`protocol.realtime_gate`: freshness by capture time, the deadman stop, stale commands,
mid-period application, the end rule), so the simulator is only a different body.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Literal, Protocol

from protocol.capture import Capture, frame_of
from protocol.messages import Ack, Command, EpisodeStart, Frame, TrialEnd, TrialStart
from protocol.realtime_gate import Clock, EndRule, GateSettings, run_gated
from protocol.robot_link import LinkError as BodyError
from simhost.task.metrics import SuccessRule
from simhost.task import metrics


class Body(Protocol):
    """What `run_trial` needs of a robot in a world."""

    motor: str  # "discrete" | "velocity"

    def reset(self, x: float, y: float, yaw: float) -> None: ...

    def step(self, command: Command | None) -> None:
        """Advance one control period under `command` (None: stop, deadman)."""

    def sense(self) -> Capture: ...


class _Presence(Protocol):
    present: bool


class _Named(Protocol):
    robot: str


class Link(Protocol):
    """What a trial needs of its link to the controller (`BodyLink`, `InprocLink`)."""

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
    success_radius: float = 0.2  # [m]
    max_frames: int = 500
    success_rule: SuccessRule = "stop_within"
    stop_radius: float | None = None  # [m] "end_within": the trial ends inside this radius (≤ success_radius)
    geodesic_length: float | None = None  # [m] known to a simulator; None on a robot
    timing: Literal["lockstep", "realtime"] = "lockstep"
    rate_hz: float = 30.0  # [Hz] real time
    deadman_s: float = 0.2  # [s] real time
    apply_phase: float = 0.5  # [periods] real time: when in a period the newest command is applied


@dataclass
class TrialRecord:
    """What happened in one trial, with everything a plot or a metric needs."""

    spec: TrialSpec
    outcome: str = "timeout"  # "success" | "timeout" | "aborted"
    reason: str = ""
    frames: int = 0
    path: list[tuple[float, float]] = field(default_factory=list)  # [m] robot centre per frame
    headings: list[float] = field(default_factory=list)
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
    link_error: bool = False  # the trial ended because the link to the controller failed (BodyError)

    @property
    def collisions(self) -> int:
        return len(self.collision_points)

    @property
    def path_length(self) -> float:
        return metrics.path_length(self.path) if len(self.path) > 1 else 0.0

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


def _out_of_frames(record: TrialRecord, sensed: Capture, spec: TrialSpec) -> None:
    """The last frame went by: "end_within" still scores the final position (V11); else a timeout."""
    distance = math.hypot(sensed.x - spec.goal[0], sensed.y - spec.goal[1])
    if spec.success_rule == "end_within" and distance <= spec.success_radius:
        record.outcome, record.reason = "success", f"final position {distance:.2f} m from the goal"
    else:
        record.reason = f"{spec.max_frames} frames without success"


def _stop(record: TrialRecord, sensed: Capture, spec: TrialSpec) -> None:
    """The controller said stop (metrics.py "stop_within"): success within the radius, else a failure."""
    distance = math.hypot(sensed.x - spec.goal[0], sensed.y - spec.goal[1])
    if distance <= spec.success_radius:
        record.outcome, record.reason = "success", f"stop {distance:.2f} m from the goal"
    else:
        record.outcome, record.reason = "aborted", f"stopped {distance:.2f} m from the goal"


def run_trial(link: Link, body: Body, spec: TrialSpec, first_seq: int = 0,
              should_stop: Callable[[], bool] | None = None, clock: Clock = Clock()) -> TrialRecord:
    """Run one trial and tell the controller its end; returns the record (never raises BodyError:
    a controller that fails mid-trial makes the trial `aborted` with the reason).

    `should_stop()`, when given, is asked after each command, before the body acts on it (lockstep
    only): True ends the trial there, `aborted` with the reason "stopped by the caller" (a
    research probe that has seen what it came for)."""
    record = TrialRecord(spec)
    started = time.monotonic()
    link.reset_commands(first_seq)
    link.control(TrialStart(episode_id=spec.episode_id, trial=spec.trial))
    body.reset(*spec.start)
    sensed = body.sense()
    record.stamps.append(time.monotonic())
    record.path.append((sensed.x, sensed.y))
    record.headings.append(sensed.heading)
    try:
        if spec.timing == "lockstep":
            _lockstep(link, body, spec, record, sensed, first_seq, should_stop)
        else:
            if should_stop is not None:
                raise ValueError("should_stop: lockstep trials only")
            _realtime(link, body, spec, record, sensed, first_seq, clock)
    except BodyError as exc:
        record.outcome, record.reason, record.link_error = "aborted", str(exc), True
        body.step(None)  # the robot stops
    record.wall_s = time.monotonic() - started
    record.next_seq = first_seq + record.frames + 1
    if link.controller.present:
        ack = link.control(
            TrialEnd(
                episode_id=spec.episode_id, trial=spec.trial, outcome=record.outcome,  # type: ignore[arg-type]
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


def _after_step(body: Body, record: TrialRecord, command: Command | None) -> Capture:
    body.step(command)
    sensed = body.sense()
    record.frames += 1
    record.stamps.append(time.monotonic())
    record.path.append((sensed.x, sensed.y))
    record.headings.append(sensed.heading)
    if sensed.collision.hit:
        record.collision_points.append((sensed.x, sensed.y))
    return sensed


def _lockstep(link: Link, body: Body, spec: TrialSpec, record: TrialRecord, sensed: Capture, seq: int,
              should_stop: Callable[[], bool] | None) -> None:
    rule = end_rule(spec)
    applied = -1
    dt = 1.0 / spec.rate_hz
    for n in range(spec.max_frames):
        if rule.ends_at(sensed):
            record.outcome, record.reason = "success", "centre within the success radius"
            return
        frame = frame_of(seq + n, n * dt, applied, sensed)
        command = link.exchange(frame)
        record.commands.append((command.seq, command.action or "", command.linear, command.angular))
        if rule.ends_on(command):
            _stop(record, sensed, spec)
            return
        if should_stop is not None and should_stop():
            record.outcome, record.reason = "aborted", "stopped by the caller"
            return
        sensed = _after_step(body, record, command)
        applied = seq + n
    if rule.ends_at(sensed):
        record.outcome, record.reason = "success", "centre within the success radius"
    else:
        _out_of_frames(record, sensed, spec)


def _realtime(link: Link, body: Body, spec: TrialSpec, record: TrialRecord, sensed: Capture, seq: int,
              clock: Clock) -> None:
    rule = end_rule(spec)
    state = [sensed]  # what the body senses now: the frame the gate publishes next

    def drive(command: Command | None) -> None:
        if command is not None and (not record.commands or record.commands[-1][0] != command.seq):
            record.commands.append((command.seq, command.action or "", command.linear, command.angular))
        if command is not None and rule.ends_on(command):
            _stop(record, state[0], spec)
        else:
            state[0] = _after_step(body, record, command)

    result = run_gated(link, lambda: state[0], drive, spec.max_frames, rule=rule, first_seq=seq, clock=clock,
                       settings=GateSettings(rate_hz=spec.rate_hz, deadman_s=spec.deadman_s,
                                             apply_phase=spec.apply_phase))
    record.deadman_stops, record.deadman_at = result.deadman_stops, result.deadman_at
    record.stale_commands, record.late_ticks = result.stale_commands, result.late_ticks
    record.tick_jitter_ms = result.tick_lateness_ms
    if result.ended_by == "controller_vanished":
        raise BodyError(f"robot {link.settings.robot}: the controller vanished at frame {seq + result.frames - 1};"
                        " robot stopped")
    if result.ended_by == "within":
        record.outcome, record.reason = "success", "centre within the success radius"
    elif result.ended_by == "max_frames":
        _out_of_frames(record, state[0], spec)
