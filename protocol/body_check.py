"""Protocol conformance checker: joins as the controller side and checks a live body (the
simulator host or a robot's adapter) against `docs/protocol.md`, reporting every failure.

    python -m protocol.body_check --robot-id robot0 [--listen EP | --connect EP] [--seconds 10]
                                   [--check-deadman] [--json report.json]

It is what a robot talks to in place of the controller: it declares `<ns>/alive/controller`,
answers the body's control calls (`episode_start`, `trial_start`, `trial_end`) as a controller
would, and answers every frame with a command from a simple policy (`--policy goal`: turn to the
episode's goal and drive to it, `stop` within the radius; `--policy constant`: the same command
every frame, e.g. `--linear 0 --angular 0.5` to turn in place). Checks:

- liveliness: the body's token `<ns>/alive/body` is present, and stays so; the body subscribes
  to `<ns>/cmd`;
- control: every request decodes; `trial_start` names the current episode; `trial_end` names the
  running trial and its frame count agrees with the frames seen;
- messages: every frame decodes (types, ranges, image size; `docs/protocol.md` §2–§3) and its
  clock `t` never goes back;
- seq: +1 per frame within a trial (a resend repeats the same bytes), never backwards;
- frame_rate, jitter: frames/s within `--rate-tolerance` of `--rate`, and the p99 of
  |arrival interval − period| within `--max-jitter-ms` (`--rate 0`: not checked, e.g. lockstep);
- applied_seq: never ahead of the frame (`< seq`), never a command that was not sent, never
  backwards, and every frame that arrives `--applied-bound-ms` after command n was sent reports
  `applied_seq ≥ n`;
- deadman (opt-in, it stops the robot): in the last part of the run no command is sent; the
  odometry must show motion before and stop changing within 300 ms + one frame period after.

A body that ends its run inside the window (its token goes after its frames: a robot adapter's
last trial ended) is judged on the time it ran, and the report says "ended after N frames".

The report also says which senses the body declares with `episode_start` (`senses`:
protocol/declared_senses.py; not a check: a body may declare none, and then they are unknown).

Uses only `protocol`, Zenoh and numpy, so a robot integrator runs it with the controller installed.
Exit code 0 when every check passes, 1 otherwise.
"""

from __future__ import annotations

import argparse
import logging
import math
import queue
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

import numpy as np
import zenoh

from protocol.angles import wrap_angle
from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, UsageError, add_debug_option, add_renamed_option, run_main
from protocol.codec import decode, encode
from protocol.declared_senses import DeclaredSenses
from protocol.errors import ProtocolError
from protocol.helpers.measurement import machine_info, percentiles
from protocol.keys import Keys
from protocol.messages import CONTROL_HZ, Ack, Command, Consolidation, EpisodeStart, Frame, TrialEnd, TrialStart
from protocol.motors import DISCRETE_MODE, VELOCITY_MODE, motor_kind
from protocol.transport import PeerPresence, ZenohSettings, declare_alive, open_session

MAX_LISTED = 20  # failures listed per check (all are counted)


