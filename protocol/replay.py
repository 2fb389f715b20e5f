"""The replay body: feeds a recording's frames to a controller, open loop, and compares the
controller's commands with the recorded ones. Written against `protocol` only (plus `mcap`), it is
a second, independent body implementation, and the way to debug a robot's run at a desk:

    python -m protocol.replay run.mcap --connect tcp/127.0.0.1:7447 [--json report.json]

Lockstep: each recorded frame is sent as its recorded bytes, and the next one only after the
command answering it. The control calls are the recorded ones (`episode_start` with its agent
settings, `trial_start`, `trial_end`), so the controller starts from the same state. With
`--frames answered` (the default) only the frames that the recorded controller answered are fed
(all of them in a lockstep recording; in a real-time one the controller skipped frames that were
replaced while it was busy, and feeding the same frames reproduces its state). With the same
controller settings, a lockstep replay matches exactly: same commands, same memory checksums.

Exit code 0 when every compared command (and consolidation) matches, 1 otherwise.
"""

from __future__ import annotations

import argparse
import logging
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal

from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, add_debug_option, add_renamed_option, run_main
from protocol.codec import decode
from protocol.errors import ProtocolError
from protocol.keys import Keys
from protocol.messages import Ack, Command, EpisodeStart, Frame, TrialEnd, TrialStart
from protocol.recording import Recording, read_recording
from protocol.robot_link import RobotLink, RobotLinkSettings
from protocol.transport import ZenohSettings

FrameChoice = Literal["answered", "all"]


@dataclass
class _Segment:
    """One recorded trial: from its trial_start to the next trial_start or episode_start."""

    start: TrialStart
    start_payload: bytes
    frames: list[tuple[int, bytes]] = field(default_factory=list)  # (seq, payload), first of each seq
    commands: dict[int, Command] = field(default_factory=dict)  # recorded, by seq
    end_payload: bytes | None = None
    end_ack: Ack | None = None
    _ended: bool = False


@dataclass
class TrialReplay:
    episode_id: str
    trial: int
    frames_recorded: int
    frames_fed: int
    compared: int = 0
    matched: int = 0
    unrecorded: int = 0  # frames fed with no recorded command (--frames all)
    consolidation_match: bool | None = None  # None: no trial_end recorded
    mismatches: list[dict] = field(default_factory=list)  # first few


@dataclass
class ReplayReport:
    recording: str
    robot_id: str
    frames: FrameChoice
    trials: list[TrialReplay] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    @property
    def compared(self) -> int:
        return sum(t.compared for t in self.trials)

    @property
    def matched(self) -> int:
        return sum(t.matched for t in self.trials)

    @property
    def ok(self) -> bool:
        return (not self.errors and self.compared > 0 and self.matched == self.compared
                and all(t.consolidation_match is not False for t in self.trials))

    def as_dict(self) -> dict:
        return {"recording": self.recording, "robot_id": self.robot_id, "frames": self.frames, "ok": self.ok,
                "compared": self.compared, "matched": self.matched, "mismatched": self.compared - self.matched,
                "errors": self.errors, "trials": [asdict(t) for t in self.trials]}


def plan(recording: Recording) -> list[tuple[bytes, EpisodeStart] | _Segment]:
    """The recording as a sequence of episode starts and trial segments."""
    keys = Keys(recording.robot_id)
    steps: list[tuple[bytes, EpisodeStart] | _Segment] = []
    segment: _Segment | None = None
    last_request: object | None = None
    for entry in recording.entries:
        if entry.topic == keys.control:
            try:
                message = decode(entry.payload, (EpisodeStart, TrialStart, TrialEnd, Ack))
            except ProtocolError:
                continue
            if isinstance(message, EpisodeStart):
                segment = None
                steps.append((entry.payload, message))
            elif isinstance(message, TrialStart):
                segment = _Segment(message, entry.payload)
                steps.append(segment)
            elif isinstance(message, TrialEnd) and segment is not None:
                segment.end_payload, segment._ended = entry.payload, True
            elif isinstance(message, Ack) and isinstance(last_request, TrialEnd) and segment is not None:
                segment.end_ack = message
            if not isinstance(message, Ack):
                last_request = message
        elif entry.topic == keys.frame and segment is not None and not segment._ended:
            try:
                frame = decode(entry.payload, Frame)
            except ProtocolError:
                continue  # the controller dropped it too
            if not segment.frames or frame.seq > segment.frames[-1][0]:
                segment.frames.append((frame.seq, entry.payload))
        elif entry.topic == keys.cmd and segment is not None:
            try:
                command = decode(entry.payload, Command)
            except ProtocolError:
                continue
            segment.commands.setdefault(command.seq, command)
    return steps


def _same(a: Command, b: Command) -> bool:
    return (a.seq, a.mode, a.linear, a.angular, a.action) == (b.seq, b.mode, b.linear, b.angular, b.action)


