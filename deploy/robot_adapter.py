"""Robot adapter template: a differential-drive robot with a USB camera, speaking mbcx protocol v1
to the controller (`docs/protocol.md`). Copy it, fill in the places marked `TODO(robot)`, run it on
the robot next to the controller:

    python -m controller --timing realtime --memory /var/lib/mbcx/memory.npz &      # or the systemd unit
    python deploy/robot_adapter.py --connect tcp/127.0.0.1:7447 --goal 3.0 0.0 --camera 0
    python deploy/robot_adapter.py --fake-camera ...     # no camera: synthetic images (bench test)
    python deploy/robot_adapter.py --record run.mcap ... # record the run; replay it at a desk with
                                                         #   python -m protocol.replay run.mcap

It needs `protocol` (installed with the controller: `pip install mbcx`, or run from the repo) and
OpenCV, nothing of the simulator. What it does per trial (`protocol.robot_link.run_realtime_trial`):
capture a frame and the odometry at 30 Hz, publish it, apply at mid-period the newest command whose
seq is newer than the last applied, and stop the motors when no fresh command came for 200 ms
(deadman) or when the controller vanishes: the simulator's body follows the same gate
(`protocol.realtime_gate`).

Only the velocity motor is implemented (linear, angular in [-1, 1] scaled by `max_linear`,
`max_angular`); the discrete actions (forward 0.25 m, turn 10°) would need motion primitives that
span several ticks.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
import threading
import time
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from protocol.bumpers import BUMPER_LAYOUTS, bumper_layout, pressed_push, pressed_zones
from protocol.capture import Capture
from protocol.declared_senses import DeclaredSenses
from protocol.helpers.cli_errors import OneLineParser, add_debug_option, add_renamed_option, run_main
from protocol.messages import CONTROL_HZ, SUCCESS_RADIUS, Collision, Command, EpisodeStart, TrialEnd, TrialStart
from protocol.motors import VELOCITY_MODE
from protocol.realtime_gate import RealtimeResult
from protocol.robot_link import RobotLink, RobotLinkSettings, run_realtime_trial
from protocol.transport import ZenohSettings

log = logging.getLogger("robot_adapter")


@dataclass(frozen=True)
class RobotSettings:
    """TODO(robot): your robot's figures."""

    wheel_base: float = 0.30  # [m] distance between the wheels' contact points
    max_linear: float = 0.30  # [m/s] forward speed at linear = 1
    max_angular: float = 1.5  # [rad/s] turn rate at angular = 1 (CCW positive)
    width: int = 64  # [px] frame sent to the controller (it resizes anyway; 64x64 is the default)
    height: int = 64  # [px]
    rate_hz: float = CONTROL_HZ  # [Hz] capture and control rate
    deadman_s: float = 0.2  # [s] stop the motors when no fresh command came for this long
    bumper_layout: str = "kobuki"  # your bumper's zones (protocol/bumpers.py): "kobuki" (3) | "create3" (5)
    heading_source: str | None = None  # what turns your odometry's heading: "wheels" | "gyro"; None: not said
    camera_delay_frames: int | None = None  # frames between capture and the frame that carries it, if measured

    def __post_init__(self) -> None:
        if self.wheel_base <= 0 or self.max_linear <= 0 or self.max_angular <= 0:
            raise ValueError("wheel_base, max_linear, max_angular: expected > 0")
        zoned = [name for name, layout in BUMPER_LAYOUTS.items() if not layout.continuous]
        if self.bumper_layout not in zoned:
            raise ValueError(f"bumper_layout: expected one of {zoned} (a bumper's zones), got {self.bumper_layout!r}")
        self.senses()  # checks heading_source and camera_delay_frames

    def senses(self) -> DeclaredSenses:
        """What this robot declares with `episode_start` (docs/protocol.md §3): its pose is odometry."""
        return DeclaredSenses(pose="odometry", heading=self.heading_source, bumpers=self.bumper_layout,
                              camera_delay_frames=self.camera_delay_frames)


