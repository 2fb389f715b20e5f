"""Network partitions between the body and the controller, healed (`python -m simhost partitions`).

Body and controller are Zenoh clients of one router (`simhost.transport.router`); the router is
frozen (SIGSTOP) for `cut_s` and thawed (SIGCONT): to both sides the link goes silent at once,
as when a robot drives out of Wi-Fi range, and what was in flight is delivered late after the
heal, as TCP does. Each case runs one episode of the kinematic robot (velocity motor) with a
controller process that saves its memory after every trial; the cut falls in trial 2, right
after a frame went out (so the controller's answer is held up in the router). A cut longer than
the lease (1 s) makes each side see the other vanish: the trial is aborted and the body resumes
the episode once the controller is back (`simhost.task.recovery`); with `restart_controller`,
the controller is killed during the cut and a new one started on the same memory file.

Measured per case (monotonic times, on the body):

- `stop_after_cut_ms` (real time): the first step after the cut with the motors stopped;
  lockstep never steps without a command: `moved_during_cut` says whether a step in the cut was
  driven by a command that came through after the cut began (one reaching the body within
  `IN_FLIGHT_S` of the freeze had left the router before it, and may);
- `link_back_ms`: from the heal to the first word from the controller (a command, or its
  liveliness token back); `commands_back_ms`: to the first step driven by a command answering a
  frame sent after the heal;
- `stale_steps`: steps driven by a command whose frame went out more than the deadman time
  (200 ms) before the step; `old_commands_after_heal`: commands answering a frame sent before the
  cut applied after the heal; `stale_refused`: commands the body refused as stale;
- memory: the checksum of the memory file copied at the heal (loaded through the controller's
  resume path, in process) against the one trial 1's `trial_end` reported; after a restart, the
  new controller's log saying it resumed from the file; lockstep: the whole episode (trials that
  were not aborted) against the same episode without a cut: commands, path and consolidation.
"""

from __future__ import annotations

import logging
import os
import shutil
import signal
import threading
import time
from contextlib import ExitStack
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import zenoh

from protocol.capture import Capture
from simhost.senses.robot_senses import Truth
from protocol.codec import decode
from protocol.helpers.measurement import machine_info
from protocol.messages import Command, EpisodeStart, TrialStart
from protocol.transport import free_tcp_endpoint
from simhost.perf.realtime_meter import seq_of
from simhost.perf.soak import reload_checksum
from simhost.task.episode_runner import EpisodePlan, run_episode
from simhost.task.tasks import task_named
from simhost.task.recovery import ResumeAfterLinkLoss
from simhost.task.trial import TrialRecord
from protocol.robot_link import RobotLink, RobotLinkSettings
from simhost.transport.launch import controller_process
from simhost.transport.router import client_config, client_settings, router_process, write_config
from simhost.world.kinematic import KinematicRobot, KinematicSettings, room_with_obstacle

DEADMAN_S = 0.2  # [s] the body's deadman (TrialSpec's default)
IN_FLIGHT_S = 0.010  # [s] a message reaching the body this soon after the freeze had left the router before it
START = (2.0, 3.0, 0.0)  # [m, m, rad] in the 6 m room, facing the block 0.6 m ahead: trial 1 learns
GOAL = (9.0, 3.0)  # [m] outside the room: never reached, every trial runs its frames
MOTOR = "velocity"  # the kinematic body's kind here: commands held until the next, as a robot's
TASK = "igibson"  # scored by the centre alone (the goal is never reached: every trial runs its frames)


@dataclass(frozen=True)
class PartitionCase:
    timing: str  # "realtime" | "lockstep"
    cut_s: float  # [s] how long the router stays frozen
    restart_controller: bool = False  # kill the controller during the cut; start a new one on its memory file

    def __post_init__(self) -> None:
        if self.timing not in ("realtime", "lockstep"):
            raise ValueError(f"timing: expected 'realtime' or 'lockstep', got {self.timing!r}")
        if not self.cut_s > 0:
            raise ValueError(f"cut_s: expected > 0, got {self.cut_s}")
        if self.restart_controller and self.cut_s < 2.0:
            raise ValueError("restart_controller: the cut must last >= 2 s (the new controller starts inside it)")

    @property
    def name(self) -> str:
        return f"{self.timing} {self.cut_s:g} s" + (" + controller restarted" if self.restart_controller else "")


CASES = tuple(PartitionCase(t, c) for t in ("realtime", "lockstep") for c in (0.5, 2.0, 10.0)) + (
    PartitionCase("realtime", 10.0, True), PartitionCase("lockstep", 10.0, True))


