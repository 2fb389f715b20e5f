"""The ROS 2 adapter: a process that joins a ROS 2 graph running rmw_zenoh, as a node of its own,
and is the body of protocol v1 for the controller. No ROS is installed or imported: it speaks
rmw_zenoh's wire format (`rmw_zenoh.py`) with CDR from `rosbags` (`ros_messages.py`).

    camera /camera/image_raw (sensor_msgs/msg/Image) ─┐
    odometry /odom (nav_msgs/msg/Odometry)           ─┼─> Frame at 30 Hz ─> controller
    bumper (settings.bumpers: topic, type, layout)   ─┘
    /cmd_vel (geometry_msgs/msg/Twist) <── linear·v_max, angular·ω_max <── Command

The bumper is a push vector (`geometry_msgs/msg/Vector3Stamped`, one message a bump), a Kobuki's
`kobuki_ros_interfaces/msg/BumperEvent` or a Create 3's `irobot_create_msgs/msg/HazardDetectionVector`;
with a zoned layout (protocol/bumpers.py) the frame reports the pressed zones' centre as the push
direction, turned into the episode frame with the odometry's heading, and no force.

Two Zenoh sessions: one in the ROS graph (a client of the rmw_zenoh router, `rmw_zenohd`, on
tcp/127.0.0.1:7447 by default) and the controller link (`protocol.robot_link`). The controller's
own default port is also 7447: give it another (`--listen tcp/127.0.0.1:7448`).

Zenoh callbacks decode and check every ROS message (a bad one is counted by topic and field and
dropped, never raised) and keep the newest; the real-time loop (`run_realtime_trial`, the same as
the robot adapter template's and the simulator's: `protocol.realtime_gate`) takes the newest image
and pose at each tick, and publishes a Twist each period at mid-period, a zero Twist when the
deadman fires or the controller says stop.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import signal
import sys
import threading
import time
from collections import deque
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import zenoh

from deploy.ros2.bumper_state import PressedSignals
from deploy.ros2.config import RosAdapterSettings
from deploy.ros2.rmw_zenoh import (DEFAULT_QOS, PUBLISHER, SENSOR_QOS, SUBSCRIPTION, NodeName, Qos, RosInputError,
                                   decode_attachment, encode_attachment, gid, topic_key)
from deploy.ros2.ros_messages import (BUMPER_EVENT, HAZARD_DETECTION_VECTOR, IMAGE, ODOMETRY, TWIST, BumperChange,
                                      Pose2D, Push, decode_bumper_event, decode_collision, decode_hazards,
                                      decode_image, decode_odometry, encode_twist, type_hash)
from deploy.robot_adapter import run_episode
from protocol.bumpers import bumper_layout, contact_bearing, pressed_push, pressed_zones
from protocol.capture import Capture
from protocol.helpers.atomic_files import write_json
from protocol.helpers.cli_errors import OneLineParser, UsageError, add_debug_option, add_renamed_option
from protocol.codec import decode
from protocol.errors import ProtocolError
from protocol.helpers.measurement import percentiles
from protocol.messages import SUCCESS_RADIUS, Collision, Command, Frame
from protocol.motors import VELOCITY_MODE
from protocol.rejects import RejectCounter
from protocol.robot_link import RobotLink, RobotLinkSettings
from protocol.transport import AddressError, ZenohSettings, declare_alive, open_session

log = logging.getLogger("ros2_adapter")

ROS_ROUTER = "tcp/127.0.0.1:7447"  # rmw_zenohd's default listen port
CONTROLLER = "tcp/127.0.0.1:7448"  # the controller started with --listen on this one
FIGURES_KEPT = 100_000  # samples kept per figure (about an hour at 30 Hz)


@dataclass(frozen=True)
class Entity:
    """One publisher or subscription of the adapter's node, as the ROS graph sees it."""

    kind: str  # PUBLISHER | SUBSCRIPTION
    entity_id: int
    topic: str  # fully qualified
    ros_type: str
    type_hash: str
    qos: Qos

    def key(self, domain_id: int) -> str:
        return topic_key(domain_id, self.topic, self.ros_type, self.type_hash)


