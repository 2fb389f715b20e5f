"""The ROS 2 messages the adapter speaks, as CDR through `rosbags` (no ROS installed): what comes
in (`sensor_msgs/msg/Image`, `nav_msgs/msg/Odometry`, and the bumper: `geometry_msgs/msg/Vector3Stamped`,
`kobuki_ros_interfaces/msg/BumperEvent` or `irobot_create_msgs/msg/HazardDetectionVector`) decoded
and held to what protocol v1 needs, what goes out (`geometry_msgs/msg/Twist`) encoded. A message
that does not decode or makes no sense raises `RosInputError` naming the field.

`rosbags` ships the standard messages; the two robots' bumper messages are registered from their
official definitions, copied into `msg/` (its README says from where, and under which licence).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from deploy.ros2.rmw_zenoh import HUMBLE_TYPE_HASH, RosInputError

IMAGE = "sensor_msgs/msg/Image"
ODOMETRY = "nav_msgs/msg/Odometry"
VECTOR3_STAMPED = "geometry_msgs/msg/Vector3Stamped"
TWIST = "geometry_msgs/msg/Twist"
BUMPER_EVENT = "kobuki_ros_interfaces/msg/BumperEvent"
HAZARD_DETECTION = "irobot_create_msgs/msg/HazardDetection"
HAZARD_DETECTION_VECTOR = "irobot_create_msgs/msg/HazardDetectionVector"

MSG_DIR = Path(__file__).resolve().parent / "msg"
# Registered from msg/, each after the types it uses.
COPIED_TYPES = (BUMPER_EVENT, HAZARD_DETECTION, HAZARD_DETECTION_VECTOR)
# The bumper messages, and the layouts (protocol/bumpers.py) whose zones each names. A push vector
# names none: a zoned layout takes the zone the push's bearing presses (None: any layout).
BUMPER_TYPES: dict[str, tuple[str, ...] | None] = {
    VECTOR3_STAMPED: None, BUMPER_EVENT: ("kobuki",), HAZARD_DETECTION_VECTOR: ("create3",)}
BUMPER_EVENT_PRESSED = 1  # BumperEvent.state PRESSED (RELEASED 0), from its .msg
HAZARD_BUMP = 1  # HazardDetection.type BUMP, from its .msg

DISTROS = {"humble": Stores.ROS2_HUMBLE, "jazzy": Stores.ROS2_JAZZY, "kilted": Stores.ROS2_KILTED}

# sensor_msgs/image_encodings.hpp names the adapter accepts, with channels and the RGB order
ENCODINGS: dict[str, tuple[int, tuple[int, ...]]] = {
    "rgb8": (3, (0, 1, 2)), "bgr8": (3, (2, 1, 0)), "rgba8": (4, (0, 1, 2)), "bgra8": (4, (2, 1, 0)),
    "mono8": (1, (0,)),
}
MAX_CAMERA_SIDE = 8192  # [px] a camera image larger than this per side is refused
MAX_POSITION = 1e6  # [m] protocol v1 refuses positions beyond this


def msg_path(ros_type: str) -> Path:
    """The copied `.msg` file of `ros_type` ("package/msg/Name")."""
    package, _, name = ros_type.split("/")
    return MSG_DIR / package / "msg" / f"{name}.msg"


@lru_cache(maxsize=None)
def typestore(distro: str):
    """`distro`'s standard messages, and the bumper messages of COPIED_TYPES from their .msg files."""
    if distro not in DISTROS:
        raise ValueError(f"distro: expected one of {sorted(DISTROS)}, got {distro!r}")
    store = get_typestore(DISTROS[distro])
    for ros_type in COPIED_TYPES:
        store.register(get_types_from_msg(msg_path(ros_type).read_text(), ros_type))
    return store


def type_hash(ros_type: str, distro: str) -> str:
    """`RIHS01_<sha256>` of the type as `distro` defines it (REP-2016); Humble has none."""
    if distro == "humble":
        typestore(distro)
        return HUMBLE_TYPE_HASH
    return typestore(distro).hash_rihs01(ros_type)


def _decode(payload: bytes, ros_type: str, distro: str):
    try:
        return typestore(distro).deserialize_cdr(payload, ros_type)
    except SerdeError as exc:
        raise RosInputError("<cdr>", f"not a {ros_type} in CDR ({exc})") from None
    except (ValueError, TypeError, OverflowError, MemoryError, IndexError) as exc:  # defensive: hostile bytes
        raise RosInputError("<cdr>", f"not a {ros_type} in CDR ({type(exc).__name__}: {exc})") from None


def _finite(value: float, field: str, bound: float | None = None) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise RosInputError(field, f"expected a finite number, got {value}")
    if bound is not None and abs(value) > bound:
        raise RosInputError(field, f"expected |{field}| <= {bound:g}, got {value:g}")
    return value


# --- in ----------------------------------------------------------------------------------------