@dataclass(frozen=True)
class PartitionSettings:
    frames: int = 60  # per trial (2 s in real time)
    trials: int = 3
    cut_trial: int = 2
    cut_after_frames: int = 20  # frames of the cut trial sent before the cut
    agent: dict = field(default_factory=dict)  # EpisodeStart.agent

    def __post_init__(self) -> None:
        if not 1 <= self.cut_trial <= self.trials or not 0 < self.cut_after_frames < self.frames:
            raise ValueError("cut_trial, cut_after_frames: expected a frame inside one of the trials")
        if self.cut_trial < 2:
            raise ValueError("cut_trial: expected >= 2 (trial 1's memory is what must survive)")


class _StepLog:
    """The robot, with each step's time, the command seq that drove it (None: stopped) and pose."""

    def __init__(self, robot: KinematicRobot) -> None:
        self.robot, self.motor = robot, robot.motor
        self.steps: list[tuple[float, int | None, float, float]] = []

    def reset(self, x: float, y: float, yaw: float, episode: str = "", trial: int = 1) -> None:
        self.robot.reset(x, y, yaw, episode, trial)

    def step(self, command: Command | None) -> None:
        self.robot.step(command)
        self.steps.append((time.monotonic(), None if command is None else command.seq, self.robot.x, self.robot.y))

    def sense(self) -> Capture:
        return self.robot.sense()

    def truth(self) -> Truth:
        return self.robot.truth()


class _Watch:
    """Taps: frame publish and command arrival times (monotonic) by seq in the running trial, the
    controller's token events, and the trigger of the cut."""

    def __init__(self, settings: PartitionSettings) -> None:
        self.s = settings
        self.offset = time.perf_counter() - time.monotonic()
        self.trial_starts = 0
        self.sent: dict[int, float] = {}  # seq -> first publish time (seqs rise over an episode)
        self.arrived: list[tuple[float, int]] = []
        self.presence: list[tuple[float, bool]] = []
        self.cut_frames = 0
        self.trigger = threading.Event()

    def tap(self, key: str, payload: bytes, direction: str, t_ns: int) -> None:
        kind, t = key.rsplit("/", 1)[-1], t_ns / 1e9 - self.offset
        if kind == "control" and direction == "out":
            message = decode(payload)
            if isinstance(message, TrialStart):
                self.trial_starts += 1
            if isinstance(message, EpisodeStart):
                self.sent.clear()  # seqs start again with an episode (and a resumed one)
            return
        seq = seq_of(payload) if kind in ("frame", "cmd") else None
        if seq is None:
            return
        if kind == "frame" and direction == "out":
            self.sent.setdefault(seq, t)
            if self.trial_starts == self.s.cut_trial:
                self.cut_frames += 1
                if self.cut_frames == self.s.cut_after_frames:
                    self.trigger.set()
        elif kind == "cmd" and direction == "in":
            self.arrived.append((t, seq))

    def on_presence(self, sample: zenoh.Sample) -> None:
        self.presence.append((time.monotonic(), sample.kind == zenoh.SampleKind.PUT))


def plan_for(case: PartitionCase, s: PartitionSettings, episode_id: str) -> EpisodePlan:
    return EpisodePlan(episode_id=episode_id, start=START, goal=GOAL, motor=MOTOR,
                       task=replace(task_named(TASK), max_frames=s.frames), max_trials=s.trials,
                       stop_when_learnt=False, timing=case.timing, agent=dict(s.agent) or None)


def _trial_line(r: TrialRecord) -> dict:
    return {"trial": r.spec.trial, "outcome": r.outcome, "frames": r.frames, "link_error": r.link_error,
            "reason": r.reason, "deadman_stops": r.deadman_stops, "stale_refused": r.stale_commands,
            "memory_checksum": (r.consolidation or {}).get("memory_checksum")}


def _same_run(a: list[TrialRecord], b: list[TrialRecord]) -> bool:
    """The same trials: commands (but their seqs: a rerun trial's keep counting), path, consolidation."""
    def commands(r: TrialRecord) -> list[tuple]:
        return [c[1:] for c in r.commands]

    return len(a) == len(b) and all(commands(x) == commands(y) and x.path == y.path and x.consolidation == y.consolidation
                                    for x, y in zip(a, b))