def entities(settings: RosAdapterSettings) -> dict[str, Entity]:
    """The node's four entities, by role. Entity ids are unique within the node (rmw_zenoh numbers
    them per context; any unique ids do)."""
    s, h = settings, (lambda t: type_hash(t, settings.distro))
    return {
        "camera": Entity(SUBSCRIPTION, 1, s.topic("camera_topic"), IMAGE, h(IMAGE), SENSOR_QOS),
        "odom": Entity(SUBSCRIPTION, 2, s.topic("odom_topic"), ODOMETRY, h(ODOMETRY), DEFAULT_QOS),
        # the Create 3 publishes its hazards periodically, as sensor data; the other two are one message an event
        "collision": Entity(SUBSCRIPTION, 3, s.topic("bumpers"), s.bumpers.type, h(s.bumpers.type),
                            SENSOR_QOS if s.bumpers.type == HAZARD_DETECTION_VECTOR else DEFAULT_QOS),
        "cmd_vel": Entity(PUBLISHER, 4, s.topic("cmd_vel_topic"), TWIST, h(TWIST), DEFAULT_QOS),
    }


def decode_sample(role: str, payload: bytes, attachment: bytes | None, settings: RosAdapterSettings):
    """The checked content of one sample on the topic of `role` ("camera": an image array, "odom":
    a Pose2D, "collision": by the bumper's type a Push, a BumperChange or the frozenset of the
    zones pressed) and its attachment; RosInputError naming the field otherwise."""
    checked = decode_attachment(attachment)
    if role == "camera":
        return decode_image(payload, settings.distro), checked
    if role == "odom":
        return decode_odometry(payload, settings.distro), checked
    if role == "collision":
        bumpers = settings.bumpers
        signals = tuple(zone.signal for zone in bumper_layout(bumpers.layout).zones)
        if bumpers.type == BUMPER_EVENT:
            return decode_bumper_event(payload, settings.distro, signals), checked
        if bumpers.type == HAZARD_DETECTION_VECTOR:
            return decode_hazards(payload, settings.distro, signals), checked
        return decode_collision(payload, settings.distro, (settings.base_frame, settings.odom_frame)), checked
    raise ValueError(f"role: expected 'camera', 'odom' or 'collision', got {role!r}")


@dataclass
class Newest:
    """The newest good message of one topic."""

    value: object = None
    stamp_ns: int = 0  # [ns] source timestamp from the attachment (publisher's system clock)
    arrived: float = -math.inf  # [s] monotonic arrival
    received: int = 0  # good messages


class SensorsAbsent(RuntimeError, UsageError):
    """No image or odometry came within the sensor timeout: one line naming the topics."""