@dataclass(frozen=True)
class BodyCheckSettings:
    robot_id: str = "robot0"  # namespace mbcx/<robot_id>
    zenoh: ZenohSettings = field(default_factory=lambda: ZenohSettings(listen=("tcp/127.0.0.1:7447",)))
    seconds: float = 10.0  # [s] measured from the first frame of the first trial
    wait_s: float = 30.0  # [s] for the body's token and its first trial
    rate_hz: float = CONTROL_HZ  # [Hz] expected frame rate; 0: rate and jitter not checked
    rate_tolerance: float = 0.1  # relative deviation allowed from rate_hz
    max_jitter_ms: float = 10.0  # [ms] p99 of |arrival interval - period|
    applied_bound_ms: float = 200.0  # [ms] after command n is sent, frames must report applied_seq >= n
    check_deadman: bool = False
    deadman_window_s: float = 1.5  # [s] at the end of the run without commands
    deadman_bound_ms: float = 300.0  # [ms] plus one frame period: the odometry must be still by then
    still_m: float = 1e-3  # [m] per frame: less than this is "not moving"
    still_rad: float = 2e-3  # [rad] per frame
    policy: Literal["goal", "constant"] = "goal"
    linear: float = 0.3  # constant policy, velocity motor [-1, 1]
    angular: float = 0.0  # constant policy, velocity motor [-1, 1]
    action: str = "forward"  # constant policy, discrete motor

    def __post_init__(self) -> None:
        Keys(self.robot_id)
        if self.seconds <= 0 or self.wait_s <= 0:
            raise ValueError(f"seconds, wait_s: expected > 0, got {self.seconds}, {self.wait_s}")
        if self.rate_hz < 0:
            raise ValueError(f"rate_hz: expected >= 0, got {self.rate_hz}")
        if self.policy not in ("goal", "constant"):
            raise ValueError(f"policy: expected 'goal' or 'constant', got {self.policy!r}")
        if not (-1 <= self.linear <= 1 and -1 <= self.angular <= 1):
            raise ValueError("linear, angular: expected values in [-1, 1]")
        if self.action not in ("forward", "left", "right", "stop"):
            raise ValueError(f"action: expected forward, left, right or stop, got {self.action!r}")
        if self.check_deadman and self.deadman_window_s >= self.seconds:
            raise ValueError(f"deadman_window_s ({self.deadman_window_s}) must be shorter than seconds ({self.seconds})")


@dataclass
class Check:
    name: str
    summary: str = ""
    failures: list[str] = field(default_factory=list)
    failure_count: int = 0
    figures: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.failure_count == 0

    def fail(self, text: str) -> None:
        self.failure_count += 1
        if len(self.failures) < MAX_LISTED:
            self.failures.append(text)

    def as_dict(self) -> dict:
        return {"name": self.name, "ok": self.ok, "summary": self.summary, "failure_count": self.failure_count,
                "failures": self.failures, "figures": self.figures}


@dataclass
class Report:
    robot_id: str
    checks: list[Check]
    machine: dict
    ended_after: int | None = None  # frames, when the body ended its run inside the window
    episodes: int = 0  # episode_start requests answered
    senses: DeclaredSenses | None = None  # what the last episode_start declared; None: nothing

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    def senses_line(self) -> str:
        if not self.episodes:
            return "no episode_start came: nothing declared"
        if self.senses is None:
            return "not declared (episode_start carried no senses: unknown)"
        return self.senses.describe()

    def as_dict(self) -> dict:
        return {"robot_id": self.robot_id, "ok": self.ok, "checks": [c.as_dict() for c in self.checks],
                "ended_after_frames": self.ended_after, "machine": self.machine,
                "senses": None if self.senses is None else self.senses.as_map(), "senses_summary": self.senses_line()}


def format_report(report: Report) -> str:
    lines = [f"protocol conformance of body '{report.robot_id}'"]
    for c in report.checks:
        lines.append(f"{'PASS' if c.ok else 'FAIL'}  {c.name:<12} {c.summary}")
        for text in c.failures:
            lines.append(f"        - {text}")
        if c.failure_count > len(c.failures):
            lines.append(f"        ... and {c.failure_count - len(c.failures)} more")
    lines.append(f"      {'senses':<12} {report.senses_line()}")
    passed = sum(c.ok for c in report.checks)
    ended = f" (the body ended after {report.ended_after} frames)" if report.ended_after is not None else ""
    lines.append(f"{'CONFORMS' if report.ok else 'DOES NOT CONFORM'}{ended}: {passed}/{len(report.checks)} checks passed")
    return "\n".join(lines)


def policy_command(s: BodyCheckSettings, frame: Frame, episode: EpisodeStart) -> Command:
    """The checker's answer to one frame."""
    discrete = motor_kind(episode.motor).mode == DISCRETE_MODE
    if s.policy == "constant":
        if discrete:
            return Command(seq=frame.seq, mode=DISCRETE_MODE, action=s.action)  # type: ignore[arg-type]
        return Command(seq=frame.seq, mode=VELOCITY_MODE, linear=s.linear, angular=s.angular)
    dx, dy = episode.goal[0] - frame.x, episode.goal[1] - frame.y
    err = wrap_angle(math.atan2(dy, dx) - frame.heading)
    within = math.hypot(dx, dy) <= episode.success_radius
    if discrete:
        action = "stop" if within else "forward" if abs(err) < math.radians(10) else "left" if err > 0 else "right"
        return Command(seq=frame.seq, mode=DISCRETE_MODE, action=action)  # type: ignore[arg-type]
    if within:
        return Command(seq=frame.seq, mode=VELOCITY_MODE, action="stop")
    return Command(seq=frame.seq, mode=VELOCITY_MODE, linear=0.5 * max(0.0, math.cos(err)),
                   angular=float(np.clip(2.0 * err / math.pi, -1.0, 1.0)))