def run_episode_through_router(case: PartitionCase, s: PartitionSettings, workdir: Path, cut: bool = True,
                               log: logging.Logger | None = None) -> tuple[list[TrialRecord], dict]:
    """One episode through a fresh router and controller, with the case's cut (or none); returns
    the trial records and the raw measurements."""
    log = log or logging.getLogger("simhost.partitions")
    workdir.mkdir(parents=True, exist_ok=True)
    router = free_tcp_endpoint()
    config = write_config(workdir / "zenoh-client.json5", client_config())
    memory = workdir / "memory.npz"
    memory.unlink(missing_ok=True)
    watch, events, errors = _Watch(s), {}, []
    robot_id = "part"

    def controller(stack: ExitStack, name: str):
        return stack.enter_context(controller_process(router, robot_id=robot_id, timing=case.timing, memory=memory,
                                                      log_path=workdir / f"{name}.log", zenoh_config=config))

    with ExitStack() as stack:
        rproc = stack.enter_context(router_process(router, workdir, workdir / "router.log"))
        first = controller(stack, "controller")
        link = stack.enter_context(RobotLink(RobotLinkSettings(robot_id=robot_id, zenoh=client_settings(router, config),
                                                         wait_controller_s=60.0)))
        link.taps.append(watch.tap)
        presence = link.session.liveliness().declare_subscriber(link.keys.alive_controller, watch.on_presence)
        stack.callback(presence.undeclare)
        link.wait_for_controller()
        body = _StepLog(KinematicRobot(room_with_obstacle(), KinematicSettings(motor=MOTOR)))
        plan = plan_for(case, s, f"partition-{case.timing}")
        resume = ResumeAfterLinkLoss(link, plan, wait_s=case.cut_s + 60.0)

        def cutter() -> None:
            try:
                if not watch.trigger.wait(timeout=120.0):
                    raise RuntimeError("the cut trial never reached its cut frame")
                time.sleep(0.0015)  # the frame is through the router; its command is not back yet
                events["cut"] = time.monotonic()
                os.kill(rproc.pid, signal.SIGSTOP)
                if case.restart_controller:
                    time.sleep(0.2)
                    os.kill(first.pid, signal.SIGKILL)
                    first.wait()
                    events["killed"] = time.monotonic()
                    controller(stack, "controller-restarted")
                time.sleep(max(0.0, events["cut"] + case.cut_s - time.monotonic()))
                shutil.copyfile(memory, workdir / "memory-at-heal.npz")
                events["heal"] = time.monotonic()
                os.kill(rproc.pid, signal.SIGCONT)
            except Exception as exc:  # noqa: BLE001 - reported by the caller
                errors.append(repr(exc))
                os.kill(rproc.pid, signal.SIGCONT)

        thread = threading.Thread(target=cutter, daemon=True) if cut else None
        if thread is not None:
            thread.start()
        records = run_episode(link, body, plan, reconnect=resume if cut else None, log=log)
        if thread is not None:
            thread.join(timeout=case.cut_s + 60.0)
    if errors:
        raise RuntimeError(f"partition {case.name}: {errors[0]}")
    raw = {"events": events, "watch": watch, "steps": body.steps, "resumes": resume.resumes, "plan": plan,
           "memory_at_heal": workdir / "memory-at-heal.npz",
           "restarted_log": workdir / "controller-restarted.log" if case.restart_controller else None}
    return records, raw