class RosGraph:
    """The adapter's node in the ROS 2 graph: `with RosGraph(settings, zenoh_settings) as ros:`
    declares the node, its subscriptions and its /cmd_vel publisher (data keys and liveliness
    tokens as rmw_zenoh writes them), and keeps the newest image and pose, the push vectors not yet
    taken and the bumper zones pressed (`PressedSignals`)."""

    def __init__(self, settings: RosAdapterSettings, zenoh_settings: ZenohSettings,
                 wait_router_s: float = 60.0) -> None:
        self.settings = settings
        self.zenoh_settings = zenoh_settings
        self.wait_router_s = wait_router_s  # [s] for the rmw_zenoh router; 0: for ever
        self.entities = entities(settings)
        self.rejects = RejectCounter(log)
        self._lock = threading.Condition()
        self.image, self.pose = Newest(), Newest()
        self._pushes: list[tuple[float, str]] = []  # push vectors not yet taken: (direction, frame_id)
        self._pressed = PressedSignals()  # zones named by BumperEvent / HazardDetectionVector messages
        self.collisions_received = 0  # good messages on the bumper's topic
        self.cmd_vel_sent = 0
        self.tokens: list[str] = []

    def __enter__(self) -> "RosGraph":
        s = self.settings
        self.session = open_when_router_listens(self.zenoh_settings, self.wait_router_s)
        self.node = NodeName(s.domain_id, str(self.session.info.zid()), 0, s.namespace, s.node_name)
        self._declared: list = []
        self.tokens = [self.node.node_token()]
        for role, e in self.entities.items():
            self.tokens.append(self.node.entity_token(e.kind, e.entity_id, e.topic, e.ros_type, e.type_hash, e.qos))
        callbacks = {"camera": self._on_image, "odom": self._on_odom, "collision": self._on_collision}
        for role, callback in callbacks.items():
            self._declared.append(self.session.declare_subscriber(self.entities[role].key(s.domain_id), callback))
        cmd = self.entities["cmd_vel"]
        self._cmd_pub = self.session.declare_publisher(cmd.key(s.domain_id), express=True,
                                                       reliability=zenoh.Reliability.RELIABLE)
        self._cmd_gid = gid(self.tokens[1 + list(self.entities).index("cmd_vel")])
        self._cmd_seq = 0
        self._token_handles = [declare_alive(self.session, token) for token in self.tokens]
        return self

    def __exit__(self, *exc: object) -> None:
        for handle in self._token_handles:
            handle.undeclare()
        for sub in self._declared:
            sub.undeclare()
        self._cmd_pub.undeclare()
        self.session.close()

    # --- in: Zenoh callbacks (decode, check, keep the newest; never raise) -----------------------

    def _take(self, role: str, sample: zenoh.Sample):
        """Decode one sample of `role`; on bad input count it under its topic and field, return None."""
        topic = self.entities[role].topic
        try:
            attachment = sample.attachment.to_bytes() if sample.attachment is not None else None
            value, checked = decode_sample(role, sample.payload.to_bytes(), attachment, self.settings)
        except RosInputError as exc:
            with self._lock:
                self.rejects.reject(topic, exc.field, str(exc))
            return None, 0
        except Exception as exc:  # noqa: BLE001 - a hostile message must never kill the callback thread
            with self._lock:
                self.rejects.reject(topic, "<unexpected>", f"{type(exc).__name__}: {exc}")
            return None, 0
        return value, checked.source_timestamp_ns

    def _keep(self, newest: Newest, value: object, stamp_ns: int) -> None:
        with self._lock:
            newest.value, newest.stamp_ns, newest.arrived = value, stamp_ns, time.monotonic()
            newest.received += 1
            self._lock.notify_all()

    def _on_image(self, sample: zenoh.Sample) -> None:
        image, stamp = self._take("camera", sample)
        if image is not None:
            self._keep(self.image, image, stamp)

    def _on_odom(self, sample: zenoh.Sample) -> None:
        pose, stamp = self._take("odom", sample)
        if pose is not None:
            self._keep(self.pose, pose, stamp)

    def _on_collision(self, sample: zenoh.Sample) -> None:
        bump, _ = self._take("collision", sample)
        if bump is None:
            return
        with self._lock:
            if isinstance(bump, Push):
                self._pushes.append((bump.direction, bump.frame_id))
                del self._pushes[:-64]  # a flood of bumps keeps only the newest
            elif isinstance(bump, BumperChange):
                self._pressed.change(bump.signal, bump.pressed)
            else:
                self._pressed.replace(bump)
            self.collisions_received += 1

    # --- for the loop ------------------------------------------------------------------------------

    def newest(self) -> tuple[Newest, Pose2D | None, list[tuple[float, str]]]:
        """(a copy of the newest image's record, the newest pose, collision events since the last call)."""
        with self._lock:
            pushes, self._pushes = self._pushes, []
            image = Newest(self.image.value, self.image.stamp_ns, self.image.arrived, self.image.received)
            return image, self.pose.value, pushes

    def take_pressed(self) -> frozenset[int | str]:
        """The bumper zones (their signals) pressed now or since the last call (`PressedSignals.take`)."""
        with self._lock:
            return self._pressed.take()

    def wait_for_sensors(self, timeout_s: float) -> None:
        """Block until an image and a pose have come; SensorsAbsent naming what is missing and where."""
        deadline = time.monotonic() + timeout_s
        with self._lock:
            while self.image.value is None or self.pose.value is None:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    missing = [f"{self.entities[r].topic} ({self.entities[r].key(self.settings.domain_id)})"
                               for r, n in (("camera", self.image), ("odom", self.pose)) if n.value is None]
                    raise SensorsAbsent(
                        f"no message on {', '.join(missing)} within {timeout_s:g} s (ROS side: {self.zenoh_settings.mode}"
                        f" {list(self.zenoh_settings.connect)}; rejected so far: {self.rejects.as_dict() or 'none'})")
                self._lock.wait(min(remaining, 0.5))

    def publish_twist(self, linear_x: float, angular_z: float) -> None:
        """One Twist on /cmd_vel with rmw_zenoh's attachment (sequence number from 1)."""
        self._cmd_seq += 1
        attachment = encode_attachment(self._cmd_seq, time.time_ns(), self._cmd_gid)
        self._cmd_pub.put(encode_twist(linear_x, angular_z, self.settings.distro), attachment=attachment)
        self.cmd_vel_sent += 1

    def counts(self) -> dict:
        with self._lock:
            return {"received": {self.entities["camera"].topic: self.image.received,
                                 self.entities["odom"].topic: self.pose.received,
                                 self.entities["collision"].topic: self.collisions_received},
                    "rejected": self.rejects.as_dict(), "cmd_vel_sent": self.cmd_vel_sent}