def _brief(c: Command) -> dict:
    return {"mode": c.mode, "linear": c.linear, "angular": c.angular, "action": c.action}


def replay(recording: Recording, link: RobotLink, frames: FrameChoice = "answered", source: str = "",
           log: logging.Logger | None = None) -> ReplayReport:
    """Feed `recording` to the controller behind `link` (opened, controller present) in lockstep."""
    log = log or logging.getLogger("replay")
    report = ReplayReport(recording=source, robot_id=recording.robot_id, frames=frames)
    for step in plan(recording):
        if isinstance(step, tuple):
            payload, request = step
            ack = link.control(request, check_ok=False)
            if not ack.ok:
                report.errors.append(f"episode_start {request.episode_id}: refused: {ack.error}")
                return report
            continue
        segment = step
        ack = link.control(segment.start, check_ok=False)
        result = TrialReplay(segment.start.episode_id, segment.start.trial, len(segment.frames), 0)
        report.trials.append(result)
        if not ack.ok:
            report.errors.append(f"trial_start {segment.start.trial}: refused: {ack.error}")
            return report
        link.reset_commands()
        for seq, payload in segment.frames:
            recorded = segment.commands.get(seq)
            if recorded is None and frames == "answered":
                continue
            command = link.exchange_payload(payload, seq)
            result.frames_fed += 1
            if recorded is None:
                result.unrecorded += 1
                continue
            result.compared += 1
            if _same(command, recorded):
                result.matched += 1
            elif len(result.mismatches) < 10:
                result.mismatches.append({"seq": seq, "recorded": _brief(recorded), "replayed": _brief(command)})
        if segment.end_payload is not None:
            end = decode(segment.end_payload, TrialEnd)
            ack = link.control(end, check_ok=False)
            if segment.end_ack is not None and segment.end_ack.consolidation is not None:
                result.consolidation_match = ack.consolidation == segment.end_ack.consolidation
        log.info("trial %d: %d/%d commands match", result.trial, result.matched, result.compared)
    if not report.trials:
        report.errors.append("the recording holds no trial (no trial_start on the control channel)")
    return report


def format_report(report: ReplayReport) -> str:
    lines = [f"replay of {report.recording or 'a recording'} (robot id {report.robot_id}, frames: {report.frames})",
             f"{'episode':<16} {'trial':>5} {'recorded':>8} {'fed':>6} {'compared':>8} {'matched':>8} {'memory':>7}"]
    for t in report.trials:
        memory = {None: "-", True: "same", False: "DIFF"}[t.consolidation_match]
        lines.append(f"{t.episode_id[:16]:<16} {t.trial:>5} {t.frames_recorded:>8} {t.frames_fed:>6} "
                     f"{t.compared:>8} {t.matched:>8} {memory:>7}")
        for m in t.mismatches[:3]:
            lines.append(f"    seq {m['seq']}: recorded {m['recorded']} replayed {m['replayed']}")
    lines += [f"error: {e}" for e in report.errors]
    verdict = "MATCH" if report.ok else "MISMATCH"
    lines.append(f"{verdict}: {report.matched}/{report.compared} commands identical")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m protocol.replay", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("recording", type=Path)
    p.add_argument("--connect", action="append", default=None,
                   help="the controller's endpoint (repeatable); default tcp/127.0.0.1:7447")
    p.add_argument("--listen", action="append", default=[], help="or listen here for the controller")
    add_renamed_option(p, "--robot-id", "--robot", default=None, help="robot id (default: the recording's)")
    p.add_argument("--frames", choices=("answered", "all"), default="answered")
    p.add_argument("--zenoh-config", default=None)
    p.add_argument("--allow-remote", action="store_true")
    p.add_argument("--json", type=Path, default=None)
    p.add_argument("--log-level", default="WARNING")
    p.add_argument("--wait", type=float, default=30.0, metavar="SECONDS", help="[s] for the controller to appear")
    add_debug_option(p)
    args = p.parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), stream=sys.stderr)
    recording = read_recording(args.recording)
    robot_id = args.robot_id or recording.robot_id
    connect = tuple(args.connect) if args.connect is not None else (() if args.listen else ("tcp/127.0.0.1:7447",))
    zenoh = ZenohSettings(connect=connect, listen=tuple(args.listen), config_file=args.zenoh_config,
                          allow_remote=args.allow_remote)
    with RobotLink(RobotLinkSettings(robot_id=robot_id, zenoh=zenoh, wait_controller_s=args.wait)) as link:
        link.wait_for_controller()
        report = replay(recording, link, args.frames, source=str(args.recording))
    print(format_report(report))
    if args.json:
        write_json(args.json, report.as_dict())
    return 0 if report.ok else 1


if __name__ == "__main__":
    sys.exit(run_main("protocol.replay", main))