def measure(case: PartitionCase, records: list[TrialRecord], raw: dict, reference: list[TrialRecord] | None) -> dict:
    """The case's figures (module doc) from one run's records and raw measurements."""
    ev, watch, steps = raw["events"], raw["watch"], raw["steps"]
    cut, heal = ev["cut"], ev["heal"]
    ms = lambda dt: None if dt is None else round(1000.0 * dt, 1)  # noqa: E731
    first = lambda xs: min(xs) if xs else None  # noqa: E731
    arrived: dict[int, float] = {}
    for t, seq in watch.arrived:
        arrived.setdefault(seq, t)
    # Lockstep: a step in the cut driven by a command that came through after the cut began.
    moved = any(cut < t < heal and seq is not None and arrived.get(seq, cut) > cut + IN_FLIGHT_S
                for t, seq, _, _ in steps)
    stopped_at = first([t for t, seq, _, _ in steps if t > cut and seq is None])
    stale_steps = sum(1 for t, seq, _, _ in steps
                      if seq is not None and seq in watch.sent and t - watch.sent[seq] > DEADMAN_S)
    seen: set[int] = set()
    old_after_heal = 0
    for t, seq, _, _ in steps:
        if seq is None or seq in seen:
            continue
        seen.add(seq)
        if t > heal and seq in watch.sent and watch.sent[seq] < cut:
            old_after_heal += 1
    back = [t for t, _ in watch.arrived if t > heal] + [t for t, present in watch.presence if present and t > heal]
    fresh = [t for t, seq, _, _ in steps if t > heal and seq is not None and watch.sent.get(seq, -1.0) > heal]
    vanished = first([t for t, present in watch.presence if not present and t > cut])
    checksum_before = records[0].consolidation["memory_checksum"] if records and records[0].consolidation else None
    at_heal, error = reload_checksum(raw["memory_at_heal"], raw["plan"])
    done = [r for r in records if not r.link_error]
    restarted = raw["restarted_log"]
    realtime = case.timing == "realtime"  # lockstep applies a late command by design: the world waited
    out = {
        "case": case.name, "timing": case.timing, "cut_s": case.cut_s, "restart_controller": case.restart_controller,
        "stop_after_cut_ms": ms(stopped_at - cut) if case.timing == "realtime" and stopped_at else None,
        "moved_during_cut": moved,
        "controller_vanished_after_cut_ms": ms(vanished - cut) if vanished else None,
        "link_back_ms": ms(first(back) - heal) if back else None,
        "commands_back_ms": ms(first(fresh) - heal) if fresh else None,
        "stale_steps": stale_steps if realtime else None,
        "old_commands_after_heal": old_after_heal if realtime else None,
        "stale_refused": sum(r.stale_commands for r in records),
        "resumes": len(raw["resumes"]),
        "resume_ms": [ms(r["resumed"] - r["asked"]) for r in raw["resumes"]],
        "trials": [_trial_line(r) for r in records],
        "episode_continued": bool(done) and done[-1].spec.trial == raw["plan"].max_trials and len(done) == raw["plan"].max_trials,
        "memory_checksum_trial1": checksum_before,
        "memory_file_at_heal": at_heal,
        "memory_file_error": error,
        "memory_intact": checksum_before is not None and at_heal == checksum_before,
        "restarted_controller_resumed_from_file": (
            "memory resumed from" in restarted.read_text(errors="replace") if restarted and restarted.exists() else None),
        "identical_to_uncut": None if reference is None else _same_run(reference, done),
    }
    return out


def run_partitions(cases: tuple[PartitionCase, ...] = CASES, settings: PartitionSettings = PartitionSettings(),
                   workdir: Path = Path("results/partitions"), log: logging.Logger | None = None) -> dict:
    """Every case in turn (a lockstep reference first, when a lockstep case is asked for)."""
    machine = machine_info()
    reference = None
    if any(c.timing == "lockstep" for c in cases):
        reference, _ = run_episode_through_router(PartitionCase("lockstep", 1.0), settings, workdir / "reference",
                                                  cut=False, log=log)
    results = []
    for k, case in enumerate(cases):
        records, raw = run_episode_through_router(case, settings, workdir / f"case{k}", log=log)
        results.append(measure(case, records, raw, reference if case.timing == "lockstep" else None))
    return {"machine": {**machine, "load_average_after": machine_info()["load_average"]},
            "settings": asdict(settings), "deadman_s": DEADMAN_S, "cases": results}


def _num(value, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def format_partitions(result: dict) -> str:
    m = result["machine"]
    lines = [f"machine: {m['cpu_model']} ({m['cpu_count']} cpus), load average {m['load_average']} at the start,"
             f" {m['load_average_after']} at the end",
             f"{'case':<36} {'stop ms':>7} {'vanish ms':>9} {'link back ms':>12} {'cmds back ms':>12} {'stale':>5}"
             f" {'old':>3} {'refused':>7} {'resumes':>7} {'memory':>6} {'same as uncut':>13} {'continued':>9}"]
    for c in result["cases"]:
        stop = _num(c["stop_after_cut_ms"], ".0f") if c["timing"] == "realtime" else (
            "moved" if c["moved_during_cut"] else "held")
        lines.append(
            f"{c['case']:<36} {stop:>7} {_num(c['controller_vanished_after_cut_ms'], '.0f'):>9}"
            f" {_num(c['link_back_ms'], '.0f'):>12} {_num(c['commands_back_ms'], '.0f'):>12} {_num(c['stale_steps'], 'd'):>5}"
            f" {_num(c['old_commands_after_heal'], 'd'):>3} {c['stale_refused']:>7d} {c['resumes']:>7d}"
            f" {'intact' if c['memory_intact'] else 'LOST':>6} {_num(c['identical_to_uncut'], ''):>13}"
            f" {str(c['episode_continued']):>9}")
    lines.append(f"targets: deadman stop <= {1000 * DEADMAN_S:.0f} ms after the cut, link back <= 1000 ms after the heal,"
                 " 0 stale commands applied, memory intact")
    return "\n".join(lines)