# --- the robot as `deploy.robot_adapter.run_episode` sees it ------------------------------------------


class EpisodeOdometry:
    """The ROS odometry seen from the pose where the trial started (`reset`): x forward, y left,
    as the robot adapter template's odometry (the goal is given in this frame)."""

    def __init__(self, ros: RosGraph) -> None:
        self._ros = ros
        self._origin = Pose2D(0.0, 0.0, 0.0)
        self.x = self.y = self.heading = 0.0

    def reset(self) -> None:
        with self._ros._lock:
            pose = self._ros.pose.value
        self._origin = pose if pose is not None else Pose2D(0.0, 0.0, 0.0)
        self.x = self.y = self.heading = 0.0

    def update(self, pose: Pose2D) -> None:
        o = self._origin
        dx, dy = pose.x - o.x, pose.y - o.y
        c, s = math.cos(-o.yaw), math.sin(-o.yaw)
        self.x, self.y = c * dx - s * dy, s * dx + c * dy
        self.heading = math.remainder(pose.yaw - o.yaw, math.tau)

    def to_episode_frame(self, direction_odom: float) -> float:
        return math.remainder(direction_odom - self._origin.yaw, math.tau)


@dataclass
class Figures:
    """What the adapter measures while it runs (all on this computer's clocks)."""

    frame_out_ns: dict[int, int] = field(default_factory=dict)  # seq -> perf_counter_ns at publish
    image_stamp_ns: dict[int, int] = field(default_factory=dict)  # seq -> ROS source stamp of its image
    rtt_ms: deque = field(default_factory=lambda: deque(maxlen=FIGURES_KEPT))  # frame -> its command
    ros_latency_ms: deque = field(default_factory=lambda: deque(maxlen=FIGURES_KEPT))  # image stamp -> its Twist
    twist_at: deque = field(default_factory=lambda: deque(maxlen=FIGURES_KEPT))  # [s] monotonic, each Twist
    stale_images: int = 0  # ticks whose newest image was older than two periods


class RosRobot:
    """Camera, odometry and bumps from the ROS graph in (`capture`), /cmd_vel out (`drive`)."""

    def __init__(self, ros: RosGraph) -> None:
        self.ros = ros
        self.settings = ros.settings
        self.odometry = EpisodeOdometry(ros)
        self.motors = self  # run_episode calls robot.motors.stop()
        self.collisions = 0
        self.path_length = 0.0
        self.figures = Figures()
        self._lock = threading.Lock()
        self._last_stamp = 0
        self._driven_seq = -1

    # taps on the controller link: frame out, command in (for the round trip and the latency)
    def tap(self, key: str, payload: bytes, direction: str, t_ns: int) -> None:
        kind = key.rsplit("/", 1)[-1]
        try:
            if kind == "frame" and direction == "out":
                seq = decode(payload, Frame).seq
                with self._lock:
                    self.figures.frame_out_ns[seq] = t_ns
                    self.figures.image_stamp_ns[seq] = self._last_stamp
                    for old in [k for k in self.figures.frame_out_ns if k < seq - 300]:
                        self.figures.frame_out_ns.pop(old, None)
                        self.figures.image_stamp_ns.pop(old, None)
            elif kind == "cmd" and direction == "in":
                seq = decode(payload, Command).seq
                with self._lock:
                    sent = self.figures.frame_out_ns.pop(seq, None)
                    if sent is not None:
                        self.figures.rtt_ms.append((t_ns - sent) / 1e6)
        except ProtocolError:
            pass  # the link counts bad commands itself

    def capture(self) -> Capture:
        newest, pose, pushes = self.ros.newest()
        s, image = self.settings, newest.value
        if image.shape[:2] != (s.height, s.width):
            image = cv2.resize(image, (s.width, s.height), interpolation=cv2.INTER_AREA)
        o = self.odometry
        x0, y0 = o.x, o.y
        o.update(pose)
        self.path_length += math.hypot(o.x - x0, o.y - y0)
        collision = self._collision(pushes, pose)
        self.collisions += collision.hit
        with self._lock:
            if time.monotonic() - newest.arrived > 2.0 / s.rate_hz:
                self.figures.stale_images += 1
            self._last_stamp = newest.stamp_ns
        return Capture(image=image, x=o.x, y=o.y, heading=o.heading, collision=collision)

    def _collision(self, pushes: list[tuple[float, str]], pose: Pose2D) -> Collision:
        """This frame's collision: with the `continuous` layout the newest push vector as it is (in
        the episode frame); with zones, the zones pressed (by the bumper's messages, or by the
        bearing of each push vector: none outside the bumper's arc) reported by their centre."""
        s, o = self.settings, self.odometry
        layout = bumper_layout(s.bumpers.layout)
        if layout.continuous:
            if not pushes:
                return Collision(hit=False)
            direction, frame_id = pushes[-1]
            odom_direction = direction + pose.yaw if frame_id == s.base_frame else direction
            return Collision(hit=True, direction=o.to_episode_frame(odom_direction), force=0.0)
        signals = set(self.ros.take_pressed())
        for direction, frame_id in pushes:
            zone = layout.zone_of(contact_bearing(direction, 0.0 if frame_id == s.base_frame else pose.yaw))
            if zone is not None:
                signals.add(zone.signal)
        zones = pressed_zones(layout, signals)
        if not zones:
            return Collision(hit=False)
        return Collision(hit=True, direction=pressed_push(zones, o.heading), force=0.0)

    def drive(self, command: Command | None) -> None:
        s = self.settings
        if command is None or command.action == "stop" or command.mode != VELOCITY_MODE:
            self.ros.publish_twist(0.0, 0.0)
        else:
            self.ros.publish_twist(command.linear * s.max_linear, command.angular * s.max_angular)
        now_ns = time.time_ns()
        with self._lock:
            self.figures.twist_at.append(time.monotonic())
            if command is not None and command.seq > self._driven_seq:
                self._driven_seq = command.seq
                stamp = self.figures.image_stamp_ns.get(command.seq)
                if stamp:
                    self.figures.ros_latency_ms.append((now_ns - stamp) / 1e6)

    def stop(self) -> None:
        self.ros.publish_twist(0.0, 0.0)


