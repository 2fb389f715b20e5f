"""End to end across machines: the controller on aarch64 (qemu-user) driving the x86-64 simulator
over Zenoh on loopback, against the controller on x86-64 driving it the same way.

    python -m tests.cross_arch.end_to_end --out DIR [--json REPORT.json] [--size 64] [--trials 2] [--code REV]

1. For each machine: ``python -m controller --listen tcp/127.0.0.1:<free port>`` on it, and
   ``simhost run --connect`` (the pybullet simulator, the motor's default episode) with ``--record``:
   the trial lines of the two runs must be the same.
2. Each recording is replayed (``python -m protocol.replay``) against a fresh controller on the
   other machine: every command and every consolidation must match.

``--code REV``: git revision REV's controller (and protocol) on both machines instead of this tree's;
the simulator and the replay tool are this tree's.

Zenoh runs as everywhere in the project (``protocol/transport.py``): loopback endpoints only,
multicast scouting and gossip off. Before each run the controller is handed the run's episode
start once with a long timeout: under qemu-user the first episode's arena (the draw of the discrete
robot's 32 000 KCs above all) can take longer to build on a loaded machine than the body's 10 s for
a control call, and says nothing of a robot's own CPU (emulation is not the board). That warm-up
episode is replaced by the run's own, which resets the memory.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from protocol.codec import decode
from protocol.helpers.cli_errors import OneLineParser, run_main
from protocol.messages import EpisodeStart
from protocol.recording import read_recording
from protocol.replay import plan
from protocol.robot_link import RobotLink, RobotLinkSettings
from protocol.transport import ZenohSettings, free_tcp_endpoint
from tests.cross_arch.arm64_env import Arm64Env, ensure
from tests.cross_arch.compare import REPO, head_commit, say, tree_of

MACHINES = ("x86_64", "aarch64")
WARM_UP_S = 600.0  # [s] the warm-up's control call (qemu-user; a loaded machine)


@contextmanager
def controller(machine: str, endpoint: str, env: Arm64Env, log: Path, tree: Path = REPO) -> Iterator[None]:
    """A controller process (``tree``'s) on ``machine`` listening on ``endpoint``; stopped (SIGINT) on exit."""
    python = env.python() if machine == "aarch64" else [sys.executable]
    environ = env.environ(tree) if machine == "aarch64" else {**os.environ, "PYTHONPATH": str(tree)}
    with open(log, "w") as out:
        proc = subprocess.Popen([*python, "-m", "controller", "--listen", endpoint, "--no-telemetry"],
                                cwd=tree, env=environ, stdout=out, stderr=subprocess.STDOUT)
    try:
        yield
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def warm_up(endpoint: str, request: EpisodeStart) -> None:
    """Hand the controller ``request`` with a long timeout, so that its agent for those settings exists."""
    settings = RobotLinkSettings(zenoh=ZenohSettings(connect=(endpoint,)), control_timeout_s=WARM_UP_S,
                                 wait_controller_s=WARM_UP_S)
    with RobotLink(settings) as link:
        link.wait_for_controller()
        ack = link.control(request)
    if not ack.ok:
        raise RuntimeError(f"warm-up episode refused: {ack.error}")


def run_episode(machine: str, out: Path, env: Arm64Env, motor: str, size: int, trials: int,
                tree: Path = REPO) -> dict:
    """``simhost run --connect`` against a controller on ``machine``: its results.json, and the recording."""
    endpoint = free_tcp_endpoint()
    folder = out / f"run-{machine}"
    folder.mkdir(parents=True, exist_ok=True)
    started = time.monotonic()
    with controller(machine, endpoint, env, folder / "controller.log", tree):
        warm_up(endpoint, EpisodeStart(episode_id="warm-up", goal=(0.0, 0.0), success_radius=0.2, max_frames=1,
                                       motor=motor, agent={"variant": "full"}))
        cmd = [sys.executable, "-m", "simhost", "run", "--connect", endpoint, "--motor", motor, "--size", str(size),
               "--trials", str(trials), "--out", str(folder), "--record", str(folder / "run.mcap"), "--wait", "120"]
        done = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"simhost run against the {machine} controller failed:\n{done.stdout[-2000:]}"
                           f"\n{done.stderr[-3000:]}")
    say(f"run with the controller on {machine}: {time.monotonic() - started:.0f} s")
    results = json.loads((folder / "results.json").read_text())
    return {"trials": results["trials"], "recording": str(folder / "run.mcap"), "wall_s": round(time.monotonic() - started, 1)}