# --- sensors ----------------------------------------------------------------------------------


class UsbCamera:
    """Frames from a USB camera through OpenCV, as RGB uint8 (height, width, 3)."""

    def __init__(self, index: int | str, settings: RobotSettings) -> None:
        import cv2

        self._cv2 = cv2
        self.settings = settings
        self.capture = cv2.VideoCapture(index)
        if not self.capture.isOpened():
            raise RuntimeError(f"camera {index!r}: cannot be opened (is it plugged in? try --camera 1, or --fake-camera)")
        # TODO(robot): a small capture size keeps USB bandwidth and latency low; some cameras need MJPG.
        self.capture.set(cv2.CAP_PROP_FRAME_WIDTH, 160)
        self.capture.set(cv2.CAP_PROP_FRAME_HEIGHT, 120)
        self.capture.set(cv2.CAP_PROP_BUFFERSIZE, 1)  # newest frame, not a queued old one

    def read(self) -> np.ndarray:
        ok, bgr = self.capture.read()
        if not ok:
            raise RuntimeError("camera: no frame (unplugged?)")
        small = self._cv2.resize(bgr, (self.settings.width, self.settings.height), interpolation=self._cv2.INTER_AREA)
        return self._cv2.cvtColor(small, self._cv2.COLOR_BGR2RGB)

    def close(self) -> None:
        self.capture.release()


