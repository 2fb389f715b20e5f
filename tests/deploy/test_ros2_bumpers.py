"""The ROS 2 adapter's bumpers: a Kobuki's `BumperEvent` and a Create 3's `HazardDetectionVector`
become the zones of protocol/bumpers.py's layouts, and the frame reports their centre as the push.

Every message here is built from the official `.msg` definitions copied in deploy/ros2/msg/ (each
file held to its blob id in the official repository, as msg/README.md gives it), registered in a
`rosbags` typestore of the test's own and serialized by `rosbags`: not by the adapter's code."""

from __future__ import annotations

import hashlib
import math
import struct
import time

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from deploy.ros2.adapter import RosGraph, RosRobot, decode_sample, entities
from deploy.ros2.bumper_state import PressedSignals
from deploy.ros2.config import BumperSource, RosAdapterSettings
from deploy.ros2.rmw_zenoh import RosInputError
from deploy.ros2.ros_messages import (BUMPER_EVENT, BUMPER_EVENT_PRESSED, HAZARD_BUMP, HAZARD_DETECTION,
                                      HAZARD_DETECTION_VECTOR, decode_bumper_event, decode_hazards, type_hash)
from protocol.angles import wrap_angle
from protocol.bumpers import bumper_layout
from protocol.messages import Collision
from protocol.transport import ZenohSettings, open_session
from tests.deploy.ros_graph import ROOT, SETTINGS, ros_router
from tests.processes import wait_until

MSG = ROOT / "deploy" / "ros2" / "msg"
# git blob ids of the files in the official repositories (kobuki-base/kobuki_ros_interfaces at
# 7711d4fb…, iRobotEducation/irobot_create_msgs at a4b94407…; `git ls-tree` there)
OFFICIAL_BLOBS = {
    "kobuki_ros_interfaces/msg/BumperEvent.msg": "530244eff43424b24a6d312fa8e9859f8c54b63f",
    "irobot_create_msgs/msg/HazardDetection.msg": "12ee7982e667d76ea5f30e06b7b72b942c0db37c",
    "irobot_create_msgs/msg/HazardDetectionVector.msg": "42d769f912eefc8933ec8497f6560d46b71028ab",
}
# docs/senses.md [C3-SIM]: the Create 3's bump frame ids, right to left
CREATE3_FRAMES = ("bump_right", "bump_front_right", "bump_front_center", "bump_front_left", "bump_left")


def official_store():
    """Jazzy's messages and the two robots' from the copied official files: the test's own typestore."""
    store = get_typestore(Stores.ROS2_JAZZY)
    for name in (BUMPER_EVENT, HAZARD_DETECTION, HAZARD_DETECTION_VECTOR):
        package, _, short = name.split("/")
        store.register(get_types_from_msg((MSG / package / "msg" / f"{short}.msg").read_text(), name))
    return store


STORE = official_store()
T = STORE.types


def header(frame_id: str):
    return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=1, nanosec=2), frame_id=frame_id)


def bumper_event(bumper: int, state: int) -> bytes:
    return bytes(STORE.serialize_cdr(T[BUMPER_EVENT](bumper=bumper, state=state), BUMPER_EVENT))


def hazards(*detections: tuple[int, str]) -> bytes:
    vector = T[HAZARD_DETECTION_VECTOR](header=header("base_link"), detections=[
        T[HAZARD_DETECTION](header=header(frame_id), type=kind) for kind, frame_id in detections])
    return bytes(STORE.serialize_cdr(vector, HAZARD_DETECTION_VECTOR))


KOBUKI = RosAdapterSettings(**SETTINGS, bumpers=BumperSource("/events/bumper", BUMPER_EVENT))
CREATE3 = RosAdapterSettings(**SETTINGS, bumpers=BumperSource("/hazard_detection", HAZARD_DETECTION_VECTOR))
KOBUKI_SIGNALS = (2, 1, 0)
EVENT, HAZARD = T[BUMPER_EVENT], T[HAZARD_DETECTION]


# --- the definitions -------------------------------------------------------------------------------


