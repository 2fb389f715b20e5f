"""`python -m simhost replay run.mcap`: start a controller process (lockstep) and feed it the
recording's frames with the replay body (`protocol/replay.py`, written against `protocol` only);
compares the controller's commands with the recorded ones. Exit code 0 when all match.

    python -m simhost replay run.mcap [--frames answered|all] [--json report.json]
    python -m simhost replay run.mcap --connect tcp/127.0.0.1:7447   # a controller you started
"""

from __future__ import annotations

import argparse
import json
from contextlib import ExitStack
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.recording import read_recording
from protocol.replay import format_report, replay
from protocol.robot_link import RobotLink, RobotLinkSettings
from protocol.transport import ZenohSettings, free_tcp_endpoint
from simhost.transport.launch import controller_process


def add_parser(commands: argparse._SubParsersAction) -> None:
    p = commands.add_parser("replay", help="replay an MCAP recording to a controller and compare commands",
                            description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("recording", type=Path)
    p.add_argument("--frames", choices=("answered", "all"), default="answered",
                   help="feed only the frames the recorded controller answered (default), or all")
    p.add_argument("--agent", default=None,
                   help="the controller's default agent settings as JSON (default: as recorded)")
    p.add_argument("--connect", default=None, help="replay to a controller already running there")
    p.add_argument("--wait", type=float, default=30.0, metavar="SECONDS",
                   help="[s] how long to wait for the controller (with --connect: one you started) before giving up")
    p.add_argument("--json", type=Path, default=None)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    recording = read_recording(args.recording)
    agent = json.loads(args.agent if args.agent is not None else recording.metadata.get("controller_agent", "{}"))
    endpoint = args.connect or free_tcp_endpoint()
    with ExitStack() as stack:
        if args.connect is None:
            stack.enter_context(controller_process(endpoint, robot_id=recording.robot_id, timing="lockstep", agent=agent,
                                                   log_path=args.recording.with_suffix(".replay.log")))
        settings = RobotLinkSettings(robot_id=recording.robot_id, zenoh=ZenohSettings(connect=(endpoint,)),
                                     wait_controller_s=args.wait)
        link = stack.enter_context(RobotLink(settings))
        link.wait_for_controller()
        report = replay(recording, link, args.frames, source=str(args.recording))
    print(format_report(report))
    if args.json:
        write_json(args.json, report.as_dict())
        print(f"wrote {args.json}")
    return 0 if report.ok else 1