def replay_on(machine: str, recording: Path, out: Path, env: Arm64Env, tree: Path = REPO) -> dict:
    """``protocol.replay`` of ``recording`` against a fresh controller on ``machine``: its report."""
    endpoint = free_tcp_endpoint()
    report = out / f"replay-on-{machine}.json"
    started = time.monotonic()
    first = next(step for step in plan(read_recording(recording)) if isinstance(step, tuple))
    with controller(machine, endpoint, env, out / f"replay-on-{machine}.controller.log", tree):
        warm_up(endpoint, decode(first[0], EpisodeStart))
        done = subprocess.run([sys.executable, "-m", "protocol.replay", str(recording), "--connect", endpoint,
                               "--json", str(report), "--wait", "120"],
                              cwd=REPO, capture_output=True, text=True)
    if not report.exists():
        raise RuntimeError(f"replay against the {machine} controller wrote no report (exit {done.returncode}):"
                           f"\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}")
    say(f"replay on {machine}: {time.monotonic() - started:.0f} s, exit {done.returncode}")
    data = json.loads(report.read_text())
    return {"exit": done.returncode, "compared": sum(t["compared"] for t in data["trials"]),
            "matched": sum(t["matched"] for t in data["trials"]),
            "consolidations_match": [t["consolidation_match"] for t in data["trials"]],
            "errors": data.get("errors", []), "wall_s": round(time.monotonic() - started, 1)}


TRIAL_FIELDS = ("trial", "outcome", "frames", "collisions", "path_length", "spl", "learning")  # learning: its memory checksum


def trial_lines(trials: list[dict]) -> list[dict]:
    """What a run's trial lines say (results.json's rows, the fields that describe the trial)."""
    return [{k: t[k] for k in TRIAL_FIELDS if k in t} for t in trials]


def end_to_end(out: Path, motor: str = "discrete", size: int = 64, trials: int = 2,
               env: Arm64Env | None = None, tree: Path = REPO, code: str | None = None) -> dict:
    """Both runs and both replays (module doc); ``tree``: the controller's code (``code``: its revision)."""
    started, commit = time.monotonic(), head_commit()
    out.mkdir(parents=True, exist_ok=True)
    env = env or ensure(log=say)
    runs = {m: run_episode(m, out, env, motor, size, trials, tree) for m in MACHINES}
    replays = {
        "x86_64 recording on aarch64": replay_on("aarch64", Path(runs["x86_64"]["recording"]), out, env, tree),
        "aarch64 recording on x86_64": replay_on("x86_64", Path(runs["aarch64"]["recording"]), out, env, tree),
    }
    lines = {m: trial_lines(r["trials"]) for m, r in runs.items()}
    same = lines["x86_64"] == lines["aarch64"]
    replays_ok = all(r["exit"] == 0 and r["compared"] > 0 and r["matched"] == r["compared"]
                     and all(c is not False for c in r["consolidations_match"]) and not r["errors"]
                     for r in replays.values())
    return {"motor": motor, "size": size, "code": code or "this tree", "this_tree": commit,
            "trial_lines": lines, "trial_lines_agree": same, "replays": replays,
            "agree": same and replays_ok, "wall_s": round(time.monotonic() - started, 1),
            "runs_wall_s": {m: r["wall_s"] for m, r in runs.items()}}


def format_report(report: dict) -> str:
    lines = [f"{report['motor']} robot, {report['size']} px, controller over Zenoh on loopback:"]
    for machine, rows in report["trial_lines"].items():
        for row in rows:
            lines.append(f"  controller on {machine:8} trial {row['trial']}: {row['outcome']}, {row['frames']} frames,"
                         f" {row['collisions']} collisions")
    lines.append(f"  trial lines {'the same' if report['trial_lines_agree'] else 'DIFFER'}")
    for what, r in report["replays"].items():
        lines.append(f"  replay of the {what}: {r['matched']}/{r['compared']} commands match,"
                     f" consolidations {r['consolidations_match']}, exit {r['exit']}")
    lines.append("all agree" if report["agree"] else "THEY DIFFER")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m tests.cross_arch.end_to_end", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--json", type=Path, default=None)
    p.add_argument("--motor", choices=("discrete", "velocity"), default="discrete")
    p.add_argument("--size", type=int, default=64)
    p.add_argument("--trials", type=int, default=2)
    p.add_argument("--code", metavar="REV", help="run git revision REV's controller on both machines")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="mbcx-end-to-end-") as tmp:
        tree = tree_of(args.code, Path(tmp) / "code") if args.code else REPO
        report = end_to_end(args.out, args.motor, args.size, args.trials, tree=tree, code=args.code)
    print(format_report(report))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(report, indent=1))
    return 0 if report["agree"] else 1


if __name__ == "__main__":
    sys.exit(run_main("tests.cross_arch.end_to_end", main))