def test_the_copied_definitions_are_the_official_files() -> None:
    provenance = (MSG / "README.md").read_text()
    for path, blob in OFFICIAL_BLOBS.items():
        data = (MSG / path).read_bytes()
        assert hashlib.sha1(b"blob %d\0" % len(data) + data).hexdigest() == blob, path
        assert blob in provenance and path in provenance
    assert "BSD" in provenance and (MSG / "irobot_create_msgs" / "LICENSE").read_text().startswith("Copyright 2021 iRobot")


def test_the_layouts_signals_are_the_messages_constants() -> None:
    kobuki = {z.name: z.signal for z in bumper_layout("kobuki").zones}
    assert kobuki == {"left": EVENT.LEFT, "centre": EVENT.CENTER, "right": EVENT.RIGHT}
    assert BUMPER_EVENT_PRESSED == EVENT.PRESSED and EVENT.RELEASED == 0
    assert HAZARD_BUMP == HAZARD.BUMP
    assert tuple(z.signal for z in bumper_layout("create3").zones) == CREATE3_FRAMES


@pytest.mark.parametrize("distro", ("jazzy", "kilted", "humble"))
def test_the_adapter_decodes_what_rosbags_serializes_from_the_official_definitions(distro: str) -> None:
    assert decode_bumper_event(bumper_event(EVENT.LEFT, EVENT.PRESSED), distro, KOBUKI_SIGNALS).pressed is True
    change = decode_bumper_event(bumper_event(EVENT.RIGHT, EVENT.RELEASED), distro, KOBUKI_SIGNALS)
    assert (change.signal, change.pressed) == (EVENT.RIGHT, False)
    got = decode_hazards(hazards((HAZARD.BUMP, "bump_front_left"), (HAZARD.CLIFF, "cliff_front_left"),
                                 (HAZARD.BUMP, "bump_right"), (HAZARD.BACKUP_LIMIT, "base_link")), distro, CREATE3_FRAMES)
    assert got == {"bump_front_left", "bump_right"}  # the cliff and the backup limit are not bumps
    assert decode_hazards(hazards(), distro, CREATE3_FRAMES) == frozenset()
    if distro != "humble":  # the adapter's keys carry the same hash as the test's own store of the definitions
        assert type_hash(BUMPER_EVENT, distro) == STORE.hash_rihs01(BUMPER_EVENT)
        assert type_hash(HAZARD_DETECTION_VECTOR, distro) == STORE.hash_rihs01(HAZARD_DETECTION_VECTOR)


@pytest.mark.parametrize("payload, decoder, field", [
    (bumper_event(3, 1), decode_bumper_event, "bumper"),
    (bumper_event(1, 2), decode_bumper_event, "state"),
    (bumper_event(1, 1)[:-1], decode_bumper_event, "<cdr>"),
    (hazards((1, "bump_rear")), decode_hazards, "detections.header.frame_id"),
    (hazards((1, "bump_left"))[:-3], decode_hazards, "<cdr>"),
])
def test_a_bad_bumper_message_is_refused_naming_the_field(payload: bytes, decoder, field: str) -> None:
    signals = KOBUKI_SIGNALS if decoder is decode_bumper_event else CREATE3_FRAMES
    with pytest.raises(RosInputError) as info:
        decoder(payload, "jazzy", signals)
    assert info.value.field == field, str(info.value)
    attachment = struct.pack("<qqB16s", 1, 1, 16, bytes(16))
    with pytest.raises(RosInputError):  # and through the adapter's own entry point
        decode_sample("collision", payload, attachment, KOBUKI if decoder is decode_bumper_event else CREATE3)


# --- the state of the zones ----------------------------------------------------------------------


def test_a_zone_is_reported_while_pressed_and_a_short_press_once() -> None:
    zones = PressedSignals()
    zones.change(0, True)
    assert zones.take() == {0} and zones.take() == {0}  # held: every frame
    zones.change(0, False)
    assert zones.take() == frozenset()
    zones.change(2, True)
    zones.change(2, False)  # pressed and released between two frames
    assert zones.take() == {2} and zones.take() == frozenset()
    zones.replace(frozenset({"bump_left"}))
    zones.replace(frozenset())
    assert zones.take() == {"bump_left"} and zones.take() == frozenset()
    zones.tap(1)
    assert zones.take() == {1} and zones.take() == frozenset()


