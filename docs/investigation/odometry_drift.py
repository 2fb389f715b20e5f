"""Where the odometry's error comes from (docs/senses.md, "What the senses do to the model"): the full
model's first trial on one episode of every scene, with wheel odometry and no error of its own
(`dead_reckoning`, gyro heading, no drift), sliding on (Habitat's default) and off (the bump sensor
stops the robot), against the true pose (and the model given the true pose, for reference). Per trial: the reported position's final error, the
sideways travel no wheel sees (the part of each step across the heading), success and collisions.

    .venv/bin/python -m docs.investigation.odometry_drift --out docs/results-data/senses/odometry_drift.json
"""

from __future__ import annotations

import math
import statistics
import sys
from pathlib import Path

from protocol.helpers.atomic_files import write_json
from protocol.motors import DEFAULT_MOTOR, DISCRETE_MODE, motor_kind
from protocol.helpers.cli_errors import OneLineParser, run_main
from simhost.experiments.bench import select_episodes
from simhost.experiments.jobs import RunSpec, job_from_episode, make_body, plan_for
from simhost.senses.actuation import ActuationSettings
from simhost.senses.odometry import OdometrySettings, wheel_motion
from simhost.senses.settings import SenseSettings
from simhost.task.episode_runner import run_episode
from simhost.task.tasks import task_named
from simhost.transport.inproc import InprocLink
from simhost.world.camera import CameraSettings
from simhost.world.engine import WorldSettings
from simhost.world.motors import sim_motor, sim_motor_names
from simhost.world.sim_body import SimBodySettings

ODOMETRY = OdometrySettings(pose="dead_reckoning", heading="gyro")
SETTINGS = {
    "ideal (true pose)": SenseSettings(),
    "sliding on": SenseSettings(odometry=ODOMETRY),
    "sliding off": SenseSettings(odometry=ODOMETRY, actuation=ActuationSettings(sliding=False)),
}


def unseen_travel(path: list[tuple[float, float]], headings: list[float]) -> float:
    """[m] the sum over steps of the true displacement across the heading (what wheels cannot see)."""
    total = 0.0
    for (x0, y0), (x1, y1), h0, h1 in zip(path, path[1:], headings, headings[1:]):
        forward, turn = wheel_motion((x0, y0, h0), (x1, y1, h1))
        total += math.sqrt(max(0.0, (x1 - x0) ** 2 + (y1 - y0) ** 2 - forward ** 2))
    return total


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m docs.investigation.odometry_drift", description=__doc__)
    p.add_argument("--motor", default=DEFAULT_MOTOR, choices=sim_motor_names())
    p.add_argument("--size", type=int, default=64)
    p.add_argument("--renderer", choices=("gl", "tiny"), default="gl")
    p.add_argument("--out", type=Path, default=Path("results/odometry_drift.json"))
    argv = sys.argv[1:] if argv is None else argv
    args = p.parse_args(argv)
    episodes = select_episodes((args.motor,), None, None, per_scene=1)
    task = task_named(sim_motor(args.motor).task)
    run = RunSpec("full", {"variant": "full"}, max_trials=1, stop_when_learnt=False)
    rows = []
    for name, senses in SETTINGS.items():
        if motor_kind(args.motor).mode != DISCRETE_MODE and name == "sliding off":  # sliding is the discrete robot's
            continue
        body = SimBodySettings(motor=args.motor, camera=CameraSettings(args.size, args.size), senses=senses,
                               world=WorldSettings(renderer=args.renderer))
        for episode in episodes:
            job = job_from_episode(episode, "bench", (run,), task, body)
            body_instance = make_body(job)
            try:
                with InprocLink() as link:
                    record = run_episode(link, body_instance, plan_for(job, run))[0]
            finally:
                body_instance.close()  # type: ignore[attr-defined]
            (x, y), (ox, oy, _) = record.path[-1], record.odometry[-1]
            rows.append({"senses": name, "episode": episode.episode_id, "success": record.outcome == "success",
                         "collisions": record.collisions, "frames": record.frames,
                         "final_error_m": round(math.hypot(ox - x, oy - y), 4),
                         "unseen_travel_m": round(unseen_travel(record.path, record.headings), 4)})
            print(rows[-1], flush=True)
    summary = {name: {"episodes": len(mine), "sr": statistics.fmean(r["success"] for r in mine),
                      "collisions": statistics.fmean(r["collisions"] for r in mine),
                      "final_error_m_median": statistics.median(r["final_error_m"] for r in mine),
                      "unseen_travel_m_median": statistics.median(r["unseen_travel_m"] for r in mine)}
               for name in SETTINGS if (mine := [r for r in rows if r["senses"] == name])}
    write_json(args.out, {"command": "python -m docs.investigation.odometry_drift " + " ".join(argv),
                          "motor": args.motor, "size": args.size, "summary": summary, "trials": rows}, newline=True)
    for name, s in summary.items():
        print(f"{name}: SR {s['sr']:.3f}, collisions {s['collisions']:.1f}, final odometry error median"
              f" {s['final_error_m_median']:.2f} m, unseen sideways travel median {s['unseen_travel_m_median']:.2f} m")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_main("odometry_drift", main))
