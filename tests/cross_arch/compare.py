"""The cross-architecture comparison: the controller on aarch64 (qemu-user) against x86-64, on real
simulator frames, for every profile, both motors, 64 and 256 px.

    python -m tests.cross_arch.compare --out DIR [--json TABLE.json] [--frames 100] [--jobs 2]
    python -m tests.cross_arch.compare --out DIR --code REV               # REV's controller on both
    python -m tests.cross_arch.compare --out DIR --x86-identity REV       # REV's against this one, x86-64

1. Frames: ``simhost record`` runs the default episode of each motor at each size (the x86-64
   controller as its own process, lockstep, the pybullet simulator and its default camera), two
   trials of at most ``--frames`` frames: deterministic, made anew each run, never committed.
2. Both machines replay each recording's controller-bound messages open loop into the controller's
   own session (``tests/cross_arch/trace.py``) for each profile, and at 64 px the memory file saved
   after trial 1 on each machine is loaded on the other (a session resume) to run trial 2 again
   (the file does not depend on the frame size; emulated 256 px trials are the slow part).
3. The table: per motor, size and profile, the frames whose PN vector (its bytes), kWTA winners and
   command differ, and whether each trial's memory checksum after consolidation agrees, and for the
   memory files whether the loaded checksum and the next trial's commands agree.

``--code REV`` runs git revision REV's controller (and protocol) on both machines instead of this
tree's (the trace tool is this tree's): today's check against an older controller. ``--x86-identity
REV`` compares REV's controller with this tree's, both on x86-64: the fix changes no x86-64 result.

Exit code 0 when everything agrees. Progress on stderr; ``--json`` writes the table (with the
machines' descriptions and timings).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path

from controller.profiles import PROFILES
from protocol.helpers.cli_errors import OneLineParser, run_main
from protocol.motors import motor_names
from tests.cross_arch.arm64_env import Arm64Env, ensure
from tests.cross_arch.trace import log_of_recording, write_log

REPO = Path(__file__).resolve().parents[2]
SIZES = (64, 256)
MOTORS = motor_names()  # the built-in kinds
MEMORY_FILE_SIZE = 64  # [px] the frame size at which memory files cross machines


@dataclass(frozen=True)
class Case:
    motor: str
    size: int

    @property
    def name(self) -> str:
        return f"{self.motor}-{self.size}"


@dataclass(frozen=True)
class Side:
    """One side of the comparison: a label, the machine, and the tree whose controller runs."""

    label: str
    machine: str  # "x86_64" | "aarch64"
    tree: Path


def tree_of(rev: str, into: Path) -> Path:
    """Git revision REV's controller and protocol packages, with this tree's trace tool, under ``into``."""
    archive = subprocess.run(["git", "archive", "--format=tar", rev, "controller", "protocol"],
                             cwd=REPO, check=True, capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    (into / "tests").mkdir(exist_ok=True)
    shutil.copyfile(REPO / "tests" / "__init__.py", into / "tests" / "__init__.py")
    shutil.copytree(REPO / "tests" / "cross_arch", into / "tests" / "cross_arch",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return into


def head_commit() -> str:
    """This tree's commit, with "+uncommitted changes" when tracked files differ from it (the results
    under docs/results-data aside: the checks write there while they run)."""
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                            ":(exclude)docs/results-data"], cwd=REPO, capture_output=True, text=True).stdout.strip()
    return head + ("+uncommitted changes" if dirty else "")


def say(text: str) -> None:
    print(f"[cross-arch {time.strftime('%H:%M:%S')}] {text}", file=sys.stderr, flush=True)


def record(case: Case, out: Path, frames: int) -> Path:
    """The case's recording's message log (made with the x86-64 controller)."""
    mcap = out / f"{case.name}.mcap"
    subprocess.run([sys.executable, "-m", "simhost", "record", "--out", str(mcap), "--body", "sim",
                    "--motor", case.motor, "--size", str(case.size), "--trials", "2", "--frames", str(frames)],
                   check=True, cwd=REPO, capture_output=True, text=True)
    log = out / f"{case.name}.log"
    write_log(log, log_of_recording(mcap))
    return log


def trace_job(log: Path, out: Path, memory: Path | None, resume: Path | None) -> dict:
    """One job of ``tests.cross_arch.trace --jobs``: every profile on ``log``."""
    return {"log": str(log), "out": str(out), "profiles": list(PROFILES),
            "memory_dir": None if memory is None else str(memory), "resume": None if resume is None else str(resume)}


def run(cmd: list[str], env: dict[str, str], what: str, cwd: Path = REPO) -> float:
    started = time.monotonic()
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{what} failed (exit {done.returncode}):\n{done.stderr[-3000:]}")
    say(f"{what}: {time.monotonic() - started:.0f} s")
    return time.monotonic() - started


def run_traces(python: list[str], environ: dict[str, str], jobs: list[dict], out: Path, what: str,
               cwd: Path = REPO) -> float:
    """One ``tests.cross_arch.trace --jobs`` process for a list of jobs (one start-up, one MB draw a
    motor); its jobs file is written in ``out``, named after ``what``."""
    name = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in what)
    jobs_file = out / f"jobs.{name}.json"
    jobs_file.write_text(json.dumps(jobs))
    return run([*python, "-m", "tests.cross_arch.trace", "--jobs", str(jobs_file)], environ, what, cwd)


def differing(a: list[dict], b: list[dict], key: str) -> int:
    """Frames whose ``key`` differs (a missing frame counts as differing)."""
    return sum(x[key] != y[key] for x, y in zip(a, b)) + abs(len(a) - len(b))


def table(case: Case, a_side: dict, b_side: dict, a_from_b: dict | None, b_from_a: dict | None,
          labels: tuple[str, str] = ("x86_64", "aarch64")) -> list[dict]:
    """Per profile: frames that differ, checksums, and the memory files loaded across (a_from_b: side a
    resumed from side b's memory file after trial 1; None: not run for this case)."""
    la, lb = labels
    rows = []
    for profile in PROFILES:
        a, b = a_side[profile], b_side[profile]
        trial_2 = [f for f in a["frames"] if f["trial"] >= 2]
        trial_2_b = [f for f in b["frames"] if f["trial"] >= 2]
        after_1 = {t["trial"]: t["memory_checksum"] for t in a["trials"]}[1]
        after_1_b = {t["trial"]: t["memory_checksum"] for t in b["trials"]}[1]
        rows.append({
            "motor": case.motor, "size": case.size, "profile": profile, "frames": len(a["frames"]),
            "pn_differ": differing(a["frames"], b["frames"], "pn"),
            "winners_differ": differing(a["frames"], b["frames"], "winners"),
            "commands_differ": differing(a["frames"], b["frames"], "command"),
            "checksums": [{"trial": t["trial"], la: t["memory_checksum"], lb: u["memory_checksum"]}
                          for t, u in zip(a["trials"], b["trials"])],
            "checksums_agree": [t["memory_checksum"] for t in a["trials"]] == [u["memory_checksum"] for u in b["trials"]],
            "vision_sources": {la: a["vision_sources"], lb: b["vision_sources"]},
            "memory_file": None if a_from_b is None or b_from_a is None else {
                f"{la} file on {lb}": {
                    "loaded_checksum_agrees": b_from_a[profile]["loaded_checksum"] == after_1,
                    "next_commands_differ": differing(trial_2, b_from_a[profile]["frames"], "command"),
                    "next_checksums_agree": b_from_a[profile]["trials"] == [t for t in a["trials"] if t["trial"] >= 2],
                },
                f"{lb} file on {la}": {
                    "loaded_checksum_agrees": a_from_b[profile]["loaded_checksum"] == after_1_b,
                    "next_commands_differ": differing(trial_2_b, a_from_b[profile]["frames"], "command"),
                    "next_checksums_agree": a_from_b[profile]["trials"] == [t for t in b["trials"] if t["trial"] >= 2],
                },
            },
        })
    return rows


def agrees(row: dict) -> bool:
    files = (row["memory_file"] or {}).values()
    return (row["pn_differ"] == row["winners_differ"] == row["commands_differ"] == 0 and row["checksums_agree"]
            and all(f["loaded_checksum_agrees"] and f["next_commands_differ"] == 0 and f["next_checksums_agree"]
                    for f in files))


def compare(out: Path, frames: int = 100, jobs: int = 2, env: Arm64Env | None = None,
            sides: tuple[Side, Side] | None = None) -> dict:
    """Run the whole comparison in ``out``; the table (module doc). ``sides``: by default this
    tree's controller on x86-64 and on aarch64."""
    started, commit = time.monotonic(), head_commit()
    out.mkdir(parents=True, exist_ok=True)
    sides = sides or (Side("x86_64", "x86_64", REPO), Side("aarch64", "aarch64", REPO))
    if any(side.machine == "aarch64" for side in sides):
        env = env or ensure(log=say)
    cases = [Case(m, s) for m in MOTORS for s in SIZES]
    timings: dict[str, float] = {}
    say(f"recording {len(cases)} runs of {2 * frames} frames at most (x86-64 controller, simulator)")
    t0 = time.monotonic()
    logs = {c: record(c, out, frames) for c in cases}
    timings["record_s"] = time.monotonic() - t0

    def path(c: Case, side: Side, what: str) -> Path:
        return out / f"{c.name}.{side.label}.{what}"

    def python_of(side: Side) -> tuple[list[str], dict[str, str]]:
        if side.machine == "aarch64":
            assert env is not None
            return env.python(), env.environ(side.tree)
        return [sys.executable], {**os.environ, "PYTHONPATH": str(side.tree)}

    def traces(task: tuple[Side, str, list[dict]]) -> float:
        side, what, jobs_of_task = task
        python, environ = python_of(side)
        return run_traces(python, environ, jobs_of_task, out, f"{what} on {side.label}", side.tree)

    a, b = sides
    crossing = [c for c in cases if c.size == MEMORY_FILE_SIZE]

    def full_jobs(side: Side, motor: str) -> list[dict]:
        return [trace_job(logs[c], path(c, side, "json"), path(c, side, "memory"), None)
                for c in cases if c.motor == motor]

    def resume_jobs(side: Side, other: Side, motor: str) -> list[dict]:
        return [trace_job(logs[c], path(c, side, f"from-{other.label}.json"), None, path(c, other, "memory"))
                for c in crossing if c.motor == motor]

    # a process per side and motor, so that each draws its motor's MB once: side a's traces (x86-64,
    # quick), then side b's with b's resumes from a's memory files (emulated: the slow part, both motors
    # at once), then a's resumes from b's
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        t0 = time.monotonic()
        list(pool.map(traces, [(a, f"{m} traces", full_jobs(a, m)) for m in MOTORS]))
        list(pool.map(traces, [(b, f"{m} traces and {a.label}'s memory files", full_jobs(b, m) + resume_jobs(b, a, m))
                               for m in MOTORS]))
        list(pool.map(traces, [(a, f"{m} {b.label}'s memory files", resume_jobs(a, b, m)) for m in MOTORS]))
        timings["traces_s"] = time.monotonic() - t0

    def load(p: Path) -> dict:
        return json.loads(p.read_text())

    rows = []
    for c in cases:
        resumes = ((load(path(c, a, f"from-{b.label}.json")), load(path(c, b, f"from-{a.label}.json")))
                   if c.size == MEMORY_FILE_SIZE else (None, None))
        rows += table(c, load(path(c, a, "json")), load(path(c, b, "json")), *resumes, (a.label, b.label))
    timings["total_s"] = time.monotonic() - started
    machines = {side.label: (f"qemu-user ({env.home.name})" if side.machine == "aarch64" and env else platform.platform())
                for side in sides}
    return {"rows": rows, "agree": all(agrees(r) for r in rows), "frames_per_trial_at_most": frames,
            "sides": [{"label": s.label, "machine": s.machine, "code": str(s.tree)} for s in sides],
            "this_tree": commit,
            "machines": machines, "timings": {k: round(v, 1) for k, v in timings.items()}}


# the boards' cores (qemu-user CPU models): which a Raspberry Pi has
BOARD_CORES = {"cortex-a53": "Raspberry Pi Zero 2 W, Pi 3", "cortex-a72": "Raspberry Pi 4",
               "cortex-a76": "Raspberry Pi 5"}
CORES_SIZE = 64  # [px]
CORES_FRAMES = 30  # frames per trial at most


def cores(out: Path, frames: int = CORES_FRAMES, env: Arm64Env | None = None,
          cpus: tuple[str, ...] = tuple(BOARD_CORES), jobs: int = 2) -> dict:
    """The comparison's traces on the cores of the boards (qemu's CPU models: their instruction set
    extensions, so that cv2's and numpy's run-time dispatch takes the paths it takes on the board),
    every profile, both motors, at CORES_SIZE on a shorter recording, against x86-64."""
    started, commit = time.monotonic(), head_commit()
    out.mkdir(parents=True, exist_ok=True)
    env = env or ensure(log=say)
    cases = [Case(m, CORES_SIZE) for m in MOTORS]
    logs = {c: record(c, out, frames) for c in cases}
    machines = ("x86_64", *cpus)

    def traces(machine: str) -> float:
        work = [trace_job(logs[c], out / f"{c.name}.{machine}.json", None, None) for c in cases]
        if machine == "x86_64":
            return run_traces([sys.executable], {**os.environ, "PYTHONPATH": str(REPO)}, work, out, "x86_64")
        return run_traces(env.python(cpu=machine), env.environ(REPO), work, out, f"aarch64 -cpu {machine}")

    with ThreadPoolExecutor(max_workers=jobs) as pool:
        list(pool.map(traces, machines))
    rows = []
    for c in cases:
        x86 = json.loads((out / f"{c.name}.x86_64.json").read_text())
        for cpu in cpus:
            arm = json.loads((out / f"{c.name}.{cpu}.json").read_text())
            rows += [{**r, "cpu": cpu} for r in table(c, x86, arm, None, None, ("x86_64", cpu))]
    return {"rows": rows, "agree": all(agrees(r) for r in rows), "frames_per_trial_at_most": frames,
            "cores": {cpu: BOARD_CORES.get(cpu, "") for cpu in cpus}, "machines": {
                "x86_64": platform.platform(), **{cpu: f"qemu-user -cpu {cpu} ({env.home.name})" for cpu in cpus}},
            "this_tree": commit, "timings": {"total_s": round(time.monotonic() - started, 1)}}


def format_table(result: dict) -> str:
    la, lb = (s["label"] for s in result["sides"])
    lines = [f"{'motor':9} {'px':>4} {'profile':10} {'frames':>6} {'PN≠':>4} {'kWTA≠':>5} {'cmd≠':>5} "
             f"{f'memory checksums after each trial ({la} = {lb})':56} memory file across"]
    for r in result["rows"]:
        sums = ", ".join(f"t{c['trial']} {c[la][:10]}{'=' if c[la] == c[lb] else '≠'}"
                         f"{c[lb][:10]}" for c in r["checksums"])
        files = r["memory_file"]
        across = "-" if files is None else " ".join(
            ("ok" if f["loaded_checksum_agrees"] and f["next_commands_differ"] == 0 and f["next_checksums_agree"]
             else "DIFFERS") for f in files.values())
        lines.append(f"{r['motor']:9} {r['size']:>4} {r['profile']:10} {r['frames']:>6} {r['pn_differ']:>4} "
                     f"{r['winners_differ']:>5} {r['commands_differ']:>5} {sums:56} {across}")
    lines.append("all agree" if result["agree"] else "THEY DIFFER")
    return "\n".join(lines)


def format_cores(result: dict) -> str:
    lines = [f"{'core':11} {'motor':9} {'px':>4} {'profile':10} {'frames':>6} {'PN≠':>4} {'kWTA≠':>5} {'cmd≠':>5}"
             " memory checksums (x86_64 = core)"]
    for r in result["rows"]:
        lines.append(f"{r['cpu']:11} {r['motor']:9} {r['size']:>4} {r['profile']:10} {r['frames']:>6} {r['pn_differ']:>4}"
                     f" {r['winners_differ']:>5} {r['commands_differ']:>5} {'same' if r['checksums_agree'] else 'DIFFER'}")
    lines.append("all agree" if result["agree"] else "THEY DIFFER")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m tests.cross_arch.compare", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True, help="working folder (recordings, traces)")
    p.add_argument("--json", type=Path, default=None, help="write the table here")
    p.add_argument("--frames", type=int, default=100, help="frames per trial at most (2 trials)")
    p.add_argument("--jobs", type=int, default=2, help="traces run at once")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--code", metavar="REV", help="run git revision REV's controller on both machines")
    which.add_argument("--x86-identity", metavar="REV", help="REV's controller against this tree's, both on x86-64")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="mbcx-cross-arch-") as tmp:
        sides = None
        if args.code:
            tree = tree_of(args.code, Path(tmp) / "code")
            sides = (Side(f"x86_64@{args.code}", "x86_64", tree), Side(f"aarch64@{args.code}", "aarch64", tree))
        elif args.x86_identity:
            tree = tree_of(args.x86_identity, Path(tmp) / "code")
            sides = (Side(f"x86_64@{args.x86_identity}", "x86_64", tree), Side("x86_64@this tree", "x86_64", REPO))
        result = compare(args.out, args.frames, args.jobs, sides=sides)
        print(format_table(result))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result, indent=1))
    return 0 if result["agree"] else 1


if __name__ == "__main__":
    sys.exit(run_main("tests.cross_arch.compare", main))
