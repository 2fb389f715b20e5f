"""What the controller computes from a recorded run, frame by frame: run on x86-64 and on aarch64
and compared by tests/cross_arch/test_cross_arch.py.

    python -m tests.cross_arch.trace LOG OUT.json --profile published [--memory-dir DIR]
    python -m tests.cross_arch.trace LOG OUT.json --profile published --resume MEMORY.npz
    python -m tests.cross_arch.trace --jobs JOBS.json   # several, in one process

LOG is a run's controller-bound messages (``log_of_recording`` makes it from an MCAP recording): the
episode start, trial starts, frames and trial ends, fed open loop to the controller's own session
(``controller.session.ControllerSession``) with the agent settings of ``--profile``. For every frame
OUT holds a digest of the PN vector and of the kWTA winners (from the MB's own observe call) and the
command as answered; for every trial the memory checksum after consolidation. ``--memory-dir``
keeps the memory file as saved after trial 1; ``--resume`` starts instead from such a file (the
session's resume, as after a restart) and feeds trial 2 on: the memory file across machines.
Written against the controller and protocol only (numpy, cv2, msgpack): it runs in the aarch64
environment as it is. JOBS.json is a list of {"log", "out", "profiles", "memory_dir", "resume"}
(the last two may be null): one process for several runs saves emulated start-ups (a few seconds
each under qemu-user), and within a process the MB's connectivity is drawn once per set of
arguments (``draws_once``: the draw depends on the arena's sizes and seed only, so profiles and
frame sizes that share them share one draw, identical to drawing it anew).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import platform
import shutil
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import msgpack
import numpy as np

from controller import mushroom_body
from controller.agent import Agent
from controller.session import ControllerSession
from controller.settings import AgentSettings
from protocol.codec import decode
from protocol.helpers.cli_errors import OneLineParser, run_main
from protocol.messages import EpisodeStart, Frame, TrialEnd, TrialStart

KINDS = ("episode_start", "trial_start", "frame", "trial_end")


@contextmanager
def draws_once() -> Iterator[None]:
    """Within it, the MB's ``draw_connectivity`` draws once per set of arguments and hands out
    copies of that draw (it is a pure function of them); restored on exit."""
    draw = mushroom_body.draw_connectivity
    drawn: dict[tuple[int, int, float, int], tuple[np.ndarray, np.ndarray]] = {}

    def once(n_pn: int, n_kc: int, pn_per_kc: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
        key = (n_pn, n_kc, pn_per_kc, seed)
        if key not in drawn:
            drawn[key] = draw(n_pn, n_kc, pn_per_kc, seed)
        fan_in, pn_idx = drawn[key]
        return fan_in.copy(), pn_idx.copy()

    mushroom_body.draw_connectivity = once  # type: ignore[assignment]
    try:
        yield
    finally:
        mushroom_body.draw_connectivity = draw


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def write_log(path: Path, items: list[tuple[str, bytes]]) -> None:
    """A message log: msgpack list of [kind, payload] (kind one of KINDS)."""
    path.write_bytes(msgpack.packb([[k, p] for k, p in items], use_bin_type=True))


def log_of_recording(path: Path) -> list[tuple[str, bytes]]:
    """The controller-bound messages of an MCAP recording, in order (x86-64 side: needs mcap)."""
    from protocol.recording import read_recording
    from protocol.replay import plan

    items: list[tuple[str, bytes]] = []
    for step in plan(read_recording(path)):
        if isinstance(step, tuple):
            items.append(("episode_start", step[0]))
            continue
        items.append(("trial_start", step.start_payload))
        items += [("frame", payload) for _, payload in step.frames]
        if step.end_payload is not None:
            items.append(("trial_end", step.end_payload))
    return items


def read_log(path: Path) -> list[tuple[str, bytes]]:
    items = msgpack.unpackb(path.read_bytes(), raw=False)
    for kind, _ in items:
        if kind not in KINDS:
            raise ValueError(f"{path}: unknown message kind {kind!r}")
    return [(k, bytes(p)) for k, p in items]


class TracingAgent(Agent):
    """The controller's agent, with its MB's observe calls seen: the PN vector the vision gave and
    the winners kWTA chose, as they were used (no second computation)."""

    def __init__(self, settings: AgentSettings | None = None, motor: str = "discrete") -> None:
        super().__init__(settings, motor)
        self.seen: list[tuple[bytes, bytes]] = []  # (PN vector, winners) of each observed frame

    def start_episode(self, *args: Any, **kwargs: Any) -> None:
        super().start_episode(*args, **kwargs)
        mb = self.mushroom_body
        if getattr(mb, "_traced", False):
            return
        observe = mb.observe

        def traced(x: np.ndarray) -> tuple[float, float]:
            z = observe(x)
            winners = mb._ring_winners[mb._frame % mb._ring_len]  # noqa: SLF001 (the winners just stored)
            self.seen.append((x.tobytes(), winners.tobytes()))
            return z

        mb.observe = traced  # type: ignore[method-assign]
        mb._traced = True  # noqa: SLF001


def trace(log: list[tuple[str, bytes]], profile: str, memory_dir: Path | None = None,
          resume: Path | None = None) -> dict:
    """Feed the log to a session with ``profile``'s settings; what it computed (module doc)."""
    agents: list[TracingAgent] = []

    def make_agent(settings: AgentSettings) -> Agent:
        agents.append(TracingAgent(settings))
        return agents[-1]

    scratch = Path(tempfile.mkdtemp(prefix="mbcx-trace-"))
    memory = scratch / "memory.npz"
    if resume is not None:
        shutil.copyfile(resume, memory)
    session = ControllerSession(AgentSettings(profile=profile), memory_path=str(memory), make_agent=make_agent)
    frames: list[dict] = []
    trials: list[dict] = []
    trial = 0
    loaded = None
    try:
        for kind, payload in log:
            if kind == "episode_start":
                request = decode(payload, EpisodeStart)
                if resume is not None:
                    request = dataclasses.replace(request, resume=True)
                ack = session.control(request)
                if not ack.ok:
                    raise RuntimeError(f"episode_start refused: {ack.error}")
                if resume is not None:
                    loaded = session.agent.memory_checksum()
            elif kind == "trial_start":
                request = decode(payload, TrialStart)
                trial = request.trial
                if resume is not None and trial < 2:
                    continue
                ack = session.control(request)
                if not ack.ok:
                    raise RuntimeError(f"trial_start refused: {ack.error}")
            elif kind == "frame":
                if resume is not None and trial < 2:
                    continue
                agent = agents[-1]
                before = len(agent.seen)
                answer = session.frame(decode(payload, Frame))
                command = answer.command if answer is not None else None
                seen = agent.seen[before:]
                frames.append({
                    "trial": trial,
                    "pn": digest(seen[0][0]) if seen else None,
                    "winners": digest(seen[0][1]) if seen else None,
                    "command": None if command is None else [command.seq, command.mode, command.action,
                                                             command.linear, command.angular],
                })
            elif kind == "trial_end":
                if resume is not None and trial < 2:
                    continue
                ack = session.control(decode(payload, TrialEnd))
                if not ack.ok or ack.consolidation is None:
                    raise RuntimeError(f"trial_end refused: {ack.error}")
                trials.append({"trial": trial, "memory_checksum": ack.consolidation.memory_checksum})
                if trial == 1 and memory_dir is not None:
                    memory_dir.mkdir(parents=True, exist_ok=True)
                    shutil.copyfile(memory, memory_dir / "memory_after_trial_1.npz")
        agent = agents[-1]
        return {"machine": platform.machine(), "profile": profile, "resumed_from": str(resume) if resume else None,
                "loaded_checksum": loaded, "vision_sources": getattr(agent.vision, "sources", None),
                "frames": frames, "trials": trials}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m tests.cross_arch.trace", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", type=Path, nargs="?")
    p.add_argument("out", type=Path, nargs="?")
    p.add_argument("--profile", action="append", help="repeatable: one trace per profile")
    p.add_argument("--jobs", type=Path, default=None, help="a JSON list of jobs (module doc)")
    p.add_argument("--memory-dir", type=Path, default=None, help="keep each profile's memory after trial 1 here")
    p.add_argument("--resume", type=Path, default=None, help="start from this memory file (a profile's own: "
                   "with several profiles, DIR/<profile>/memory_after_trial_1.npz)")
    args = p.parse_args(argv)
    if args.jobs is not None:
        jobs = json.loads(args.jobs.read_text())
    elif args.log is not None and args.out is not None and args.profile:
        jobs = [{"log": args.log, "out": args.out, "profiles": args.profile, "memory_dir": args.memory_dir,
                 "resume": args.resume}]
    else:
        p.error("give LOG OUT --profile P, or --jobs FILE")
    with draws_once():
        for job in jobs:
            run_job(Path(job["log"]), Path(job["out"]), job["profiles"],
                    Path(job["memory_dir"]) if job.get("memory_dir") else None,
                    Path(job["resume"]) if job.get("resume") else None)
    return 0


def run_job(log_path: Path, out_path: Path, profiles: list[str], memory_dir: Path | None,
            resume: Path | None) -> None:
    """Trace one log for each profile into out_path (module doc)."""
    log = read_log(log_path)
    out = {}
    for profile in profiles:
        start = resume / profile / "memory_after_trial_1.npz" if resume is not None and resume.is_dir() else resume
        keep = memory_dir / profile if memory_dir is not None else None
        out[profile] = trace(log, profile, keep, start)
    out_path.write_text(json.dumps(out))


if __name__ == "__main__":
    sys.exit(run_main("tests.cross_arch.trace", main))
