"""A body as its own process, for killing it with SIGKILL at a known point (fault tests).

    python -m tests.reliability.body_process --connect EP --pause-at K

Runs episode "ep0" in lockstep with the kinematic robot: trial 1 in full, then trial 2 up to
frame K (K frames exchanged), prints one JSON line per milestone on stdout, then waits to be
killed (it exits by itself after `--linger` seconds). The same steps run in-process via
`partial_trial` give the reference a test compares with.
"""

from __future__ import annotations

import json
import sys
import time

from protocol.capture import frame_of
from protocol.helpers.cli_errors import OneLineParser, run_main
from protocol.messages import EpisodeStart, TrialEnd, TrialStart
from protocol.robot_link import RobotLink, RobotLinkSettings
from simhost.task.trial import run_trial
from tests.reliability.helpers import GOAL, link_zenoh, robot, spec

FRAMES = 100


def start_episode(link: RobotLink, resume: bool = False) -> None:
    # The paper's rules, whose trials here are long enough to be cut in the middle (the published
    # profile reaches this goal in 54 frames); what is tested is the link, not the model.
    link.control(EpisodeStart(episode_id="ep0", goal=GOAL, success_radius=0.2, max_frames=FRAMES,
                              motor="discrete", resume=resume, agent={"profile": "paper"}))


def partial_trial(link: RobotLink, body, trial: int, frames: int) -> list[int]:
    """Start `trial` and exchange `frames` frames (stepping the robot); the command seqs."""
    link.reset_commands()
    link.control(TrialStart(episode_id="ep0", trial=trial))
    s = spec(trial)
    body.reset(*s.start)
    seqs = []
    for seq in range(frames):
        command = link.exchange(frame_of(seq, seq / 30, seq - 1, body.sense()))
        seqs.append(command.seq)
        body.step(command)
    return seqs


def end_interrupted_trial(link: RobotLink, trial: int, frames: int):
    """What a restarted body tells the controller about the trial its predecessor left unfinished."""
    return link.control(TrialEnd(episode_id="ep0", trial=trial, outcome="aborted", frames=frames,
                                 path_length=0.0, collisions=0, reason="the body restarted mid-trial"))


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser()
    p.add_argument("--connect", required=True)
    p.add_argument("--pause-at", type=int, required=True)
    p.add_argument("--linger", type=float, default=60.0)
    args = p.parse_args(argv)
    body = robot()
    with RobotLink(RobotLinkSettings(zenoh=link_zenoh(args.connect), wait_controller_s=30)) as link:
        link.wait_for_controller()
        start_episode(link)
        record = run_trial(link, body, spec(1, FRAMES))
        print(json.dumps({"trial": 1, "outcome": record.outcome, "checksum": record.consolidation["memory_checksum"],
                          "commands": [c[0] for c in record.commands]}), flush=True)
        partial_trial(link, body, 2, args.pause_at)
        print(json.dumps({"paused": 2, "frame": args.pause_at, "t": time.time()}), flush=True)
        time.sleep(args.linger)  # the test kills us here
    return 0


if __name__ == "__main__":
    sys.exit(run_main("tests.reliability.body_process", main))