# --- figures and the command line -----------------------------------------------------------------------


def summary(robot: RosRobot, results, goal: tuple[float, float], radius: float) -> dict:
    f = robot.figures
    with robot._lock:
        twists = np.asarray(f.twist_at)
        rtt, latency = list(f.rtt_ms), list(f.ros_latency_ms)
    intervals = np.diff(twists) * 1e3 if twists.size > 1 else np.asarray([])
    distance = math.hypot(robot.odometry.x - goal[0], robot.odometry.y - goal[1])
    last = results[-1] if results else None
    return {
        "trials": [{"frames": r.frames, "commands_applied": r.commands_applied, "applied": r.applied,
                    "deadman_stops": r.deadman_stops, "late_ticks": r.late_ticks, "ended_by": r.ended_by}
                   for r in results],
        "outcome": ("success" if last and last.ended_by == "stop" and distance <= radius
                    else "timeout" if last and last.ended_by == "max_frames" else "aborted"),
        "distance_to_goal_m": round(distance, 4),
        "pose": [round(robot.odometry.x, 4), round(robot.odometry.y, 4), round(robot.odometry.heading, 4)],
        "collisions": robot.collisions,
        "rtt_ms": percentiles(rtt),  # frame published -> its command arrived (controller link)
        "ros_latency_ms": percentiles(latency),  # ROS image source stamp -> the Twist computed from it
        "cmd_vel_rate_hz": round(float(1e3 / np.median(intervals)), 2) if intervals.size else None,
        "cmd_vel_interval_ms": percentiles(intervals),
        "stale_image_ticks": f.stale_images,
        **robot.ros.counts(),
    }


ROUTER_HINT = ("start the ROS 2 graph's router there: ros2 run rmw_zenoh_cpp rmw_zenohd (or, for a test without"
               " ROS, the project's router: python -m simhost.transport.router --listen {endpoint})")