# --- the settings ---------------------------------------------------------------------------------


def test_the_bumper_source_is_named_and_checked() -> None:
    assert KOBUKI.bumpers.layout == "kobuki" and CREATE3.bumpers.layout == "create3"
    assert RosAdapterSettings(**SETTINGS).bumpers == BumperSource("/collision", "geometry_msgs/msg/Vector3Stamped",
                                                                  "continuous")
    assert BumperSource(layout="kobuki").layout == "kobuki"  # a push vector can be read as zones
    assert KOBUKI.declared_senses().bumpers == "kobuki" and KOBUKI.declared_senses().pose == "odometry"
    assert entities(KOBUKI)["collision"].key(0) == (
        "0/events/bumper/kobuki_ros_interfaces::msg::dds_::BumperEvent_/" + STORE.hash_rihs01(BUMPER_EVENT))
    for values, match in (
            ({"bumpers": {"topic": "/b", "type": "std_msgs/msg/Bool"}}, "bumpers.type"),
            ({"bumpers": {"type": BUMPER_EVENT, "layout": "create3"}}, "bumpers.layout: kobuki_ros_interfaces"),
            ({"bumpers": {"type": HAZARD_DETECTION_VECTOR, "layout": "roomba"}}, "bumpers.layout"),
            ({"bumpers": {"topic": "/b", "zones": 3}}, r"bumpers: unknown key\(s\) \['zones'\]"),
            ({"bumpers": "/events/bumper"}, "bumpers: expected a JSON object"),
            ({"bumpers": {"topic": "/bad topic"}}, "topic"),
            ({"collision_topic": "/collision"}, "collision_topic is now bumpers.topic"),
            ({"heading_source": "compass"}, "^heading_source: expected one of wheels, gyro"),
            ({"camera_delay_frames": -1}, "^camera_delay_frames"),
    ):
        with pytest.raises(ValueError, match=match):
            RosAdapterSettings.from_mapping({**SETTINGS, **values})


# --- through the ROS graph to the frame ---------------------------------------------------------


def image_cdr() -> bytes:
    image = T["sensor_msgs/msg/Image"](header=header("camera"), height=2, width=2, encoding="rgb8", is_bigendian=0,
                                       step=6, data=np.zeros(12, np.uint8))
    return bytes(STORE.serialize_cdr(image, "sensor_msgs/msg/Image"))


def odometry_cdr(yaw: float) -> bytes:
    zero, cov = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0), np.zeros(36)
    pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=0.0, y=0.0, z=0.0),
                                       orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2),
                                                                                     w=math.cos(yaw / 2)))
    odom = T["nav_msgs/msg/Odometry"](
        header=header("odom"), child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=T["geometry_msgs/msg/Twist"](linear=zero, angular=zero),
                                                          covariance=cov))
    return bytes(STORE.serialize_cdr(odom, "nav_msgs/msg/Odometry"))


class Robot:
    """The ROS side: publishes on the adapter's keys with rmw_zenoh's attachment."""

    def __init__(self, session, ros: RosGraph) -> None:
        self.pubs = {role: session.declare_publisher(e.key(0)) for role, e in ros.entities.items() if role != "cmd_vel"}
        self.seq = 0

    def put(self, role: str, payload: bytes) -> None:
        self.seq += 1
        self.pubs[role].put(payload, attachment=struct.pack("<qqB16s", self.seq, time.time_ns(), 16, bytes(16)))


def pushed_from(collision: Collision, heading: float, bearing_deg: float) -> bool:
    """docs/protocol.md §3 written out: pushed away from an obstacle at `bearing_deg` (body frame)."""
    expected = wrap_angle(heading + math.radians(bearing_deg) + math.pi)
    return collision.hit and collision.force == 0.0 and abs(wrap_angle(collision.direction - expected)) < 1e-9


