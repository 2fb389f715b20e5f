"""The ROS 2 adapter's settings: which robot (topics, frames, top speeds, its bumper, what it
declares it senses), which ROS graph (domain, node name, distro) and how to run (rate, deadman,
frame size). Read from a JSON file (`robot.example.json`); every key is checked and a bad one is a
ValueError naming it."""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

from deploy.ros2.rmw_zenoh import NodeName, qualify
from deploy.ros2.ros_messages import BUMPER_TYPES, DISTROS, VECTOR3_STAMPED
from protocol.bumpers import BUMPER_LAYOUTS
from protocol.declared_senses import DeclaredSenses, SensesError
from protocol.messages import CONTROL_HZ

RENAMED = {"collision_topic": "bumpers.topic"}  # old key -> where it went
SENSES_KEYS = {"heading": "heading_source", "camera_delay_frames": "camera_delay_frames", "bumpers": "bumpers.layout"}


@dataclass(frozen=True)
class BumperSource:
    """Where the robot's bumper speaks, and which zones it has (protocol/bumpers.py).

    `type`: `geometry_msgs/msg/Vector3Stamped` (one message a bump: the push received, pointing
    away from the obstacle, in `base_frame` or `odom_frame`; any layout: `continuous` passes the
    direction on, a zoned one reports the zone it presses), `kobuki_ros_interfaces/msg/BumperEvent`
    (layout `kobuki`) or `irobot_create_msgs/msg/HazardDetectionVector` (layout `create3`).
    `layout` left out: the type's own (`continuous` for the push vector)."""

    topic: str = "/collision"
    type: str = VECTOR3_STAMPED
    layout: str = ""

    def __post_init__(self) -> None:
        if self.type not in BUMPER_TYPES:
            raise ValueError(f"bumpers.type: expected one of {list(BUMPER_TYPES)}, got {self.type!r}")
        layouts = BUMPER_TYPES[self.type] or tuple(BUMPER_LAYOUTS)
        if not self.layout:
            object.__setattr__(self, "layout", layouts[0])
        if self.layout not in layouts:
            raise ValueError(f"bumpers.layout: {self.type} names the zones of {', '.join(layouts)}, got {self.layout!r}")

    @classmethod
    def from_mapping(cls, values: object) -> "BumperSource":
        if not isinstance(values, dict):
            raise ValueError(f"bumpers: expected a JSON object with topic, type, layout, got {type(values).__name__}")
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise ValueError(f"bumpers: unknown key(s) {unknown}; known: {known}")
        return cls(**values)


@dataclass(frozen=True)
class RosAdapterSettings:
    max_linear: float  # [m/s] v_max: /cmd_vel linear.x at command linear = 1
    max_angular: float  # [rad/s] ω_max: /cmd_vel angular.z at command angular = 1 (CCW positive)
    domain_id: int = 0  # ROS_DOMAIN_ID
    distro: str = "jazzy"  # "jazzy" | "kilted" (RIHS01 hashes) | "humble" (no hash)
    namespace: str = "/"  # the adapter node's namespace; relative topic names are resolved in it
    node_name: str = "mbcx_adapter"
    camera_topic: str = "/camera/image_raw"  # sensor_msgs/msg/Image, rgb8 | bgr8 | rgba8 | bgra8 | mono8
    odom_topic: str = "/odom"  # nav_msgs/msg/Odometry, pose in the odometry frame
    bumpers: BumperSource = dataclasses.field(default_factory=BumperSource)  # the bumper's topic, message, zones
    cmd_vel_topic: str = "/cmd_vel"  # geometry_msgs/msg/Twist, published at rate_hz
    base_frame: str = "base_link"  # a collision vector in this frame is turned by the robot's heading
    odom_frame: str = "odom"  # a collision vector in this frame is taken as it is
    width: int = 64  # [px] frame sent to the controller (the camera image is resized to it)
    height: int = 64  # [px]
    rate_hz: float = CONTROL_HZ  # [Hz] frames to the controller and /cmd_vel messages
    deadman_s: float = 0.2  # [s] zero /cmd_vel when no fresh command came for this long
    sensor_timeout_s: float = 10.0  # [s] how long to wait for the first image and odometry
    # declared with episode_start (protocol/declared_senses.py), when known: what turns the odometry's
    # heading ("wheels" | "gyro"; Kobuki and Create 3: "gyro") and the camera's delay [frames]
    heading_source: str | None = None
    camera_delay_frames: int | None = None

    def __post_init__(self) -> None:
        for name in ("max_linear", "max_angular", "rate_hz", "deadman_s", "sensor_timeout_s"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name}: expected a finite number > 0, got {value!r}")
        if self.distro not in DISTROS:
            raise ValueError(f"distro: expected one of {sorted(DISTROS)}, got {self.distro!r}")
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 1024:
                raise ValueError(f"{name}: expected an integer 1..1024 px, got {value!r}")
        NodeName(self.domain_id, "0", 0, self.namespace, self.node_name)  # checks domain, namespace, name
        for name in ("camera_topic", "odom_topic", "cmd_vel_topic"):
            qualify(self.namespace, getattr(self, name))
        if not isinstance(self.bumpers, BumperSource):
            raise ValueError(f"bumpers: expected a BumperSource, got {type(self.bumpers).__name__}")
        qualify(self.namespace, self.bumpers.topic)
        try:
            self.declared_senses()
        except SensesError as exc:  # named by this file's keys
            raise ValueError(f"{SENSES_KEYS.get(exc.field, exc.field)}: {exc.problem}") from None
        for name in ("base_frame", "odom_frame"):
            if not getattr(self, name):
                raise ValueError(f"{name}: expected a frame id, got ''")

    def topic(self, name: str) -> str:
        """The fully qualified name of `camera_topic`, `odom_topic`, ... (`bumpers`: its topic)."""
        return qualify(self.namespace, self.bumpers.topic if name == "bumpers" else getattr(self, name))

    def declared_senses(self) -> DeclaredSenses:
        """What the adapter declares with `episode_start` (docs/protocol.md §3): the pose is the
        robot's odometry, the bumper's zones are `bumpers.layout`."""
        return DeclaredSenses(pose="odometry", heading=self.heading_source, bumpers=self.bumpers.layout,
                              camera_delay_frames=self.camera_delay_frames)

    @classmethod
    def from_mapping(cls, values: dict) -> "RosAdapterSettings":
        if not isinstance(values, dict):
            raise ValueError(f"settings: expected a JSON object, got {type(values).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        renamed = sorted(set(values) & set(RENAMED))
        if renamed:
            raise ValueError(f"settings: {renamed[0]} is now {RENAMED[renamed[0]]}"
                             ' (e.g. "bumpers": {"topic": "/collision"})')
        unknown = sorted(set(values) - known - {"comment"})
        if unknown:
            raise ValueError(f"settings: unknown key(s) {unknown}; known: {sorted(known)}")
        missing = [name for name in ("max_linear", "max_angular") if name not in values]
        if missing:
            raise ValueError(f"settings: {missing} required (the robot's top speeds)")
        values = {k: v for k, v in values.items() if k != "comment"}
        if "bumpers" in values:
            values["bumpers"] = BumperSource.from_mapping(values["bumpers"])
        return cls(**values)

    @classmethod
    def from_file(cls, path: str | Path) -> "RosAdapterSettings":
        try:
            values = json.loads(Path(path).read_text(encoding="utf-8"))
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path}: not UTF-8 text (byte {exc.start})") from None
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path}: not JSON ({exc})") from None
        try:
            return cls.from_mapping(values)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{path}: {exc}") from None