def open_when_router_listens(zenoh_settings: ZenohSettings, wait_s: float, every_s: float = 5.0):
    """The ROS-side session, waiting for the router as a robot's service must (it may start later):
    says once, and then every `every_s`, where it looks and how to start one; UsageError naming the
    endpoint after `wait_s` (0: wait for ever)."""
    if zenoh_settings.mode != "client":
        return open_session(zenoh_settings)
    endpoint = ", ".join(zenoh_settings.connect)
    started = last_said = time.monotonic()
    said = False
    while True:
        try:
            return open_session(zenoh_settings)
        except AddressError:
            now = time.monotonic()
            if wait_s and now - started >= wait_s:
                raise UsageError(f"no rmw_zenoh router at {endpoint} after {wait_s:g} s: "
                                 + ROUTER_HINT.format(endpoint=zenoh_settings.connect[0])
                                 + "; or wait longer (--wait SECONDS, 0: for ever)") from None
            if not said or now - last_said >= every_s:
                log.warning("waiting for the rmw_zenoh router at %s: %s", endpoint,
                            ROUTER_HINT.format(endpoint=zenoh_settings.connect[0]))
                said, last_said = True, now
            time.sleep(0.2)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = OneLineParser(prog="python -m deploy.ros2", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", type=Path, required=True, help="robot settings, JSON (deploy/ros2/robot.example.json)")
    p.add_argument("--ros", action="append", default=None, help=f"rmw_zenoh router endpoint (default {ROS_ROUTER})")
    p.add_argument("--ros-mode", choices=("client", "peer"), default="client",
                   help="client of the router (default; the router forwards) or peer")
    p.add_argument("--ros-listen", action="append", default=[], help="also listen here on the ROS side (tests)")
    p.add_argument("--controller", action="append", default=None, help=f"controller endpoint (default {CONTROLLER})")
    p.add_argument("--allow-remote", action="store_true", help="accept non-loopback endpoints (a router on the LAN)")
    add_renamed_option(p, "--robot-id", "--robot", default="robot0", help="robot id: protocol keys under mbcx/<robot>/")
    p.add_argument("--goal", type=float, nargs=2, default=(2.0, 0.0), metavar=("X", "Y"),
                   help="[m] goal from the pose at the trial's start (x forward, y left)")
    p.add_argument("--radius", type=float, default=SUCCESS_RADIUS, help="[m] success radius")
    p.add_argument("--trials", type=int, default=1)
    p.add_argument("--frames", type=int, default=900, help="max frames per trial (30 s at 30 Hz)")
    p.add_argument("--agent", default=None, help='agent settings as JSON, e.g. \'{"variant": "full"}\'')
    p.add_argument("--json", type=Path, default=None, help="write the summary (figures, counts) here")
    p.add_argument("--wait", type=float, default=60.0, metavar="SECONDS",
                   help="[s] for the rmw_zenoh router (saying how to start one meanwhile); 0: for ever")
    p.add_argument("--log-level", default="INFO")
    add_debug_option(p)
    return p.parse_args(argv)


def main(argv: list[str] | None = None, stop: threading.Event | None = None) -> int:
    args = parse_args(argv)
    logging.basicConfig(level=args.log_level.upper(), stream=sys.stderr,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    try:
        settings = RosAdapterSettings.from_file(args.config)
        ros_zenoh = ZenohSettings(mode=args.ros_mode, connect=tuple(args.ros or (ROS_ROUTER,)),
                                  listen=tuple(args.ros_listen), allow_remote=args.allow_remote)
        link_settings = RobotLinkSettings(robot_id=args.robot_id, zenoh=ZenohSettings(
            connect=tuple(args.controller or (CONTROLLER,)), allow_remote=args.allow_remote))
        agent = json.loads(args.agent) if args.agent else None
    except ValueError as exc:  # json.JSONDecodeError is one
        raise UsageError(f"bad setting: {exc}") from None
    if stop is None:
        stop = threading.Event()
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
    goal = (float(args.goal[0]), float(args.goal[1]))
    with ExitStack() as stack:
        ros = stack.enter_context(RosGraph(settings, ros_zenoh, args.wait))
        robot = RosRobot(ros)
        stack.callback(robot.stop)
        log.info("in the ROS graph as %s: %s", ros.node.name, ", ".join(f"{e.kind} {e.topic}" for e in ros.entities.values()))
        link = stack.enter_context(RobotLink(link_settings))
        link.taps.append(robot.tap)
        ros.wait_for_sensors(settings.sensor_timeout_s)
        link.wait_for_controller()
        results = run_episode(link, robot, goal, args.trials, args.frames, args.radius, agent, stop,
                              settings.declared_senses())
        robot.stop()
        report = summary(robot, results, goal, args.radius)
        report["commands_rejected"] = link.stats.commands_rejected
    if args.json:
        write_json(args.json, report)
    print(json.dumps(report))
    return 0