@pytest.mark.parametrize("settings", [KOBUKI, CREATE3], ids=["kobuki", "create3"])
def test_pressed_zones_reach_the_frame_as_their_centre_in_the_episode_frame(settings: RosAdapterSettings) -> None:
    yaw0, turned = 0.4, 0.9  # the odometry's yaw at the trial's start, and how far the robot turned since
    with ros_router() as router, RosGraph(settings, ZenohSettings(mode="client", connect=(router,))) as ros, \
            open_session(ZenohSettings(connect=(router,))) as session:
        robot, rosrobot = Robot(session, ros), RosRobot(ros)
        bump = robot.pubs["collision"]
        assert wait_until(lambda: bump.matching_status.matching, timeout=10)

        def send(role: str, payload: bytes) -> None:
            before = ros.collisions_received if role == "collision" else ros.pose.received
            robot.put(role, payload)
            assert wait_until(lambda: (ros.collisions_received if role == "collision" else ros.pose.received) > before,
                              timeout=10)

        robot.put("camera", image_cdr())
        send("odom", odometry_cdr(yaw0))
        ros.wait_for_sensors(10)
        rosrobot.odometry.reset()
        send("odom", odometry_cdr(yaw0 + turned))
        if settings is KOBUKI:
            send("collision", bumper_event(EVENT.LEFT, EVENT.PRESSED))
            assert pushed_from(rosrobot.capture().collision, turned, 60.0)
            assert pushed_from(rosrobot.capture().collision, turned, 60.0)  # held: reported again
            send("collision", bumper_event(EVENT.CENTER, EVENT.PRESSED))
            assert pushed_from(rosrobot.capture().collision, turned, 30.0)  # left and centre: between them
            send("collision", bumper_event(EVENT.LEFT, EVENT.RELEASED))
            send("collision", bumper_event(EVENT.CENTER, EVENT.RELEASED))
        else:
            send("collision", hazards((HAZARD.BUMP, "bump_front_right"), (HAZARD.CLIFF, "cliff_side_left")))
            assert pushed_from(rosrobot.capture().collision, turned, -36.0)
            send("collision", hazards((HAZARD.BUMP, "bump_left")))
            send("collision", hazards())  # released before the frame: still reported, once
            assert pushed_from(rosrobot.capture().collision, turned, 72.0)
            send("collision", hazards((HAZARD.CLIFF, "cliff_front_left")))  # a hazard, not a bump
        assert rosrobot.capture().collision == Collision(hit=False)
        assert ros.rejects.total == 0, ros.rejects.as_dict()
        robot.put("collision", bumper_event(7, 1) if settings is KOBUKI else hazards((HAZARD.BUMP, "bump_back")))
        assert wait_until(lambda: ros.rejects.total == 1, timeout=10)  # counted, dropped
        assert rosrobot.capture().collision == Collision(hit=False)


def test_a_push_vector_read_as_zones_reports_the_zone_and_none_behind() -> None:
    settings = RosAdapterSettings(**SETTINGS, bumpers=BumperSource(layout="kobuki"))
    vector = T["geometry_msgs/msg/Vector3Stamped"]
    with ros_router() as router, RosGraph(settings, ZenohSettings(mode="client", connect=(router,))) as ros, \
            open_session(ZenohSettings(connect=(router,))) as session:
        robot, rosrobot = Robot(session, ros), RosRobot(ros)
        assert wait_until(lambda: robot.pubs["collision"].matching_status.matching, timeout=10)
        robot.put("camera", image_cdr())
        robot.put("odom", odometry_cdr(0.0))
        ros.wait_for_sensors(10)
        rosrobot.odometry.reset()
        rosrobot.capture()
        # push (base_link, away from the obstacle) -> the zone centre reported; the obstacle is at push − 180°
        for push_deg, reported_deg in ((-170.0, 0.0), (100.0, -60.0), (0.0, None), (-100.0, 60.0)):
            a = math.radians(push_deg)
            before = ros.collisions_received
            robot.put("collision", bytes(STORE.serialize_cdr(vector(header=header("base_link"), vector=T[
                "geometry_msgs/msg/Vector3"](x=math.cos(a), y=math.sin(a), z=0.0)), "geometry_msgs/msg/Vector3Stamped")))
            assert wait_until(lambda: ros.collisions_received > before, timeout=10)
            c = rosrobot.capture().collision
            if reported_deg is None:  # pushed forwards: the obstacle is behind the bumper
                assert c == Collision(hit=False)
            else:
                assert pushed_from(c, 0.0, reported_deg), (push_deg, c)