class _Trial:
    def __init__(self, episode_id: str, trial: int) -> None:
        self.episode_id, self.trial = episode_id, trial
        self.last: Frame | None = None
        self.last_payload = b""
        self.frames = 0  # distinct frames seen
        self.sent: list[tuple[float, int]] = []  # (monotonic send time, seq) in order
        self.sent_seqs: set[int] = set()
        self.bound_index = 0  # sent[:bound_index] are older than the applied bound at the last frame
        self.due: tuple[float, int] = (0.0, -1)  # (send time, seq) of the highest command in sent[:bound_index]
        self.last_applied = -1
        self.poses: list[tuple[float, float, float, float]] = []  # (arrival, x, y, heading)


class ConformanceChecker:
    """`ConformanceChecker(settings).run()` -> Report. Blocks for about `seconds` (+ waiting)."""

    def __init__(self, settings: BodyCheckSettings, log: logging.Logger | None = None) -> None:
        self.s = settings
        self.keys = Keys(settings.robot_id)
        self.log = log or logging.getLogger("conformance")
        self._events: queue.SimpleQueue = queue.SimpleQueue()
        self.c_live, self.c_control = Check("liveliness"), Check("control")
        self.c_messages, self.c_seq = Check("messages"), Check("seq")
        self.c_rate, self.c_jitter = Check("frame_rate"), Check("jitter")
        self.c_applied, self.c_deadman = Check("applied_seq"), Check("deadman")
        self.episode: EpisodeStart | None = None
        self.trial: _Trial | None = None
        self.trials_seen = 0
        self.arrivals: list[float] = []  # in-trial distinct frames, for rate and jitter
        self.body_t: list[float] = []
        self.frames_total = self.frames_invalid = self.frames_outside = self.resends = 0
        self.commands_sent = 0
        self.control_counts = {"episode_start": 0, "trial_start": 0, "trial_end": 0}
        self.window_start: float | None = None
        self.stop_at: float | None = None  # commands stopped here (deadman phase)
        self.deadman_trial: _Trial | None = None
        # The body may end its run inside the window (a robot adapter's last trial): it is judged
        # on the time it ran, not failed for leaving. `ended_at`: when its token went after frames.
        self.ended_at: float | None = None
        self.cmd_matched = False  # a subscriber of <ns>/cmd was seen while the body ran

    # --- Zenoh callbacks: enqueue only ---------------------------------------------------------

    def _on_frame(self, sample: zenoh.Sample) -> None:
        self._events.put(("frame", sample.payload.to_bytes(), time.monotonic()))

    def _on_query(self, query: zenoh.Query) -> None:
        self._events.put(("query", query, time.monotonic()))

    # --- run -----------------------------------------------------------------------------------

    def run(self) -> Report:
        s = self.s
        with open_session(s.zenoh) as session:
            self._cmd_pub = session.declare_publisher(self.keys.cmd, congestion_control=zenoh.CongestionControl.DROP,
                                                      express=True)
            frames = session.declare_subscriber(self.keys.frame, self._on_frame)
            queryable = session.declare_queryable(self.keys.control, self._on_query)
            token = declare_alive(session, self.keys.alive_controller)
            body = PeerPresence(self.keys.alive_body).attach(session)
            try:
                self._loop(body)
            finally:
                matching = self.cmd_matched or self._cmd_pub.matching_status.matching
                present, appeared, vanished = body.snapshot()
                body.close()
                token.undeclare()
                queryable.undeclare()
                frames.undeclare()
        self._judge_liveliness(present, appeared, vanished, matching)
        return self._report()

    def _loop(self, body: PeerPresence) -> None:
        s = self.s
        give_up = time.monotonic() + s.wait_s
        if not body.wait(True, timeout=s.wait_s):
            self.c_live.fail(f"no body token on {self.keys.alive_body} within {s.wait_s:.0f} s")
            return
        self._body_seen_at = time.monotonic()
        while True:
            now = time.monotonic()
            if self.window_start is None and now > give_up:
                self.c_control.fail(f"no trial started (no trial_start followed by frames) within {s.wait_s:.0f} s")
                return
            if self.window_start is not None:
                if now >= self.window_start + s.seconds:
                    return
                if not body.present and self.arrivals:  # the body ended its run: judge what it ran
                    self.ended_at = now
                    return
                if s.check_deadman and self.stop_at is None and now >= self.window_start + s.seconds - s.deadman_window_s:
                    self.stop_at, self.deadman_trial = now, self.trial
            try:
                kind, payload, arrived = self._events.get(timeout=0.01)
            except queue.Empty:
                continue
            if kind == "query":
                self._answer(payload)
            else:
                self._frame(payload, arrived)

    # --- control -------------------------------------------------------------------------------

    def _answer(self, query: zenoh.Query) -> None:
        with query:
            raw = query.payload.to_bytes() if query.payload is not None else b""
            try:
                request = decode(raw, (EpisodeStart, TrialStart, TrialEnd))
            except ProtocolError as exc:
                self.c_control.fail(f"invalid control request: {exc}")
                query.reply_err(f"protocol error: {exc}".encode())
                return
            query.reply(self.keys.control, encode(self._control(request)))

    def _control(self, request: EpisodeStart | TrialStart | TrialEnd) -> Ack:
        if isinstance(request, EpisodeStart):
            self.control_counts["episode_start"] += 1
            self.episode, self.trial = request, None
            return Ack(request="episode_start", ok=True, episode_id=request.episode_id)
        name = "trial_start" if isinstance(request, TrialStart) else "trial_end"
        self.control_counts[name] += 1
        if self.episode is None or request.episode_id != self.episode.episode_id:
            current = self.episode.episode_id if self.episode else "none"
            self.c_control.fail(f"{name} for episode {request.episode_id!r}, but the current episode is {current!r}")
            return Ack(request=name, ok=False, episode_id=request.episode_id, trial=request.trial,
                       error=f"episode_id: no episode {request.episode_id!r} here (current: {current})")
        if isinstance(request, TrialStart):
            self.trial = _Trial(request.episode_id, request.trial)
            self.trials_seen += 1
            return Ack(request=name, ok=True, episode_id=request.episode_id, trial=request.trial)
        trial = self.trial
        if trial is None or trial.trial != request.trial:
            running = trial.trial if trial else "none"
            self.c_control.fail(f"trial_end for trial {request.trial}, but the running trial is {running}")
            return Ack(request=name, ok=False, episode_id=request.episode_id, trial=request.trial,
                       error=f"trial: trial {request.trial} is not running (current: {running})")
        if abs(request.frames - trial.frames) > 2:
            self.c_control.fail(f"trial_end of trial {request.trial} says {request.frames} frames;"
                                f" {trial.frames} distinct frames arrived")
        self.trial = None
        return Ack(request=name, ok=True, episode_id=request.episode_id, trial=request.trial,
                   consolidation=Consolidation(consolidated=False, ltm_changed=False, learning_finished=False,
                                               views_learned_left=0, views_learned_right=0, memory_checksum=""))

    # --- frames --------------------------------------------------------------------------------

    def _frame(self, payload: bytes, arrived: float) -> None:
        self.frames_total += 1
        try:
            frame = decode(payload, Frame)
        except ProtocolError as exc:
            self.frames_invalid += 1
            self.c_messages.fail(f"frame #{self.frames_total} invalid: {exc}")
            return
        trial = self.trial
        if trial is None or self.episode is None:
            self.frames_outside += 1
            return
        if self.window_start is None:
            self.window_start = arrived
        last = trial.last
        if last is not None:
            if frame.seq == last.seq:
                if payload != trial.last_payload:
                    self.c_seq.fail(f"trial {trial.trial}: seq {frame.seq} repeated with different content")
                else:
                    self.resends += 1
                return
            if frame.seq < last.seq:
                self.c_seq.fail(f"trial {trial.trial}: seq went back from {last.seq} to {frame.seq}")
            elif frame.seq > last.seq + 1:
                self.c_seq.fail(f"trial {trial.trial}: seq jumped from {last.seq} to {frame.seq}"
                                f" ({frame.seq - last.seq - 1} missing)")
            if frame.t < last.t:
                self.c_messages.fail(f"trial {trial.trial}: t went back from {last.t:.6f} to {frame.t:.6f} s"
                                     f" at seq {frame.seq}")
        trial.last, trial.last_payload = frame, payload
        trial.frames += 1
        if not self.cmd_matched:
            self.cmd_matched = self._cmd_pub.matching_status.matching
        self.arrivals.append(arrived)
        self.body_t.append(frame.t)
        trial.poses.append((arrived, frame.x, frame.y, frame.heading))
        self._check_applied(trial, frame, arrived)
        if self.stop_at is None:
            command = policy_command(self.s, frame, self.episode)
            self._cmd_pub.put(encode(replace(command, compute_us=int((time.monotonic() - arrived) * 1e6))))
            trial.sent.append((time.monotonic(), frame.seq))
            trial.sent_seqs.add(frame.seq)
            self.commands_sent += 1

    def _check_applied(self, trial: _Trial, frame: Frame, arrived: float) -> None:
        a, tag = frame.applied_seq, f"trial {trial.trial} seq {frame.seq}"
        if a >= frame.seq:
            self.c_applied.fail(f"{tag}: applied_seq {a} is not older than the frame itself")
        if a != -1 and a not in trial.sent_seqs:
            self.c_applied.fail(f"{tag}: applied_seq {a} names a command that was never sent in this trial")
        if a < trial.last_applied:
            self.c_applied.fail(f"{tag}: applied_seq went back from {trial.last_applied} to {a}")
        trial.last_applied = max(trial.last_applied, a)
        bound = self.s.applied_bound_ms / 1e3
        while trial.bound_index < len(trial.sent) and trial.sent[trial.bound_index][0] <= arrived - bound:
            sent_at, seq = trial.sent[trial.bound_index]
            if seq > trial.due[1]:
                trial.due = (sent_at, seq)
            trial.bound_index += 1
        if trial.bound_index:
            sent_at, due = trial.due
            if a < due:
                self.c_applied.fail(f"{tag}: arrived {1e3 * (arrived - sent_at):.0f} ms after command {due} was sent,"
                                    f" still reports applied_seq {a}")

    # --- verdicts ------------------------------------------------------------------------------

    def _judge_liveliness(self, present: bool, appeared: int, vanished: int, matching: bool) -> None:
        c = self.c_live
        c.figures = {"appeared": appeared, "vanished": vanished, "subscribes_cmd": matching,
                     "ended_after_frames": len(self.arrivals) if self.ended_at is not None else None}
        if self.ended_at is not None:  # one vanishing, after its frames: the body's run ended
            vanished -= 1
        if appeared and vanished:
            c.fail(f"the body's token vanished {vanished} time(s) during the check")
        if appeared and not matching:
            c.fail(f"no subscriber of {self.keys.cmd} matched the checker's command publisher")
        c.summary = (f"token {self.keys.alive_body} present, cmd subscribed" if c.ok and appeared
                     else c.summary or "see failures")
        if self.ended_at is not None and self.window_start is not None:
            c.summary += (f"; the body ended after {len(self.arrivals)} frames"
                          f" ({self.ended_at - self.window_start:.1f} s of the {self.s.seconds:g} s window),"
                          " judged on those")

    def _report(self) -> Report:
        s = self.s
        n = len(self.arrivals)
        self.c_control.figures = dict(self.control_counts)
        if self.window_start is not None and not self.control_counts["episode_start"]:
            self.c_control.fail("frames were answered without an episode_start")
        self.c_control.summary = (f"{self.control_counts['episode_start']} episode_start,"
                                  f" {self.control_counts['trial_start']} trial_start,"
                                  f" {self.control_counts['trial_end']} trial_end answered")
        self.c_messages.figures = {"frames": self.frames_total, "invalid": self.frames_invalid,
                                   "outside_trial": self.frames_outside}
        self.c_messages.summary = (f"{self.frames_total} frames, {self.frames_invalid} invalid"
                                   + (f", {self.frames_outside} outside a trial (ignored)" if self.frames_outside else ""))
        if self.window_start is not None and n == 0:
            self.c_messages.fail("no valid frame arrived during a trial")
        self.c_seq.figures = {"frames": n, "resends": self.resends}
        self.c_seq.summary = f"{n} distinct frames in {self.trials_seen} trial(s), {self.resends} resends"
        self._judge_rate()
        self.c_applied.figures = {"commands_sent": self.commands_sent, "bound_ms": s.applied_bound_ms}
        self.c_applied.summary = (f"{self.commands_sent} commands sent; applied within {s.applied_bound_ms:.0f} ms"
                                  if self.c_applied.ok else f"{self.c_applied.failure_count} frame(s) out of rule")
        checks = [self.c_live, self.c_control, self.c_messages, self.c_seq, self.c_rate, self.c_jitter, self.c_applied]
        if s.check_deadman:
            self._judge_deadman()
            checks.append(self.c_deadman)
        return Report(robot_id=s.robot_id, checks=checks, machine=machine_info(),
                      ended_after=len(self.arrivals) if self.ended_at is not None else None,
                      episodes=self.control_counts["episode_start"],
                      senses=self.episode.senses if self.episode is not None else None)

    def _judge_rate(self) -> None:
        s = self.s
        arrivals = np.asarray(self.arrivals)
        if s.rate_hz == 0:
            self.c_rate.summary = self.c_jitter.summary = "not checked (--rate 0)"
            return
        if arrivals.size < 3:
            self.c_rate.fail(f"only {arrivals.size} frames: rate not measurable")
            self.c_jitter.summary = "not measurable"
            return
        fps = (arrivals.size - 1) / (arrivals[-1] - arrivals[0])
        intervals = np.diff(arrivals)
        jitter = np.abs(intervals - 1.0 / s.rate_hz) * 1e3
        t_intervals = np.diff(np.asarray(self.body_t))
        t_intervals = t_intervals[t_intervals > 0]
        body_fps = float(1.0 / np.median(t_intervals)) if t_intervals.size else None
        self.c_rate.figures = {"fps": round(float(fps), 2), "expected": s.rate_hz, "body_clock_fps":
                               None if body_fps is None else round(body_fps, 2)}
        self.c_rate.summary = f"{fps:.1f} frames/s arriving (expected {s.rate_hz:g} ± {100 * s.rate_tolerance:.0f} %)"
        if abs(fps - s.rate_hz) > s.rate_tolerance * s.rate_hz:
            self.c_rate.fail(f"{fps:.2f} frames/s, expected {s.rate_hz:g} ± {100 * s.rate_tolerance:.0f} %")
        spread = percentiles(jitter, digits=None)
        p50, p99, worst = spread["p50"], spread["p99"], spread["max"]
        self.c_jitter.figures = {"p50_ms": round(p50, 3), "p99_ms": round(p99, 3), "max_ms": round(worst, 3)}
        self.c_jitter.summary = f"|interval - period| p50 {p50:.2f} ms, p99 {p99:.2f} ms, max {worst:.1f} ms"
        if p99 > s.max_jitter_ms:
            self.c_jitter.fail(f"p99 {p99:.2f} ms > {s.max_jitter_ms:g} ms")

    def _judge_deadman(self) -> None:
        s, c = self.s, self.c_deadman
        trial, stop = self.deadman_trial, self.stop_at
        if trial is None or stop is None:
            c.fail("no trial was running when commands stopped: deadman not checked")
            return
        poses = np.asarray(trial.poses)
        if poses.size == 0:
            c.fail("no frames in the trial")
            return
        t, xy, heading = poses[:, 0], poses[:, 1:3], poses[:, 3]
        step = np.hypot(*np.diff(xy, axis=0).T)
        turn = np.abs([wrap_angle(a) for a in np.diff(heading)])
        moving = (step > s.still_m) | (turn > s.still_rad)
        arrived = t[1:]
        period = 1.0 / s.rate_hz if s.rate_hz else 0.0
        bound = s.deadman_bound_ms / 1e3 + period
        before = moving[(arrived > stop - 0.5) & (arrived <= stop)]
        after_mask = arrived > stop
        c.figures = {"bound_ms": round(bound * 1e3, 1)}
        if not before.any():
            c.fail("the robot did not move in the 0.5 s before commands stopped: cannot judge the deadman"
                   " (use a policy that moves it, e.g. --policy constant --linear 0 --angular 0.5)")
            return
        if not (arrived > stop + bound + 2 * max(period, 0.02)).any():
            c.fail("the trial ended (or frames stopped) too soon after commands stopped to judge the deadman")
            return
        moved_after = arrived[after_mask & moving]
        latency = float(moved_after.max() - stop) if moved_after.size else 0.0
        c.figures["still_after_ms"] = round(latency * 1e3, 1)
        c.summary = f"odometry still {latency * 1e3:.0f} ms after the last command (bound {bound * 1e3:.0f} ms)"
        if latency > bound:
            c.fail(f"the odometry still changed {latency * 1e3:.0f} ms after the last command"
                   f" (bound {s.deadman_bound_ms:.0f} ms + one frame = {bound * 1e3:.0f} ms)")


