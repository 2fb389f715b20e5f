"""One trial over the protocol, for any body that can sense and step (pybullet or kinematic), over
any link to a controller: `simhost.transport.body_link` (Zenoh, another process) or
`simhost.transport.inproc` (this process). This is the one trial loop: `simhost run`, the
benchmark, the sweep, the profiler and the investigation scripts all run their trials here.

Lockstep: frame n is published, the world steps only after command n (docs/protocol.md §4 "Timing").
Real time: the world steps at `rate_hz` of wall-clock time; the newest command with a newer seq
wins. A command drives the robot only while fresh: until the period it drives would end more
than `deadman_s` after the frame it answers was captured; with no fresh command the robot is
stopped (deadman). So the robot never moves on a view older than `deadman_s`, and a command
that arrives later than that (held up by the network, e.g. across a partition) is stale: counted,
never applied.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Literal, Protocol

import numpy as np

from protocol.messages import Ack, Collision, Command, EpisodeStart, Frame, TrialEnd, TrialStart
from protocol.robot_link import LinkError as BodyError
from simhost.task.metrics import SuccessRule
from simhost.task import metrics


@dataclass(frozen=True)
class Sensed:
    """What a body measures after a step (or at reset)."""

    image: np.ndarray  # uint8 (h, w, 3) RGB, or (h, w) mono
    x: float  # [m] world
    y: float  # [m] world
    heading: float  # [rad] world, [-π, π]
    collision: Collision


class Body(Protocol):
    """What `run_trial` needs of a robot in a world."""

    motor: str  # "discrete" | "velocity"

    def reset(self, x: float, y: float, yaw: float) -> None: ...

    def step(self, command: Command | None) -> None:
        """Advance one control period under `command` (None: stop, deadman)."""

    def sense(self) -> Sensed: ...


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


def _frame(seq: int, t: float, applied: int, sensed: Sensed) -> Frame:
    image = np.ascontiguousarray(sensed.image, dtype=np.uint8)
    return Frame(
        seq=seq, t=t, applied_seq=applied, image=image.tobytes(), w=image.shape[1], h=image.shape[0],
        encoding="rgb8" if image.ndim == 3 else "mono8", x=float(sensed.x), y=float(sensed.y),
        heading=float(math.remainder(sensed.heading, math.tau)), collision=sensed.collision,
    )


def _within(sensed: Sensed, spec: TrialSpec) -> bool:
    """The trial ends here (metrics.py "centre_within", "end_within")."""
    radius = spec.stop_radius if spec.success_rule == "end_within" and spec.stop_radius else spec.success_radius
    return spec.success_rule != "stop_within" and \
        math.hypot(sensed.x - spec.goal[0], sensed.y - spec.goal[1]) <= radius


def _out_of_frames(record: TrialRecord, sensed: Sensed, spec: TrialSpec) -> None:
    """The last frame went by: "end_within" still scores the final position (V11); else a timeout."""
    distance = math.hypot(sensed.x - spec.goal[0], sensed.y - spec.goal[1])
    if spec.success_rule == "end_within" and distance <= spec.success_radius:
        record.outcome, record.reason = "success", f"final position {distance:.2f} m from the goal"
    else:
        record.reason = f"{spec.max_frames} frames without success"


def _stop(record: TrialRecord, sensed: Sensed, spec: TrialSpec) -> None:
    """The controller said stop (metrics.py "stop_within"): success within the radius, else a failure."""
    distance = math.hypot(sensed.x - spec.goal[0], sensed.y - spec.goal[1])
    if distance <= spec.success_radius:
        record.outcome, record.reason = "success", f"stop {distance:.2f} m from the goal"
    else:
        record.outcome, record.reason = "aborted", f"stopped {distance:.2f} m from the goal"


def run_trial(link: Link, body: Body, spec: TrialSpec, first_seq: int = 0,
              should_stop: Callable[[], bool] | None = None) -> TrialRecord:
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
            _realtime(link, body, spec, record, sensed, first_seq)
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


def _after_step(body: Body, record: TrialRecord, command: Command | None) -> Sensed:
    body.step(command)
    sensed = body.sense()
    record.frames += 1
    record.stamps.append(time.monotonic())
    record.path.append((sensed.x, sensed.y))
    record.headings.append(sensed.heading)
    if sensed.collision.hit:
        record.collision_points.append((sensed.x, sensed.y))
    return sensed


def _lockstep(link: Link, body: Body, spec: TrialSpec, record: TrialRecord, sensed: Sensed, seq: int,
              should_stop: Callable[[], bool] | None) -> None:
    applied = -1
    dt = 1.0 / spec.rate_hz
    for n in range(spec.max_frames):
        if _within(sensed, spec):
            record.outcome, record.reason = "success", "centre within the success radius"
            return
        frame = _frame(seq + n, n * dt, applied, sensed)
        command = link.exchange(frame)
        record.commands.append((command.seq, command.action or "", command.linear, command.angular))
        if command.action == "stop" and spec.success_rule == "stop_within":
            _stop(record, sensed, spec)
            return
        if should_stop is not None and should_stop():
            record.outcome, record.reason = "aborted", "stopped by the caller"
            return
        sensed = _after_step(body, record, command)
        applied = seq + n
    if _within(sensed, spec):
        record.outcome, record.reason = "success", "centre within the success radius"
    else:
        _out_of_frames(record, sensed, spec)


def _realtime(link: Link, body: Body, spec: TrialSpec, record: TrialRecord, sensed: Sensed, seq: int) -> None:
    period = 1.0 / spec.rate_hz
    t0 = time.monotonic()
    applied = -1  # seq of the command applied last
    seen = -1  # seq of the newest command looked at (applied, or stale)
    current: Command | None = None
    current_at = -math.inf  # [s] when the frame `current` answers was captured (its tick, monotonic)
    for n in range(spec.max_frames):
        tick = t0 + n * period
        now = time.monotonic()
        if now < tick:
            time.sleep(tick - now)
        now = time.monotonic()
        record.tick_jitter_ms.append((now - tick) * 1000.0)
        if now - tick > period:
            record.late_ticks += 1
        if _within(sensed, spec):
            record.outcome, record.reason = "success", "centre within the success radius"
            return
        link.publish(_frame(seq + n, now - t0, applied, sensed))
        # The motors take the newest command at mid-period, as a motor driver applies a command
        # when it arrives: an answer to this frame that comes within half a period acts at once.
        apply_at = tick + spec.apply_phase * period
        if time.monotonic() < apply_at:
            time.sleep(apply_at - time.monotonic())
        now = time.monotonic()
        fresh, _ = link.latest_command(newer_than=seen)  # the link drops the last trial's
        if fresh is not None:
            seen, captured = fresh.seq, min(now, t0 + (fresh.seq - seq) * period)  # never in the future
            if now + period - captured > spec.deadman_s:
                record.stale_commands += 1  # answers a view too old to act on
            else:
                current, current_at, applied = fresh, captured, fresh.seq
                record.commands.append((fresh.seq, fresh.action or "", fresh.linear, fresh.angular))
                if fresh.action == "stop" and spec.success_rule == "stop_within":
                    _stop(record, sensed, spec)
                    return
        if now + period - current_at > spec.deadman_s:
            if current is not None:
                record.deadman_stops += 1
                record.deadman_at = now
            current = None
            if not link.controller.present:
                body.step(None)
                raise BodyError(f"robot {link.settings.robot}: the controller vanished at frame {seq + n}; robot stopped")
        sensed = _after_step(body, record, current)
        if current is not None and current.mode == "discrete":
            current = None  # a discrete action is applied once
    _out_of_frames(record, sensed, spec)