def decode_image(payload: bytes, distro: str) -> np.ndarray:
    """An RGB (h, w, 3) or mono (h, w) uint8 image. Refused: encodings other
    than ENCODINGS ("encoding"), sizes that disagree with the data ("width", "height", "step",
    "data")."""
    m = _decode(payload, IMAGE, distro)
    if m.encoding not in ENCODINGS:
        raise RosInputError("encoding", f"expected one of {sorted(ENCODINGS)}, got {m.encoding[:64]!r}")
    channels, order = ENCODINGS[m.encoding]
    for field, side in (("width", m.width), ("height", m.height)):
        if not 1 <= side <= MAX_CAMERA_SIDE:
            raise RosInputError(field, f"expected 1..{MAX_CAMERA_SIDE} px, got {side}")
    if m.step < m.width * channels:
        raise RosInputError("step", f"expected >= width*channels = {m.width * channels} bytes, got {m.step}")
    if len(m.data) != m.step * m.height:
        raise RosInputError("data", f"expected step*height = {m.step * m.height} bytes ({m.width}x{m.height} "
                                    f"{m.encoding}, step {m.step}), got {len(m.data)}")
    rows = np.asarray(m.data, dtype=np.uint8).reshape(m.height, m.step)[:, : m.width * channels]
    pixels = rows.reshape(m.height, m.width, channels)
    image = pixels[:, :, 0] if channels == 1 else pixels[:, :, list(order)]
    return np.ascontiguousarray(image)


@dataclass(frozen=True)
class Pose2D:
    x: float  # [m] in the odometry frame
    y: float  # [m]
    yaw: float  # [rad] CCW from +x, [-π, π]


def yaw_of(qx: float, qy: float, qz: float, qw: float) -> float:
    """Yaw of a unit quaternion (rotation about z of the ZYX Euler angles) [rad]."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def decode_odometry(payload: bytes, distro: str) -> Pose2D:
    """The planar pose of an Odometry message (pose.pose; the twist and covariances are unused)."""
    m = _decode(payload, ODOMETRY, distro)
    p, q = m.pose.pose.position, m.pose.pose.orientation
    x = _finite(p.x, "pose.pose.position.x", MAX_POSITION)
    y = _finite(p.y, "pose.pose.position.y", MAX_POSITION)
    quat = [_finite(v, "pose.pose.orientation") for v in (q.x, q.y, q.z, q.w)]
    norm = math.sqrt(sum(v * v for v in quat))
    if abs(norm - 1.0) > 0.01:
        raise RosInputError("pose.pose.orientation", f"expected a unit quaternion, got norm {norm:.4g}")
    return Pose2D(x, y, yaw_of(*quat))


@dataclass(frozen=True)
class Push:
    """One collision event: the push the robot received, pointing away from the obstacle."""

    direction: float  # [rad] in `frame_id`
    frame_id: str


def decode_collision(payload: bytes, distro: str, frames: tuple[str, ...]) -> Push:
    """A Vector3Stamped whose vector is the push the robot received (x, y; z ignored), in one of
    `frames` (header.frame_id). Refused: another frame ("header.frame_id"), a zero or non-finite
    vector ("vector")."""
    m = _decode(payload, VECTOR3_STAMPED, distro)
    if m.header.frame_id not in frames:
        raise RosInputError("header.frame_id", f"expected one of {list(frames)}, got {m.header.frame_id[:64]!r}")
    vx, vy = _finite(m.vector.x, "vector"), _finite(m.vector.y, "vector")
    if math.hypot(vx, vy) < 1e-9:
        raise RosInputError("vector", "expected a non-zero push direction in x, y")
    return Push(math.atan2(vy, vx), m.header.frame_id)


@dataclass(frozen=True)
class BumperChange:
    """A Kobuki bumper event: one zone (its `BumperEvent.bumper`) pressed or released."""

    signal: int  # LEFT 0, CENTER 1, RIGHT 2
    pressed: bool


def decode_bumper_event(payload: bytes, distro: str, signals: tuple[int | str, ...]) -> BumperChange:
    """A `kobuki_ros_interfaces/msg/BumperEvent`. Refused: a `bumper` not among `signals` (the
    layout's zones) ("bumper"), a `state` neither RELEASED nor PRESSED ("state")."""
    m = _decode(payload, BUMPER_EVENT, distro)
    if m.bumper not in signals:
        raise RosInputError("bumper", f"expected one of {list(signals)}, got {m.bumper}")
    if m.state not in (0, BUMPER_EVENT_PRESSED):
        raise RosInputError("state", f"expected 0 (RELEASED) or {BUMPER_EVENT_PRESSED} (PRESSED), got {m.state}")
    return BumperChange(int(m.bumper), m.state == BUMPER_EVENT_PRESSED)


def decode_hazards(payload: bytes, distro: str, signals: tuple[int | str, ...]) -> frozenset[str]:
    """The bumper zones a `irobot_create_msgs/msg/HazardDetectionVector` says are pressed now:
    the frame ids of its BUMP detections (other hazards are not bumps and are passed over).
    Refused: a BUMP in a frame that is none of `signals` ("detections.header.frame_id")."""
    m = _decode(payload, HAZARD_DETECTION_VECTOR, distro)
    bumps = set()
    for detection in m.detections:
        if detection.type != HAZARD_BUMP:
            continue
        frame_id = detection.header.frame_id
        if frame_id not in signals:
            raise RosInputError("detections.header.frame_id",
                                f"expected a bump in one of {list(signals)}, got {frame_id[:64]!r}")
        bumps.add(frame_id)
    return frozenset(bumps)


# --- out ---------------------------------------------------------------------------------------


def encode_twist(linear_x: float, angular_z: float, distro: str) -> bytes:
    """A Twist in CDR (little-endian): linear.x [m/s] forward, angular.z [rad/s] CCW, rest 0."""
    store = typestore(distro)
    vector, twist = store.types["geometry_msgs/msg/Vector3"], store.types[TWIST]
    message = twist(linear=vector(x=float(linear_x), y=0.0, z=0.0), angular=vector(x=0.0, y=0.0, z=float(angular_z)))
    return bytes(store.serialize_cdr(message, TWIST, little_endian=True))