def check_body(settings: BodyCheckSettings) -> Report:
    return ConformanceChecker(settings).run()


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m protocol.body_check", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    d = BodyCheckSettings()
    add_renamed_option(p, "--robot-id", "--robot", default=d.robot_id, help="robot id: keys under mbcx/<robot_id>/")
    p.add_argument("--listen", action="append", default=None,
                   help="endpoint to listen on (repeatable; default tcp/127.0.0.1:7447 when --connect is not given)")
    p.add_argument("--connect", action="append", default=[], help="endpoint to connect to (repeatable)")
    p.add_argument("--zenoh-config", default=None, help="a json5 Zenoh config (deployments; see deploy/)")
    p.add_argument("--allow-remote", action="store_true", help="accept non-loopback endpoints")
    p.add_argument("--seconds", type=float, default=d.seconds, help="[s] measured from the first trial frame")
    p.add_argument("--wait", type=float, default=d.wait_s, help="[s] for the body and its first trial")
    p.add_argument("--rate", type=float, default=d.rate_hz, help="[Hz] expected frame rate; 0: not checked")
    p.add_argument("--rate-tolerance", type=float, default=d.rate_tolerance)
    p.add_argument("--max-jitter-ms", type=float, default=d.max_jitter_ms)
    p.add_argument("--applied-bound-ms", type=float, default=d.applied_bound_ms)
    p.add_argument("--check-deadman", action="store_true", help="stop commanding at the end and check the robot stops")
    p.add_argument("--deadman-window", type=float, default=d.deadman_window_s, help="[s] without commands at the end")
    p.add_argument("--deadman-bound-ms", type=float, default=d.deadman_bound_ms)
    p.add_argument("--policy", choices=("goal", "constant"), default=d.policy)
    p.add_argument("--linear", type=float, default=d.linear)
    p.add_argument("--angular", type=float, default=d.angular)
    p.add_argument("--action", default=d.action)
    p.add_argument("--json", type=Path, default=None, help="write the report as JSON here")
    p.add_argument("--log-level", default="WARNING")
    add_debug_option(p)
    args = p.parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), stream=sys.stderr)
    try:
        listen = tuple(args.listen) if args.listen is not None else (() if args.connect else ("tcp/127.0.0.1:7447",))
        settings = BodyCheckSettings(
            robot_id=args.robot_id, zenoh=ZenohSettings(listen=listen, connect=tuple(args.connect),
                                                  config_file=args.zenoh_config, allow_remote=args.allow_remote),
            seconds=args.seconds, wait_s=args.wait, rate_hz=args.rate, rate_tolerance=args.rate_tolerance,
            max_jitter_ms=args.max_jitter_ms, applied_bound_ms=args.applied_bound_ms,
            check_deadman=args.check_deadman, deadman_window_s=args.deadman_window,
            deadman_bound_ms=args.deadman_bound_ms, policy=args.policy, linear=args.linear,
            angular=args.angular, action=args.action,
        )
    except ValueError as exc:
        raise UsageError(f"bad setting: {exc}") from None
    report = check_body(settings)
    print(format_report(report))
    if args.json:
        write_json(args.json, report.as_dict())
    return 0 if report.ok else 1


if __name__ == "__main__":
    sys.exit(run_main("protocol.body_check", main))
