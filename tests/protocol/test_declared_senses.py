"""`EpisodeStart.senses`: what a body declares it senses, checked naming the entry, through the codec
and back, and left off the wire when not declared (v1 stays what it was)."""

from __future__ import annotations

import msgpack
import pytest

from protocol.bumpers import BUMPER_LAYOUTS
from protocol.codec import decode, encode, to_wire
from protocol.declared_senses import DeclaredSenses, SensesError
from protocol.errors import ProtocolError
from protocol.messages import EpisodeStart

EPISODE = dict(episode_id="ep", goal=(2.0, 0.0), success_radius=0.2, max_frames=900, motor="velocity")


def wire_with(senses) -> bytes:
    raw = to_wire(EpisodeStart(**EPISODE))
    raw["senses"] = senses
    return msgpack.packb(raw, use_bin_type=True)


@pytest.mark.parametrize("senses", [
    DeclaredSenses(),
    DeclaredSenses(pose="truth", bumpers="continuous", camera_delay_frames=0),
    DeclaredSenses(pose="odometry", heading="wheels", bumpers="kobuki"),
    DeclaredSenses(pose="odometry", heading="gyro", bumpers="create3", camera_delay_frames=3),
])
def test_declared_senses_round_trip_through_the_codec(senses: DeclaredSenses) -> None:
    message = EpisodeStart(**EPISODE, senses=senses)
    back = decode(encode(message), EpisodeStart)
    assert back == message and back.senses == senses


def test_not_declared_is_left_off_the_wire_and_absent_reads_as_unknown() -> None:
    plain = EpisodeStart(**EPISODE)
    assert "senses" not in to_wire(plain)  # what a body sent before the field existed, byte for byte
    assert decode(encode(plain), EpisodeStart).senses is None
    assert decode(wire_with(None), EpisodeStart).senses is None  # nil: unknown too
    # an unknown entry is left out of the map, and absent reads as unknown
    assert to_wire(EpisodeStart(**EPISODE, senses=DeclaredSenses(bumpers="kobuki")))["senses"] == {"bumpers": "kobuki"}
    assert decode(wire_with({"pose": "odometry"}), EpisodeStart).senses == DeclaredSenses(pose="odometry")


@pytest.mark.parametrize("senses, field", [
    ({"pose": "gps"}, "senses.pose"),
    ({"pose": 1}, "senses.pose"),
    ({"bumpers": "roomba"}, "senses.bumpers"),
    ({"bumpers": ["kobuki"]}, "senses.bumpers"),
    ({"pose": "odometry", "heading": "compass"}, "senses.heading"),
    ({"pose": "truth", "heading": "gyro"}, "senses.heading"),
    ({"heading": "gyro"}, "senses.heading"),
    ({"camera_delay_frames": -1}, "senses.camera_delay_frames"),
    ({"camera_delay_frames": 2.0}, "senses.camera_delay_frames"),
    ({"camera_delay_frames": True}, "senses.camera_delay_frames"),
    ({"camera_delay_frames": 10_000}, "senses.camera_delay_frames"),
    ({"force": True}, "senses.force"),
    ("odometry", "senses"),
    ([1, 2], "senses"),
])
def test_a_bad_declaration_is_refused_naming_its_entry(senses, field: str) -> None:
    with pytest.raises(ProtocolError) as info:
        decode(wire_with(senses), EpisodeStart)
    assert info.value.field == field, str(info.value)
    assert "\n" not in str(info.value)


def test_the_dataclass_refuses_what_the_wire_refuses() -> None:
    with pytest.raises(SensesError, match=r"^senses\.bumpers: expected one of continuous, kobuki, create3"):
        DeclaredSenses(bumpers="roomba")
    with pytest.raises(SensesError, match=r"^senses\.heading: .*only with pose 'odometry'"):
        DeclaredSenses(pose="truth", heading="gyro")
    # the layouts offered are protocol.bumpers' own
    assert {DeclaredSenses(bumpers=name).bumpers for name in BUMPER_LAYOUTS} == set(BUMPER_LAYOUTS)


def test_describe_names_every_entry_and_what_is_unknown() -> None:
    assert DeclaredSenses().describe() == "pose unknown, bumpers unknown, camera delay unknown"
    text = DeclaredSenses(pose="odometry", heading="gyro", bumpers="create3", camera_delay_frames=2).describe()
    assert text == "pose odometry (heading from gyro), bumpers create3 (5 zones, their centres), camera delay 2 frame(s)"
    assert "the exact push direction" in DeclaredSenses(pose="truth", bumpers="continuous").describe()


def test_the_conformance_report_says_what_a_body_declares() -> None:
    from protocol.body_check import Report, format_report

    def report(episodes: int, senses: DeclaredSenses | None) -> Report:
        return Report(robot_id="r", checks=[], machine={}, episodes=episodes, senses=senses)

    assert "no episode_start came" in format_report(report(0, None))
    assert "senses       not declared" in format_report(report(1, None))
    declared = DeclaredSenses(pose="odometry", heading="gyro", bumpers="create3")
    assert f"senses       {declared.describe()}" in format_report(report(2, declared))
    assert report(2, declared).as_dict()["senses"] == {"pose": "odometry", "heading": "gyro", "bumpers": "create3"}
    assert report(1, None).as_dict()["senses"] is None


def test_recordings_schema_takes_the_declaration() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    from protocol.recording import json_schema

    schema = json_schema(EpisodeStart)
    for senses in (None, DeclaredSenses(pose="odometry", heading="gyro", bumpers="kobuki", camera_delay_frames=1)):
        wire = msgpack.unpackb(encode(EpisodeStart(**EPISODE, senses=senses)))
        jsonschema.validate(wire, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({**msgpack.unpackb(encode(EpisodeStart(**EPISODE))), "senses": {"force": 1}}, schema)