class SyntheticCamera:
    """No camera: vertical stripes that shift with the heading, so views change as the robot turns."""

    def __init__(self, settings: RobotSettings, heading=lambda: 0.0) -> None:
        self.settings, self.heading = settings, heading
        self._columns = np.arange(settings.width)

    def read(self) -> np.ndarray:
        s = self.settings
        phase = self.heading() * s.width / (math.pi / 2)
        stripes = (np.sin((self._columns + phase) * 2 * math.pi / 16) > 0).astype(np.uint8)
        row = np.stack([60 + 150 * stripes, 90 + 60 * stripes, 200 - 120 * stripes], axis=-1)
        image = np.repeat(row[None, :, :], s.height, axis=0)
        image[s.height // 2:] //= 2  # a darker floor
        return image.astype(np.uint8)

    def close(self) -> None:
        pass


class Odometry:
    """Pose in the odometry (world) frame of the episode.

    TODO(robot): read your wheel encoders (or the motor controller's odometry) in `update`. This
    placeholder integrates the commanded wheel speeds (dead reckoning without slip), which is
    enough for a bench test with the wheels off the ground.
    """

    def __init__(self) -> None:
        self.x = self.y = self.heading = 0.0
        self._last = time.monotonic()

    def reset(self, x: float = 0.0, y: float = 0.0, heading: float = 0.0) -> None:
        self.x, self.y, self.heading = x, y, heading
        self._last = time.monotonic()

    def update(self, left_mps: float, right_mps: float, wheel_base: float) -> None:
        now = time.monotonic()
        dt, self._last = now - self._last, now
        v, w = (left_mps + right_mps) / 2, (right_mps - left_mps) / wheel_base
        self.heading = math.remainder(self.heading + w * dt, math.tau)
        self.x += v * dt * math.cos(self.heading)
        self.y += v * dt * math.sin(self.heading)


class Bumpers:
    """The bump switches, as zones of a named layout (`protocol/bumpers.py`, docs/senses.md).

    TODO(robot): read your switches (GPIO, the base's sensor packet, ...) in `read`, returning the
    `signal` of every zone pressed now: for `kobuki` the `kobuki_msgs/BumperEvent` constants (LEFT 0,
    CENTER 1, RIGHT 2), for `create3` the hazard frame ids (`bump_left` ... `bump_right`).

    A bumper tells which zones are pressed, not where on them nor how hard: the frame carries
    their centre as the push direction (pointing away from the obstacle, world frame: heading +
    zone centre + π, docs/protocol.md §3) and force 0.
    """

    def __init__(self, layout: str = "kobuki") -> None:
        self.layout = bumper_layout(layout)
        if self.layout.continuous:
            raise ValueError(f"bumpers: layout {layout!r} has no zones; a bumper's layout has (kobuki, create3)")

    def read(self) -> set[int | str]:
        return set()

    def collision(self, heading: float) -> Collision:
        return zones_collision(self.layout.name, self.read(), heading)


def zones_collision(layout: str, pressed: set[int | str], heading: float) -> Collision:
    """The collision of one frame from the zones pressed (their `signal`s in `layout`) and the
    odometry's heading [rad]; no zone pressed: no collision. ValueError naming an unknown signal."""
    zones = pressed_zones(bumper_layout(layout), pressed)
    if not zones:
        return Collision(hit=False)
    return Collision(hit=True, direction=pressed_push(zones, heading), force=0.0)


class Motors:
    """TODO(robot): your motor driver (serial to a motor controller, PWM, a CAN bus, ...).

    `set_wheels` receives wheel speeds in m/s; `stop` must stop the robot at once (it is called by
    the deadman, on a vanished controller and at exit).
    """

    def __init__(self) -> None:
        self.left = self.right = 0.0  # [m/s] what was last commanded

    def set_wheels(self, left_mps: float, right_mps: float) -> None:
        self.left, self.right = left_mps, right_mps  # TODO(robot): send to the driver

    def stop(self) -> None:
        self.set_wheels(0.0, 0.0)


# --- the robot as the protocol sees it ------------------------------------------------------------


class DiffDriveRobot:
    """Camera + odometry + bumpers in (`capture`), motors out (`drive`)."""

    def __init__(self, settings: RobotSettings, camera, odometry: Odometry, bumpers: Bumpers, motors: Motors) -> None:
        self.settings, self.camera, self.odometry, self.bumpers, self.motors = settings, camera, odometry, bumpers, motors
        self.collisions = 0
        self.path_length = 0.0

    def capture(self) -> Capture:
        o = self.odometry
        x0, y0 = o.x, o.y
        o.update(self.motors.left, self.motors.right, self.settings.wheel_base)
        self.path_length += math.hypot(o.x - x0, o.y - y0)
        collision = self.bumpers.collision(o.heading)
        self.collisions += collision.hit
        return Capture(image=self.camera.read(), x=o.x, y=o.y, heading=o.heading, collision=collision)

    def drive(self, command: Command | None) -> None:
        s = self.settings
        if command is None or command.action == "stop" or command.mode != VELOCITY_MODE:
            self.motors.stop()
            return
        v = command.linear * s.max_linear
        w = command.angular * s.max_angular
        self.motors.set_wheels(v - w * s.wheel_base / 2, v + w * s.wheel_base / 2)


# --- episode loop ---------------------------------------------------------------------------------


def run_episode(link: RobotLink, robot: DiffDriveRobot, goal: tuple[float, float], trials: int, max_frames: int,
                success_radius: float = SUCCESS_RADIUS, agent: dict | None = None,
                stop: threading.Event | None = None, senses: DeclaredSenses | None = None) -> list[RealtimeResult]:
    """EpisodeStart (declaring `senses`), then `trials` trials in real time, each ended with TrialEnd."""
    s = robot.settings
    episode_id = f"robot-{int(time.time())}"
    link.control(EpisodeStart(episode_id=episode_id, goal=goal, success_radius=success_radius,
                              max_frames=max_frames, motor="velocity", agent=agent, senses=senses))
    results = []
    for trial in range(1, trials + 1):
        # TODO(robot): bring the robot back to its start pose between trials (by hand or by driving),
        # and reset the odometry there, so every trial starts at the same place of the episode frame.
        robot.odometry.reset()
        robot.collisions, robot.path_length = 0, 0.0
        link.control(TrialStart(episode_id=episode_id, trial=trial))
        result = run_realtime_trial(link, robot.capture, robot.drive, max_frames, rate_hz=s.rate_hz,
                                    deadman_s=s.deadman_s, should_stop=stop.is_set if stop else None)
        robot.motors.stop()
        results.append(result)
        distance = math.hypot(robot.odometry.x - goal[0], robot.odometry.y - goal[1])
        outcome = ("success" if result.ended_by == "stop" and distance <= success_radius
                   else "timeout" if result.ended_by == "max_frames" else "aborted")
        log.info("trial %d: %s (%s), %d frames, %d commands applied, %d deadman stops", trial, outcome,
                 result.ended_by, result.frames, result.commands_applied, result.deadman_stops)
        if not link.controller.present:
            break
        link.control(TrialEnd(episode_id=episode_id, trial=trial, outcome=outcome, frames=result.frames,
                              path_length=robot.path_length, collisions=robot.collisions,
                              reason=result.ended_by))
        if stop is not None and stop.is_set():
            break
    return results


def main(argv: list[str] | None = None, stop: threading.Event | None = None) -> int:
    p = OneLineParser(prog="robot_adapter.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_renamed_option(p, "--robot-id", "--robot", default="robot0", help="robot id: keys under mbcx/<robot>/")
    p.add_argument("--connect", action="append", default=None, help="controller endpoint (default tcp/127.0.0.1:7447)")
    p.add_argument("--listen", action="append", default=[])
    p.add_argument("--zenoh-config", default=None, help="a json5 Zenoh config (see deploy/zenoh/)")
    p.add_argument("--allow-remote", action="store_true")
    p.add_argument("--camera", default="0", help="OpenCV camera index or device path")
    p.add_argument("--fake-camera", action="store_true", help="synthetic images instead of a camera")
    p.add_argument("--goal", type=float, nargs=2, default=(2.0, 0.0), metavar=("X", "Y"), help="[m] odometry frame")
    p.add_argument("--radius", type=float, default=SUCCESS_RADIUS, help="[m] success radius")
    p.add_argument("--trials", type=int, default=1)
    p.add_argument("--frames", type=int, default=900, help="max frames per trial (30 s at 30 Hz)")
    p.add_argument("--agent", default=None, help='agent settings as JSON, e.g. \'{"variant": "full"}\'')
    p.add_argument("--record", type=Path, default=None, help="record the run to this MCAP file")
    p.add_argument("--log-level", default="INFO")
    add_debug_option(p)
    args = p.parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), stream=sys.stderr,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    settings = RobotSettings()
    connect = tuple(args.connect) if args.connect is not None else (() if args.listen else ("tcp/127.0.0.1:7447",))
    zenoh = ZenohSettings(connect=connect, listen=tuple(args.listen), config_file=args.zenoh_config,
                          allow_remote=args.allow_remote)
    odometry, motors = Odometry(), Motors()
    camera = (SyntheticCamera(settings, heading=lambda: odometry.heading) if args.fake_camera
              else UsbCamera(int(args.camera) if args.camera.isdigit() else args.camera, settings))
    robot = DiffDriveRobot(settings, camera, odometry, Bumpers(settings.bumper_layout), motors)
    try:
        with ExitStack() as stack:
            link = stack.enter_context(RobotLink(RobotLinkSettings(robot_id=args.robot_id, zenoh=zenoh)))
            if args.record:
                from protocol.recording import McapRecorder

                recorder = stack.enter_context(McapRecorder(args.record, args.robot_id, {"body": "robot_adapter",
                                                                                      "timing": "realtime",
                                                                                      "motor": "velocity"}))
                link.taps.append(recorder.tap)
                recorder.subscribe(link.session, link.keys.telemetry)
            link.wait_for_controller()
            results = run_episode(link, robot, tuple(args.goal), args.trials, args.frames, args.radius,
                                  json.loads(args.agent) if args.agent else None, stop, settings.senses())
    finally:
        motors.stop()
        camera.close()
    print(json.dumps([{"frames": r.frames, "commands_applied": r.commands_applied, "applied": r.applied,
                       "deadman_stops": r.deadman_stops, "late_ticks": r.late_ticks, "ended_by": r.ended_by}
                      for r in results]))
    return 0


if __name__ == "__main__":
    sys.exit(run_main("robot_adapter.py", main))
